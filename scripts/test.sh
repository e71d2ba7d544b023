#!/usr/bin/env bash
# Runs the whole test suite (unit, integration over real DDS on loopback, regression).
# Extra arguments go to pytest, e.g. scripts/test.sh -k observer -x
#   scripts/test.sh --quick   the everyday subset: every test not marked `integration` (real
#                             node processes over DDS) or `slow` (more than ~20 s), from every
#                             layer (tests/core, graph, bags, campaign, tools); CI runs all.
#   scripts/test.sh tests/core   one layer
# The tests run in RLV_TEST_WORKERS worker processes (pytest-xdist; default: the machine's
# cores, at most 4; 0: in this process), a test file per worker at a time (--dist loadfile),
# so each file's module fixtures are built once, the files with slow tests first (the order
# of tests/conftest.py; --no-loadscope-reorder keeps it). Every test holds a ROS domain of
# its own, so workers never see each other's graphs (tests/conftest.py).
set -uo pipefail
marker=()
if [ "${1:-}" = "--quick" ]; then
  shift
  marker=(-m "not integration and not slow")
fi
cores=$(nproc 2>/dev/null || echo 1)
workers=${RLV_TEST_WORKERS:-$(( cores < 4 ? cores : 4 ))}
if ! [[ "$workers" =~ ^[0-9]+$ ]]; then
  echo "test.sh: RLV_TEST_WORKERS must be a whole number of worker processes (0: none), got '$workers'" >&2
  exit 2
fi
parallel=()
if [ "$workers" -gt 0 ]; then
  parallel=(-n "$workers" --dist loadfile --no-loadscope-reorder)
fi
source "$(dirname "$0")/env.sh"
rlv_ensure_setup
cd "$RLV_ROOT"
start=$(date +%s)
echo "test.sh: $workers worker process(es) (RLV_TEST_WORKERS)"
python -m pytest "${parallel[@]}" "${marker[@]}" "$@"
rc=$?
echo "test.sh: pytest exit code $rc after $(( $(date +%s) - start )) s"
# pytest's own codes mapped to the project's (README, "Exit codes"): 0 all passed,
# 1 a test failed (or pytest's internal error, or no test collected), 2 bad arguments
# (pytest's usage error 4), 130 interrupted (pytest's 2).
case "$rc" in
  0) exit 0 ;;
  2) exit 130 ;;
  4) exit 2 ;;
  5) echo "test.sh: pytest collected no tests: that is a failure" >&2; exit 1 ;;
  *) exit 1 ;;
esac
