"""Suite-wide guards: loopback-only DDS and a ROS domain of this test run's own.

Set before any test imports rclpy, so that every node created in-process or in a child
process (which inherits os.environ) stays on loopback and never sees another run.
"""
import fcntl
import itertools
import os
import sys
import tempfile

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.pop('ROS_STATIC_PEERS', None)
os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
os.environ['MPLBACKEND'] = 'Agg'
os.environ['PYTHONUNBUFFERED'] = '1'
if 'AMENT_PREFIX_PATH' not in os.environ:
    os.environ['AMENT_PREFIX_PATH'] = sys.prefix

# Fast DDS supports domain ids 0..101. Every id a test run uses is held with an exclusive
# flock on /tmp/rlv-ros-domains/<id>.lock for as long as it is in use, so parallel test runs
# (and scripts) on one machine never share a domain; the run's default id is held for the
# whole session, and each test that asks for `ros_domain_id` gets one of its own.
_LOCK_DIR = os.path.join(tempfile.gettempdir(), 'rlv-ros-domains')
_FIRST_ID, _LAST_ID = 1, 100
_search_start = itertools.count((os.getpid() * 7) % (_LAST_ID - _FIRST_ID + 1))


def _acquire_domain():
    """Return (domain_id, open lock file) for a domain no other process holds."""
    os.makedirs(_LOCK_DIR, exist_ok=True)
    span = _LAST_ID - _FIRST_ID + 1
    start = next(_search_start)
    for offset in range(span):
        domain = _FIRST_ID + (start + offset) % span
        handle = open(os.path.join(_LOCK_DIR, f'{domain}.lock'), 'w')
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            handle.close()
            continue
        return domain, handle
    raise RuntimeError(f'no free ROS domain id in {_FIRST_ID}..{_LAST_ID} (all locked)')


_SESSION_DOMAIN, _SESSION_LOCK = _acquire_domain()
os.environ['ROS_DOMAIN_ID'] = str(_SESSION_DOMAIN)


@pytest.fixture
def ros_domain_id(monkeypatch):
    """A ROS_DOMAIN_ID held by this test alone on this machine (also exported to children)."""
    domain, handle = _acquire_domain()
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    try:
        yield domain
    finally:
        handle.close()


REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture
def repo_root():
    """Absolute path of the repository root."""
    return REPO_ROOT
