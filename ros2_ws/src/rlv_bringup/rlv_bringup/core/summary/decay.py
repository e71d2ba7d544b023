"""How an error converges: finite time or exponential (``decay``).

Executive summary
-----------------
The paper claims finite-time convergence (Theorem 2: ``s`` reaches 0 in finite time, then
``e`` along ``de/dt = -k sn^gamma(e)``, finite time for 0 < gamma < 1). A convergence *time*
against a band cannot tell that from an exponential decay: every decay enters a band. The
*shape* of the decay can. For ``de/dt = -c |e|^g sgn(e)`` the time to fall by a fixed factor
from the level L is proportional to ``L^(1 - g)``:

* exponential (g = 1, a linear loop): every quarter decade takes the same time, slope 0;
* finite time (g < 1: the terminal attractor, super-twisting's s with g = 1/2, a saturated
  ramp with g = 0): each quarter decade takes less time than the one before, slope 1 - g > 0;
* slower than exponential (g > 1, e.g. Table 3's gamma = 1.5): slope 1 - g < 0.

Equivalently, ``L^b / b`` with ``b = 1 - g`` falls linearly in time (exactly, for that law).
`decay_kind` measures b on an error norm from its peak: the envelope ``E(t) = max over
tau >= t of |e(tau)|`` (monotone; an oscillating decay such as super-twisting's twisting is
judged by its peaks), the points where E first falls a quarter decade below the last point
(or more, in one drop of a twisting decay) down to `FLOOR_FACTOR` times the floor (the
sensor floor or the error's own residual, whichever is larger: below it the decay is not the
law's), and over the last `FIT_POINTS` of them (the asymptotic regime the claim is about)
the exponent b whose Box-Cox transform ``(L^b - 1)/b`` is most nearly linear in time
(`box_cox_exponent`). ``b >= SLOPE_THRESHOLD``: finite time; ``|b| < SLOPE_THRESHOLD``:
exponential; ``b <= -SLOPE_THRESHOLD``: slower than exponential. Quarter decades crossed
within `RESOLVED_STEPS` samples are faster than the sample time can resolve (a discrete
deadbeat step reaches its set in one step): finite time in discrete time. Fewer than
`MIN_LEVELS` quarter decades above the floor: undetermined. Validated on the scalar
super-twisting loop, the terminal attractor with g = 1/2, a first-order linear loop and
g = 1.5 (tests/core/test_decay.py); a super-twisting loop needs a few twists above the floor
(with Levant's gains k1 = 1.5, k3 = 1.1 one twist contracts |s| by 1.6 decades, with k1 =
0.5, k3 = 1 by 0.5).
"""
import math

import numpy as np

from rlv_bringup.core.summary.arrays import float_or_none

FINITE_TIME = 'finite_time'
EXPONENTIAL = 'exponential'
SLOWER = 'slower_than_exponential'
UNDETERMINED = 'undetermined'
LEVELS_PER_DECADE = 4
FLOOR_FACTOR = 3.0
FIT_POINTS = 11
MIN_LEVELS = 4
SLOPE_THRESHOLD = 0.25
RESOLVED_STEPS = 3
MAX_DECADES = 12.0


def envelope(values):
    """``E_k = max_{j >= k} values_j`` (non-finite values count as +inf)."""
    values = np.where(np.isfinite(values), values, np.inf)
    return np.maximum.accumulate(values[::-1])[::-1]


def _record_lows(times, env, lowest):
    """The points where the envelope first falls a quarter decade (or more, in one drop of
    an oscillating decay) below the last point, down to ``lowest``: ``(t, level)``."""
    step = 10.0 ** (-1.0 / LEVELS_PER_DECADE)
    kept_t, kept_level = [float(times[0])], [float(env[0])]
    drops = np.flatnonzero(env[1:] < env[:-1]) + 1
    for k in drops:
        if env[k] <= kept_level[-1] * step:
            if env[k] < lowest:
                break
            kept_t.append(float(times[k]))
            kept_level.append(float(env[k]))
    return np.asarray(kept_t), np.asarray(kept_level)


# The exponents tried by `box_cox_exponent`: a grid of 0.01 over [-2, 2].
BOX_COX_GRID = np.round(np.arange(-2.0, 2.0 + 1e-9, 0.01), 2)


def box_cox_exponent(times, levels):
    """The exponent b = 1 - g for which ``(L^b - 1) / b`` (``log L`` at b = 0) is most
    nearly linear in time (largest R^2 of the least-squares line, b on `BOX_COX_GRID`; the
    first of equal ones): for ``dL/dt = -c L^g`` exactly ``L^(1-g) / (1-g)`` falls linearly.

    All exponents at once: with ``tau`` the centred times and ``y`` a centred transform, the
    line's residual sum of squares is ``sum(y^2) - (tau . y)^2 / (tau . tau)``, computed
    directly as ``sum((y - slope tau)^2)`` (the least squares of a line with an intercept).
    """
    x = np.log(levels / levels[0])
    tau = (times - times[0]) - np.mean(times - times[0])
    grid = BOX_COX_GRID[:, None]
    with np.errstate(divide='ignore', invalid='ignore'):
        y = np.where(grid == 0.0, x, np.expm1(grid * x) / np.where(grid == 0.0, 1.0, grid))
    y = y - y.mean(axis=1, keepdims=True)
    spread = np.sum(y ** 2, axis=1)
    slope = (y @ tau) / (tau @ tau)
    residual = np.sum((y - slope[:, None] * tau) ** 2, axis=1)
    with np.errstate(divide='ignore', invalid='ignore'):
        r2 = np.where(spread > 0.0, 1.0 - residual / spread, -np.inf)
    r2 = np.where(np.isnan(r2), -np.inf, r2)
    if not np.isfinite(r2).any():
        return 0.0
    return float(BOX_COX_GRID[int(np.argmax(r2))])


def decay_kind(t, error_norm, floor):
    """Classify the decay of ``error_norm`` from its peak (module summary).

    Parameters
    ----------
    t : ndarray
        Sample times [s], increasing, uniform step.
    error_norm : ndarray
        The error norm per sample, from the start of the decay to the end of its window.
    floor : float
        Level below which the error is not the law's (the sensor floor), same unit; the
        error's own residual (its smallest envelope value) raises it.

    Returns
    -------
    dict
        ``kind``, ``slope`` (b), ``levels`` (quarter decades fitted), ``decades`` (peak over
        the floor, log10), ``peak``, ``floor``.
    """
    t = np.asarray(t, dtype=float)
    error_norm = np.asarray(error_norm, dtype=float)
    out = {'kind': UNDETERMINED, 'slope': None, 'levels': 0, 'decades': None,
           'peak': None, 'floor': None}
    if t.size < 4 or not np.isfinite(error_norm).any():
        return out
    k_peak = int(np.nanargmax(np.where(np.isfinite(error_norm), error_norm, -np.inf)))
    env = envelope(error_norm[k_peak:])
    times = t[k_peak:]
    peak = float(env[0])
    floor = max(float(floor), float(env[-1]), 0.0)
    out.update(peak=float_or_none(peak), floor=float_or_none(floor))
    if not (math.isfinite(peak) and peak > 0.0):
        return out
    # A residual of exactly 0 (a synthetic decay): the levels stop MAX_DECADES below the peak.
    lowest = max(FLOOR_FACTOR * floor, peak * 10.0 ** -MAX_DECADES)
    decades = math.log10(peak / lowest)
    out['decades'] = float_or_none(decades)
    points_t, points_level = _record_lows(times, env, lowest)
    points_t, points_level = points_t[-FIT_POINTS:], points_level[-FIT_POINTS:]
    out['levels'] = int(points_t.size - 1)
    if points_t.size - 1 < MIN_LEVELS:
        return out
    dt = float(np.median(np.diff(t))) if t.size > 1 else 1.0
    if np.all(np.diff(points_t) <= RESOLVED_STEPS * dt):
        out.update(kind=FINITE_TIME, slope=None)
        return out
    slope = box_cox_exponent(points_t, points_level)
    if slope >= SLOPE_THRESHOLD:
        kind = FINITE_TIME
    elif slope <= -SLOPE_THRESHOLD:
        kind = SLOWER
    else:
        kind = EXPONENTIAL
    out.update(kind=kind, slope=slope)
    return out
