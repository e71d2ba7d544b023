"""Actuator between the torque command and the torque the plant integrates (docs/realism.md).

Per body axis, at each step k the commanded torque u_k (held over the step) passes:

1. saturation ``sat(u_k)`` to +-torque_limit;
2. a first-order lag of time constant tau, discretised exactly over dt for the input held
   over the step: ``y = e a_{k-1} + (1 - e) sat(u_k)``, ``e = exp(-dt / tau)``; for a unit
   step from rest ``a_k = 1 - exp(-(k + 1) dt / tau)``, the lag's output at the end of the
   step, the value held (zero-order hold) over step k;
3. a rate limit R [N m/s]: ``a_k = a_{k-1} + clip(y - a_{k-1}, -R dt, R dt)``.

``tau = 0`` and ``R = 0`` are the ideal actuator (``a_k = sat(u_k)``, the same bits as
without this module: the lag and the limit are then not computed). The state ``a_{k-1}`` is
the torque applied over the previous step (zero before step 0).
"""
import math

import numpy as np
from rlv_common.core.jit import compiled

# Layout of the coefficient vector (`actuator_vector`).
A_DECAY, A_RATE_STEP, A_LAG, A_RATE, ACTUATOR_SIZE = range(5)


def actuator_vector(dt, time_constant, rate_limit):
    """Coefficients (layout ``A_*``) of a lag ``time_constant`` [s] and a rate limit [N m/s].

    Computed once in Python, so every process uses the same bits.
    """
    coefficients = np.zeros(ACTUATOR_SIZE)
    if time_constant > 0.0:
        coefficients[A_DECAY] = math.exp(-dt / time_constant)
        coefficients[A_LAG] = 1.0
    if rate_limit > 0.0:
        coefficients[A_RATE_STEP] = rate_limit * dt
        coefficients[A_RATE] = 1.0
    return coefficients


def is_ideal(coefficients):
    """True when neither the lag nor the rate limit is active."""
    return coefficients[A_LAG] == 0.0 and coefficients[A_RATE] == 0.0


@compiled
def actuator_output(previous, saturated, coefficients):
    """The torque applied over this step (new array (3,)) from the saturated command.

    ``previous`` is the torque applied over the previous step; nothing is modified.
    """
    applied = saturated.copy()
    for i in range(3):
        value = saturated[i]
        if coefficients[A_LAG] != 0.0:
            decay = coefficients[A_DECAY]
            value = decay * previous[i] + (1.0 - decay) * value
        if coefficients[A_RATE] != 0.0:
            step = coefficients[A_RATE_STEP]
            value = previous[i] + min(max(value - previous[i], -step), step)
        applied[i] = value
    return applied
