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
        self._wn = tuple(float(w) for w in self.natural_frequency)
        self._x = [0.0] * len(self._wn)   # command x (plain floats: the per-step path)
        self._v = [0.0] * len(self._wn)   # its rate dx/dt

    @property
    def value(self):
        """The filtered command x, a new ndarray."""
        return np.array(self._x)

    @property
    def rate(self):
        """Its rate dx/dt, a new ndarray."""
        return np.array(self._v)

    def reset(self, value, rate=None):
        """Start at ``value`` (rate 0 unless given): no initial command transient."""
        x = np.array(value, dtype=float).reshape(self.natural_frequency.shape)
        v = np.zeros_like(x) if rate is None else np.array(rate, dtype=float).reshape(x.shape)
        self._x, self._v = x.tolist(), v.tolist()

    def update(self, raw, dt):
        """Advance one step of ``dt`` towards the raw command ``raw`` (forward Euler)."""
        raw = np.asarray(raw, dtype=float).reshape(self.natural_frequency.shape)
        self.update_floats(raw.tolist(), dt)

    def update_floats(self, raw, dt):
        """`update` with ``raw`` a sequence of floats (same arithmetic, element by element)."""
        if not dt > 0.0 or any(w * dt >= 1.0 for w in self._wn):
            raise ValueError(f'dt = {dt!r} s must be > 0 and < 1/natural_frequency')
        x, v = self._x, self._v
        for i, wn in enumerate(self._wn):
            accel = wn * wn * (raw[i] - x[i]) - 2.0 * wn * v[i]
            x[i] = x[i] + dt * v[i]
            v[i] = v[i] + dt * accel
