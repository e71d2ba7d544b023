#!/usr/bin/env bash
# Replay a recorded bag with its timing and QoS (see docs/recording.md).
# Usage: scripts/replay.sh --help
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_recorder.replay_node "$@"
