# Sourced by every entry script: the project's venv, the ament index, and loopback-only DDS.
# Usage: source "$(dirname "$0")/env.sh"   (nothing to source by hand: every script does it)
RLV_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export RLV_ROOT
export RLV_VENV="${RLV_VENV:-$RLV_ROOT/.venv}"
# DDS must never discover or send on any interface other than loopback.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
unset ROS_STATIC_PEERS
# A domain of its own unless the caller chose one (e.g. to watch a run from another shell):
# the first id from a PID-derived start whose lock file no other run holds (tests/conftest.py
# takes the same locks). The lock's file descriptor is inherited by the script's processes,
# so the id stays taken until the last of them exits. Fast DDS supports ids 0..101.
if [ -z "${ROS_DOMAIN_ID:-}" ]; then
  _rlv_lock_dir="${TMPDIR:-/tmp}/rlv-ros-domains"
  mkdir -p "$_rlv_lock_dir" 2>/dev/null || true
  for _rlv_i in $(seq 0 99); do
    _rlv_id=$(( ( ($$ + _rlv_i) % 100 ) + 1 ))
    # (no redirection on this exec: `exec ... 2>/dev/null` would silence the script's stderr)
    [ -w "$_rlv_lock_dir" ] || break
    exec {_rlv_fd}>"$_rlv_lock_dir/$_rlv_id.lock" || continue
    if flock -n "$_rlv_fd"; then
      export ROS_DOMAIN_ID=$_rlv_id
      break
    fi
    exec {_rlv_fd}>&-
  done
  [ -n "${ROS_DOMAIN_ID:-}" ] || export ROS_DOMAIN_ID=$(( ($$ % 100) + 1 ))
  unset _rlv_i _rlv_id _rlv_lock_dir
fi
export RMW_IMPLEMENTATION=rmw_fastrtps_cpp
# The compiled flight software's machine code (numba cache), warmed by setup.sh.
export NUMBA_CACHE_DIR="${NUMBA_CACHE_DIR:-$RLV_VENV/numba-cache}"
export PYTHONUNBUFFERED=1
export MPLBACKEND=Agg
rlv_activate() {
  # shellcheck disable=SC1091
  source "$RLV_VENV/bin/activate"
  export AMENT_PREFIX_PATH="$RLV_VENV"
}
rlv_ensure_setup() {
  # Runs scripts/setup.sh when the venv is missing or stale (it is a no-op when fresh).
  bash "$RLV_ROOT/scripts/setup.sh" --quiet-if-fresh || exit $?
  rlv_activate
}
