"""Guidance schedules: angle of attack on Mach, bank angle on time (docs/guidance.md sec. 2).

Both are piecewise-linear tables held constant beyond their ends. The defaults are the design
notes' alpha corridor (20, 51.2452 deg), (10, 45), (6, 30), (3, 20) in (Mach, deg) and the bank
profile of docs/guidance.md (tuned with ``rlv_analysis.core.trajectory_check``).
"""
import math

import numpy as np
from rlv_common.core.jit import compiled


class ScheduleError(ValueError):
    """A schedule table that is not a valid piecewise-linear function."""


class PiecewiseLinear:
    """``y(x)`` through the points ``(xs[i], ys[i])``, constant outside ``[xs[0], xs[-1]]``.

    Parameters
    ----------
    xs, ys : sequence of float
        Breakpoints (``xs`` strictly increasing, >= 1 point) and values.
    name : str
        Used in error messages.
    """

    def __init__(self, xs, ys, name='schedule'):
        try:
            self.xs = tuple(float(x) for x in xs)
            self.ys = tuple(float(y) for y in ys)
        except (TypeError, ValueError):
            raise ScheduleError(f'{name}: breakpoints must be numbers, got {xs!r}, {ys!r}') \
                from None
        if not self.xs or len(self.xs) != len(self.ys):
            raise ScheduleError(f'{name}: need as many x as y values (>= 1), got '
                                f'{len(self.xs)} and {len(self.ys)}')
        if not all(math.isfinite(v) for v in self.xs + self.ys):
            raise ScheduleError(f'{name}: breakpoints must be finite')
        if any(b <= a for a, b in zip(self.xs, self.xs[1:])):
            raise ScheduleError(f'{name}: x breakpoints must increase strictly, got {self.xs}')
        self.name = name
        self.x_array, self.y_array = np.array(self.xs), np.array(self.ys)

    def __call__(self, x):
        return interpolate(self.x_array, self.y_array, float(x))


@compiled
def interpolate(xs, ys, x):
    """``y(x)`` of the table ``(xs, ys)``: linear between breakpoints, constant beyond."""
    last = xs.shape[0] - 1
    if x <= xs[0]:
        return ys[0]
    if x >= xs[last]:
        return ys[last]
    i = np.searchsorted(xs, x, side='right') - 1
    return ys[i] + (x - xs[i]) / (xs[i + 1] - xs[i]) * (ys[i + 1] - ys[i])


DEFAULT_ALPHA_MACH = (3.0, 6.0, 10.0, 20.0)
DEFAULT_ALPHA_DEG = (20.0, 30.0, 45.0, 51.2452)
# Bank profile [s], [deg]: see docs/guidance.md (sign = lift to starboard).
# Roll-in to 58 deg over 10 s, the large manoeuvre (reversal to -70 deg at 77-90 s, back to
# +58 deg at 140-150 s), then 12 s reversals placed by trajectory_check.design_bank_reversals
# (heading corridor +-4 deg about 180 deg) and frozen here.
DEFAULT_BANK_TIME = (0.0, 10.0, 77.0, 90.0, 140.0, 150.0, 188.8, 200.8, 255.4, 267.4, 309.4,
                     321.4, 348.0, 360.0, 383.6, 395.6, 418.8, 430.8, 450.8, 462.8, 479.7,
                     491.7)
DEFAULT_BANK_DEG = (0.0, 58.0, 58.0, -70.0, -70.0, 58.0, 58.0, -58.0, -58.0, 58.0, 58.0,
                    -58.0, -58.0, 58.0, 58.0, -58.0, -58.0, 58.0, 58.0, -58.0, -58.0, 58.0)


def alpha_schedule(mach=DEFAULT_ALPHA_MACH, alpha_deg=DEFAULT_ALPHA_DEG):
    """Angle-of-attack command [rad] as a function of Mach."""
    return PiecewiseLinear(mach, [math.radians(a) for a in alpha_deg], 'alpha schedule')


def bank_schedule(time=DEFAULT_BANK_TIME, bank_deg=DEFAULT_BANK_DEG):
    """Bank-angle command [rad] as a function of time [s]."""
    return PiecewiseLinear(time, [math.radians(b) for b in bank_deg], 'bank schedule')
