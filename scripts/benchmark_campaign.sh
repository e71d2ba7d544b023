#!/usr/bin/env bash
# Campaign throughput: flights/s with 1 and 2 workers, overhead per task, 1000 x 500 s projection.
# Usage: scripts/benchmark_campaign.sh [--flights N] [--duration S] [--short-flights N]
#          [--max-workers W] [--repeats R] [--json FILE]
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_campaign.benchmark "$@"
