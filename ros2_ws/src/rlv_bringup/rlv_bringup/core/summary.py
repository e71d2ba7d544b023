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
"""
import json
import math

import numpy as np
from rlv_common.core.angles import wrap_angle

from rlv_bringup.core import timeseries as tsc

# Incremented whenever a field is added, removed or changes meaning (docs/summary-schema.md).
SCHEMA_VERSION = 3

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
# Manoeuvre windows (docs/summary-schema.md, "Where each maximum comes from"): the attitude
# command moves faster than MANOEUVRE_RATE_DEG_S (the 2-norm of its backward difference; the
# alpha schedule alone stays below 0.13 deg/s, a bank reversal drives the roll command at
# ~10 deg/s), each window extended by MANOEUVRE_MARGIN_S on both sides: before, the command
# filter is already accelerating while its rate is still below the threshold; after, the loops
# catch up.
MANOEUVRE_RATE_DEG_S = 1.0
MANOEUVRE_MARGIN_S = 5.0
ORIGIN_TRANSIENT = 'initial_transient'
ORIGIN_MANOEUVRE = 'manoeuvre'
ORIGIN_CRUISE = 'cruise'
ORIGIN_NOT_CONVERGED = 'not_converged'
# Chattering and smoothness (`chattering`, `estimate_smoothness`): the share of a signal's
# power above this frequency; at dt = 0.01 s (Nyquist 50 Hz) the loops' bandwidths, the
# disturbance (< 0.2 Hz) and the guidance manoeuvres lie far below it.
SMOOTHNESS_CUTOFF_HZ = 10.0
# Relative rms below which a detrended signal counts as without variation (rounding level).
VARIATION_RTOL = 1e-9
# Start of the fixed `steady` window of the chattering and smoothness figures [s]: after the
# initial transient of every nominal flight (outer convergence within 14.4 s in 99 % of the
# 1000 runs of campaigns/paper_dispersions.yaml); the same window for every scheme, also for
# one that never converges.
STEADY_FROM_S = 15.0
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


def _abs_finite(array):
    """|x| where x is finite, -inf elsewhere, one contiguous row per column of ``array``
    (shape (columns, n)): computed once per array, then reduced per mask along its rows
    (a maximum does not depend on the order it is taken in)."""
    by_axis = np.ascontiguousarray(array.T)
    return np.where(np.isfinite(by_axis), np.abs(by_axis), -np.inf)


def _peak_of_abs(magnitude):
    """Per column max of an `_abs_finite` array; NaN where a column has no finite value."""
    if magnitude.shape[1] == 0:
        return np.full(magnitude.shape[0], np.nan)
    peak = magnitude.max(axis=1)
    return np.where(np.isneginf(peak), np.nan, peak)


def _nanmax_abs(array):
    """Column-wise max |x| ignoring NaN; NaN where a column has no finite value."""
    return _peak_of_abs(_abs_finite(array))


def _signed_peak(array, magnitude=None):
    """Column-wise value with the largest magnitude, keeping its sign (NaN-aware).

    ``magnitude`` is `_abs_finite` of ``array`` when the caller has it already.
    """
    peaks = np.full(array.shape[1], np.nan)
    if array.shape[0] == 0:
        return peaks
    magnitude = _abs_finite(array) if magnitude is None else magnitude
    index = magnitude.argmax(axis=1)
    found = ~np.isneginf(magnitude.max(axis=1))
    columns = np.arange(array.shape[1])
    peaks[found] = array[index[found], columns[found]]
    return peaks


def _true_runs(mask):
    """Start and end indices (both inclusive) of every run of consecutive True in ``mask``."""
    padded = np.concatenate(([False], np.asarray(mask, dtype=bool), [False]))
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return edges[0::2], edges[1::2] - 1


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
    for start, end in zip(*_true_runs(inside)):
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
    # The same C-ordered rows either way, so the sums below add in the same order.
    if not (error.flags.c_contiguous and finite_rows.all()):
        error = error[finite_rows]
    if error.shape[0] == 0:
        return {'rms': None, 'max': None, 'per_axis_rms': None, 'per_axis_max': None}
    squared = error ** 2
    per_axis_rms = np.sqrt(np.mean(squared, axis=0))
    per_axis_max = np.abs(np.ascontiguousarray(error.T)).max(axis=1)
    return {
        'rms': _float_or_none(np.sqrt(np.mean(squared))),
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


def first_crossing_overshoot(t, error, band, hold_s=CONVERGENCE_HOLD_S):
    """Signed overshoot of one axis' tracking error after its first zero crossing.

    The transient is the stretch before the axis settles (``settling_time_s`` =
    `convergence_time` of ``|error|`` with ``band`` and ``hold_s``; the whole run if it never
    settles). Its reference sign is that of the first sample outside ``band`` (smaller
    errors are below the figure's resolution: noise, a residual of the initial condition).
    The first zero crossing is the first later sample of the opposite sign; the overshoot is
    the signed extreme of the error from that sample until the sign returns or the
    transient ends.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s], increasing.
    error : ndarray, shape (n,)
        Tracking error of one axis (any unit; the results are in that unit).
    band : float
        Settling band and resolution, same unit as ``error``.
    hold_s : float
        Time the error must stay within ``band`` to count as settled [s].

    Returns
    -------
    dict
        ``first_peak`` (signed extreme before the crossing, or over the transient when there
        is none), ``first_zero_crossing_s``, ``overshoot`` (signed; 0.0 without a crossing),
        ``overshoot_t_s``, ``overshoot_ratio`` = ``|overshoot| / |first_peak|``,
        ``settling_time_s``. Without any sample outside the band in the transient:
        ``overshoot`` 0.0, the others ``None`` except ``settling_time_s``.
    """
    error = np.asarray(error, dtype=float)
    settling = convergence_time(t, np.abs(error), band, hold_s) if len(t) else None
    block = {'first_peak': None, 'first_zero_crossing_s': None, 'overshoot': 0.0,
             'overshoot_t_s': None, 'overshoot_ratio': None, 'settling_time_s': settling}
    end = len(t) if settling is None else int(np.searchsorted(t, settling))
    transient = error[:end]
    outside = np.flatnonzero(np.abs(transient) > band)     # NaN compares False: skipped
    if outside.size == 0:
        return block
    sign = math.copysign(1.0, transient[outside[0]])
    crossed = np.flatnonzero(sign * transient[outside[0]:] < 0.0)
    if crossed.size == 0:
        block['first_peak'] = _float_or_none(_signed_peak(transient[:, None])[0])
        block['overshoot_ratio'] = 0.0
        return block
    crossing = outside[0] + int(crossed[0])
    returned = np.flatnonzero(sign * transient[crossing:] > 0.0)
    lobe_end = crossing + int(returned[0]) if returned.size else end
    first_peak = float(_signed_peak(transient[:crossing, None])[0])
    lobe = transient[crossing:lobe_end]
    k_extreme = crossing + int(np.argmax(np.where(np.isfinite(lobe), np.abs(lobe), -np.inf)))
    block.update(first_peak=first_peak, first_zero_crossing_s=float(t[crossing]),
                 overshoot=float(error[k_extreme]), overshoot_t_s=float(t[k_extreme]),
                 overshoot_ratio=abs(float(error[k_extreme])) / abs(first_peak))
    return block


def _overshoot_block(t, attitude_error_deg):
    block = {'band_deg': OUTER_BAND_DEG, 'hold_s': CONVERGENCE_HOLD_S}
    for j, name in enumerate(AXES_ATTITUDE):
        axis = first_crossing_overshoot(t, attitude_error_deg[:, j], OUTER_BAND_DEG)
        block[name] = {
            'first_peak_deg': axis['first_peak'],
            'first_zero_crossing_s': axis['first_zero_crossing_s'],
            'overshoot_deg': axis['overshoot'],
            'overshoot_t_s': axis['overshoot_t_s'],
            'overshoot_ratio': axis['overshoot_ratio'],
            'settling_time_s': axis['settling_time_s'],
        }
    return block


def command_rate_norm(t, command):
    """2-norm of the backward difference of the attitude command [rad/s] (0 at the first row).

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times [s], increasing.
    command : ndarray, shape (n, 3)
        Attitude command Omega_d [rad]; differences are wrapped to [-pi, pi).
    """
    rate = np.zeros(len(t))
    if len(t) > 1:
        step = wrap_angle(np.diff(command, axis=0)) / np.diff(t)[:, None]
        rate[1:] = np.linalg.norm(step, axis=1)
    return rate


def manoeuvre_windows(t, command, rate_threshold=math.radians(MANOEUVRE_RATE_DEG_S),
                      margin_s=MANOEUVRE_MARGIN_S):
    """Time windows in which the attitude command manoeuvres.

    A window runs from the first to the last sample of a stretch where `command_rate_norm`
    exceeds ``rate_threshold`` [rad/s], extended by ``margin_s`` [s] on both sides (clipped
    to the run); overlapping windows are merged.

    Returns
    -------
    list of [float, float]
        ``[start_s, end_s]`` per window, in time order.
    """
    fast = command_rate_norm(t, command) > rate_threshold    # NaN compares False
    windows = []
    for start, end in zip(*_true_runs(fast)):
        begin = max(float(t[start]) - margin_s, float(t[0]))
        finish = min(float(t[end]) + margin_s, float(t[-1]))
        if windows and begin <= windows[-1][1]:
            windows[-1][1] = max(windows[-1][1], finish)
        else:
            windows.append([begin, finish])
    return windows


def peak_origin(t_peak, transient_end_s, windows):
    """Where a maximum at ``t_peak`` [s] comes from.

    ``'initial_transient'`` before ``transient_end_s``; else ``'manoeuvre'`` inside one of
    ``windows`` (see `manoeuvre_windows`); else ``'cruise'``. ``'not_converged'`` when the
    transient never ended (``transient_end_s`` is None); None without a peak.
    """
    if t_peak is None:
        return None
    if transient_end_s is None:
        return ORIGIN_NOT_CONVERGED
    masks = origin_masks(np.array([t_peak]), transient_end_s, windows)
    return next(origin for origin, mask in masks.items() if mask[0])


def _select(array, mask):
    """The samples of ``mask`` along the last axis of ``array``: a view when they are one
    stretch (a suffix, a window), else a compressed copy."""
    index = np.flatnonzero(mask)
    if index.size and index[-1] - index[0] + 1 == index.size:
        return array[..., index[0]:index[-1] + 1]
    return np.compress(mask, array, axis=-1)


def _masked_peaks(t, magnitude, mask):
    """Per column max |x| over the rows of ``mask`` (NaN without a finite value) and the time
    of its first occurrence (None without one); ``magnitude`` is `_abs_finite` of the data."""
    if not mask.any():
        return np.full(magnitude.shape[0], np.nan), [None] * magnitude.shape[0]
    rows, times_masked = _select(magnitude, mask), _select(t, mask)
    peak = rows.max(axis=1)
    index = rows.argmax(axis=1)
    found = ~np.isneginf(peak)
    times = [float(times_masked[k]) if ok else None for k, ok in zip(index, found)]
    return np.where(found, peak, np.nan), times


def _timed_peaks(t, magnitude, mask, transient_end_s, windows, names):
    """``{'t_s': {axis: ..}, 'origin': {axis: ..}}``: the time of the per-axis max |x| over
    the rows of ``mask`` and its `peak_origin` (the maximum itself is reported elsewhere);
    ``magnitude`` is `_abs_finite` of the data."""
    _, times = _masked_peaks(t, magnitude, mask)
    return {'t_s': dict(zip(names, times)),
            'origin': {name: peak_origin(when, transient_end_s, windows)
                       for name, when in zip(names, times)}}


def origin_masks(t, transient_end_s, windows):
    """Per origin the samples that `peak_origin` gives that origin (``{origin: bool (n,)}``).

    Only ``initial_transient``, ``manoeuvre`` and ``cruise``; all empty when the transient
    never ended.
    """
    if transient_end_s is None:
        empty = np.zeros(len(t), dtype=bool)
        return {ORIGIN_TRANSIENT: empty, ORIGIN_MANOEUVRE: empty, ORIGIN_CRUISE: empty}
    transient = t < transient_end_s
    in_window = np.zeros(len(t), dtype=bool)
    for start, end in windows:
        in_window |= (t >= start) & (t <= end)
    manoeuvre = in_window & ~transient
    return {ORIGIN_TRANSIENT: transient, ORIGIN_MANOEUVRE: manoeuvre,
            ORIGIN_CRUISE: ~transient & ~manoeuvre}


def _masked_maxima(t, magnitude, mask, scale, names):
    """``{'max': {axis: ..}, 't_s': {axis: ..}}``: per axis max |x| * scale over the rows of
    ``mask`` and its time (None without a row); ``magnitude`` is `_abs_finite` of the data."""
    peaks, times = _masked_peaks(t, magnitude, mask)
    return {'max': _per_axis(peaks * scale, names), 't_s': dict(zip(names, times))}


def _peaks_by_origin(t, array, scale, transient_end_s, windows, names):
    """`_masked_maxima` over the samples of each origin (`origin_masks`)."""
    return {origin: _masked_maxima(t, array, mask, scale, names)
            for origin, mask in origin_masks(t, transient_end_s, windows).items()}


def _peaks_per_window(t, array, scale, transient_end_s, windows, names):
    """`_masked_maxima` per manoeuvre window over its samples after the transient: which
    manoeuvre is the hardest, free of the transient's tail."""
    after = t >= transient_end_s if transient_end_s is not None else np.zeros(len(t), bool)
    return [_masked_maxima(t, array, after & (t >= start) & (t <= end), scale, names)
            for start, end in windows]


def _peak_origin_block(t, attitude_error, torque, outer_end_s, torque_end_s, windows):
    """Times and origins of the Table 4 maxima and the peak torques (docs/summary-schema.md).

    ``attitude_error`` and ``torque`` are given as `_abs_finite` magnitudes.
    """
    everywhere = np.ones(len(t), dtype=bool)

    def after(start_s):
        return t >= start_s if start_s is not None else np.zeros(len(t), dtype=bool)

    return {
        'manoeuvre_rate_threshold_deg_s': MANOEUVRE_RATE_DEG_S,
        'manoeuvre_margin_s': MANOEUVRE_MARGIN_S,
        'manoeuvre_windows_s': windows,
        'attitude_transient_end_s': outer_end_s,
        'torque_transient_end_s': torque_end_s,
        'max_abs_attitude_error': _timed_peaks(t, attitude_error, everywhere, outer_end_s,
                                               windows, AXES_ATTITUDE),
        'max_abs_attitude_error_after_convergence': _timed_peaks(
            t, attitude_error, after(outer_end_s), outer_end_s, windows, AXES_ATTITUDE),
        'max_abs_torque': _timed_peaks(t, torque, everywhere, torque_end_s, windows,
                                       AXES_XYZ),
        'max_abs_torque_after_transient': _timed_peaks(
            t, torque, after(torque_end_s), torque_end_s, windows, AXES_XYZ),
        'max_abs_attitude_error_by_origin_deg': _peaks_by_origin(
            t, attitude_error, math.degrees(1.0), outer_end_s, windows, AXES_ATTITUDE),
        'max_abs_torque_by_origin_Nm': _peaks_by_origin(t, torque, 1.0, torque_end_s,
                                                        windows, AXES_XYZ),
        'max_abs_attitude_error_per_manoeuvre_deg': _peaks_per_window(
            t, attitude_error, math.degrees(1.0), outer_end_s, windows, AXES_ATTITUDE),
    }


def _torque_block(series, t, torque, torque_limit, dt, transient_end_s):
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


def _truth_or_measured(timeseries, truth_columns, measured_columns):
    """The truth columns when the series holds them (any value not NaN), else the measured."""
    if all(timeseries.has_data(name) for name in truth_columns):
        return truth_columns
    return measured_columns


def _finite_prefix(values):
    """The leading rows of ``values`` (n, m) up to the first row with a non-finite value."""
    bad = np.flatnonzero(~np.all(np.isfinite(values), axis=1))
    return values[:bad[0]] if bad.size else values


def total_variation_per_s(values, dt):
    """Per column ``sum_k |x_k - x_(k-1)| / ((n - 1) dt)``: the mean rate of change of the
    signal's magnitude, e.g. ``4 A f`` for ``A sin(2 pi f t)`` over whole periods.

    ``values`` is (n, m); NaN per column when n < 2.
    """
    values = np.asarray(values, dtype=float)
    if values.shape[0] < 2:
        return np.full(values.shape[1], np.nan)
    return np.abs(np.diff(values, axis=0)).sum(axis=0) / ((values.shape[0] - 1) * dt)


def power_fraction_above(values, dt, cutoff_hz=SMOOTHNESS_CUTOFF_HZ):
    """Per column the fraction of the power of the linearly detrended signal above
    ``cutoff_hz``: ``sum_{f > cutoff} |X(f)|^2 / sum_{f > 0} |X(f)|^2`` of its real FFT.

    The least-squares line is removed first so that a ramp or an offset (a slow manoeuvre, a
    bias) does not count as low-frequency power. A signal without variation gives 0. NaN per
    column when n < 4.
    """
    values = np.asarray(values, dtype=float)
    n = values.shape[0]
    if n < 4:
        return np.full(values.shape[1], np.nan)
    k = np.arange(n, dtype=float)
    design = np.column_stack((np.ones(n), k - k.mean()))
    coefficients, *_ = np.linalg.lstsq(design, values, rcond=None)
    residual = values - design @ coefficients
    power = np.abs(np.fft.rfft(residual, axis=0)) ** 2
    frequency = np.fft.rfftfreq(n, dt)
    total = power[frequency > 0.0].sum(axis=0)
    above = power[frequency > cutoff_hz].sum(axis=0)
    # A residual at the rounding level of the signal (a constant, an exact line) is no
    # variation: its spectrum is that of the rounding errors.
    scale = np.sqrt(np.mean(values ** 2, axis=0))
    varies = np.sqrt(np.mean(residual ** 2, axis=0)) > VARIATION_RTOL * scale
    with np.errstate(invalid='ignore', divide='ignore'):
        return np.where(varies & (total > 0.0),
                        above / np.where(total > 0.0, total, 1.0), 0.0)


def _smoothness(values, dt, tv_key, power_key):
    values = _finite_prefix(values)
    return {tv_key: _per_axis(total_variation_per_s(values, dt), AXES_XYZ),
            power_key: _per_axis(power_fraction_above(values, dt), AXES_XYZ)}


def _smoothness_windows(t, values, dt, start_s, tv_key, power_key):
    """`_smoothness` over ``t >= start_s`` (all None without a start), over the fixed window
    ``t >= STEADY_FROM_S`` (under ``steady``; None when the run is shorter) and over the whole
    run (under ``whole_run``)."""
    if start_s is None:
        block = {tv_key: _per_axis([math.nan] * 3, AXES_XYZ),
                 power_key: _per_axis([math.nan] * 3, AXES_XYZ)}
    else:
        block = _smoothness(values[t >= start_s], dt, tv_key, power_key)
    steady = t >= STEADY_FROM_S
    steady_block = (_smoothness(values[steady], dt, tv_key, power_key)
                    if np.count_nonzero(steady) >= 4 else
                    {tv_key: _per_axis([math.nan] * 3, AXES_XYZ),
                     power_key: _per_axis([math.nan] * 3, AXES_XYZ)})
    return {'from_s': start_s, 'cutoff_hz': SMOOTHNESS_CUTOFF_HZ, **block,
            'steady': {'from_s': STEADY_FROM_S, **steady_block},
            'whole_run': _smoothness(values, dt, tv_key, power_key)}


def chattering_block(series, t, dt, start_s):
    """Chattering of the commanded torque ``M`` (docs/summary-schema.md, "Chattering"):
    per axis its total variation per second [N m/s] and the fraction of its power above
    `SMOOTHNESS_CUTOFF_HZ`, over ``t >= start_s`` (the end of the initial transient), over
    ``t >= STEADY_FROM_S`` and over the whole run."""
    return _smoothness_windows(t, series.columns_array(tsc.TORQUE_COLUMNS), dt, start_s,
                               'torque_total_variation_per_s',
                               'torque_power_above_10hz_fraction')


def estimate_smoothness_block(series, t, dt, start_s):
    """The same two figures for the observers' outputs ``Df_hat`` [rad/s^2] and
    ``Dd_hat`` [rad/s^3]: how smooth the estimate the controller is fed is (the sigmoid of
    the SESO against the sign function of the STESO); None where a column is missing."""
    block = {}
    for loop, columns in (('outer', tsc.OUTER_ESTIMATE_COLUMNS),
                          ('inner', tsc.INNER_ESTIMATE_COLUMNS)):
        values = (series.columns_array(columns) if all(c in series for c in columns)
                  else np.full((len(t), 3), np.nan))
        block[loop] = _smoothness_windows(t, values, dt, start_s, 'total_variation_per_s',
                                          'power_above_10hz_fraction')
    return block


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
    attitude_magnitude = _abs_finite(attitude_error)
    rate_magnitude = _abs_finite(rates)
    torque_magnitude = _abs_finite(torque)

    attitude_error_deg = attitude_error * deg
    outer = _convergence_block(t, attitude_error_deg, OUTER_BAND_DEG, 'deg')
    inner = _convergence_block(t, rate_error * deg, INNER_BAND_DEG_S, 'deg_s')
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
        'max_abs_attitude_error_deg': _per_axis(_peak_of_abs(attitude_magnitude) * deg,
                                                AXES_ATTITUDE),
        'max_abs_attitude_error_after_convergence_deg': (
            _per_axis(_peak_of_abs(_select(attitude_magnitude, after_mask)) * deg, AXES_ATTITUDE)
            if after_mask.any() else {name: None for name in AXES_ATTITUDE}),
        'convergence_time_s': {'outer': outer['converged_s'], 'inner': inner['converged_s']},
        'convergence': {'outer': outer, 'inner': inner},
        'max_abs_rate_deg_s': _per_axis(_peak_of_abs(rate_magnitude) * deg, AXES_RATE),
        'peak_rate_deg_s': _per_axis(_signed_peak(rates, rate_magnitude) * deg, AXES_RATE),
        'max_abs_rate_error_deg_s': _per_axis(_nanmax_abs(rate_error) * deg, AXES_RATE),
        'max_abs_torque_Nm': _per_axis(_peak_of_abs(torque_magnitude), AXES_XYZ),
        'torque': _torque_block(timeseries, t, torque, scenario.get('torque_limit_Nm'), dt,
                                torque_end),
        'attitude_overshoot': _overshoot_block(t, attitude_error_deg),
        'peak_origin': _peak_origin_block(t, attitude_magnitude, torque_magnitude, after,
                                          torque_end,
                                          manoeuvre_windows(t, command)),
        'observer_estimation_error': {
            'outer': _observer_error(timeseries, tsc.OUTER_ESTIMATE_COLUMNS,
                                     tsc.OUTER_TRUTH_COLUMNS, after_mask),
            'inner': _observer_error(timeseries, tsc.INNER_ESTIMATE_COLUMNS,
                                     tsc.INNER_TRUTH_COLUMNS, after_mask),
        },
        'chattering': chattering_block(timeseries, t, dt, torque_end),
        'estimate_smoothness': estimate_smoothness_block(timeseries, t, dt, torque_end),
        'end': _end_state(timeseries),
        'flight': _peak_flight(timeseries),
        'finite': bool(np.all(np.isfinite(attitude)) and np.all(np.isfinite(rates))
                       and np.all(np.isfinite(torque))),
    }
    return summary


_ORIGIN_SHORT = {ORIGIN_TRANSIENT: 'transient', ORIGIN_MANOEUVRE: 'manoeuvre',
                 ORIGIN_CRUISE: 'cruise', ORIGIN_NOT_CONVERGED: 'not converged', None: 'n/a'}


def overshoot_headline(summary):
    """One line: per axis the overshoot after the first zero crossing (signed, its ratio to
    the first peak and its time), then where each Table 4 maximum comes from."""
    overshoot = summary.get('attitude_overshoot')
    if not overshoot:
        return 'overshoot after the first zero crossing [deg]: n/a'
    origins = ((summary.get('peak_origin') or {}).get('max_abs_attitude_error') or {}).get(
        'origin') or {}
    parts = []
    for name in AXES_ATTITUDE:
        axis = overshoot.get(name) or {}
        if axis.get('overshoot_t_s') is not None:
            parts.append(f"{name} {axis['overshoot_deg']:+.3g} "
                         f"({100.0 * axis['overshoot_ratio']:.0f} % at "
                         f"{axis['overshoot_t_s']:.2f} s)")
        elif axis.get('first_peak_deg') is None:
            parts.append(f"{name} 0 (within {overshoot['band_deg']} deg)")
        else:
            parts.append(f'{name} 0 (no crossing)')
    sources = ', '.join(_ORIGIN_SHORT.get(origins.get(name)) for name in AXES_ATTITUDE)
    return (f"overshoot after the first zero crossing [deg]: {', '.join(parts)}; "
            f"Table 4 maxima from {sources}")


def write_summary(summary, path):
    """Write the summary as strict JSON (``allow_nan=False``), indented, keys in order."""
    with open(path, 'w', encoding='utf-8') as stream:
        json.dump(summary, stream, indent=2, allow_nan=False)
        stream.write('\n')


def read_summary(path):
    """Read a summary JSON written by `write_summary`."""
    with open(path, encoding='utf-8') as stream:
        return json.load(stream)
