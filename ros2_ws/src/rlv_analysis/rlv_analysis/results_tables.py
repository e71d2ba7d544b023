"""Markdown tables of docs/results.md from the run summaries, beside the paper's figures.

Every cell is read from a summary (`rlv_bringup.core.summary`); the paper's figures
(`PAPER`) are shown beside them, never used in a computation.
"""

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


def fmt(value, digits=3):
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


def table4(summaries):
    """Markdown Table 4: paper beside measured, both gain sets, three scenarios."""
    lines = ['| axis | paper proposed | paper compared | '
             + ' | '.join(f'{s} / {g}' for g in GAIN_ORDER for s in SCENARIO_ORDER) + ' |',
             '|---|---|---|' + '---|' * (len(GAIN_ORDER) * len(SCENARIO_ORDER))]
    for axis in ('alpha', 'beta', 'gamma'):
        cells = [axis, fmt(PAPER['proposed'][axis]), fmt(PAPER['compared'][axis])]
        for gains in GAIN_ORDER:
            for name in SCENARIO_ORDER:
                cells.append(fmt(summaries[(name, gains)]['max_abs_attitude_error_deg'][axis]))
        lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def _row(label, getter, summaries, paper=None):
    cells = [label, paper if paper is not None else '-']
    for gains in GAIN_ORDER:
        for name in SCENARIO_ORDER:
            try:
                cells.append(fmt(getter(summaries[(name, gains)])))
            except (KeyError, TypeError):
                cells.append('n/a')
    return '| ' + ' | '.join(cells) + ' |'


def worst(per_axis):
    values = [v for v in (per_axis or {}).values() if v is not None]
    return max(values) if values else None


def _peak_at(summary, loop):
    block = summary['convergence'][loop]
    peak = block.get('peak_deg', block.get('peak_deg_s'))
    return f"{fmt(peak)} ({fmt(block['peak_t_s'])})" if peak is not None else None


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
             fmt(PAPER['convergence_outer_s'])))
    add(_row('settled to end, outer [s]',
             lambda s: s['convergence']['outer']['settled_to_end_s'], summaries))
    add(_row('convergence inner [s]', lambda s: s['convergence_time_s']['inner'], summaries,
             fmt(PAPER['convergence_inner_s'])))
    add(_row('peak attitude error norm [deg] (at t [s])', lambda s: _peak_at(s, 'outer'),
             summaries))
    add(_row('peak rate error norm [deg/s] (at t [s])', lambda s: _peak_at(s, 'inner'),
             summaries))
    add(_row('outer: below 10 % of peak (held 5 s) [s]',
             lambda s: s['convergence']['outer']['below_fraction_of_peak_s'], summaries,
             fmt(PAPER['convergence_outer_s'])))
    add(_row('inner: below 10 % of peak (held 5 s) [s]',
             lambda s: s['convergence']['inner']['below_fraction_of_peak_s'], summaries,
             fmt(PAPER['convergence_inner_s'])))
    for axis in ('wx', 'wy', 'wz'):
        add(_row(f'peak rate {axis} [deg/s] (signed)', lambda s, a=axis: s['peak_rate_deg_s'][a],
                 summaries, fmt(PAPER['peak_rates_deg_s'][axis])))
    for axis in ('wx', 'wy', 'wz'):
        add(_row(f'max abs rate error {axis} [deg/s]',
                 lambda s, a=axis: s['max_abs_rate_error_deg_s'][a], summaries))
    for axis in 'xyz':
        add(_row(f'max abs torque M_{axis} [N m]', lambda s, a=axis: s['max_abs_torque_Nm'][a],
                 summaries, '< ' + fmt(PAPER['max_torque_Nm'])))
    for axis in 'xyz':
        add(_row(f'peak demand / limit, {axis}',
                 lambda s, a=axis: s['torque']['demand_over_limit'][a], summaries))
    for axis in 'xyz':
        add(_row(f'max abs M_{axis} after the transient [N m]',
                 lambda s, a=axis: s['torque']['max_abs_after_transient_Nm'][a], summaries))
    add(_row('max step change of M after the transient, worst axis [N m]',
             lambda s: worst(s['torque']['max_abs_step_change_after_transient_Nm']),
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
                    ', '.join(fmt(whole.get(a)) for a in 'xyz'),
                    ', '.join(fmt(after.get(a)) for a in 'xyz'),
                    fmt(block['after_convergence']['rms'])]) + ' |')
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
            fmt(limit), summary['status'], fmt(summary['duration_s']),
            ', '.join(fmt(errors[a]) for a in ('alpha', 'beta', 'gamma')),
            fmt(summary['torque']['saturated_time_s']),
            fmt(max(ratios) if ratios else None),
            (summary['message'] or '-').replace('|', '/')]) + ' |')
    return '\n'.join(lines)


def axis_of_max(per_axis):
    items = [(v, k) for k, v in (per_axis or {}).items() if v is not None]
    return max(items)[1] if items else None
