#!/usr/bin/env bash
# Replay a recorded bag with its timing and QoS (see docs/recording.md).
# Usage: scripts/replay.sh BAG [--rate R | --as-fast-as-possible] [--clock] [--skip-damaged]
#   [--topics T ...]
#   [--exclude T ...] [--loop] [--start-offset S] [--remap OLD:=NEW ...] [--namespace NS ...]
#   [--sync TOPIC ... [--sync-on T ...]] [--wait-for-subscribers N] [--delay S]
#   exit 0 done, 2 bad input or damaged bag, 4 sync timeout, 130 Ctrl-C, 143 SIGTERM
# Interrupted during the set-up: 130/143 like the program itself (exec resets the traps).
trap 'exit 130' INT
trap 'exit 143' TERM
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_recorder.replay_node "$@"
