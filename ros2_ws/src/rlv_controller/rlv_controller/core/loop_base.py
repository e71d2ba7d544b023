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
from .reaching_law import deadbeat_branch, explicit_reaching_step, implicit_reaching_step
from .sliding import FastTerminalSurface, implicit_sn, PlainSurface, sn_scalar

ZERO3 = (0.0, 0.0, 0.0)
NO_HOLD = (False, False, False)

# Gains vector: k (0 for the compared law), k1..k4, gamma, epsilon, implicit (1/0),
# implicit sn^gamma (1/0), horizon [steps], anti-windup (1/0), then the law's own slots:
# outer: rate limit (3), acceleration limit (3), limits active; inner: J0 (3), torque limit
# (3), feed-forward of d omega_c/dt; the proportional gain of the linear law (0 for the
# super-twisting laws); the outer law's variant slots (G_LAW_EXTRA .., outer_law).
(G_K, G_K1, G_K2, G_K3, G_K4, G_GAMMA, G_EPSILON, G_IMPLICIT, G_IMPLICIT_SN, G_HORIZON,
 G_ANTI_WINDUP) = range(11)
G_LAW_A, G_LAW_B, G_LAW_FLAG, G_LINEAR_GAIN, G_LAW_EXTRA = 11, 14, 17, 18, 19
GAINS_SIZE = G_LAW_EXTRA + 16
# State vector: surface integral (3), chi (3), s and chi of the last step (3 + 3), the
# components held by anti-windup at the last step (chi 3, integral 3), the counts of steps in
# the implicit deadbeat branch (x, y, z, all: reaching_law.deadbeat_branch) and of committed
# steps, the law's own slots.
(S_INTEGRAL, S_CHI, S_LAST_SURFACE, S_LAST_CHI, S_HOLD_CHI, S_HOLD_INTEGRAL, S_DEADBEAT,
 S_STEPS, S_LAW) = (0, 3, 6, 9, 12, 15, 18, 22, 23)
DEADBEAT_KEYS = ('x', 'y', 'z', 'all')
NO_BRANCH = (0.0, 0.0, 0.0, 0.0)


def make_surface(law, gains, values=None):
    """``s = e`` for the compared and linear laws, else the fast-terminal surface (21)/(39)."""
    if law in ('compared', 'linear'):
        return PlainSurface(3, values)
    return FastTerminalSurface(gains.k, gains.gamma, gains.epsilon, 3, values)


def gains_vector(gains, surface_k, law=None):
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
    if (gains.law if law is None else law) == 'linear':
        vector[G_LINEAR_GAIN] = gains.k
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
        self.gains_vector = gains_vector(gains, self._k, self.law)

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

    @property
    def deadbeat_counts(self):
        """Steps in the implicit deadbeat branch since reset: dict x, y, z, all, steps.

        ``all``: the implicit step took ``v = -s/h`` (``||s + h chi|| <= h^2 k3``); x, y, z:
        that axis's component alone was inside the ball (``reaching_law.deadbeat_branch``).
        """
        counts = {key: int(self.state[S_DEADBEAT + i]) for i, key in enumerate(DEADBEAT_KEYS)}
        counts['steps'] = int(self.state[S_STEPS])
        return counts

    @property
    def deadbeat_fraction(self):
        """Fractions of the committed steps in the deadbeat branch (x, y, z, all), or None
        when the law has no implicit branch (explicit discretisation, linear law) or no step
        was taken."""
        return deadbeat_fraction(self.gains_vector, self.state)

    def reset(self):
        """Zero the integrators and the diagnostics."""
        self.state[:] = 0.0


def has_deadbeat_branch(gains):
    """Whether the law of a gains vector is the implicit super-twisting law."""
    return gains[G_IMPLICIT] != 0.0 and gains[G_LINEAR_GAIN] == 0.0


def deadbeat_fraction(gains, state):
    """``{x, y, z, all}`` fractions of a law's committed steps in the deadbeat branch, or
    None (no implicit branch, or no step)."""
    steps = state[S_STEPS]
    if not has_deadbeat_branch(gains) or steps <= 0.0:
        return None
    return {key: float(state[S_DEADBEAT + i]) / steps for i, key in enumerate(DEADBEAT_KEYS)}


def deadbeat_line(loop_name, fraction):
    """One log line of a loop's deadbeat-branch fractions (``None``: no implicit branch)."""
    if fraction is None:
        return f'{loop_name} deadbeat-branch fraction: n/a (no implicit super-twisting step)'
    return (f'{loop_name} deadbeat-branch fraction: '
            + ', '.join(f'{key} {fraction[key]:.4f}' for key in DEADBEAT_KEYS))


@compiled
def surface_terms(state, gains, e0, e1, e2, dt):
    """Surface, reaching-law value, next chi, sn^gamma of step k (tuples of 3 floats) and the
    deadbeat-branch flags ``(x, y, z, all)`` (zeros unless implicit).

    The linear law (``G_LINEAR_GAIN`` = its gain kp > 0): ``s = e``, ``v = -kp e``, no chi,
    no sn^gamma (its ``G_K`` is 0).
    """
    kp = gains[G_LINEAR_GAIN]
    if kp != 0.0:
        zero = (0.0, 0.0, 0.0)
        return ((e0, e1, e2), (-kp * e0, -kp * e1, -kp * e2), zero, zero, NO_BRANCH)
    k = gains[G_K]
    s = (e0 + k * state[S_INTEGRAL], e1 + k * state[S_INTEGRAL + 1],
         e2 + k * state[S_INTEGRAL + 2])
    chi = (state[S_CHI], state[S_CHI + 1], state[S_CHI + 2])
    k1, k2, k3, k4 = gains[G_K1], gains[G_K2], gains[G_K3], gains[G_K4]
    if gains[G_IMPLICIT] != 0.0:
        # Backward Euler over the horizon h = n dt; chi advances by dt at the rate of h.
        h = gains[G_HORIZON] * dt
        v, chi_h = implicit_reaching_step(s, chi, k1, k2, k3, k4, h)
        branch = deadbeat_branch(s, chi, k3, h)
        ratio = dt / h
        chi_next = (chi[0] + ratio * (chi_h[0] - chi[0]),
                    chi[1] + ratio * (chi_h[1] - chi[1]),
                    chi[2] + ratio * (chi_h[2] - chi[2]))
    else:
        h = dt
        v, chi_next = explicit_reaching_step(s, chi, k1, k2, k3, k4, dt)
        branch = NO_BRANCH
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
    return s, v, chi_next, sn, branch


@compiled
def commit(state, gains, s, chi_next, sn, hold_chi, hold_integral, branch, dt):
    """Commit step k: integral += dt sn, chi = chi_next, except the held components; count
    the step and its deadbeat-branch flags."""
    state[S_STEPS] += 1.0
    for i in range(4):
        state[S_DEADBEAT + i] += branch[i]
    for i in range(3):
        state[S_LAST_SURFACE + i] = s[i]
        state[S_LAST_CHI + i] = state[S_CHI + i]
        state[S_HOLD_CHI + i] = 1.0 if hold_chi[i] else 0.0
        state[S_HOLD_INTEGRAL + i] = 1.0 if hold_integral[i] else 0.0
        if not hold_chi[i]:
            state[S_CHI + i] = chi_next[i]
        if gains[G_K] != 0.0 and not hold_integral[i]:
            state[S_INTEGRAL + i] = state[S_INTEGRAL + i] + dt * sn[i]
