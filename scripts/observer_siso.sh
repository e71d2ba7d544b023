#!/usr/bin/env bash
# SISO observer test of Sec. V (Table 2, Fig. 3): SESO vs STESO on dx/dt = Delta_f(t).
# Usage: scripts/observer_siso.sh [--json FILE] [--plot FILE.png] [--observer seso|steso|both]
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_analysis.observer_siso "$@"
