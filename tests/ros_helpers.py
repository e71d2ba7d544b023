"""Helpers for integration tests with real ROS 2 processes over DDS on loopback.

- `ProcessGroup`: start node processes (each in a process group of its own, output to log
  files) and guarantee on exit that every one of them, and every process they started, is
  gone (SIGINT -> SIGTERM -> SIGKILL), then assert there are no leftovers.
- `leftover_pids` / `assert_no_leftovers`: the leftover-process check.
- `TopicProbe`: an in-process rclpy node that records messages of some topics, with waiters.
- `python_module` / `node_argv`: command lines for ``python -m <module> --ros-args ...``.

Use together with the ``ros_domain_id`` fixture of ``tests/conftest.py``, which exports a
domain of the test's own to the children.
"""
import os
import signal
import sys
import tempfile
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rlv_bringup.core import scenarios
from rlv_common.processes import (
    clean_zombie_shm,
    group_alive,
    ManagedProcess,
    shm_snapshot,
    stop_all,
)
from rlv_common.qos import DATA_QOS


def python_module(module, *args):
    """``[python, -m, module, *args]`` with this interpreter (the venv's)."""
    return [sys.executable, '-m', module, *map(str, args)]


def node_argv(module, node_name=None, params_file=None, params=None, extra=()):
    """Command line of a node executable with ROS arguments.

    Parameters
    ----------
    params : dict, optional
        ``-p name:=value`` overrides (values formatted as YAML scalars).
    """
    argv = python_module(module, *extra) + ['--ros-args']
    if node_name:
        argv += ['-r', f'__node:={node_name}']
    if params_file:
        argv += ['--params-file', str(params_file)]
    for name, value in (params or {}).items():
        if isinstance(value, bool):
            value = 'true' if value else 'false'
        argv += ['-p', f'{name}:={value}']
    return argv


def leftover_pids(pids):
    """The pids (process-group leaders) among ``pids`` whose group still has a process."""
    return [pid for pid in pids if group_alive(pid)]


def assert_no_leftovers(pids, timeout=2.0):
    """Fail the test if any process group among ``pids`` is still alive after ``timeout``."""
    deadline = time.monotonic() + timeout
    alive = leftover_pids(pids)
    while alive and time.monotonic() < deadline:
        time.sleep(0.05)
        alive = leftover_pids(pids)
    assert not alive, f'leftover processes (group ids): {alive}'


class ProcessGroup:
    """Context manager for test child processes with guaranteed cleanup.

    Examples
    --------
    >>> with ProcessGroup() as group:                       # doctest: +SKIP
    ...     plant = group.start('plant', node_argv('rlv_dynamics.plant_node'))
    ...     assert group.wait(plant, 30) == 0
    """

    def __init__(self, log_dir=None, env=None):
        self._own_dir = log_dir is None
        self.log_dir = log_dir or tempfile.mkdtemp(prefix='rlv-test-logs-')
        self.env = dict(os.environ if env is None else env)
        self.procs = []
        self.killed = []
        self._shm_before = shm_snapshot()

    def start(self, name, argv, env=None):
        """Start a child; its stdout/stderr go to ``<log_dir>/<name>.log``."""
        log = open(os.path.join(self.log_dir, f'{name}.log'), 'wb')
        try:
            proc = ManagedProcess(name, argv, env=dict(self.env, **(env or {})),
                                  stdout=log, stderr=log)
        finally:
            log.close()
        self.procs.append(proc)
        return proc

    def log(self, proc):
        """The child's output so far (stdout and stderr)."""
        with open(os.path.join(self.log_dir, f'{proc.name}.log'), 'rb') as stream:
            return stream.read().decode(errors='replace')

    def logs(self):
        """All children's outputs, labelled (for assertion messages)."""
        return '\n'.join(f'--- {proc.name} (exit {proc.poll()}) ---\n{self.log(proc)}'
                         for proc in self.procs)

    def wait(self, proc, timeout):
        """Exit code of ``proc`` or None if it is still running after ``timeout`` s."""
        return proc.wait(timeout=timeout)

    def interrupt(self, proc):
        """Send SIGINT to a child's group (as Ctrl-C in its terminal would)."""
        proc.signal_group(signal.SIGINT)

    def stop(self):
        """Stop every child (escalating) and clean the shared memory of killed ones."""
        self.killed = stop_all(self.procs)
        if self.killed:
            clean_zombie_shm(self._shm_before)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
        assert_no_leftovers([proc.pid for proc in self.procs])
        return False


class TopicProbe:
    """An in-process node recording every message of some topics (for test assertions).

    Parameters
    ----------
    topics : dict
        ``{topic_name: message_type}``.
    qos : rclpy.qos.QoSProfile, optional
        Default: the graph's data QoS.
    """

    def __init__(self, topics, qos=None, node_name='rlv_test_probe'):
        self._rclpy = rclpy
        self._context = rclpy.Context()
        rclpy.init(context=self._context)
        self.node = rclpy.create_node(node_name, context=self._context)
        self.messages = {topic: [] for topic in topics}
        for topic, msg_type in topics.items():
            self.node.create_subscription(
                msg_type, topic, self.messages[topic].append, qos or DATA_QOS)
        self.executor = SingleThreadedExecutor(context=self._context)
        self.executor.add_node(self.node)

    def spin_for(self, seconds):
        """Process incoming messages for ``seconds``."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.02)

    def spin_until(self, predicate, timeout):
        """Spin until ``predicate()`` is true; returns its final value."""
        deadline = time.monotonic() + timeout
        while not predicate() and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.02)
        return predicate()

    def wait_for_messages(self, topic, count, timeout):
        """Spin until ``topic`` has ``count`` messages; returns them."""
        self.spin_until(lambda: len(self.messages[topic]) >= count, timeout)
        return self.messages[topic]

    def close(self):
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self._rclpy.try_shutdown(context=self._context)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False


def processes_with(text):
    """PIDs of live processes whose command line contains ``text`` (e.g. a run directory)."""
    found = []
    for entry in os.listdir('/proc'):
        if not entry.isdigit() or int(entry) == os.getpid():
            continue
        try:
            with open(f'/proc/{entry}/cmdline', 'rb') as stream:
                cmdline = stream.read().replace(b'\0', b' ').decode(errors='replace')
            with open(f'/proc/{entry}/stat', 'rb') as stream:
                state = stream.read().split(b') ')[-1][:1]
        except OSError:
            continue
        if text in cmdline and state != b'Z':
            found.append(int(entry))
    return found


def assert_no_processes_with(text, timeout=2.0):
    """Fail if a process whose command line contains ``text`` is still alive."""
    deadline = time.monotonic() + timeout
    alive = processes_with(text)
    while alive and time.monotonic() < deadline:
        time.sleep(0.05)
        alive = processes_with(text)
    assert not alive, f'leftover processes mentioning {text!r}: {alive}'


def installed_param_file(name='paper.yaml'):
    """Path of a parameter file installed with rlv_bringup (share/rlv_bringup/config)."""
    return os.path.join(scenarios.config_dir(), name)
