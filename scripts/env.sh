# Sourced by every entry script: the project's venv, the ament index, and loopback-only DDS.
# Usage: source "$(dirname "$0")/env.sh"   (nothing to source by hand: every script does it)
RLV_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
export RLV_ROOT
export RLV_VENV="${RLV_VENV:-$RLV_ROOT/.venv}"
# DDS must never discover, listen or send on any interface other than loopback. The Fast DDS
# profile config/fastdds_loopback.xml does it all by itself (UDPv4 on 127.0.0.1 plus shared
# memory, discovery by unicast to 127.0.0.1, no multicast), so rmw takes it as it is
# (ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT: every socket of every process on 127.0.0.1).
# SYSTEM_DEFAULT without that profile would multicast on every interface: the profile is
# used only when rlv_common/dds_profile.py (standard library only, run with the host's
# python3) finds it readable and loopback-only; otherwise DDS falls back to LOCALHOST
# (discovery on this host, but rmw's own send sockets off loopback). A profile in the
# working directory (DEFAULT_FASTRTPS_PROFILES.xml) is never loaded, and no variable adds
# peers, transports or a discovery server (docs/node-graph.md, "DDS on loopback only").
export RLV_FASTDDS_PROFILE="$RLV_ROOT/config/fastdds_loopback.xml"
unset ROS_STATIC_PEERS ROS_LOCALHOST_ONLY ROS_DISCOVERY_SERVER FASTDDS_BUILTIN_TRANSPORTS \
  FASTDDS_ENVIRONMENT_FILE
export SKIP_DEFAULT_XML_FILE=1
_rlv_dds_check="$RLV_ROOT/ros2_ws/src/rlv_common/rlv_common/dds_profile.py"
# A profile already found usable (same profile, same checker) is not checked again.
_rlv_dds_ok="$RLV_VENV/.rlv-stamps/dds-profile-ok"
_rlv_dds_hash=$(cat "$RLV_FASTDDS_PROFILE" "$_rlv_dds_check" 2>/dev/null | sha256sum | cut -c1-64)
_rlv_python="$RLV_VENV/bin/python"
[ -x "$_rlv_python" ] || _rlv_python="${PYTHON:-python3}"
if [ -r "$RLV_FASTDDS_PROFILE" ] && { [ "$(cat "$_rlv_dds_ok" 2>/dev/null)" = "$_rlv_dds_hash" ] \
    || _rlv_dds_problems=$("$_rlv_python" -I -S "$_rlv_dds_check" "$RLV_FASTDDS_PROFILE" 2>&1); }
then
  [ -d "${_rlv_dds_ok%/*}" ] && echo "$_rlv_dds_hash" > "$_rlv_dds_ok" 2>/dev/null
  export FASTRTPS_DEFAULT_PROFILES_FILE="$RLV_FASTDDS_PROFILE"   # the name Fast DDS 2.x reads
  export FASTDDS_DEFAULT_PROFILES_FILE="$RLV_FASTDDS_PROFILE"    # the name Fast DDS 3.x reads
  export ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT
else
  echo "env.sh: warning: the loopback DDS profile is not usable" \
    "(${_rlv_dds_problems:-$RLV_FASTDDS_PROFILE is missing or unreadable}); falling back to" \
    "ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (discovery on this host only)" >&2
  unset FASTRTPS_DEFAULT_PROFILES_FILE FASTDDS_DEFAULT_PROFILES_FILE
  export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
fi
unset _rlv_dds_problems _rlv_dds_check _rlv_dds_ok _rlv_dds_hash _rlv_python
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
# One BLAS / OpenMP thread per process, as Dask gives its workers: the stack's arrays are
# small, and OpenBLAS's extra threads spin after each call on a core another process (a node
# of the graph, a campaign worker) needs: a 500 s flight's summary took 250 ms of CPU with
# them and 120 ms without, with the same figures (docs/architecture.md, "The compiled
# per-step path").
export OPENBLAS_NUM_THREADS="${OPENBLAS_NUM_THREADS:-1}"
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
export MKL_NUM_THREADS="${MKL_NUM_THREADS:-1}"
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
