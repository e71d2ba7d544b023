"""Smoothness of a signal: total variation per second and the share of power above a cutoff.

The two figures of the torque's chattering and of the smoothness of the observers'
estimates (docs/summary-schema.md, "Chattering"), over the rows after the initial transient,
over the fixed window from `STEADY_FROM_S` and over the whole run.
"""
import math

import numpy as np
import scipy.fft

from rlv_bringup.core import timeseries as tsc
from rlv_bringup.core.summary.arrays import AXES_XYZ, per_axis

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


def _finite_prefix(values):
    """The leading rows of ``values`` (n, m) up to the first row with a non-finite value."""
    finite = np.isfinite(values)
    if finite.all():            # the usual case, one contiguous reduction instead of n rows
        return values
    bad = np.flatnonzero(~np.all(finite, axis=1))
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

    The line is the closed form of the least squares on the orthogonal basis ``1``,
    ``k - mean(k)``: offset ``mean(x)``, slope ``sum((k - mean(k)) x) / sum((k - mean(k))^2)``
    (the same fit as ``numpy.linalg.lstsq`` to rounding, a fifth of its cost); each column is
    one contiguous row while it is reduced. The FFT is SciPy's (the same pocketfft values as
    ``numpy.fft``, faster on lengths with large prime factors, which the window after the
    transient usually has).
    """
    values = np.asarray(values, dtype=float)
    n = values.shape[0]
    if n < 4:
        return np.full(values.shape[1], np.nan)
    lanes = np.ascontiguousarray(values.T)
    k = np.arange(n, dtype=float)
    k -= k.mean()
    slope = (lanes @ k) / (k @ k)
    residual = lanes - lanes.mean(axis=1)[:, None] - slope[:, None] * k
    spectrum = scipy.fft.rfft(residual, axis=1)
    power = spectrum.real ** 2 + spectrum.imag ** 2
    # rfftfreq is increasing: f > 0 from bin 1, f > cutoff from the first bin above it.
    above_from = np.searchsorted(np.fft.rfftfreq(n, dt), cutoff_hz, side='right')
    total = power[:, 1:].sum(axis=1)
    above = power[:, above_from:].sum(axis=1)
    # A residual at the rounding level of the signal (a constant, an exact line) is no
    # variation: its spectrum is that of the rounding errors.
    scale = np.sqrt(np.einsum('ij,ij->i', lanes, lanes) / n)
    varies = np.sqrt(np.einsum('ij,ij->i', residual, residual) / n) > VARIATION_RTOL * scale
    with np.errstate(invalid='ignore', divide='ignore'):
        return np.where(varies & (total > 0.0),
                        above / np.where(total > 0.0, total, 1.0), 0.0)


def _smoothness(values, dt, tv_key, power_key):
    values = _finite_prefix(values)
    return {tv_key: per_axis(total_variation_per_s(values, dt), AXES_XYZ),
            power_key: per_axis(power_fraction_above(values, dt), AXES_XYZ)}


def smoothness_windows(t, values, dt, start_s, tv_key, power_key):
    """`_smoothness` over ``t >= start_s`` (all None without a start), over the fixed window
    ``t >= STEADY_FROM_S`` (under ``steady``; None when the run is shorter) and over the whole
    run (under ``whole_run``)."""
    if start_s is None:
        block = {tv_key: per_axis([math.nan] * 3, AXES_XYZ),
                 power_key: per_axis([math.nan] * 3, AXES_XYZ)}
    else:
        block = _smoothness(values[t >= start_s], dt, tv_key, power_key)
    steady = t >= STEADY_FROM_S
    steady_block = (_smoothness(values[steady], dt, tv_key, power_key)
                    if np.count_nonzero(steady) >= 4 else
                    {tv_key: per_axis([math.nan] * 3, AXES_XYZ),
                     power_key: per_axis([math.nan] * 3, AXES_XYZ)})
    return {'from_s': start_s, 'cutoff_hz': SMOOTHNESS_CUTOFF_HZ, **block,
            'steady': {'from_s': STEADY_FROM_S, **steady_block},
            'whole_run': _smoothness(values, dt, tv_key, power_key)}


def estimate_smoothness_block(series, t, dt, start_s):
    """The same two figures for the observers' outputs ``Df_hat`` [rad/s^2] and
    ``Dd_hat`` [rad/s^3]: how smooth the estimate the controller is fed is (the sigmoid of
    the SESO against the sign function of the STESO); None where a column is missing."""
    block = {}
    for loop, columns in (('outer', tsc.OUTER_ESTIMATE_COLUMNS),
                          ('inner', tsc.INNER_ESTIMATE_COLUMNS)):
        values = (series.columns_array(columns) if all(c in series for c in columns)
                  else np.full((len(t), 3), np.nan))
        block[loop] = smoothness_windows(t, values, dt, start_s, 'total_variation_per_s',
                                          'power_above_10hz_fraction')
    return block
