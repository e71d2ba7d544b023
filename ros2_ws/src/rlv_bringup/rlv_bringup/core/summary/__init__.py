"""Summary figures of a closed-loop run, a pure function of its `TimeSeries`.

Executive summary
-----------------
`summarize(timeseries, scenario, wall_time_s)` turns the per-step record of a run (the
in-process reference loop, or a ROS monitor node that fills a `TimeSeries` from the topics)
into the JSON-ready dict documented in ``docs/summary-schema.md``: peak attitude tracking
errors (Table 4 of Mu et al. 2019), convergence times of the outer loop (attitude error,
eq. 16) and inner loop (rate error against the rate command, eq. 19), peak body rates, peak
torques against the actuator limit, the observers' estimation errors against the true
lumped terms Delta f, Delta d of eq. (3), and the shape of the initial transient: per attitude
axis the signed overshoot after the first zero crossing of the tracking error, the time of
every maximum, and whether each maximum comes from the initial transient, a manoeuvre of the
attitude command or cruise (`attitude_overshoot`, `peak_origin`).

Every figure is computed from the stored columns only, so two runs with equal time series
have equal summaries. Degrees appear only in the output (keys ending in ``_deg``/``_deg_s``).
NaN values (missing columns, a run that blew up) become ``None`` so that the JSON is strict.

The figures come from one module per kind of metric: `convergence`, `origins` (overshoot and
origins of the maxima), `torque` (torque and chattering), `estimation`, `smoothness`,
`windows` (figures over fixed windows of the flight, the same for every scheme) and
`settling` (bands above the sensor floor, the decay's kind of `decay`), on the array helpers
of `arrays`; `summarize` assembles them in the schema's key order. Their
public names are importable from this package too.
"""
import json
import math

import numpy as np
from rlv_common.core.angles import wrap_angle

from rlv_bringup.core import timeseries as tsc
from rlv_bringup.core.summary.arrays import (
    abs_finite,
    AXES_ATTITUDE,
    AXES_RATE,
    AXES_XYZ,
    float_or_none,
    json_safe,
    nanmax_abs,
    peak_of_abs,
    per_axis,
    select,
    signed_peak,
)
from rlv_bringup.core.summary.columns import SeriesColumns
from rlv_bringup.core.summary.convergence import (
    convergence_block,
    CONVERGENCE_HOLD_S,
    convergence_time,
    INNER_BAND_DEG_S,
    OUTER_BAND_DEG,
    PEAK_FRACTION,
    peak_relative_convergence,
    settled_time,
    transient_end,
)
from rlv_bringup.core.summary.estimation import error_stats, observer_error_block
from rlv_bringup.core.summary.origins import (
    command_rate_norm,
    first_crossing_overshoot,
    MANOEUVRE_MARGIN_S,
    MANOEUVRE_RATE_DEG_S,
    manoeuvre_windows,
    ORIGIN_CRUISE,
    ORIGIN_MANOEUVRE,
    origin_masks,
    ORIGIN_NOT_CONVERGED,
    ORIGIN_TRANSIENT,
    overshoot_block,
    overshoot_headline,
    peak_origin,
    peak_origin_block,
)
from rlv_bringup.core.summary.settling import settling_block
from rlv_bringup.core.summary.smoothness import (
    estimate_smoothness_block,
    power_fraction_above,
    SMOOTHNESS_CUTOFF_HZ,
    STEADY_FROM_S,
    total_variation_per_s,
    VARIATION_RTOL,
)
from rlv_bringup.core.summary.torque import chattering_block, SATURATION_RTOL, torque_block
from rlv_bringup.core.summary.windows import WINDOWS, windows_block

__all__ = [
    'AXES_ATTITUDE', 'AXES_RATE', 'AXES_XYZ', 'chattering_block', 'command_rate_norm',
    'CONVERGENCE_HOLD_S', 'convergence_time', 'error_stats', 'estimate_smoothness_block',
    'first_crossing_overshoot', 'INNER_BAND_DEG_S', 'json_safe', 'MANOEUVRE_MARGIN_S',
    'MANOEUVRE_RATE_DEG_S', 'manoeuvre_windows', 'ORIGIN_CRUISE', 'ORIGIN_MANOEUVRE',
    'ORIGIN_NOT_CONVERGED', 'ORIGIN_TRANSIENT', 'origin_masks', 'OUTER_BAND_DEG',
    'overshoot_headline', 'PEAK_FRACTION', 'peak_origin', 'peak_relative_convergence',
    'power_fraction_above', 'read_summary', 'SATURATION_RTOL', 'SCHEMA_VERSION',
    'settled_time', 'SMOOTHNESS_CUTOFF_HZ', 'STEADY_FROM_S', 'summarize',
    'total_variation_per_s', 'transient_end', 'VARIATION_RTOL', 'WINDOWS', 'wrap_angle',
    'write_summary',
]

# Incremented whenever a field is added, removed or changes meaning (docs/summary-schema.md).
SCHEMA_VERSION = 4


def _last_finite(series, name):
    if name not in series:
        return None
    values = series.column(name)
    finite = values[np.isfinite(values)]
    return float_or_none(finite[-1]) if finite.size else None


def _end_state(series):
    return {
        't_s': _last_finite(series, 't'),
        'mach': _last_finite(series, 'mach'),
        'altitude_m': _last_finite(series, 'altitude'),
        'speed_m_s': _last_finite(series, 'speed'),
        'qbar_Pa': _last_finite(series, 'qbar'),
    }


def _peak_flight(series):
    peak = {}
    if series.has_data('qbar'):
        peak['max_qbar_Pa'] = float_or_none(np.nanmax(series.column('qbar')))
    if series.has_data('pos_x') and series.has_data('pos_z'):
        range_m = np.hypot(series.column('pos_x'), series.column('pos_z'))
        peak['max_range_m'] = float_or_none(np.nanmax(range_m))
    return peak


def _truth_or_measured(timeseries, truth_columns, measured_columns):
    """The truth columns when the series holds them (any value not NaN), else the measured."""
    if all(timeseries.has_data(name) for name in truth_columns):
        return truth_columns
    return measured_columns


def summarize(timeseries, scenario, wall_time_s, status='ok', message=None):
    """Summary dict of a run (schema in ``docs/summary-schema.md``).

    Parameters
    ----------
    timeseries : TimeSeries
        One row per step with at least `rlv_bringup.core.timeseries.REQUIRED_COLUMNS`.
    scenario : dict
        What was run: observer, law, gain file, duration, dt, ... Copied into the summary.
        ``scenario['dt']`` [s] is used for saturated time; ``scenario['torque_limit_Nm']``
        (optional; a number or one per axis) for the saturation figures.
    wall_time_s : float
        Wall-clock time of the run [s] (for the real-time factor).
    status : str
        ``'ok'``, ``'diverged'`` or ``'error'``.
    message : str, optional
        Why the run stopped early (for a status other than ``'ok'``).

    Returns
    -------
    dict
        JSON-serialisable (no NaN; missing figures are ``None``).
    """
    missing = [name for name in tsc.REQUIRED_COLUMNS if name not in timeseries]
    if missing:
        raise tsc.TimeSeriesError(f'cannot summarise: time series lacks column(s) {missing}')
    if 'dt' not in scenario:
        raise ValueError('scenario dict must give the step "dt" [s]')
    dt = float(scenario['dt'])
    timeseries = SeriesColumns(timeseries)
    t = timeseries.column('t')
    steps = len(timeseries)
    duration = steps * dt
    deg = math.degrees(1.0)

    # Tracking is judged on the physics: the true attitude and rates (equal to the measured
    # ones with the sensors off; a series without the truth columns uses the measured).
    attitude = timeseries.columns_array(_truth_or_measured(
        timeseries, tsc.TRUE_ATTITUDE_COLUMNS, tsc.ATTITUDE_COLUMNS))
    command = timeseries.columns_array(tsc.COMMAND_COLUMNS)
    # Wrapped: the roll command is 180 deg and the measured roll may be reported as -180.
    attitude_error = wrap_angle(attitude - command)
    rates = timeseries.columns_array(_truth_or_measured(
        timeseries, tsc.TRUE_RATE_COLUMNS, tsc.RATE_COLUMNS))
    rate_error = rates - timeseries.columns_array(tsc.RATE_COMMAND_COLUMNS)
    torque = timeseries.columns_array(tsc.TORQUE_COLUMNS)
    # |x| (finite samples) of each array once: every maximum and its time reduce these.
    attitude_magnitude = abs_finite(attitude_error)
    rate_magnitude = abs_finite(rates)
    torque_magnitude = abs_finite(torque)

    attitude_error_deg = attitude_error * deg
    outer = convergence_block(t, attitude_error_deg, OUTER_BAND_DEG, 'deg')
    inner = convergence_block(t, rate_error * deg, INNER_BAND_DEG_S, 'deg_s')
    after = outer['converged_s']
    torque_end = transient_end(outer, inner)
    after_mask = t >= after if after is not None else np.zeros(steps, dtype=bool)
    wall = float(wall_time_s)
    summary = {
        'schema_version': SCHEMA_VERSION,
        'status': status,
        'message': message,
        'scenario': json_safe(scenario),
        'duration_s': duration,
        'steps': steps,
        'wall_time_s': wall,
        'real_time_factor': duration / wall if wall > 0.0 else None,
        'max_abs_attitude_error_deg': per_axis(peak_of_abs(attitude_magnitude) * deg,
                                                AXES_ATTITUDE),
        'max_abs_attitude_error_after_convergence_deg': (
            per_axis(peak_of_abs(select(attitude_magnitude, after_mask)) * deg, AXES_ATTITUDE)
            if after_mask.any() else {name: None for name in AXES_ATTITUDE}),
        'convergence_time_s': {'outer': outer['converged_s'], 'inner': inner['converged_s']},
        'convergence': {'outer': outer, 'inner': inner},
        'max_abs_rate_deg_s': per_axis(peak_of_abs(rate_magnitude) * deg, AXES_RATE),
        'peak_rate_deg_s': per_axis(signed_peak(rates, rate_magnitude) * deg, AXES_RATE),
        'max_abs_rate_error_deg_s': per_axis(nanmax_abs(rate_error) * deg, AXES_RATE),
        'max_abs_torque_Nm': per_axis(peak_of_abs(torque_magnitude), AXES_XYZ),
        'torque': torque_block(timeseries, t, torque, scenario.get('torque_limit_Nm'), dt,
                                torque_end),
        'attitude_overshoot': overshoot_block(t, attitude_error_deg),
        'peak_origin': peak_origin_block(t, attitude_magnitude, torque_magnitude, after,
                                          torque_end,
                                          manoeuvre_windows(t, command)),
        'observer_estimation_error': {
            'outer': observer_error_block(timeseries, tsc.OUTER_ESTIMATE_COLUMNS,
                                     tsc.OUTER_TRUTH_COLUMNS, after_mask),
            'inner': observer_error_block(timeseries, tsc.INNER_ESTIMATE_COLUMNS,
                                     tsc.INNER_TRUTH_COLUMNS, after_mask),
        },
        'chattering': chattering_block(timeseries, t, dt, torque_end),
        'estimate_smoothness': estimate_smoothness_block(timeseries, t, dt, torque_end),
        'windows': windows_block(timeseries, t, dt, float(scenario.get('duration_s', duration)),
                                 attitude_error, torque, scenario.get('torque_limit_Nm')),
        'settling': settling_block(t, attitude_error_deg, rate_error * deg,
                                   scenario.get('attitude_floor_deg'),
                                   scenario.get('rate_floor_deg_s')),
        'end': _end_state(timeseries),
        'flight': _peak_flight(timeseries),
        'finite': bool(np.all(np.isfinite(attitude)) and np.all(np.isfinite(rates))
                       and np.all(np.isfinite(torque))),
    }
    return summary


def write_summary(summary, path):
    """Write the summary as strict JSON (``allow_nan=False``), indented, keys in order."""
    with open(path, 'w', encoding='utf-8') as stream:
        json.dump(summary, stream, indent=2, allow_nan=False)
        stream.write('\n')


def read_summary(path):
    """Read a summary JSON written by `write_summary`."""
    with open(path, encoding='utf-8') as stream:
        return json.load(stream)
