#!/usr/bin/env bash
# Topics, types, counts, rates, duration and completeness of a bag.
# Usage: scripts/bag_info.sh BAG [--json] [--repair]   (exit 0 complete, 1 truncated, 2 not a bag)
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_recorder.bag_info "$@"
