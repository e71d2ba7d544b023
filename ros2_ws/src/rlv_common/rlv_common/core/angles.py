"""Angle wrapping and unwrapping (radians), shared by the flight software and the reports.

A tracking error is wrapped to [-pi, pi) so that a roll near +-180 deg does not jump by
2 pi; an Euler angle integrated over a flight is unwrapped (kept continuous) instead.
"""
import math

import numpy as np

from rlv_common.core.jit import compiled

TWO_PI = 2.0 * math.pi


@compiled
def wrap_pi(angle):
    """One float wrapped to [-pi, pi) (Python's % has the sign of the divisor, as numpy's)."""
    return (angle + math.pi) % TWO_PI - math.pi


def wrap_angle(angle):
    """:func:`wrap_pi` elementwise on arrays (same values), as a float64 array."""
    return np.remainder(np.asarray(angle, dtype=float) + np.pi, TWO_PI) - np.pi


@compiled
def unwrap_near(angle, reference):
    """The 2*pi-equivalent of ``angle`` nearest to ``reference`` [rad] (continuous angles)."""
    return angle + TWO_PI * round((reference - angle) / TWO_PI)
