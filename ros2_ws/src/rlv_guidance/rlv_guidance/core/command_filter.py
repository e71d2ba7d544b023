"""Second-order critically damped command filter (docs/guidance.md sec. 3).

.. math::

    \\ddot x = \\omega_n^2 (u - x) - 2\\omega_n \\dot x

per axis, discretised with forward Euler at the flight-software step dt (the architecture's
discrete convention), so that the command x and its rate dx/dt both exist, are continuous and
are bounded by the input: for a step of size U the peak rate is ``U omega_n / e``. Stable for
``omega_n dt < 1`` (checked on entry).
"""
import numpy as np


class CommandFilter:
    """Filter a raw command vector into a smooth command and its rate.

    Parameters
    ----------
    natural_frequency : sequence of float
        omega_n per axis [rad/s], > 0.
    """

    def __init__(self, natural_frequency):
        self.natural_frequency = np.asarray(natural_frequency, dtype=float).reshape(-1)
        if not np.all(np.isfinite(self.natural_frequency)) or np.any(self.natural_frequency <= 0):
            raise ValueError(f'natural_frequency must be positive and finite, got '
                             f'{self.natural_frequency.tolist()}')
        self.value = np.zeros_like(self.natural_frequency)
        self.rate = np.zeros_like(self.natural_frequency)

    def reset(self, value, rate=None):
        """Start at ``value`` (rate 0 unless given): no initial command transient."""
        self.value = np.array(value, dtype=float).reshape(self.natural_frequency.shape)
        self.rate = np.zeros_like(self.value) if rate is None else \
            np.array(rate, dtype=float).reshape(self.value.shape)

    def update(self, raw, dt):
        """Advance one step of ``dt`` towards the raw command ``raw`` (forward Euler)."""
        wn = self.natural_frequency
        if not dt > 0.0 or np.any(wn * dt >= 1.0):
            raise ValueError(f'dt = {dt!r} s must be > 0 and < 1/natural_frequency')
        raw = np.asarray(raw, dtype=float)
        accel = wn * wn * (raw - self.value) - 2.0 * wn * self.rate
        self.value = self.value + dt * self.rate
        self.rate = self.rate + dt * accel
