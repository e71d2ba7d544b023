#!/usr/bin/env bash
# docs/robustness.md from campaign directories (generator only; scripts/run_study.sh flies them).
# Usage: scripts/make_robustness.sh DIR... [--figures DIR] [--figure-prefix P] > docs/robustness.md
source "$(dirname "$0")/env.sh"
rlv_ensure_setup >&2
exec python -m rlv_campaign.robustness "$@"
