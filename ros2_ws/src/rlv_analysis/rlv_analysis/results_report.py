"""docs/results.md: the prose template (templates/results.md.in) filled from the summaries.

The template holds the report's words in named sections with ``${name}`` placeholders
(`load_template`); this module computes each placeholder from the summaries and the tables of
`results_tables` and fills it. Nothing numeric is typed in the template.
"""
import datetime
import importlib.resources
import os
import platform
import string
import textwrap

from rlv_bringup.core import summary as summary_mod

from .results_tables import (
    axis_of_max,
    detail_table,
    fmt,
    GAIN_ORDER,
    observer_table,
    PAPER,
    SCENARIO_ORDER,
    sensitivity_table,
    table4,
    worst,
)

SENSITIVITY_LIMITS_NM = (5.0e5, 1.0e6, 2.0e6)
TEMPLATE = 'results.md.in'  # the report's prose, in rlv_analysis/templates/
SECTION_MARK = '%% section '
COMMENT_MARK = '%%'
REPORT_COLUMNS = 95  # the discussion's bullets are re-wrapped to this width after filling
# Largest step-to-step change of the torque after the transient, as a fraction of the limit,
# that the report still calls free of chattering.
CHATTER_FRACTION = 0.05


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
                 beta_whole=fmt(prop['max_abs_attitude_error_deg']['beta']),
                 beta_after=fmt(prop['max_abs_attitude_error_after_convergence_deg']['beta']))


def _chatter_phrase(template, step, worst_limit):
    """Whether the torque after the transient changes by less than 5 % of the limit a step."""
    if step is not None and worst_limit and step < CHATTER_FRACTION * worst_limit:
        return _phrase(template, 'no_chattering', step=fmt(step),
                       step_percent=f'{100 * step / worst_limit:.2g}')
    return _phrase(template, 'chattering', step=fmt(step))


def _p_torque(template, prop):
    torque = prop['torque']
    demand = torque['max_abs_demand_Nm'] or {}
    limit = torque['limit_Nm'] or {}
    axis = axis_of_max(demand)
    after = torque['max_abs_after_transient_Nm'] or {}
    step = worst(torque['max_abs_step_change_after_transient_Nm'])
    worst_limit = min(v for v in limit.values()) if limit else None
    worst_after = worst(after)
    below = ('i.e. below' if worst_after is not None and worst_after < PAPER['max_torque_Nm']
             else 'i.e. NOT below')
    return _fill(
        template, 'torque', limit_y=fmt(limit.get('y')), peak_demand=fmt(demand.get(axis)),
        demand_axis=axis,
        demand_over_limit=fmt(torque['demand_over_limit'][axis] if axis else None),
        peak_applied=fmt(worst(prop['max_abs_torque_Nm'])),
        saturated_time=fmt(torque['saturated_time_s']),
        last_saturated_t=fmt(torque['last_saturated_t_s']),
        transient_end=fmt(torque['after_transient_from_s']),
        after_transient_xyz=', '.join(fmt(after.get(a)) for a in 'xyz'), below=below,
        chatter=_chatter_phrase(template, step, worst_limit))


def _p_sensitivity(template, sensitivity, prop):
    cases = [_phrase(template, 'sensitivity_case', limit=fmt(limit), status=summ['status'],
                     worst=fmt(worst(summ['max_abs_attitude_error_after_convergence_deg'])),
                     saturated=fmt(summ['torque']['saturated_time_s']),
                     outer=fmt(summ['convergence_time_s']['outer']))
             for limit, summ in sorted(sensitivity.items())]
    return _fill(template, 'sensitivity', cases='; '.join(cases),
                 shipped=fmt(prop['torque']['limit_Nm']['y']),
                 shipped_worst=fmt(worst(prop['max_abs_attitude_error_after_convergence_deg'])))


def _p_theory(template, summaries):
    prop_p, prop_t = summaries[('proposed', 'paper')], summaries[('proposed', 'theory')]
    steso_t = summaries[('steso', 'theory')]
    comp_p, comp_t = summaries[('compared', 'paper')], summaries[('compared', 'theory')]
    same = comp_p['max_abs_attitude_error_deg'] == comp_t['max_abs_attitude_error_deg']
    relation = ('so its paper and theory columns are identical' if same else
                'yet its paper and theory columns differ (check the gain files)')
    return _fill(
        template, 'theory', proposed_status=prop_t['status'], steso_status=steso_t['status'],
        theory_alpha=fmt(prop_t['max_abs_attitude_error_deg']['alpha']),
        theory_gamma=fmt(prop_t['max_abs_attitude_error_deg']['gamma']),
        paper_alpha=fmt(prop_p['max_abs_attitude_error_deg']['alpha']),
        paper_gamma=fmt(prop_p['max_abs_attitude_error_deg']['gamma']),
        theory_demand=fmt(worst(prop_t['torque']['demand_over_limit'])),
        paper_demand=fmt(worst(prop_p['torque']['demand_over_limit'])),
        theory_saturated=fmt(prop_t['torque']['saturated_time_s']),
        paper_saturated=fmt(prop_p['torque']['saturated_time_s']), relation=relation)


def _p_compared(template, summaries):
    prop, comp = summaries[('proposed', 'paper')], summaries[('compared', 'paper')]
    a_p, a_c = (prop['max_abs_attitude_error_deg']['alpha'],
                comp['max_abs_attitude_error_deg']['alpha'])
    return _fill(template, 'compared', compared_alpha=fmt(a_c), proposed_alpha=fmt(a_p),
                 order='smaller' if a_p < a_c else 'larger')


def _p_convergence(template, prop):
    outer, inner = prop['convergence']['outer'], prop['convergence']['inner']
    inner_peak = inner.get('peak_deg_s')
    within_band = inner_peak is not None and inner_peak <= inner['band_deg_s']
    inner_text = _phrase(template, 'inner_within_band' if within_band else 'inner_enters_band',
                         peak=fmt(inner_peak), peak_t=fmt(inner['peak_t_s']),
                         band=fmt(inner['band_deg_s']), converged=fmt(inner['converged_s']))
    return _fill(template, 'convergence', outer_band=fmt(outer['band_deg']),
                 outer_converged=fmt(outer['converged_s']), inner_text=inner_text,
                 outer_fraction=fmt(outer['below_fraction_of_peak_s']),
                 inner_fraction=fmt(inner['below_fraction_of_peak_s']),
                 peak_yaw_rate=fmt(prop['peak_rate_deg_s']['wy']))


def _p_peak_rates(template, prop):
    rates = prop['peak_rate_deg_s']
    return _fill(template, 'peak_rates',
                 rates=', '.join(fmt(rates[a]) for a in ('wx', 'wy', 'wz')))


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
        template, 'observers', flight=same['flight'], after_s=fmt(same['after_s']),
        outer_seso=fmt(after[('seso', 'outer')]), outer_steso=fmt(after[('steso', 'outer')]),
        outer_word=_lower_for_seso(after[('seso', 'outer')], after[('steso', 'outer')]),
        inner_seso=fmt(after[('seso', 'inner')]), inner_steso=fmt(after[('steso', 'inner')]),
        inner_word=_lower_for_seso(after[('seso', 'inner')], after[('steso', 'inner')]),
        rms_outer_seso=fmt(rms[('seso', 'outer')]), rms_outer_steso=fmt(rms[('steso', 'outer')]),
        rms_outer_word=_lower_for_seso(rms[('seso', 'outer')], rms[('steso', 'outer')]),
        rms_inner_seso=fmt(rms[('seso', 'inner')]), rms_inner_steso=fmt(rms[('steso', 'inner')]),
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
    rows = '\n'.join(f"| {row['part']} | {fmt(row['seconds'])} | {fmt(row['us_per_step'])} | "
                     f"{100 * row['share']:.1f} % |" for row in bench['split'])
    return _fill(template, 'speed', steps=bench['steps'], wall_time=fmt(bench['wall_time_s']),
                 real_time_factor=fmt(bench['real_time_factor']),
                 target_real_time_factor=fmt(bench['target_real_time_factor']),
                 profiled_wall_time=fmt(bench['profiled_wall_time_s']), rows=rows)


def write_report(out_dir, summaries, sensitivity, duration, same_by_gains, template=None):
    """Write docs/results.md: the template's ``report`` section filled from the summaries."""
    template = template or load_template()
    prop = summaries[('proposed', 'paper')]
    now = datetime.datetime.now(datetime.timezone.utc).strftime('%Y-%m-%d %H:%M UTC')
    text = _fill(
        template, 'report', now=now, python_version=platform.python_version(),
        machine=platform.machine(), run_count=len(summaries) + len(sensitivity),
        duration=f'{duration:g}', table4=table4(summaries), detail_table=detail_table(summaries),
        shipped_limit=fmt(prop['torque']['limit_Nm']['y']),
        sensitivity_table=sensitivity_table(sensitivity, prop),
        observer_table=observer_table(same_by_gains),
        discussion=_discussion(template, summaries, sensitivity, same_by_gains),
        saturated_time=fmt(prop['torque']['saturated_time_s']),
        last_saturated_t=fmt(prop['torque']['last_saturated_t_s']),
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
