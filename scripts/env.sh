# Sourced by every entry script: the project's venv, the ament index, and loopback-only DDS.
# Usage: source "$(dirname "$0")/env.sh"   (nothing to source by hand: every script does it)
RLV_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export RLV_ROOT
export RLV_VENV="${RLV_VENV:-$RLV_ROOT/.venv}"
# DDS must never discover, listen or send on any interface other than loopback. The Fast DDS
# profile config/fastdds_loopback.xml does it all: UDPv4 on 127.0.0.1 plus shared memory,
# discovery by unicast to 127.0.0.1, no multicast; ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
# keeps discovery on this host. Every listening socket is on 127.0.0.1; the UDPv4 transport
# rmw_fastrtps adds for LOCALHOST still opens two send sockets, on 0.0.0.0 and the external
# address, that send to 127.0.0.1 only (docs/node-graph.md, "DDS on loopback only").
export RLV_FASTDDS_PROFILE="$RLV_ROOT/config/fastdds_loopback.xml"
if [ ! -r "$RLV_FASTDDS_PROFILE" ]; then
  echo "env.sh: error: the loopback DDS profile $RLV_FASTDDS_PROFILE is missing" >&2
  exit 1
fi
export FASTRTPS_DEFAULT_PROFILES_FILE="$RLV_FASTDDS_PROFILE"   # the name Fast DDS 2.x reads
export FASTDDS_DEFAULT_PROFILES_FILE="$RLV_FASTDDS_PROFILE"    # the name Fast DDS 3.x reads
unset SKIP_DEFAULT_XML_FILE FASTDDS_BUILTIN_TRANSPORTS
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
unset ROS_STATIC_PEERS ROS_LOCALHOST_ONLY
# A domain of its own unless the caller chose one (e.g. to watch a run from another shell):
# the first id from a PID-derived start whose lock file no other run holds (tests/conftest.py
# takes the same locks). The lock's file descriptor is inherited by the script's processes,
# so the id stays taken until the last of them exits. Lock files nobody holds any more are
# removed by the next run that looks for a domain; a taker checks that the file it locked is
# still the one at the path (a sweep may have removed it in between). Fast DDS supports ids
# 0..101.
_rlv_same_file() {  # fd path: does the open fd still refer to the file at path?
  [ "$(stat -L -c %d:%i "/proc/$$/fd/$1" 2>/dev/null)" = "$(stat -c %d:%i "$2" 2>/dev/null)" ]
}
if [ -z "${ROS_DOMAIN_ID:-}" ]; then
  _rlv_lock_dir="${TMPDIR:-/tmp}/rlv-ros-domains"
  mkdir -p "$_rlv_lock_dir" 2>/dev/null || true
  for _rlv_stale in "$_rlv_lock_dir"/*.lock; do
    [ -e "$_rlv_stale" ] && [ -w "$_rlv_stale" ] || continue
    exec {_rlv_fd}<"$_rlv_stale" || continue
    if flock -n "$_rlv_fd" && _rlv_same_file "$_rlv_fd" "$_rlv_stale"; then
      rm -f "$_rlv_stale"
    fi
    exec {_rlv_fd}<&-
  done
  for _rlv_i in $(seq 0 99); do
    _rlv_id=$(( ( ($$ + _rlv_i) % 100 ) + 1 ))
    # (no redirection on this exec: `exec ... 2>/dev/null` would silence the script's stderr)
    [ -w "$_rlv_lock_dir" ] || break
    exec {_rlv_fd}>"$_rlv_lock_dir/$_rlv_id.lock" || continue
    if flock -n "$_rlv_fd" && _rlv_same_file "$_rlv_fd" "$_rlv_lock_dir/$_rlv_id.lock"; then
      export ROS_DOMAIN_ID=$_rlv_id
      break
    fi
    exec {_rlv_fd}>&-
  done
  [ -n "${ROS_DOMAIN_ID:-}" ] || export ROS_DOMAIN_ID=$(( ($$ % 100) + 1 ))
  unset _rlv_i _rlv_id _rlv_lock_dir _rlv_stale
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
  # Runs scripts/setup.sh when the venv is missing or stale (it is a no-op when fresh). Its
  # messages go to stderr: a script's stdout may be a document (make_robustness.sh > F).
  bash "$RLV_ROOT/scripts/setup.sh" --quiet-if-fresh >&2 || exit $?
  rlv_activate
}
