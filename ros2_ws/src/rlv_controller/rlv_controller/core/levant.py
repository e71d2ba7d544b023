"""Levant's robust exact differentiator (first order), implicit discretisation, per axis.

For a signal f with ``|f''| <= L`` (Levant, Automatica 34(3), 1998):

.. math::

    \\dot z_0 = -\\lambda_1 L^{1/2} |z_0 - f|^{1/2}\\operatorname{sign}(z_0 - f) + z_1,
    \\qquad \\dot z_1 = -\\lambda_0 L \\operatorname{sign}(z_0 - f)

with ``lambda_1 = 1.5``, ``lambda_0 = 1.1`` (Levant's gains for the first-order
differentiator); z1 converges to f' in finite time. On ``sigma = z0 - f`` this is the
super-twisting algorithm (23) with ``k1 = lambda_1 L^0.5``, ``k3 = lambda_0 L``,
``k2 = k4 = 0``; the step uses the same backward-Euler solution
(:func:`.reaching_law.implicit_reaching_step`, here scalar): no discretisation chattering
of z1 (the forward-Euler differentiator's z1 jumps by ``lambda_0 L dt`` every step), and on
a ramp the estimate is exact after finite time (inside ``|sigma + dt z1| <= dt^2 lambda_0 L``
the step is deadbeat). Sample k: ``sigma = z0 - f_k``, then ``z0 += dt v``, ``z1 = chi+``.
"""
import math

from rlv_common.core.jit import compiled

from .reaching_law import implicit_reaching_step

LAMBDA_1 = 1.5
LAMBDA_0 = 1.1


def levant_gains(lipschitz):
    """``(k1, k3) = (lambda_1 L^0.5, lambda_0 L)`` for the Lipschitz constant L of f'."""
    lipschitz = float(lipschitz)
    if not (lipschitz > 0.0 and math.isfinite(lipschitz)):
        raise ValueError(f'Levant differentiator needs L > 0, got {lipschitz!r}')
    return LAMBDA_1 * math.sqrt(lipschitz), LAMBDA_0 * lipschitz


@compiled
def levant_step(z0, z1, f, k1, k3, dt):
    """One sample f of one axis: ``(z0+, z1+)``, z1+ the derivative estimate at this sample."""
    v, chi_next = implicit_reaching_step((z0 - f, 0.0, 0.0), (z1, 0.0, 0.0), k1, 0.0, k3,
                                         0.0, dt)
    return z0 + dt * v[0], chi_next[0]
