"""Lockstep flights on the node graph equal the in-process reference loop at every step.

Each test runs ``python -m rlv_bringup.launcher`` (what scripts/run_sim.sh runs): seven node
processes (plant, guidance, two observers, two controllers, monitor) over DDS on loopback,
with a ROS domain of the test's own, then runs `rlv_bringup.core.closed_loop.ClosedLoop` on
the same resolved scenario in this process and compares every column of the time series at
every step. Tolerance 1e-9 (absolute): the graph calls the same core functions in the same
order on the same float64 values (a CDR float64 round trip is exact), so any difference
means a step was taken with a wrong, stale or re-ordered input; in practice the runs are
bit for bit equal.

Swapping the SESO nodes for the STESO nodes must change the estimate topics and still match
the reference ``steso`` run. Every process started is gone when a test ends.
"""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from ros_helpers import assert_no_processes_with

pytestmark = pytest.mark.integration

ATOL = 1e-9
DURATION_S = 3.0
RUN_TIMEOUT_S = 120.0


def run_graph(tmp_path, *extra, duration=DURATION_S):
    """Run the launcher; returns (exit code, stderr, TimeSeries, summary dict)."""
    from rlv_bringup.core.timeseries import TimeSeries
    run_dir = str(tmp_path / 'run')
    csv_path = str(tmp_path / 'graph.csv')
    argv = [sys.executable, '-m', 'rlv_bringup.launcher', '--duration', str(duration),
            '--run-dir', run_dir, '--timeseries', csv_path, '--quiet', *extra]
    proc = subprocess.run(argv, capture_output=True, text=True, timeout=RUN_TIMEOUT_S)
    assert_no_processes_with(run_dir)
    series = TimeSeries.from_csv(csv_path) if os.path.exists(csv_path) else None
    summary_path = os.path.join(run_dir, 'summary.json')
    summary = None
    if os.path.exists(summary_path):
        with open(summary_path, encoding='utf-8') as stream:
            summary = json.load(stream)
    return proc.returncode, proc.stderr, series, summary, run_dir


def reference(scenario, duration=DURATION_S, **overrides):
    from rlv_bringup.core import closed_loop, scenarios
    spec = scenarios.resolve(scenario, duration_s=duration, **overrides)
    result = closed_loop.ClosedLoop(spec).run()
    assert result.ok, result.message
    return result.timeseries


def assert_same_series(graph, ref):
    assert graph.columns == ref.columns
    assert len(graph) == len(ref), (len(graph), len(ref))
    for name in ref.columns:
        np.testing.assert_allclose(graph[name], ref[name], rtol=0.0, atol=ATOL,
                                   err_msg=f'column {name}')



def test_proposed_lockstep_equals_reference(tmp_path, ros_domain_id):
    code, stderr, series, summary, _ = run_graph(tmp_path, '--no-record')
    assert code == 0, stderr
    assert_same_series(series, reference('proposed'))
    assert summary['status'] == 'ok'
    assert summary['node_graph']['steps'] == round(DURATION_S / 0.01)


def test_steso_nodes_change_the_estimates_and_match_reference(tmp_path, ros_domain_id):
    code, stderr, steso_series, _, _ = run_graph(tmp_path, '--scenario', 'steso',
                                                 '--no-record')
    assert code == 0, stderr
    assert_same_series(steso_series, reference('steso'))
    seso = reference('proposed')
    for name in ('Df_hat_x', 'Df_hat_y', 'Df_hat_z', 'Dd_hat_x', 'Dd_hat_y', 'Dd_hat_z'):
        assert np.max(np.abs(steso_series[name] - seso[name])) > 1e-6, name


def test_compared_law_with_recording(tmp_path, ros_domain_id):
    from rlv_bringup.launcher import recorder_available
    bag = tmp_path / 'bag'
    extra = ['--record', str(bag)] if recorder_available() else ['--no-record']
    code, stderr, series, summary, _ = run_graph(tmp_path, '--scenario', 'compared', *extra,
                                                 duration=2.0)
    assert code == 0, stderr
    assert_same_series(series, reference('compared', duration=2.0))
    if recorder_available():
        assert (bag / 'metadata.yaml').exists(), stderr
        assert summary['node_graph']['recorded_to'] == str(bag)


def test_composed_mode_equals_reference(tmp_path, ros_domain_id):
    code, stderr, series, summary, _ = run_graph(tmp_path, '--composed', '--no-record',
                                                 duration=2.0)
    assert code == 0, stderr
    assert summary['node_graph']['composed'] is True
    assert_same_series(series, reference('proposed', duration=2.0))
