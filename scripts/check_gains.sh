#!/usr/bin/env bash
# Checks a ROS 2 params YAML against Table 1, eq. (32) and the surface conditions of (21)/(39).
# Usage: scripts/check_gains.sh FILE.yaml [--json OUT] [--observer seso|steso|both]
# Exit codes: 0 all conditions pass, 1 some fail, 2 bad input.
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_controller.check_gains "$@"
