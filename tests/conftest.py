"""Suite-wide guards: loopback-only DDS and a ROS domain of this test run's own.

Set before any test imports rclpy, so that every node created in-process or in a child
process (which inherits os.environ) stays on loopback and never sees another run: the same
rule as scripts/env.sh (`rlv_common.dds_profile.loopback_environment`): the Fast DDS profile
config/fastdds_loopback.xml with ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT (every socket
on 127.0.0.1, discovery by unicast to 127.0.0.1) when the profile is readable and
loopback-only by itself, else LOCALHOST without it (docs/node-graph.md, "DDS on loopback
only").
"""
import fcntl
import itertools
import os
import sys
import tempfile
import warnings

import pytest
from rlv_common import dds_profile
from rlv_common.processes import clean_orphan_shm

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
FASTDDS_PROFILE = os.path.join(REPO_ROOT, 'config', 'fastdds_loopback.xml')
_environment, _profile_problems = dds_profile.loopback_environment(os.environ, FASTDDS_PROFILE)
if _profile_problems:
    warnings.warn('the loopback DDS profile is not usable ({}); DDS falls back to '
                  'ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST'.format('; '.join(_profile_problems)))
for _name in set(os.environ) - set(_environment):
    del os.environ[_name]
os.environ.update(_environment)
os.environ['RLV_FASTDDS_PROFILE'] = FASTDDS_PROFILE
DISCOVERY_RANGE = os.environ[dds_profile.RANGE_VARIABLE]
os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
os.environ['MPLBACKEND'] = 'Agg'
os.environ['PYTHONUNBUFFERED'] = '1'
if 'AMENT_PREFIX_PATH' not in os.environ:
    os.environ['AMENT_PREFIX_PATH'] = sys.prefix

# Fast DDS supports domain ids 0..101. Every id a test run uses is held with an exclusive
# flock on /tmp/rlv-ros-domains/<id>.lock for as long as it is in use, so parallel test runs
# (and scripts) on one machine never share a domain; the run's default id is held for the
# whole session, and each test that asks for `ros_domain_id` gets one of its own. A lock
# file is removed by its holder when it is done with it, and lock files nobody holds (a run
# that was killed) by the next run that looks for a domain; a taker checks that the file it
# locked is still the one at the path (scripts/env.sh does the same).
_LOCK_DIR = os.path.join(tempfile.gettempdir(), 'rlv-ros-domains')
_FIRST_ID, _LAST_ID = 1, 100
_search_start = itertools.count((os.getpid() * 7) % (_LAST_ID - _FIRST_ID + 1))


def _same_file(handle, path):
    try:
        held, current = os.fstat(handle.fileno()), os.stat(path)
    except OSError:
        return False
    return (held.st_dev, held.st_ino) == (current.st_dev, current.st_ino)


def _try_lock(path, mode='a'):
    """The open, exclusively locked file at ``path``, or None if another process holds it."""
    try:
        handle = open(path, mode)
    except OSError:
        return None
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        handle.close()
        return None
    if not _same_file(handle, path):
        handle.close()
        return None
    return handle


def sweep_stale_domain_locks(lock_dir=_LOCK_DIR):
    """Remove the lock files no process holds; returns their names."""
    removed = []
    for name in sorted(os.listdir(lock_dir)) if os.path.isdir(lock_dir) else ():
        if not name.endswith('.lock'):
            continue
        path = os.path.join(lock_dir, name)
        handle = _try_lock(path, 'r')
        if handle is not None:
            release_domain(handle)
            removed.append(name)
    return removed


def release_domain(handle):
    """Remove the lock file of a held domain, then release it."""
    try:
        if _same_file(handle, handle.name):
            os.unlink(handle.name)
    except OSError:
        pass
    handle.close()


def _acquire_domain():
    """Return (domain_id, open lock file) for a domain no other process holds."""
    os.makedirs(_LOCK_DIR, exist_ok=True)
    span = _LAST_ID - _FIRST_ID + 1
    start = next(_search_start)
    for offset in range(span):
        domain = _FIRST_ID + (start + offset) % span
        handle = _try_lock(os.path.join(_LOCK_DIR, f'{domain}.lock'))
        if handle is not None:
            return domain, handle
    raise RuntimeError(f'no free ROS domain id in {_FIRST_ID}..{_LAST_ID} (all locked)')


sweep_stale_domain_locks()
_SESSION_DOMAIN, _SESSION_LOCK = _acquire_domain()
os.environ['ROS_DOMAIN_ID'] = str(_SESSION_DOMAIN)


def _file_weight(items):
    """0 for a file with a `slow` test, 1 with an `integration` test, else 2."""
    marks = {mark.name for item in items for mark in item.iter_markers()}
    return 0 if 'slow' in marks else 1 if 'integration' in marks else 2


def pytest_collection_modifyitems(config, items):
    """The files with slow tests first, then those with integration tests, then the rest
    (each group in collection order, each file's tests together and in order): the parallel
    run (scripts/test.sh, pytest-xdist --dist loadfile --no-loadscope-reorder) hands out
    files in this order, so no long file starts last while the other workers are idle."""
    files = {}
    for item in items:
        files.setdefault(item.path, []).append(item)
    weight = {path: _file_weight(file_items) for path, file_items in files.items()}
    items[:] = sorted(items, key=lambda item: weight[item.path])


def pytest_unconfigure(config):
    """Give the session's domain back, remove its lock file and orphaned Fast DDS files."""
    release_domain(_SESSION_LOCK)
    clean_orphan_shm()


@pytest.fixture
def ros_domain_id(monkeypatch):
    """A ROS_DOMAIN_ID held by this test alone on this machine (also exported to children)."""
    domain, handle = _acquire_domain()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', DISCOVERY_RANGE)
    try:
        yield domain
    finally:
        release_domain(handle)


@pytest.fixture
def repo_root():
    """Absolute path of the repository root."""
    return REPO_ROOT
