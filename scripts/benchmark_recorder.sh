#!/usr/bin/env bash
# Recorder throughput (msg/s, MB/s) and the bag size of a 500 s flight.
# Usage: scripts/benchmark_recorder.sh [--steps N] [--flight-duration S] [--skip-flight]
#   [--json FILE]   (a benchmark: reports speed, never fails on it)
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_bringup.benchmark_recorder "$@"
