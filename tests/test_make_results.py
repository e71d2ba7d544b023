"""The report of make_results (results_report): the template filled from stored summaries.

`report_from_json` refills docs/results.md from docs/results/*.json; the checks read the
numbers back from the JSON files themselves, so a placeholder wired to the wrong figure or
left unfilled fails here.
"""
import json
import pathlib
import re
import shutil

import pytest
from rlv_analysis import results_report, results_tables

DOCS = pathlib.Path(__file__).resolve().parent.parent / 'docs'


@pytest.fixture()
def out_dir(tmp_path):
    shutil.copytree(DOCS / 'results', tmp_path / 'results')
    return tmp_path


def _report(out_dir):
    assert results_report.report_from_json(str(out_dir)) == 0
    return (out_dir / 'results.md').read_text(encoding='utf-8')


def _summary(out_dir, name):
    return json.loads((out_dir / 'results' / f'{name}.json').read_text(encoding='utf-8'))


def test_every_placeholder_is_filled_and_every_section_used(out_dir):
    text = _report(out_dir)
    assert '${' not in text and '%%' not in text
    sections = set(results_report.load_template())
    # The alternatives of one sentence are exclusive; every other section appears.
    assert {'report', 'discussion', 'sideslip', 'torque', 'sensitivity', 'theory', 'compared',
            'convergence', 'peak_rates', 'observers', 'trajectory', 'speed'} <= sections


def test_table4_and_prose_carry_the_summaries_numbers(out_dir):
    text = _report(out_dir)
    fmt = results_tables.fmt
    prop = _summary(out_dir, 'proposed_paper')
    errors = prop['max_abs_attitude_error_deg']
    row = next(line for line in text.splitlines() if line.startswith('| alpha |'))
    assert row.split(' | ')[3] == fmt(errors['alpha'])
    after_beta = prop['max_abs_attitude_error_after_convergence_deg']['beta']
    assert f'row instead ({fmt(after_beta)} deg here)' in ' '.join(text.split())
    assert f"proposed / paper is saturated for {fmt(prop['torque']['saturated_time_s'])} s" \
        in ' '.join(text.split())


def test_discussion_bullets_are_wrapped_to_the_report_width(out_dir):
    text = _report(out_dir)
    discussion = text.split('## Discussion')[1].split('## Wind-up')[0]
    bullets = [line for line in discussion.splitlines() if line.startswith(('- ', '  '))]
    assert len([line for line in bullets if line.startswith('- ')]) == 9
    assert max(len(line) for line in bullets) <= results_report.REPORT_COLUMNS


def test_optional_parts_follow_the_stored_files(out_dir):
    (out_dir / 'results' / 'benchmark.json').unlink()
    (out_dir / 'results' / 'observers_same_flight_paper.json').unlink()
    text = _report(out_dir)
    assert 'No `results/benchmark.json`' in text
    assert "the paper's Table 2 sense" not in text
    assert re.search(r'^- \*\*Trajectory', text, flags=re.M)


def test_a_missing_value_is_an_error_not_a_blank():
    template = results_report.load_template('%% section s\nvalue ${x}\n')
    assert results_report._fill(template, 's', x='1') == 'value 1\n'
    with pytest.raises(KeyError):
        results_report._fill(template, 's')
