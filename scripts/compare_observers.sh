#!/usr/bin/env bash
# SESO vs STESO on identical recorded inputs; writes DIR/report.md with figures.
# Usage: scripts/compare_observers.sh [--out DIR] [--duration S] [--gains paper|theory]
#   [--scenarios proposed steso compared] [--replay-from proposed]
#   [--observer NAME=COMMAND ...]   (an observer of your own beside them, docs/node-contract.md)
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_analysis.compare_observers "$@"
