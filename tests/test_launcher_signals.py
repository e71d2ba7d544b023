"""run_sim (the launcher) stops every process within 5 s on SIGINT or SIGTERM.

The launcher runs a long flight (seven node processes, each in a process group of its own);
once the flight is under way the test sends the signal to the launcher only (as Ctrl-C in
its terminal would) and checks the exit status (128 + signal), the time to stop (< 5 s, the
escalation SIGINT -> SIGTERM -> SIGKILL is bounded by 4.5 s) and that no process of the run
remains.
"""
import os
import signal
import subprocess
import sys
import time

import pytest

from ros_helpers import assert_no_processes_with, processes_with

pytestmark = pytest.mark.integration

STOP_BOUND_S = 5.0


def _wait_until_flying(run_dir, timeout=40.0):
    rows_log = os.path.join(run_dir, 'logs', 'rlv_monitor.log')
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if os.path.exists(rows_log) and len(processes_with(run_dir)) >= 7:
            time.sleep(2.0)  # nodes are up and stepping
            return True
        time.sleep(0.1)
    return False


@pytest.mark.parametrize('signum', [signal.SIGINT, signal.SIGTERM])
def test_signal_stops_everything_within_5_s(tmp_path, ros_domain_id, signum):
    run_dir = str(tmp_path / 'run')
    argv = [sys.executable, '-m', 'rlv_bringup.launcher', '--duration', '500', '--no-record',
            '--run-dir', run_dir, '--quiet']
    launcher = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, start_new_session=True)
    try:
        assert _wait_until_flying(run_dir), launcher.stderr.read() if launcher.poll() else ''
        assert launcher.poll() is None
        sent = time.monotonic()
        launcher.send_signal(signum)
        _, stderr = launcher.communicate(timeout=15.0)
        elapsed = time.monotonic() - sent
    finally:
        if launcher.poll() is None:
            os.killpg(launcher.pid, signal.SIGKILL)
            launcher.wait()
    assert launcher.returncode == 128 + signum, stderr
    assert 'interrupted' in stderr
    assert elapsed < STOP_BOUND_S, elapsed
    assert_no_processes_with(run_dir, timeout=0.5)
