#!/usr/bin/env bash
# Run the flight on the ROS 2 node graph (one process per node; lockstep by default).
# Usage: scripts/run_sim.sh [--observer seso|steso] [--controller proposed|compared|linear]
#   [--scenario proposed|steso|compared|linear] [--gains paper|theory] [--mode lockstep|realtime]
#   [--duration S] [--params FILE] [--record BAG_DIR] [--no-record] [--summary FILE.json]
#   [--timeseries FILE.csv] [--composed]      (see docs/node-graph.md; --help for all)
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_bringup.launcher "$@"
