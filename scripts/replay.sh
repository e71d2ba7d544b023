#!/usr/bin/env bash
# Replay a recorded bag with its timing and QoS (see docs/recording.md).
# Usage: scripts/replay.sh BAG [--rate R | --as-fast-as-possible] [--clock] [--topics T ...]
#   [--exclude T ...] [--loop] [--start-offset S] [--remap OLD:=NEW ...] [--namespace NS ...]
#   [--sync TOPIC ... [--sync-on T ...]] [--wait-for-subscribers N] [--delay S]
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_recorder.replay_node "$@"
