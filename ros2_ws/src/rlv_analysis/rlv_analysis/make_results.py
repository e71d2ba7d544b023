"""Generate docs/results.md and docs/figures/ from actual runs of the reference loop.

Usage::

    python -m rlv_analysis.make_results [--out-dir docs] [--duration 500] [--quiet]
        [--report-only]

Runs the three scenarios (proposed, steso, compared) with both gain sets (paper, theory) for
the full flight, plus sensitivity runs of the proposed scenario with other actuator limits
(`SENSITIVITY_LIMITS_NM`, outer acceleration limit rescaled with it), replays SESO and STESO
open loop on the proposed flights (same-flight observer comparison), then writes:

* ``docs/results.md``: Table 4 of Mu et al. (2019) side by side with the measured figures,
  the convergence times, peak rates, torques (applied, demand, limit), observer errors;
* ``docs/results/<scenario>_<gains>.json``: the summaries the tables are made of;
* ``docs/figures/``: the figures of the proposed/paper run (Figs. 4-9 and the observers), the
  comparison of the three scenarios for each gain set, and the observers of the STESO runs.

Nothing in the report is typed by hand: every number comes from the summaries. The prose is
the template ``rlv_analysis/templates/results.md.in`` (package data): named sections with
``${name}`` placeholders, filled here; ``--report-only`` refills it from the stored summaries.
"""
import argparse
import datetime
import importlib.resources
import os
import platform
import string
import sys
import textwrap

import numpy as np
from rlv_bringup.core import closed_loop, plots, scenarios
from rlv_bringup.core import summary as summary_mod
from rlv_bringup.core import timeseries as tsc

PAPER = {  # Mu et al. 2019: Table 4 and the text of Sec. V around Figs. 5-9
    'proposed': {'alpha': 1.028, 'beta': 0.18, 'gamma': 0.89},
    'compared': {'alpha': 7.2, 'beta': 0.8, 'gamma': 1.0},
    'convergence_outer_s': 1.6,
    'convergence_inner_s': 1.8,
    'peak_rates_deg_s': {'wx': -24.18, 'wy': 2.504, 'wz': 4.859},
    'max_torque_Nm': 4.0e5,
}
SCENARIO_ORDER = ('proposed', 'steso', 'compared')
GAIN_ORDER = ('paper', 'theory')
SENSITIVITY_LIMITS_NM = (5.0e5, 1.0e6, 2.0e6)
TEMPLATE = 'results.md.in'  # the report's prose, in rlv_analysis/templates/
SECTION_MARK = '%% section '
COMMENT_MARK = '%%'
REPORT_COLUMNS = 95  # the discussion's bullets are re-wrapped to this width after filling
# Largest step-to-step change of the torque after the transient, as a fraction of the limit,
# that the report still calls free of chattering.
CHATTER_FRACTION = 0.05


def _fmt(value, digits=3):
    if value is None:
        return 'n/a'
    if isinstance(value, str):
        return value
    if value == 0:
        return '0'
    magnitude = abs(value)
    if magnitude >= 1e5 or magnitude < 1e-3:
        return f'{value:.{digits}g}'
    return f'{value:.{digits}g}' if magnitude < 1 else f'{value:.{digits + 1}g}'


def run_case(spec, label, progress=True):
    """Run one spec; returns (summary, timeseries)."""
    def report(fraction, t_sim, wall):
        print(f'make_results: {label}: {100 * fraction:3.0f} %  t = {t_sim:6.1f} s  '
              f'RTF {t_sim / wall:5.1f}x', file=sys.stderr, flush=True)
    loop = closed_loop.ClosedLoop(spec)
    result = loop.run(progress=report if progress else None)
    summary = summary_mod.summarize(result.timeseries, spec.as_dict(), result.wall_time_s,
                                    result.status, result.message or None)
    return summary, result.timeseries


def _limited_spec(spec, limit):
    """The sensitivity run: torque limit AND outer acceleration limit rescaled together."""
    return scenarios.with_torque_limit(spec, limit)


def table4(summaries):
    """Markdown Table 4: paper beside measured, both gain sets, three scenarios."""
    lines = ['| axis | paper proposed | paper compared | '
             + ' | '.join(f'{s} / {g}' for g in GAIN_ORDER for s in SCENARIO_ORDER) + ' |',
             '|---|---|---|' + '---|' * (len(GAIN_ORDER) * len(SCENARIO_ORDER))]
    for axis in ('alpha', 'beta', 'gamma'):
        cells = [axis, _fmt(PAPER['proposed'][axis]), _fmt(PAPER['compared'][axis])]
        for gains in GAIN_ORDER:
            for name in SCENARIO_ORDER:
                cells.append(_fmt(summaries[(name, gains)]['max_abs_attitude_error_deg'][axis]))
        lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def _row(label, getter, summaries, paper=None):
    cells = [label, paper if paper is not None else '-']
    for gains in GAIN_ORDER:
        for name in SCENARIO_ORDER:
            try:
                cells.append(_fmt(getter(summaries[(name, gains)])))
            except (KeyError, TypeError):
                cells.append('n/a')
    return '| ' + ' | '.join(cells) + ' |'


def _worst(per_axis):
    values = [v for v in (per_axis or {}).values() if v is not None]
    return max(values) if values else None


def _peak_at(summary, loop):
    block = summary['convergence'][loop]
    peak = block.get('peak_deg', block.get('peak_deg_s'))
    return f"{_fmt(peak)} ({_fmt(block['peak_t_s'])})" if peak is not None else None


def detail_table(summaries):
    """Everything else of the comparison, one row per figure."""
    header = ('| figure | paper | '
              + ' | '.join(f'{s} / {g}' for g in GAIN_ORDER for s in SCENARIO_ORDER) + ' |')
    lines = [header, '|---|---|' + '---|' * (len(GAIN_ORDER) * len(SCENARIO_ORDER))]
    add = lines.append
    add(_row('status', lambda s: s['status'], summaries))
    for axis in ('alpha', 'beta', 'gamma'):
        add(_row(f'max abs error after convergence, {axis} [deg]',
                 lambda s, a=axis: s['max_abs_attitude_error_after_convergence_deg'][a],
                 summaries))
    add(_row('convergence outer [s]', lambda s: s['convergence_time_s']['outer'], summaries,
             _fmt(PAPER['convergence_outer_s'])))
    add(_row('settled to end, outer [s]',
             lambda s: s['convergence']['outer']['settled_to_end_s'], summaries))
    add(_row('convergence inner [s]', lambda s: s['convergence_time_s']['inner'], summaries,
             _fmt(PAPER['convergence_inner_s'])))
    add(_row('peak attitude error norm [deg] (at t [s])', lambda s: _peak_at(s, 'outer'),
             summaries))
    add(_row('peak rate error norm [deg/s] (at t [s])', lambda s: _peak_at(s, 'inner'),
             summaries))
    add(_row('outer: below 10 % of peak (held 5 s) [s]',
             lambda s: s['convergence']['outer']['below_fraction_of_peak_s'], summaries,
             _fmt(PAPER['convergence_outer_s'])))
    add(_row('inner: below 10 % of peak (held 5 s) [s]',
             lambda s: s['convergence']['inner']['below_fraction_of_peak_s'], summaries,
             _fmt(PAPER['convergence_inner_s'])))
    for axis in ('wx', 'wy', 'wz'):
        add(_row(f'peak rate {axis} [deg/s] (signed)', lambda s, a=axis: s['peak_rate_deg_s'][a],
                 summaries, _fmt(PAPER['peak_rates_deg_s'][axis])))
    for axis in ('wx', 'wy', 'wz'):
        add(_row(f'max abs rate error {axis} [deg/s]',
                 lambda s, a=axis: s['max_abs_rate_error_deg_s'][a], summaries))
    for axis in 'xyz':
        add(_row(f'max abs torque M_{axis} [N m]', lambda s, a=axis: s['max_abs_torque_Nm'][a],
                 summaries, '< ' + _fmt(PAPER['max_torque_Nm'])))
    for axis in 'xyz':
        add(_row(f'peak demand / limit, {axis}',
                 lambda s, a=axis: s['torque']['demand_over_limit'][a], summaries))
    for axis in 'xyz':
        add(_row(f'max abs M_{axis} after the transient [N m]',
                 lambda s, a=axis: s['torque']['max_abs_after_transient_Nm'][a], summaries))
    add(_row('max step change of M after the transient, worst axis [N m]',
             lambda s: _worst(s['torque']['max_abs_step_change_after_transient_Nm']),
             summaries))
    add(_row('transient end (both loops converged) [s]',
             lambda s: s['torque']['after_transient_from_s'], summaries))
    add(_row('time with an axis saturated [s]', lambda s: s['torque']['saturated_time_s'],
             summaries))
    add(_row('last saturated step [s]', lambda s: s['torque']['last_saturated_t_s'],
             summaries))
    for loop_name, unit in (('outer', 'rad/s'), ('inner', 'rad/s^2')):
        add(_row(f'{loop_name} observer error RMS [{unit}]',
                 lambda s, n=loop_name: s['observer_estimation_error'][n]['rms'], summaries))
        add(_row(f'{loop_name} observer error max after convergence [{unit}]',
                 lambda s, n=loop_name: s['observer_estimation_error'][n][
                     'after_convergence']['max'], summaries))
    add(_row('end Mach', lambda s: s['end']['mach'], summaries, '3'))
    add(_row('end altitude [km]', lambda s: s['end']['altitude_m'] / 1e3, summaries))
    add(_row('max dynamic pressure [kPa]', lambda s: s['flight']['max_qbar_Pa'] / 1e3,
             summaries))
    add(_row('real-time factor', lambda s: s['real_time_factor'], summaries))
    return '\n'.join(lines)


def same_flight_observers(series, spec, after_s):
    """SESO and STESO replayed on the signals of one flight (the paper's Table 2 sense).

    Returns ``{observer: {loop: {'whole': stats, 'after_convergence': stats}}}`` with the
    statistics of `summary.error_stats` (SI units), plus ``after_s`` and the flight's name.
    """
    truth = {'outer': series.columns_array(tsc.OUTER_TRUTH_COLUMNS),
             'inner': series.columns_array(tsc.INNER_TRUTH_COLUMNS)}
    t = series.column('t')
    after = t >= after_s if after_s is not None else np.zeros(len(t), dtype=bool)
    result = {'flight': f'{spec.scenario} / {spec.gains}', 'after_s': after_s, 'errors': {}}
    for kind in ('seso', 'steso'):
        df_hat, dd_hat = closed_loop.replay_observers(series, spec, kind)
        result['errors'][kind] = {}
        for loop, hat in (('outer', df_hat), ('inner', dd_hat)):
            error = hat - truth[loop]
            result['errors'][kind][loop] = {
                'whole': summary_mod.error_stats(error),
                'after_convergence': summary_mod.error_stats(error[after]),
                'series': error}
    return result


def _strip_series(same):
    """The JSON form of `same_flight_observers` (without the error arrays)."""
    return {'flight': same['flight'], 'after_s': same['after_s'],
            'errors': {kind: {loop: {k: v for k, v in block.items() if k != 'series'}
                              for loop, block in loops.items()}
                       for kind, loops in same['errors'].items()}}


def observer_table(same_by_gains):
    """Max and RMS estimation error of SESO and STESO fed with the same flight's signals."""
    lines = ['| flight | loop [unit] | observer | max abs, whole run (x, y, z) | '
             'max abs after convergence (x, y, z) | RMS after convergence |',
             '|---|---|---|---|---|---|']
    for gains in GAIN_ORDER:
        same = same_by_gains.get(gains)
        if same is None:
            continue
        for loop, unit in (('outer', 'rad/s'), ('inner', 'rad/s^2')):
            for kind in ('seso', 'steso'):
                block = same['errors'][kind][loop]
                whole = block['whole']['per_axis_max'] or {}
                after = block['after_convergence']['per_axis_max'] or {}
                lines.append('| ' + ' | '.join([
                    same['flight'], f'{loop} [{unit}]', kind.upper(),
                    ', '.join(_fmt(whole.get(a)) for a in 'xyz'),
                    ', '.join(_fmt(after.get(a)) for a in 'xyz'),
                    _fmt(block['after_convergence']['rms'])]) + ' |')
    return '\n'.join(lines)


def sensitivity_table(sensitivity, shipped):
    """One row per actuator limit: status, simulated time, saturation, message."""
    lines = ['| limit [N m] | status | simulated [s] | max abs error alpha, beta, gamma '
             '(whole run) [deg] | time saturated [s] | peak demand / limit | message |',
             '|---|---|---|---|---|---|---|']
    cases = list(sensitivity.items()) + [(shipped['torque']['limit_Nm']['y'], shipped)]
    for limit, summary in cases:
        errors = summary['max_abs_attitude_error_deg']
        ratios = [v for v in (summary['torque']['demand_over_limit'] or {}).values()
                  if v is not None]
        lines.append('| ' + ' | '.join([
            _fmt(limit), summary['status'], _fmt(summary['duration_s']),
            ', '.join(_fmt(errors[a]) for a in ('alpha', 'beta', 'gamma')),
            _fmt(summary['torque']['saturated_time_s']),
            _fmt(max(ratios) if ratios else None),
            (summary['message'] or '-').replace('|', '/')]) + ' |')
    return '\n'.join(lines)


def _axis_of_max(per_axis):
    items = [(v, k) for k, v in (per_axis or {}).items() if v is not None]
    return max(items)[1] if items else None


def load_template(text=None):
    """{section: string.Template} of the report template (`TEMPLATE`, package data).

    A line ``%% section NAME`` starts a section; other lines starting with ``%%`` are
    comments. ``text`` replaces the installed template (tests).
    """
    if text is None:
        text = importlib.resources.files(__package__).joinpath(
            'templates', TEMPLATE).read_text(encoding='utf-8')
    sections, name = {}, None
    for line in text.splitlines():
        if line.startswith(SECTION_MARK):
            name = line[len(SECTION_MARK):].strip()
            sections[name] = []
        elif line.startswith(COMMENT_MARK):
            continue
        elif name is not None:
            sections[name].append(line)
    return {name: string.Template('\n'.join(lines) + '\n') for name, lines in sections.items()}


def _fill(template, section, **values):
    """Section `section` with its placeholders filled (every one must be given)."""
    return template[section].substitute(values)


def _phrase(template, section, **values):
    """A filled section used inside a sentence: surrounding whitespace removed."""
    return _fill(template, section, **values).strip()


def _p_sideslip(template, prop):
    return _fill(template, 'sideslip',
                 beta_whole=_fmt(prop['max_abs_attitude_error_deg']['beta']),
                 beta_after=_fmt(prop['max_abs_attitude_error_after_convergence_deg']['beta']))


def _chatter_phrase(template, step, worst_limit):
    """Whether the torque after the transient changes by less than 5 % of the limit a step."""
    if step is not None and worst_limit and step < CHATTER_FRACTION * worst_limit:
        return _phrase(template, 'no_chattering', step=_fmt(step),
                       step_percent=f'{100 * step / worst_limit:.2g}')
    return _phrase(template, 'chattering', step=_fmt(step))


def _p_torque(template, prop):
    torque = prop['torque']
    demand = torque['max_abs_demand_Nm'] or {}
    limit = torque['limit_Nm'] or {}
    axis = _axis_of_max(demand)
    after = torque['max_abs_after_transient_Nm'] or {}
    step = _worst(torque['max_abs_step_change_after_transient_Nm'])
    worst_limit = min(v for v in limit.values()) if limit else None
    worst_after = _worst(after)
    below = ('i.e. below' if worst_after is not None and worst_after < PAPER['max_torque_Nm']
             else 'i.e. NOT below')
    return _fill(
        template, 'torque', limit_y=_fmt(limit.get('y')), peak_demand=_fmt(demand.get(axis)),
        demand_axis=axis,
        demand_over_limit=_fmt(torque['demand_over_limit'][axis] if axis else None),
        peak_applied=_fmt(_worst(prop['max_abs_torque_Nm'])),
        saturated_time=_fmt(torque['saturated_time_s']),
        last_saturated_t=_fmt(torque['last_saturated_t_s']),
        transient_end=_fmt(torque['after_transient_from_s']),
        after_transient_xyz=', '.join(_fmt(after.get(a)) for a in 'xyz'), below=below,
        chatter=_chatter_phrase(template, step, worst_limit))


def _p_sensitivity(template, sensitivity, prop):
    cases = [_phrase(template, 'sensitivity_case', limit=_fmt(limit), status=summ['status'],
                     worst=_fmt(_worst(summ['max_abs_attitude_error_after_convergence_deg'])),
                     saturated=_fmt(summ['torque']['saturated_time_s']),
                     outer=_fmt(summ['convergence_time_s']['outer']))
             for limit, summ in sorted(sensitivity.items())]
    return _fill(template, 'sensitivity', cases='; '.join(cases),
                 shipped=_fmt(prop['torque']['limit_Nm']['y']),
                 shipped_worst=_fmt(_worst(prop['max_abs_attitude_error_after_convergence_deg'])))


def _p_theory(template, summaries):
    prop_p, prop_t = summaries[('proposed', 'paper')], summaries[('proposed', 'theory')]
    steso_t = summaries[('steso', 'theory')]
    comp_p, comp_t = summaries[('compared', 'paper')], summaries[('compared', 'theory')]
    same = comp_p['max_abs_attitude_error_deg'] == comp_t['max_abs_attitude_error_deg']
    relation = ('so its paper and theory columns are identical' if same else
                'yet its paper and theory columns differ (check the gain files)')
    return _fill(
        template, 'theory', proposed_status=prop_t['status'], steso_status=steso_t['status'],
        theory_alpha=_fmt(prop_t['max_abs_attitude_error_deg']['alpha']),
        theory_gamma=_fmt(prop_t['max_abs_attitude_error_deg']['gamma']),
        paper_alpha=_fmt(prop_p['max_abs_attitude_error_deg']['alpha']),
        paper_gamma=_fmt(prop_p['max_abs_attitude_error_deg']['gamma']),
        theory_demand=_fmt(_worst(prop_t['torque']['demand_over_limit'])),
        paper_demand=_fmt(_worst(prop_p['torque']['demand_over_limit'])),
        theory_saturated=_fmt(prop_t['torque']['saturated_time_s']),
        paper_saturated=_fmt(prop_p['torque']['saturated_time_s']), relation=relation)


def _p_compared(template, summaries):
    prop, comp = summaries[('proposed', 'paper')], summaries[('compared', 'paper')]
    a_p, a_c = (prop['max_abs_attitude_error_deg']['alpha'],
                comp['max_abs_attitude_error_deg']['alpha'])
    return _fill(template, 'compared', compared_alpha=_fmt(a_c), proposed_alpha=_fmt(a_p),
                 order='smaller' if a_p < a_c else 'larger')


def _p_convergence(template, prop):
    outer, inner = prop['convergence']['outer'], prop['convergence']['inner']
    inner_peak = inner.get('peak_deg_s')
    within_band = inner_peak is not None and inner_peak <= inner['band_deg_s']
    inner_text = _phrase(template, 'inner_within_band' if within_band else 'inner_enters_band',
                         peak=_fmt(inner_peak), peak_t=_fmt(inner['peak_t_s']),
                         band=_fmt(inner['band_deg_s']), converged=_fmt(inner['converged_s']))
    return _fill(template, 'convergence', outer_band=_fmt(outer['band_deg']),
                 outer_converged=_fmt(outer['converged_s']), inner_text=inner_text,
                 outer_fraction=_fmt(outer['below_fraction_of_peak_s']),
                 inner_fraction=_fmt(inner['below_fraction_of_peak_s']),
                 peak_yaw_rate=_fmt(prop['peak_rate_deg_s']['wy']))


def _p_peak_rates(template, prop):
    rates = prop['peak_rate_deg_s']
    return _fill(template, 'peak_rates',
                 rates=', '.join(_fmt(rates[a]) for a in ('wx', 'wy', 'wz')))


def _lower_for_seso(seso, steso):
    return 'lower' if seso < steso else 'not lower'


def _p_observers(template, same_by_gains):
    same = same_by_gains.get('paper')
    if same is None:
        return ''
    err = same['errors']
    after = {(kind, loop): err[kind][loop]['after_convergence']['max']
             for kind in ('seso', 'steso') for loop in ('outer', 'inner')}
    rms = {(kind, loop): err[kind][loop]['after_convergence']['rms']
           for kind in ('seso', 'steso') for loop in ('outer', 'inner')}
    return _fill(
        template, 'observers', flight=same['flight'], after_s=_fmt(same['after_s']),
        outer_seso=_fmt(after[('seso', 'outer')]), outer_steso=_fmt(after[('steso', 'outer')]),
        outer_word=_lower_for_seso(after[('seso', 'outer')], after[('steso', 'outer')]),
        inner_seso=_fmt(after[('seso', 'inner')]), inner_steso=_fmt(after[('steso', 'inner')]),
        inner_word=_lower_for_seso(after[('seso', 'inner')], after[('steso', 'inner')]),
        rms_outer_seso=_fmt(rms[('seso', 'outer')]), rms_outer_steso=_fmt(rms[('steso', 'outer')]),
        rms_outer_word=_lower_for_seso(rms[('seso', 'outer')], rms[('steso', 'outer')]),
        rms_inner_seso=_fmt(rms[('seso', 'inner')]), rms_inner_steso=_fmt(rms[('steso', 'inner')]),
        rms_inner_word=_lower_for_seso(rms[('seso', 'inner')], rms[('steso', 'inner')]))


def _reflow(bullet):
    """Re-wrap one filled bullet (numbers of any length) to `REPORT_COLUMNS` columns."""
    text = ' '.join(bullet.split())
    text = text[2:] if text.startswith('- ') else text
    return textwrap.fill(text, width=REPORT_COLUMNS, initial_indent='- ',
                         subsequent_indent='  ', break_on_hyphens=False)


def _discussion(template, summaries, sensitivity, same_by_gains):
    prop = summaries[('proposed', 'paper')]
    bullets = [_p_sideslip(template, prop), _p_torque(template, prop),
               _p_sensitivity(template, sensitivity, prop), _p_theory(template, summaries),
               _p_compared(template, summaries), _p_convergence(template, prop),
               _p_peak_rates(template, prop), _p_observers(template, same_by_gains),
               _fill(template, 'trajectory')]
    return _fill(template, 'discussion',
                 bullets='\n'.join(_reflow(bullet) for bullet in bullets if bullet))


def speed_section(template, out_dir):
    """The benchmark figures (``results/benchmark.json`` of benchmark_reference.sh --json)."""
    path = os.path.join(out_dir, 'results', 'benchmark.json')
    if not os.path.isfile(path):
        return _fill(template, 'speed_missing')
    bench = summary_mod.read_summary(path)
    rows = '\n'.join(f"| {row['part']} | {_fmt(row['seconds'])} | {_fmt(row['us_per_step'])} | "
                     f"{100 * row['share']:.1f} % |" for row in bench['split'])
    return _fill(template, 'speed', steps=bench['steps'], wall_time=_fmt(bench['wall_time_s']),
                 real_time_factor=_fmt(bench['real_time_factor']),
                 target_real_time_factor=_fmt(bench['target_real_time_factor']),
                 profiled_wall_time=_fmt(bench['profiled_wall_time_s']), rows=rows)


def write_report(out_dir, summaries, sensitivity, duration, same_by_gains, template=None):
    """Write docs/results.md: the template's ``report`` section filled from the summaries."""
    template = template or load_template()
    prop = summaries[('proposed', 'paper')]
    now = datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')
    text = _fill(
        template, 'report', now=now, python_version=platform.python_version(),
        machine=platform.machine(), run_count=len(summaries) + len(sensitivity),
        duration=f'{duration:g}', table4=table4(summaries), detail_table=detail_table(summaries),
        shipped_limit=_fmt(prop['torque']['limit_Nm']['y']),
        sensitivity_table=sensitivity_table(sensitivity, prop),
        observer_table=observer_table(same_by_gains),
        discussion=_discussion(template, summaries, sensitivity, same_by_gains),
        saturated_time=_fmt(prop['torque']['saturated_time_s']),
        last_saturated_t=_fmt(prop['torque']['last_saturated_t_s']),
        speed=speed_section(template, out_dir))
    with open(os.path.join(out_dir, 'results.md'), 'w', encoding='utf-8') as stream:
        stream.write(text)


def report_from_json(out_dir):
    """Rebuild results.md from the stored summaries (no simulation)."""
    results = os.path.join(out_dir, 'results')
    summaries = {(name, gains): summary_mod.read_summary(
        os.path.join(results, f'{name}_{gains}.json'))
        for gains in GAIN_ORDER for name in SCENARIO_ORDER}
    sensitivity = {limit: summary_mod.read_summary(
        os.path.join(results, f'proposed_paper_limit_{limit:g}.json'))
        for limit in SENSITIVITY_LIMITS_NM}
    duration = summaries[('proposed', 'paper')]['scenario']['duration_s']
    same_by_gains = {}
    for gains in GAIN_ORDER:
        path = os.path.join(results, f'observers_same_flight_{gains}.json')
        if os.path.isfile(path):
            same_by_gains[gains] = summary_mod.read_summary(path)
    write_report(out_dir, summaries, sensitivity, duration, same_by_gains)
    print(f'make_results: rewrote {os.path.join(out_dir, "results.md")} from {results}')
    return 0


def main(argv=None):
    """Run every case, write the summaries, figures and docs/results.md."""
    parser = argparse.ArgumentParser(prog='make_results', description=__doc__.split('\n')[0])
    parser.add_argument('--out-dir', default='docs')
    parser.add_argument('--duration', type=float, default=scenarios.DEFAULT_DURATION_S)
    parser.add_argument('--quiet', action='store_true')
    parser.add_argument('--report-only', action='store_true',
                        help='rewrite results.md from the summaries in OUT_DIR/results/ '
                             'without running (figures are left as they are)')
    args = parser.parse_args(argv)
    figures = os.path.join(args.out_dir, 'figures')
    results = os.path.join(args.out_dir, 'results')
    if args.report_only:
        return report_from_json(args.out_dir)
    os.makedirs(figures, exist_ok=True)
    os.makedirs(results, exist_ok=True)
    summaries, series = {}, {}
    for gains in GAIN_ORDER:
        for name in SCENARIO_ORDER:
            spec = scenarios.resolve(name, gains, duration_s=args.duration)
            summary, ts = run_case(spec, f'{name}/{gains}', not args.quiet)
            summaries[(name, gains)] = summary
            series[(name, gains)] = ts
            summary_mod.write_summary(summary, os.path.join(results, f'{name}_{gains}.json'))
    base = scenarios.resolve('proposed', 'paper', duration_s=args.duration)
    sensitivity = {}
    for limit in SENSITIVITY_LIMITS_NM:
        sensitivity[limit], _ = run_case(_limited_spec(base, limit), f'proposed/{limit:g}',
                                         not args.quiet)
        summary_mod.write_summary(sensitivity[limit], os.path.join(
            results, f'proposed_paper_limit_{limit:g}.json'))
    plots.plot_run(series[('proposed', 'paper')], figures, 'proposed / paper gains',
                   base.torque_limit_Nm)
    for gains in GAIN_ORDER:
        plots.plot_comparison({name: series[(name, gains)] for name in SCENARIO_ORDER},
                              figures, f'comparison_{gains}',
                              f'attitude tracking, {gains} gains: proposed, steso, compared')
    same_by_gains = {}
    for gains in GAIN_ORDER:
        spec = scenarios.resolve('proposed', gains, duration_s=args.duration)
        prop = summaries[('proposed', gains)]
        same = same_flight_observers(series[('proposed', gains)], spec,
                                     prop['convergence_time_s']['outer'])
        same_by_gains[gains] = _strip_series(same)
        summary_mod.write_summary(same_by_gains[gains], os.path.join(
            results, f'observers_same_flight_{gains}.json'))
        if gains == 'paper':
            t = series[('proposed', gains)].column('t')
            for loop in ('outer', 'inner'):
                plots.plot_observer_errors(
                    t, {kind.upper(): same['errors'][kind][loop]['series']
                        for kind in ('seso', 'steso')},
                    figures, f'observers_same_flight_{loop}',
                    f'{loop} observer error, SESO vs STESO, same flight\n'
                    f'(proposed / paper, t >= {same["after_s"]:.3g} s)', loop,
                    t_min=same['after_s'])
    steso_dir = os.path.join(figures, 'steso')
    os.makedirs(steso_dir, exist_ok=True)
    plots.plot_observer(series[('steso', 'paper')], steso_dir, 'steso / paper: outer observer',
                        'outer')
    plots.plot_observer(series[('steso', 'paper')], steso_dir, 'steso / paper: inner observer',
                        'inner')
    write_report(args.out_dir, summaries, sensitivity, args.duration, same_by_gains)
    print(f'make_results: wrote {os.path.join(args.out_dir, "results.md")}')
    return 0 if all(s['status'] == 'ok' for s in summaries.values()) else 1


if __name__ == '__main__':
    sys.exit(main())
