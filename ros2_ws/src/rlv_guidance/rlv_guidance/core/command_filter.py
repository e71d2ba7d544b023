"""Second-order critically damped command filter (docs/guidance.md sec. 3).

.. math::

    \\ddot x = \\omega_n^2 (u - x) - 2\\omega_n \\dot x

per axis, discretised with forward Euler at the flight-software step dt (the architecture's
discrete convention), so that the command x and its rate dx/dt both exist, are continuous and
are bounded by the input: for a step of size U the peak rate is ``U omega_n / e``. Stable for
``omega_n dt < 1`` (checked on entry).
"""
import numpy as np
from rlv_common.core.jit import compiled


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
        self.dim = self.natural_frequency.shape[0]
        # Filter state [x (dim), dx/dt (dim)], advanced in place by filter_step.
        self.state = np.zeros(2 * self.dim)

    @property
    def value(self):
        """The filtered command x, a new ndarray."""
        return self.state[:self.dim].copy()

    @property
    def rate(self):
        """Its rate dx/dt, a new ndarray."""
        return self.state[self.dim:].copy()

    def reset(self, value, rate=None):
        """Start at ``value`` (rate 0 unless given): no initial command transient."""
        x = np.array(value, dtype=float).reshape(self.natural_frequency.shape)
        v = np.zeros_like(x) if rate is None else np.array(rate, dtype=float).reshape(x.shape)
        self.state[:self.dim], self.state[self.dim:] = x, v

    def check_dt(self, dt):
        """Raise ValueError unless ``0 < dt < 1/natural_frequency`` (forward Euler stable)."""
        if not dt > 0.0 or any(w * dt >= 1.0 for w in self.natural_frequency.tolist()):
            raise ValueError(f'dt = {dt!r} s must be > 0 and < 1/natural_frequency')

    def update(self, raw, dt):
        """Advance one step of ``dt`` towards the raw command ``raw`` (forward Euler)."""
        self.check_dt(dt)
        raw = np.asarray(raw, dtype=float).reshape(self.natural_frequency.shape)
        filter_step(self.state, self.natural_frequency, raw, float(dt))


@compiled
def filter_step(state, natural_frequency, raw, dt):
    """One forward-Euler step of the filter, ``state = [x, dx/dt]`` updated in place."""
    dim = natural_frequency.shape[0]
    for i in range(dim):
        wn = natural_frequency[i]
        x, v = state[i], state[dim + i]
        accel = wn * wn * (raw[i] - x) - 2.0 * wn * v
        state[i] = x + dt * v
        state[dim + i] = v + dt * accel
