"""scripts/compare_observers.sh end to end on a short flight (2 s, two scenarios).

Checks that (a) each scenario is flown and recorded, (b) the SESO node fed with the replayed
inputs of the recorded flight reproduces the closed loop's own recorded estimates to 1e-9
(same inputs, same code, docs/architecture.md) while the STESO node, fed identically,
gives different estimates, both scored against the recorded truth, and (c) report.md holds
Table 2, Table 4 (from the bags, equal to run_sim's own summary from the monitor's rows)
and the figures it links.
"""
import json
import os
import subprocess
import sys

import pytest

pytestmark = [pytest.mark.integration, pytest.mark.slow]


def test_compare_observers_pipeline(tmp_path, ros_domain_id):
    out = tmp_path / 'cmp'
    result = subprocess.run(
        [sys.executable, '-m', 'rlv_analysis.compare_observers', '--out', str(out),
         '--duration', '2', '--scenarios', 'proposed', 'compared'],
        capture_output=True, text=True, timeout=900)
    assert result.returncode == 0, result.stdout + result.stderr
    scores = json.loads((out / 'open_loop_scores.json').read_text())
    for loop in ('outer', 'inner'):
        assert scores[loop]['compared_steps'] == 201
        assert scores[loop]['seso_vs_closed_loop_max_abs_diff'] <= 1e-9
        seso, steso = scores[loop]['seso']['whole'], scores[loop]['steso']['whole']
        assert seso['samples'] == steso['samples'] == 200  # truth: steps 0 .. 199
        assert seso['rms'] != steso['rms']
    table4 = json.loads((out / 'table4.json').read_text())
    for scenario in ('proposed', 'compared'):
        monitor = json.loads((out / 'runs' / scenario / 'summary.json').read_text())
        for axis, value in monitor['max_abs_attitude_error_deg'].items():  # noqa: B007
            assert table4[scenario][axis] == pytest.approx(value, rel=1e-12, abs=1e-12)
    report = (out / 'report.md').read_text()
    for heading in ('## Table 2', '## Table 4', '## Open loop', '## Figures'):
        assert heading in report
    assert '| 1.028 | 0.18 | 0.89 |' in report and '0.1292' in report
    linked = [line.split('](')[1].rstrip(')') for line in report.splitlines()
              if line.startswith('![')]
    assert len(linked) >= 10
    for path in linked:
        assert os.path.getsize(out / path) > 1000, path
