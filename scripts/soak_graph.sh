#!/usr/bin/env bash
# Run N short flights in a row (default 50, recorded) and report hangs, start-up and
# shut-down times (p50/p99) and recorded runs with a per-topic count difference.
# Usage: scripts/soak_graph.sh [--runs N] [--duration S] [--no-record] [--json FILE]
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_bringup.soak "$@"
