#!/usr/bin/env bash
# Measures the controller law variants on the reference loop (docs/controllers.md, "Law
# variants: measured"): a Markdown table on stdout.
# Usage: scripts/law_variants.sh [--durations 20 500] [--gains paper] [--from-s 8]
#        [--variants NAME...]
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
exec python -m rlv_bringup.law_variants "$@"
