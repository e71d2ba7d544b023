#!/usr/bin/env bash
# Monte Carlo campaign of the reference closed loop on Dask (loopback LocalCluster by default).
# Usage: scripts/run_campaign.sh CAMPAIGN.yaml [--runs N] [--seed S] [--duration S]
#          [--workers W | --scheduler tcp://HOST:PORT] [--out DIR] [--resume DIR] [--quiet]
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_campaign.cli "$@"
