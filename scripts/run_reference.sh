#!/usr/bin/env bash
# In-process reference closed loop (plant, guidance, observers, controllers in one process).
# Usage: scripts/run_reference.sh [--scenario proposed|steso|compared|linear] [--gains paper|theory]
#          [--observer seso|steso] [--controller proposed|compared|linear] [--duration S]
#          [--params FILE] [--summary FILE.json] [--timeseries FILE.csv] [--plots DIR] [--quiet]
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_bringup.reference "$@"
