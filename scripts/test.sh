#!/usr/bin/env bash
# Runs the whole test suite (unit, integration over real DDS on loopback, regression).
# Extra arguments go to pytest, e.g. scripts/test.sh -k observer -x
set -uo pipefail
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
cd "$RLV_ROOT"
start=$(date +%s)
python -m pytest "$@"
rc=$?
echo "test.sh: pytest exit code $rc after $(( $(date +%s) - start )) s"
if [ "$rc" = 5 ]; then
  echo "test.sh: pytest collected no tests: that is a failure" >&2
  exit 1
fi
exit "$rc"
