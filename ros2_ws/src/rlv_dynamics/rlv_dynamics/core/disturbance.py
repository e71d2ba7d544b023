"""External disturbance torque acting on the truth model (the Delta d of eq. (3)).

The default profile (docs/plant.md sec. 7) is a bias plus one sinusoid per body axis,

.. math::

    M_{d,i}(t) = b_i + A_i \\sin(\\Omega_i t + \\varphi_i), \\qquad i \\in \\{x, y, z\\}

with ``A = (1e4, 2e4, 2e4) N m``, ``Omega = (0.5, 0.3, 0.4) rad/s``,
``phi = (0, 0.5, 1.0) rad``, ``b = 0``: a few 1e4 N m, ~5 % of the actuator limit and of the
order of the aerodynamic moment increments along the trajectory. It is a function of the
continuous time, so each RK4 stage sees its own value.
"""
import dataclasses
import math

DEFAULT_AMPLITUDE = (1.0e4, 2.0e4, 2.0e4)  # N m
DEFAULT_ANGULAR_FREQUENCY = (0.5, 0.3, 0.4)  # rad/s
DEFAULT_PHASE = (0.0, 0.5, 1.0)  # rad
DEFAULT_BIAS = (0.0, 0.0, 0.0)  # N m


def _triple(value, name):
    values = tuple(float(v) for v in value)
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise ValueError(f'disturbance {name} must be 3 finite numbers, got {value!r}')
    return values


@dataclasses.dataclass(frozen=True)
class SinusoidalDisturbance:
    """Bias plus sinusoid per body axis [N m]; ``enabled=False`` gives zero torque."""

    enabled: bool = True
    amplitude: tuple = DEFAULT_AMPLITUDE
    angular_frequency: tuple = DEFAULT_ANGULAR_FREQUENCY
    phase: tuple = DEFAULT_PHASE
    bias: tuple = DEFAULT_BIAS

    def __post_init__(self):
        for name in ('amplitude', 'angular_frequency', 'phase', 'bias'):
            object.__setattr__(self, name, _triple(getattr(self, name), name))

    def torque(self, time):
        """Disturbance torque (Mx, My, Mz) [N m] at ``time`` [s]."""
        if not self.enabled:
            return 0.0, 0.0, 0.0
        a, w, p, b = self.amplitude, self.angular_frequency, self.phase, self.bias
        return (b[0] + a[0] * math.sin(w[0] * time + p[0]),
                b[1] + a[1] * math.sin(w[1] * time + p[1]),
                b[2] + a[2] * math.sin(w[2] * time + p[2]))
