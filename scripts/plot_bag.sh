#!/usr/bin/env bash
# The standard figures (Figs. 4-9, observers) and summary.json of any recorded run; the time
# series only when asked for (--timeseries).
# Usage: scripts/plot_bag.sh BAG [--out DIR] [--prefix NS] [--torque-limit N_M]
#   [--timeseries FILE.parquet|FILE.csv] [--quiet]
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_analysis.plot_bag "$@"
