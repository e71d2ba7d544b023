"""State and per-step terms shared by the outer and the inner super-twisting laws.

Each step k of either law computes, on plain floats: the surface ``s`` of (21)/(39) (or
``s = e`` for the compared law), the reaching-law value ``v`` and the next ``chi`` of (23)
(:mod:`.reaching_law`) and ``sn^gamma``; then commits the surface integral and chi, except
the components that anti-windup holds.

Implicit discretisation (default): v and chi' are the backward-Euler step of (23) over the
horizon ``h = implicit_horizon * dt``; chi advances by ``dt chi'(s+)``; for gamma < 1
(sn^gamma not Lipschitz at 0) the ``sn^gamma`` term uses the implicit error
``e~ + h k sn(e~) = e + h v`` (:func:`.sliding.implicit_sn`), for gamma >= 1 the error of
step k. Explicit: every term at step k.

Compiled (:mod:`rlv_common.core.jit`): a law's state is one float64 vector (layout
``S_*``: surface integral, chi, the diagnostics of the last step, and the law's own slots
from ``S_LAW``) and its gains one vector (layout ``G_*``, built by :func:`gains_vector`);
:func:`surface_terms` and :func:`commit` are the per-step terms of both laws.
"""
import numpy as np
from rlv_common.core.jit import compiled

from .inputs import check_law
from .reaching_law import explicit_reaching_step, implicit_reaching_step
from .sliding import FastTerminalSurface, implicit_sn, PlainSurface, sn_scalar

ZERO3 = (0.0, 0.0, 0.0)
NO_HOLD = (False, False, False)

# Gains vector: k (0 for the compared law), k1..k4, gamma, epsilon, implicit (1/0),
# implicit sn^gamma (1/0), horizon [steps], anti-windup (1/0), then the law's own slots:
# outer: rate limit (3), acceleration limit (3), limits active; inner: J0 (3), torque limit
# (3), feed-forward of d omega_c/dt.
(G_K, G_K1, G_K2, G_K3, G_K4, G_GAMMA, G_EPSILON, G_IMPLICIT, G_IMPLICIT_SN, G_HORIZON,
 G_ANTI_WINDUP) = range(11)
G_LAW_A, G_LAW_B, G_LAW_FLAG, GAINS_SIZE = 11, 14, 17, 18
# State vector: surface integral (3), chi (3), s and chi of the last step (3 + 3), the
# components held by anti-windup at the last step (chi 3, integral 3), the law's own slots.
S_INTEGRAL, S_CHI, S_LAST_SURFACE, S_LAST_CHI, S_HOLD_CHI, S_HOLD_INTEGRAL, S_LAW = (
    0, 3, 6, 9, 12, 15, 18)


def make_surface(law, gains, values=None):
    """``s = e`` for the compared law, else the fast-terminal surface (21)/(39)."""
    if law == 'compared':
        return PlainSurface(3, values)
    return FastTerminalSurface(gains.k, gains.gamma, gains.epsilon, 3, values)


def gains_vector(gains, surface_k):
    """The shared slots of a law's gains vector (``G_K`` .. ``G_ANTI_WINDUP``)."""
    implicit = gains.discretization == 'implicit'
    vector = np.zeros(GAINS_SIZE)
    vector[:G_LAW_A] = (
        surface_k, gains.k1, gains.k2, gains.k3, gains.k4, gains.gamma, gains.epsilon,
        float(implicit),
        # sn^gamma is Lipschitz for gamma >= 1 (slope <= (gamma + 1) max(|e|, eps)^gamma /
        # eps): forward Euler of it is stable and chatter-free, so only gamma < 1 (unbounded
        # slope at 0) needs the implicit solve of sliding.implicit_sn.
        float(implicit and gains.gamma < 1.0), gains.implicit_horizon,
        float(gains.anti_windup))
    return vector


class SuperTwistingLoop:
    """State and gains vectors of a law, and the views of them both loops expose."""

    STATE_SIZE = S_LAW

    def __init__(self, gains, law):
        self.gains = gains
        self.law = check_law(gains.law if law is None else law)
        self.state = np.zeros(self.STATE_SIZE)
        self.surface = make_surface(self.law, gains,
                                    self.state[S_INTEGRAL:S_INTEGRAL + 3])
        self._k = self.surface.k
        self.gains_vector = gains_vector(gains, self._k)

    @property
    def chi(self):
        """Super-twisting state chi (step k+1 after a step), shape (3,)."""
        return self.state[S_CHI:S_CHI + 3].copy()

    @property
    def last_surface(self):
        """s of the last step (value of step k, before the advance), shape (3,)."""
        return self.state[S_LAST_SURFACE:S_LAST_SURFACE + 3].copy()

    @property
    def last_chi(self):
        """chi used at the last step, shape (3,)."""
        return self.state[S_LAST_CHI:S_LAST_CHI + 3].copy()

    @property
    def held_axes(self):
        """Rows (chi, surface integral) of the components held at the last step."""
        return self.state[S_HOLD_CHI:S_HOLD_INTEGRAL + 3].reshape(2, 3) != 0.0

    def reset(self):
        """Zero the integrators and the diagnostics."""
        self.state[:] = 0.0


@compiled
def surface_terms(state, gains, e0, e1, e2, dt):
    """Surface, reaching-law value, next chi and sn^gamma of step k (tuples of 3 floats)."""
    k = gains[G_K]
    s = (e0 + k * state[S_INTEGRAL], e1 + k * state[S_INTEGRAL + 1],
         e2 + k * state[S_INTEGRAL + 2])
    chi = (state[S_CHI], state[S_CHI + 1], state[S_CHI + 2])
    k1, k2, k3, k4 = gains[G_K1], gains[G_K2], gains[G_K3], gains[G_K4]
    if gains[G_IMPLICIT] != 0.0:
        # Backward Euler over the horizon h = n dt; chi advances by dt at the rate of h.
        h = gains[G_HORIZON] * dt
        v, chi_h = implicit_reaching_step(s, chi, k1, k2, k3, k4, h)
        ratio = dt / h
        chi_next = (chi[0] + ratio * (chi_h[0] - chi[0]),
                    chi[1] + ratio * (chi_h[1] - chi[1]),
                    chi[2] + ratio * (chi_h[2] - chi[2]))
    else:
        h = dt
        v, chi_next = explicit_reaching_step(s, chi, k1, k2, k3, k4, dt)
    gamma, eps = gains[G_GAMMA], gains[G_EPSILON]
    if k == 0.0:
        sn = (0.0, 0.0, 0.0)
    elif gains[G_IMPLICIT_SN] != 0.0:
        c = k * h
        sn = (sn_scalar(implicit_sn(e0 + h * v[0], c, gamma, eps), gamma, eps),
              sn_scalar(implicit_sn(e1 + h * v[1], c, gamma, eps), gamma, eps),
              sn_scalar(implicit_sn(e2 + h * v[2], c, gamma, eps), gamma, eps))
    else:
        sn = (sn_scalar(e0, gamma, eps), sn_scalar(e1, gamma, eps), sn_scalar(e2, gamma, eps))
    return s, v, chi_next, sn


@compiled
def commit(state, gains, s, chi_next, sn, hold_chi, hold_integral, dt):
    """Commit step k: integral += dt sn, chi = chi_next, except the held components."""
    for i in range(3):
        state[S_LAST_SURFACE + i] = s[i]
        state[S_LAST_CHI + i] = state[S_CHI + i]
        state[S_HOLD_CHI + i] = 1.0 if hold_chi[i] else 0.0
        state[S_HOLD_INTEGRAL + i] = 1.0 if hold_integral[i] else 0.0
        if not hold_chi[i]:
            state[S_CHI + i] = chi_next[i]
        if gains[G_K] != 0.0 and not hold_integral[i]:
            state[S_INTEGRAL + i] = state[S_INTEGRAL + i] + dt * sn[i]
