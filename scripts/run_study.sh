#!/usr/bin/env bash
# The robustness study: every campaign of campaigns/study/ on one Dask cluster (resumable:
# run it again to continue), then docs/robustness.md and docs/figures/robustness/.
# Usage: scripts/run_study.sh [--runs N] [--workers W | --scheduler tcp://HOST:PORT]
#          [--out DIR] [--campaigns FILE...] [--docs FILE] [--figures DIR] [--no-report]
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_campaign.study "$@"
