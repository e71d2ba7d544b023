#!/usr/bin/env bash
# Speed of the node graph against this machine's floor (a ring of as many processes), and of
# the composed mode. Usage: scripts/benchmark_graph.sh [--duration S] [--json FILE]
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_bringup.benchmark_graph "$@"
