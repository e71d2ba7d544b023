#!/usr/bin/env bash
# Topics, types, counts, rates, duration and completeness of a bag.
# Usage: scripts/bag_info.sh BAG [--json] [--skip-damaged] [--repair]
#   exit 0 complete, 1 damaged but shown (--skip-damaged), 2 damaged (named in one line) or not a bag
# Interrupted during the set-up: 130/143 like the program itself (exec resets the traps).
trap 'exit 130' INT
trap 'exit 143' TERM
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_recorder.bag_info "$@"
