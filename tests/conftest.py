"""Suite-wide guards: loopback-only DDS and a ROS domain of this test run's own.

Set before any test imports rclpy, so that every node created in-process or in a child
process (which inherits os.environ) stays on loopback and never sees another run.
"""
import itertools
import os
import sys

import pytest

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.pop('ROS_STATIC_PEERS', None)
os.environ.setdefault('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp')
os.environ['MPLBACKEND'] = 'Agg'
os.environ['PYTHONUNBUFFERED'] = '1'
if 'AMENT_PREFIX_PATH' not in os.environ:
    os.environ['AMENT_PREFIX_PATH'] = sys.prefix

# Fast DDS supports domain ids 0..101. Each test run takes a block of ids from its PID
# (parallel runs on one machine get different blocks with high probability), and each
# test that asks for `ros_domain_id` gets the next id of the block.
_RUN_BASE = (os.getpid() * 7) % 90 + 1
os.environ['ROS_DOMAIN_ID'] = str(_RUN_BASE)
_domain_counter = itertools.count()

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


@pytest.fixture
def ros_domain_id(monkeypatch):
    """A ROS_DOMAIN_ID unique to this test within the run (also exported to children)."""
    domain = (_RUN_BASE + next(_domain_counter)) % 100 + 1
    monkeypatch.setenv('ROS_DOMAIN_ID', str(domain))
    monkeypatch.setenv('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    return domain


@pytest.fixture
def repo_root():
    """Absolute path of the repository root."""
    return REPO_ROOT
