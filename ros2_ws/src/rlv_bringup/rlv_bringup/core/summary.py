"""Summary figures of a closed-loop run, a pure function of its `TimeSeries`.

Executive summary
-----------------
`summarize(timeseries, scenario, wall_time_s)` turns the per-step record of a run (the
in-process reference loop, or a ROS monitor node that fills a `TimeSeries` from the topics)
into the JSON-ready dict documented in ``docs/summary-schema.md``: peak attitude tracking
errors (Table 4 of Mu et al. 2019), convergence times of the outer loop (attitude error,
eq. 16) and inner loop (rate error against the rate command, eq. 19), peak body rates, peak
torques against the actuator limit, and the observers' estimation errors against the true
lumped terms Delta f, Delta d of eq. (3).

Every figure is computed from the stored columns only, so two runs with equal time series
have equal summaries. Degrees appear only in the output (keys ending in ``_deg``/``_deg_s``).
NaN values (missing columns, a run that blew up) become ``None`` so that the JSON is strict.
"""
import json
import math

import numpy as np
from rlv_common.core.angles import wrap_angle

from rlv_bringup.core import timeseries as tsc

SCHEMA_VERSION = 1

# Convergence bands (docs/summary-schema.md). Chosen once from the quantities' scales, not
# from the paper's results: 0.1 deg on the attitude error norm (the paper's Table 4 errors
# are 0.18 - 7.2 deg) and 0.5 deg/s on the rate error norm (peak rates are ~25 deg/s).
OUTER_BAND_DEG = 0.1
INNER_BAND_DEG_S = 0.5
# Convergence is "within the band for at least HOLD_S": the end of the initial transient.
CONVERGENCE_HOLD_S = 5.0
# Peak-relative convergence: below this fraction of the error norm's own peak (the absolute
# band says nothing when the error never leaves it, e.g. the inner loop behind a rate- and
# acceleration-limited command; docs/summary-schema.md).
PEAK_FRACTION = 0.1
# A torque sample is saturated when |M| >= (1 - SATURATION_RTOL) * limit.
SATURATION_RTOL = 1e-9
AXES_ATTITUDE = ('alpha', 'beta', 'gamma')
AXES_RATE = ('wx', 'wy', 'wz')
AXES_XYZ = ('x', 'y', 'z')


def _float_or_none(value):
    value = float(value)
    return value if math.isfinite(value) else None


def json_safe(value):
    """Copy of a nested dict/list with non-finite floats replaced by None (strict JSON)."""
    if isinstance(value, dict):
        return {str(key): json_safe(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(item) for item in value]
    if isinstance(value, (float, np.floating)):
        return _float_or_none(value)
    if isinstance(value, np.integer):
        return int(value)
    return value


def _per_axis(values, names):
    return {name: _float_or_none(value) for name, value in zip(names, values)}


def _nanmax_abs(array):
    """Column-wise max |x| ignoring NaN; NaN where a column has no finite value."""
    if array.shape[0] == 0:
        return np.full(array.shape[1], np.nan)
    finite = np.where(np.isfinite(array), np.abs(array), -np.inf)
    peak = finite.max(axis=0)
    return np.where(np.isneginf(peak), np.nan, peak)


def _signed_peak(array):
    """Column-wise value with the largest magnitude, keeping its sign (NaN-aware)."""
    peaks = np.full(array.shape[1], np.nan)
    for j in range(array.shape[1]):
        column = array[:, j]
        finite = np.isfinite(column)
        if finite.any():
            index = np.argmax(np.where(finite, np.abs(column), -np.inf))
            peaks[j] = column[index]
    return peaks


def convergence_time(t, error_norm, band, hold_s=CONVERGENCE_HOLD_S):
    """First time from which ``error_norm`` stays within ``band`` for at least ``hold_s``.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s], increasing.
    error_norm : ndarray, shape (n,)
        Error norm per sample; NaN counts as outside the band.
    band : float
        Band half-width, same unit as ``error_norm``.
    hold_s : float
        Minimum time spent inside the band. A stretch that reaches the end of the run
        counts only if it lasts ``hold_s`` too.

    Returns
    -------
    float or None
        ``t`` at the start of the first qualifying stretch; ``None`` if there is none.
    """
    inside = np.isfinite(error_norm) & (error_norm <= band)
    if not inside.any():
        return None
    # Start and end indices of every run of consecutive in-band samples.
    padded = np.concatenate(([False], inside, [False]))
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    starts, ends = edges[0::2], edges[1::2] - 1
    for start, end in zip(starts, ends):
        if t[end] - t[start] >= hold_s - 1e-9:
            return float(t[start])
    return None


def settled_time(t, error_norm, band):
    """First time after which ``error_norm`` stays within ``band`` until the end of the run."""
    outside = ~(np.isfinite(error_norm) & (error_norm <= band))
    if outside.all():
        return None
    if not outside.any():
        return float(t[0])
    last_out = int(np.flatnonzero(outside)[-1])
    if last_out == len(t) - 1:
        return None
    return float(t[last_out + 1])


def peak_relative_convergence(t, error_norm, fraction=PEAK_FRACTION,
                              hold_s=CONVERGENCE_HOLD_S):
    """Peak of ``error_norm`` and the first time after it from which the norm stays below
    ``fraction`` of that peak for at least ``hold_s``.

    Returns
    -------
    tuple
        ``(peak, t_peak, converged_s)``; ``converged_s`` is ``None`` when no such stretch
        exists, everything ``None`` when the norm has no finite sample or a zero peak.
    """
    finite = np.isfinite(error_norm)
    if not finite.any():
        return None, None, None
    k_peak = int(np.nanargmax(np.where(finite, error_norm, -np.inf)))
    peak = float(error_norm[k_peak])
    if peak <= 0.0:
        return peak, float(t[k_peak]), None
    converged = convergence_time(t[k_peak:], error_norm[k_peak:], fraction * peak, hold_s)
    return peak, float(t[k_peak]), converged


def _convergence_block(t, error, band, unit):
    norm = np.linalg.norm(error, axis=1) if error.shape[0] else np.zeros(0)
    peak, t_peak, relative = (peak_relative_convergence(t, norm) if len(t)
                              else (None, None, None))
    return {
        'band_' + unit: band,
        'hold_s': CONVERGENCE_HOLD_S,
        'converged_s': convergence_time(t, norm, band) if len(t) else None,
        'settled_to_end_s': settled_time(t, norm, band) if len(t) else None,
        'peak_' + unit: peak,
        'peak_t_s': t_peak,
        'peak_fraction': PEAK_FRACTION,
        'below_fraction_of_peak_s': relative,
    }


def _error_stats(error):
    finite_rows = np.all(np.isfinite(error), axis=1)
    error = error[finite_rows]
    if error.shape[0] == 0:
        return {'rms': None, 'max': None, 'per_axis_rms': None, 'per_axis_max': None}
    per_axis_rms = np.sqrt(np.mean(error ** 2, axis=0))
    per_axis_max = np.max(np.abs(error), axis=0)
    return {
        'rms': _float_or_none(np.sqrt(np.mean(error ** 2))),
        'max': _float_or_none(per_axis_max.max()),
        'per_axis_rms': _per_axis(per_axis_rms, AXES_XYZ),
        'per_axis_max': _per_axis(per_axis_max, AXES_XYZ),
    }


def _observer_error(series, hat_columns, true_columns, after_mask):
    """Estimate minus truth over the whole run, and from the outer-loop convergence on."""
    if not all(name in series for name in hat_columns + true_columns):
        block = _error_stats(np.zeros((0, 3)))
        block['after_convergence'] = _error_stats(np.zeros((0, 3)))
        return block
    error = series.columns_array(hat_columns) - series.columns_array(true_columns)
    block = _error_stats(error)
    block['after_convergence'] = _error_stats(error[after_mask])
    return block


def _limit_vector(torque_limit):
    """Per-axis limit as an array of 3 (a scalar applies to every axis); None if unknown."""
    if torque_limit is None:
        return None
    limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (3,)).copy()
    if np.any(np.isnan(limit)) or np.any(limit <= 0.0):
        raise ValueError(f'torque limit must be > 0 per axis, got {torque_limit!r}')
    return limit


def error_stats(error):
    """``rms``, ``max``, ``per_axis_rms``, ``per_axis_max`` of an (n, 3) error (finite rows)."""
    return _error_stats(np.asarray(error, dtype=float).reshape(-1, 3))


def _after_transient_torque(torque, t, start_s):
    """Peak |M| and peak step-to-step |M_k - M_k-1| over the rows with t >= start_s."""
    if start_s is None:
        return None, None
    after = torque[t >= start_s]
    if after.shape[0] < 2:
        return None, None
    return (_per_axis(_nanmax_abs(after), AXES_XYZ),
            _per_axis(_nanmax_abs(np.diff(after, axis=0)), AXES_XYZ))


def transient_end(outer, inner):
    """End of the initial transient: both loops converged (outer band, inner peak-relative).

    ``max(outer.converged_s, inner.below_fraction_of_peak_s)``; None if either is None.
    """
    times = (outer['converged_s'], inner['below_fraction_of_peak_s'])
    return None if any(v is None for v in times) else float(max(times))


def _torque_block(series, t, torque_limit, dt, transient_end_s):
    torque = series.columns_array(tsc.TORQUE_COLUMNS)
    limit = _limit_vector(torque_limit)
    peak_after, step_after = _after_transient_torque(torque, t, transient_end_s)
    block = {
        'after_transient_from_s': transient_end_s,
        'max_abs_after_transient_Nm': peak_after,
        'max_abs_step_change_after_transient_Nm': step_after,
        'limit_Nm': _per_axis(limit, AXES_XYZ) if limit is not None else None,
        'max_abs_demand_Nm': None,
        'demand_over_limit': None,
        'applied_over_limit': None,
        'saturated_time_s': None,
        'saturated_time_per_axis_s': None,
        'last_saturated_t_s': None,
    }
    if limit is not None:
        block['applied_over_limit'] = _per_axis(_nanmax_abs(torque) / limit, AXES_XYZ)
    if series.has_data(tsc.TORQUE_DEMAND_COLUMNS[0]):
        demand_peak = _nanmax_abs(series.columns_array(tsc.TORQUE_DEMAND_COLUMNS))
        block['max_abs_demand_Nm'] = _per_axis(demand_peak, AXES_XYZ)
        if limit is not None:
            block['demand_over_limit'] = _per_axis(demand_peak / limit, AXES_XYZ)
    if limit is not None and np.all(np.isfinite(limit)):
        saturated = np.abs(torque) >= (1.0 - SATURATION_RTOL) * limit
        any_saturated = saturated.any(axis=1)
        block['saturated_time_s'] = float(any_saturated.sum() * dt)
        block['saturated_time_per_axis_s'] = _per_axis(saturated.sum(axis=0) * dt, AXES_XYZ)
        if any_saturated.any():
            block['last_saturated_t_s'] = float(t[np.flatnonzero(any_saturated)[-1]])
    return block


def _last_finite(series, name):
    if name not in series:
        return None
    values = series.column(name)
    finite = values[np.isfinite(values)]
    return _float_or_none(finite[-1]) if finite.size else None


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
        peak['max_qbar_Pa'] = _float_or_none(np.nanmax(series.column('qbar')))
    if series.has_data('pos_x') and series.has_data('pos_z'):
        range_m = np.hypot(series.column('pos_x'), series.column('pos_z'))
        peak['max_range_m'] = _float_or_none(np.nanmax(range_m))
    return peak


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
    t = timeseries.column('t')
    steps = len(timeseries)
    duration = steps * dt
    deg = math.degrees(1.0)

    attitude = timeseries.columns_array(tsc.ATTITUDE_COLUMNS)
    command = timeseries.columns_array(tsc.COMMAND_COLUMNS)
    # Wrapped: the roll command is 180 deg and the measured roll may be reported as -180.
    attitude_error = wrap_angle(attitude - command)
    rates = timeseries.columns_array(tsc.RATE_COLUMNS)
    rate_error = rates - timeseries.columns_array(tsc.RATE_COMMAND_COLUMNS)
    torque = timeseries.columns_array(tsc.TORQUE_COLUMNS)

    outer = _convergence_block(t, attitude_error * deg, OUTER_BAND_DEG, 'deg')
    inner = _convergence_block(t, rate_error * deg, INNER_BAND_DEG_S, 'deg_s')
    after = outer['converged_s']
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
        'max_abs_attitude_error_deg': _per_axis(_nanmax_abs(attitude_error) * deg,
                                                AXES_ATTITUDE),
        'max_abs_attitude_error_after_convergence_deg': (
            _per_axis(_nanmax_abs(attitude_error[after_mask]) * deg, AXES_ATTITUDE)
            if after_mask.any() else {name: None for name in AXES_ATTITUDE}),
        'convergence_time_s': {'outer': outer['converged_s'], 'inner': inner['converged_s']},
        'convergence': {'outer': outer, 'inner': inner},
        'max_abs_rate_deg_s': _per_axis(_nanmax_abs(rates) * deg, AXES_RATE),
        'peak_rate_deg_s': _per_axis(_signed_peak(rates) * deg, AXES_RATE),
        'max_abs_rate_error_deg_s': _per_axis(_nanmax_abs(rate_error) * deg, AXES_RATE),
        'max_abs_torque_Nm': _per_axis(_nanmax_abs(torque), AXES_XYZ),
        'torque': _torque_block(timeseries, t, scenario.get('torque_limit_Nm'), dt,
                                transient_end(outer, inner)),
        'observer_estimation_error': {
            'outer': _observer_error(timeseries, tsc.OUTER_ESTIMATE_COLUMNS,
                                     tsc.OUTER_TRUTH_COLUMNS, after_mask),
            'inner': _observer_error(timeseries, tsc.INNER_ESTIMATE_COLUMNS,
                                     tsc.INNER_TRUTH_COLUMNS, after_mask),
        },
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
