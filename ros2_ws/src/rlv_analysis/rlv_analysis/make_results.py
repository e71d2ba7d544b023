"""Generate docs/results.md and docs/figures/ from actual runs of the reference loop.

Usage::

    python -m rlv_analysis.make_results [--out-dir docs] [--duration 500] [--quick]

Runs the three scenarios (proposed, steso, compared) with both gain sets (paper, theory) for
the full flight, plus sensitivity runs of the proposed scenario with other actuator limits
(`SENSITIVITY_LIMITS_NM`, outer acceleration limit rescaled with it), replays SESO and STESO
open loop on the proposed flights (same-flight observer comparison), then writes:

* ``docs/results.md``: Table 4 of Mu et al. (2019) side by side with the measured figures,
  the convergence times, peak rates, torques (applied, demand, limit), observer errors;
* ``docs/results/<scenario>_<gains>.json``: the summaries the tables are made of;
* ``docs/figures/``: the figures of the proposed/paper run (Figs. 4-9 and the observers), the
  comparison of the three scenarios for each gain set, and the observers of the STESO runs.

Nothing in the report is typed by hand: every number comes from the summaries.
"""
import argparse
import datetime
import os
import platform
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


def _p_sideslip(prop):
    return f"""- **Initial sideslip error dominates Table 4's beta.**
  The paper's initial attitude has
  beta = -2.0498 deg and the guidance commands beta_d = 0 from t = 0 (Sec. V); every run here
  therefore starts with that beta error, and the whole-run maximum of beta is
  {_fmt(prop['max_abs_attitude_error_deg']['beta'])} deg for proposed / paper. The paper's
  0.18 deg cannot include its own initial condition; compare it with the *after-convergence*
  row instead ({_fmt(prop['max_abs_attitude_error_after_convergence_deg']['beta'])} deg here).
"""


def _p_torque(prop):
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
    chatter = ('changes by at most {} N m from one step to the next ({:.2g} % of the limit): no '
               'step-to-step chattering'.format(_fmt(step), 100 * step / worst_limit)
               if step is not None and worst_limit and step < 0.05 * worst_limit else
               'changes by up to {} N m from one step to the next: it chatters'.format(
                   _fmt(step)))
    return f"""- **Actuator limit and torque.**
  The paper reports a peak torque below 4e5 N m and gives
  no limit; the files ship {_fmt(limit.get('y'))} N m per axis (docs/scenarios.md, limit
  sweep). The super-twisting laws are discretised implicitly and the outer rate command is
  rate- and acceleration-limited with anti-windup (docs/controllers.md). Proposed / paper: peak
  unsaturated demand {_fmt(demand.get(axis))} N m on axis {axis} (demand / limit
  {_fmt(torque['demand_over_limit'][axis] if axis else None)}), applied peak
  {_fmt(_worst(prop['max_abs_torque_Nm']))} N m; an axis is at the limit for
  {_fmt(torque['saturated_time_s'])} s in all, the last time at t =
  {_fmt(torque['last_saturated_t_s'])} s. After the initial transient (t >=
  {_fmt(torque['after_transient_from_s'])} s, both loops converged) the applied torque peaks
  at ({', '.join(_fmt(after.get(a)) for a in 'xyz')}) N m on (x, y, z), {below} the
  paper's 4e5 N m, and {chatter} (figures/torque.png).
"""


def _p_sensitivity(sensitivity, prop):
    parts = []
    for limit, summ in sorted(sensitivity.items()):
        errors = summ['max_abs_attitude_error_after_convergence_deg']
        worst = _worst(errors)
        parts.append(f"{_fmt(limit)} N m: **{summ['status']}**, worst after-convergence error "
                     f"{_fmt(worst)} deg, saturated {_fmt(summ['torque']['saturated_time_s'])} "
                     f"s, outer convergence {_fmt(summ['convergence_time_s']['outer'])} s")
    shipped = prop['torque']['limit_Nm']['y']
    return f"""- **Sensitivity to the actuator limit.**
  The limit is changed in the plant and the inner
  controller, and the outer acceleration limit is rescaled with it
  (`scenarios.with_torque_limit`: acceleration_limit J0 / torque_limit kept at its shipped
  fraction, so a larger actuator also gets a faster command). {'; '.join(parts)}; shipped
  {_fmt(shipped)} N m: worst after-convergence error
  {_fmt(_worst(prop['max_abs_attitude_error_after_convergence_deg']))} deg.
"""


def _p_theory(summaries):
    prop_p, prop_t = summaries[('proposed', 'paper')], summaries[('proposed', 'theory')]
    steso_t = summaries[('steso', 'theory')]
    comp_p, comp_t = summaries[('compared', 'paper')], summaries[('compared', 'theory')]
    same = comp_p['max_abs_attitude_error_deg'] == comp_t['max_abs_attitude_error_deg']
    relation = ('so its paper and theory columns are identical' if same else
                'yet its paper and theory columns differ (check the gain files)')
    return f"""- **Theory-consistent gains (gamma = 0.5).** Proposed / theory ends
  **{prop_t['status']}**, steso / theory **{steso_t['status']}**. Whole-run alpha and gamma
  maxima (Table 4) are {_fmt(prop_t['max_abs_attitude_error_deg']['alpha'])} and
  {_fmt(prop_t['max_abs_attitude_error_deg']['gamma'])} deg against
  {_fmt(prop_p['max_abs_attitude_error_deg']['alpha'])} and
  {_fmt(prop_p['max_abs_attitude_error_deg']['gamma'])} deg with the printed gamma = 1.5; the
  peak demand / limit is {_fmt(_worst(prop_t['torque']['demand_over_limit']))} (paper gains:
  {_fmt(_worst(prop_p['torque']['demand_over_limit']))}), with
  {_fmt(prop_t['torque']['saturated_time_s'])} s saturated (paper gains:
  {_fmt(prop_p['torque']['saturated_time_s'])} s). The compared law has no gamma, {relation}.
"""


def _p_compared(summaries):
    prop, comp = summaries[('proposed', 'paper')], summaries[('compared', 'paper')]
    a_p, a_c = (prop['max_abs_attitude_error_deg']['alpha'],
                comp['max_abs_attitude_error_deg']['alpha'])
    order = 'smaller' if a_p < a_c else 'larger'
    return f"""- **Compared controller.**
  [1] is not available; the compared law is the proposed law
  without the fast-terminal integral (rlv_controller/core/compared.py) with the same gains,
  limits, disturbance compensation and anti-windup, fed by the STESO. It is not weakened on
  purpose. Its whole-run alpha error is {_fmt(a_c)} deg against {_fmt(a_p)} deg for the
  proposed scenario: the proposed scenario's error is {order} here, and the paper's gap
  (1.028 vs 7.2 deg)
  is not reproduced, which depends on [1].
"""


def _p_convergence(prop):
    outer, inner = prop['convergence']['outer'], prop['convergence']['inner']
    inner_peak = inner.get('peak_deg_s')
    never_left = (inner_peak is not None and inner_peak <= inner['band_deg_s'])
    if never_left:
        inner_text = f"""The inner rate-error norm peaks at {_fmt(inner_peak)} deg/s (t =
  {_fmt(inner['peak_t_s'])} s), inside its {_fmt(inner['band_deg_s'])} deg/s band from
  t = 0: the rate command starts from 0 and is rate- and acceleration-limited, so the inner
  loop follows it closely from the first step, and `convergence inner` =
  {_fmt(inner['converged_s'])} s is true by the definition but says nothing about a
  transient."""
    else:
        inner_text = f"""The inner rate-error norm peaks at {_fmt(inner_peak)} deg/s (t =
  {_fmt(inner['peak_t_s'])} s) and enters its {_fmt(inner['band_deg_s'])} deg/s band at
  {_fmt(inner['converged_s'])} s."""
    return f"""- **Convergence times**
  (definitions: docs/summary-schema.md; the paper does not define
  its 1.6 s / 1.8 s). Proposed / paper: the attitude-error norm enters the
  {_fmt(outer['band_deg'])} deg band for good (5 s hold) at {_fmt(outer['converged_s'])} s
  (paper: 1.6 s). {inner_text} The peak-relative figure (below 10 % of the error's own
  peak, held 5 s) is {_fmt(outer['below_fraction_of_peak_s'])} s for the outer loop and
  {_fmt(inner['below_fraction_of_peak_s'])} s for the inner loop (paper: 1.6 s, 1.8 s). The
  rate command that removes the initial sideslip is rate- and acceleration-limited (peak yaw
  rate {_fmt(prop['peak_rate_deg_s']['wy'])} deg/s, limit 20 deg/s); the sensitivity runs
  show how the outer time changes when the acceleration limit scales with the actuator.
"""


def _p_peak_rates(prop):
    rates = prop['peak_rate_deg_s']
    return f"""- **Peak rates** (Fig. 7): ({', '.join(_fmt(rates[a]) for a in ('wx', 'wy', 'wz'))})
  deg/s against the paper's (-24.18, 2.504, 4.859) deg/s. The roll rate comes from the bank
  reversals of the guidance (docs/guidance.md), which are this project's choice; the
  paper's trajectory and bank profile are unknown.
"""


def _p_observers(same_by_gains):
    same = same_by_gains.get('paper')
    if same is None:
        return ''
    err = same['errors']
    after_seso = err['seso']['outer']['after_convergence']['max']
    after_steso = err['steso']['outer']['after_convergence']['max']
    inner_seso = err['seso']['inner']['after_convergence']['max']
    inner_steso = err['steso']['inner']['after_convergence']['max']

    rms = {kind: {loop: err[kind][loop]['after_convergence']['rms'] for loop in err[kind]}
           for kind in err}

    def word(a, b):
        return 'lower' if a < b else 'not lower'
    return f"""- **Observers on the same flight (the paper's Table 2 sense).** In closed loop each
  observer flies its own flight; here both are replayed open loop on the signals of the
  {same['flight']} flight (`closed_loop.replay_observers`; the SESO replay reproduces the
  flight's own estimates exactly). After convergence (t >= {_fmt(same['after_s'])} s) the
  maximum outer error is {_fmt(after_seso)} rad/s for the SESO and {_fmt(after_steso)} rad/s
  for the STESO ({word(after_seso, after_steso)} for the SESO), the inner
  {_fmt(inner_seso)} against {_fmt(inner_steso)} rad/s^2 ({word(inner_seso, inner_steso)}
  for the SESO) on the worst axis; the RMS after convergence is {_fmt(rms['seso']['outer'])}
  against {_fmt(rms['steso']['outer'])} rad/s (outer, {word(rms['seso']['outer'],
  rms['steso']['outer'])} for the SESO) and {_fmt(rms['seso']['inner'])} against
  {_fmt(rms['steso']['inner'])} rad/s^2 (inner, {word(rms['seso']['inner'],
  rms['steso']['inner'])} for the SESO); per axis see the table above. The paper's Table 2
  (SESO 0.1292, STESO -0.3081) is a SISO test with another
  disturbance and is not comparable in magnitude.
"""


def _reflow(paragraphs):
    """Re-wrap generated bullets (numbers of any length) to 95 columns."""
    out = []
    for bullet in paragraphs.split('\n- '):
        text = ' '.join(bullet.split())
        text = text[2:] if text.startswith('- ') else text
        out.append(textwrap.fill(text, width=95, initial_indent='- ',
                                 subsequent_indent='  ', break_on_hyphens=False))
    return '\n'.join(out) + '\n'


def _discussion(summaries, sensitivity, same_by_gains):
    prop = summaries[('proposed', 'paper')]
    return ('## Discussion (differences from the paper and why)\n\n'
            'Every number below is read from the runs of this report.\n\n'
            + _reflow(_p_sideslip(prop) + _p_torque(prop) + _p_sensitivity(sensitivity, prop)
            + _p_theory(summaries) + _p_compared(summaries) + _p_convergence(prop)
            + _p_peak_rates(prop) + _p_observers(same_by_gains)
            + """- **Trajectory, disturbance, guidance, aerodynamics**
  are the documented choices of
  docs/plant.md, docs/guidance.md and docs/scenarios.md (HORUS-2B data, US76, bank-reversal
  guidance with the large manoeuvre at 77-150 s); the paper's own are unknown, so absolute
  numbers can only be compared in order of magnitude.
"""))


def speed_section(out_dir):
    """The benchmark figures (``results/benchmark.json`` of benchmark_reference.sh --json)."""
    path = os.path.join(out_dir, 'results', 'benchmark.json')
    if not os.path.isfile(path):
        return ('## Speed\n\nNo `results/benchmark.json`: run `scripts/benchmark_reference.sh '
                '--json docs/results/benchmark.json`.\n')
    bench = summary_mod.read_summary(path)
    rows = '\n'.join(f"| {row['part']} | {_fmt(row['seconds'])} | {_fmt(row['us_per_step'])} | "
                     f"{100 * row['share']:.1f} % |" for row in bench['split'])
    return f"""## Speed (scripts/benchmark_reference.sh, one core)

{bench['steps']} steps in {_fmt(bench['wall_time_s'])} s: real-time factor
**{_fmt(bench['real_time_factor'])}x** (target {_fmt(bench['target_real_time_factor'])}x).
Cost split of a second, profiled run ({_fmt(bench['profiled_wall_time_s'])} s):

| part | s | us/step | share |
|---|---|---|---|
{rows}

The machine was shared with other work while measuring (2 cores): the figures are upper
bounds of the cost, the split is what matters.
"""


def write_report(out_dir, summaries, sensitivity, duration, same_by_gains):
    """Write docs/results.md from the summaries."""
    prop = summaries[('proposed', 'paper')]
    now = datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')
    text = f"""# Results: the reference closed loop against Mu et al. (2019)

Generated by `python -m rlv_analysis.make_results` on {now} ({platform.python_version()},
{platform.machine()}) from {len(summaries) + len(sensitivity)}
runs of {duration:g} s each (dt = 0.01 s),
configurations `rlv_bringup/config/paper.yaml` (Table 3 as printed, gamma = 1.5) and
`theory.yaml` (gamma = 0.5, 0 < gamma < 1 as eqs. 21/39 require). Scenarios: proposed =
super-twisting laws (24)/(41) + SESO, steso = same laws + STESO (42), compared = compared law
+ STESO. Definitions of every figure: docs/summary-schema.md. The summaries are in
docs/results/. Regenerate: `.venv/bin/python -m rlv_analysis.make_results`.

## Table 4: maximum attitude tracking error over the whole run [deg]

{table4(summaries)}

## Convergence, rates, torques, observers

{detail_table(summaries)}

## Sensitivity: the actuator limit

Proposed scenario, paper gains, the same limit per axis in the plant and the inner
controller (the shipped files use {_fmt(prop['torque']['limit_Nm']['y'])} N m):

{sensitivity_table(sensitivity, prop)}

## Observers on the same flight (SESO against STESO)

Both observer classes replayed open loop on the signals of the proposed flight of each gain
set (the paper compares its observers on one disturbance, Table 2); estimate minus truth of
Delta f (outer) and Delta d (inner); after convergence = from the outer convergence time on.

{observer_table(same_by_gains)}

![same-flight outer](figures/observers_same_flight_outer.png)
![same-flight inner](figures/observers_same_flight_inner.png)

{_discussion(summaries, sensitivity, same_by_gains)}
## Wind-up under saturation

The inner controller (rlv_controller, `anti_windup: true`) uses conditional integration:
on a saturated axis the super-twisting state chi_omega and the surface integral of (39) are
held when their increment would deepen the saturation. The outer controller limits its rate
command (rate and acceleration limits, docs/controllers.md) and, while a limit is active,
holds chi_Omega and its surface integral in the same way (`anti_windup: true`). The inner
saturation itself is not signalled to the outer loop; the acceleration limit (half of the
actuator's authority) keeps the inner loop off its limit after the initial transient:
proposed / paper is saturated for {_fmt(prop['torque']['saturated_time_s'])} s in all, the
last time at t = {_fmt(prop['torque']['last_saturated_t_s'])} s.

{speed_section(out_dir)}
## Figures

Proposed scenario, paper gains (Figs. 4-9 of the paper and the observers):

![trajectory](figures/trajectory.png)
![attitude](figures/attitude.png)
![tracking error](figures/tracking_error.png)
![rates](figures/rates.png)
![torque](figures/torque.png)
![velocity](figures/velocity.png)
![outer observer](figures/observer_outer.png)
![inner observer](figures/observer_inner.png)

Three scenarios side by side (Figs. 5-6 style):

![comparison paper gains](figures/comparison_paper.png)
![comparison theory gains](figures/comparison_theory.png)

Observers of the STESO runs (paper gains):

![steso outer](figures/steso/observer_outer.png)
![steso inner](figures/steso/observer_inner.png)
"""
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
