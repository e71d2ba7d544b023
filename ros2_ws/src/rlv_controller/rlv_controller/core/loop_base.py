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
"""
import numpy as np

from .inputs import check_law
from .reaching_law import explicit_reaching_step, implicit_reaching_step
from .sliding import FastTerminalSurface, implicit_sn, PlainSurface, sn_scalar

ZERO3 = (0.0, 0.0, 0.0)
NO_HOLD = (False, False, False)


def make_surface(law, gains):
    """``s = e`` for the compared law, else the fast-terminal surface (21)/(39)."""
    if law == 'compared':
        return PlainSurface(3)
    return FastTerminalSurface(gains.k, gains.gamma, gains.epsilon, 3)


class SuperTwistingLoop:
    """State and the per-step surface / reaching-law / sn^gamma terms shared by both loops."""

    def __init__(self, gains, law):
        self.gains = gains
        self.law = check_law(gains.law if law is None else law)
        self.surface = make_surface(self.law, gains)
        self._k = self.surface.k
        self._gains4 = (gains.k1, gains.k2, gains.k3, gains.k4)
        self._gamma, self._epsilon = gains.gamma, gains.epsilon
        self._implicit = gains.discretization == 'implicit'
        # sn^gamma is Lipschitz for gamma >= 1 (slope <= (gamma + 1) max(|e|, eps)^gamma /
        # eps): forward Euler of it is stable and chatter-free, so only gamma < 1 (unbounded
        # slope at 0) needs the implicit solve of sliding.implicit_sn.
        self._implicit_sn = self._implicit and gains.gamma < 1.0
        self._horizon = gains.implicit_horizon

    @property
    def chi(self):
        """Super-twisting state chi (step k+1 after a step), shape (3,)."""
        return np.array(self._chi)

    @property
    def last_surface(self):
        """s of the last step (value of step k, before the advance), shape (3,)."""
        return np.array(self._last_surface)

    @property
    def last_chi(self):
        """chi used at the last step, shape (3,)."""
        return np.array(self._last_chi)

    def _terms(self, e0, e1, e2, dt):
        """Surface, reaching-law value, next chi and sn^gamma of step k (floats)."""
        k = self._k
        integral = self.surface._values
        s = (e0 + k * integral[0], e1 + k * integral[1], e2 + k * integral[2])
        k1, k2, k3, k4 = self._gains4
        if self._implicit:
            # Backward Euler over the horizon h = n dt; chi advances by dt at the rate of h.
            h = self._horizon * dt
            v, chi_h = implicit_reaching_step(s, self._chi, k1, k2, k3, k4, h)
            chi = self._chi
            ratio = dt / h
            chi_next = (chi[0] + ratio * (chi_h[0] - chi[0]),
                        chi[1] + ratio * (chi_h[1] - chi[1]),
                        chi[2] + ratio * (chi_h[2] - chi[2]))
        else:
            h = dt
            v, chi_next = explicit_reaching_step(s, self._chi, k1, k2, k3, k4, dt)
        if k == 0.0:
            sn = ZERO3
        elif self._implicit_sn:
            gamma, eps, c = self._gamma, self._epsilon, k * h
            sn = (sn_scalar(implicit_sn(e0 + h * v[0], c, gamma, eps), gamma, eps),
                  sn_scalar(implicit_sn(e1 + h * v[1], c, gamma, eps), gamma, eps),
                  sn_scalar(implicit_sn(e2 + h * v[2], c, gamma, eps), gamma, eps))
        else:
            gamma, eps = self._gamma, self._epsilon
            sn = (sn_scalar(e0, gamma, eps), sn_scalar(e1, gamma, eps),
                  sn_scalar(e2, gamma, eps))
        return s, v, chi_next, sn

    def _advance(self, s, chi_next, sn, dt, hold_chi, hold_integral):
        """Commit step k: integral += dt sn, chi = chi_next, except the held components."""
        chi = self._chi
        self._last_surface, self._last_chi = s, chi
        if hold_chi is NO_HOLD:
            self._chi = chi_next
        else:
            self._chi = tuple(chi[i] if hold_chi[i] else chi_next[i] for i in range(3))
        if self._k != 0.0:
            integral = self.surface._values
            for i in range(3):
                if not hold_integral[i]:
                    integral[i] = integral[i] + dt * sn[i]
