"""Saturation, the signed power sn^gamma and the fast-terminal surfaces (21)/(39).

Executive summary
-----------------
Sec. IV-A of Mu et al. (2019):

.. math::

    \\mathrm{sat}(s) = \\begin{cases} 1 & s > \\varepsilon \\\\ s/\\varepsilon & |s| \\le
    \\varepsilon \\\\ -1 & s < -\\varepsilon \\end{cases}, \\qquad
    \\mathrm{sn}^\\gamma(e) = [|e_i|^\\gamma\\,\\mathrm{sat}(e_i)]_i

    s = e + k\\int_0^t \\mathrm{sn}^\\gamma(e)\\,d\\tau \\qquad (21), (39)

The boundary layer ``epsilon`` replaces sign(e) by a linear ramp near 0 (the paper's chattering
remedy). The integral is advanced by forward Euler, ``I_{k+1} = I_k + dt sn^gamma(e_k)``, and
may be frozen per axis by the caller (anti-windup, see super_twisting.py).

Assumptions: elementwise (decoupled) saturation; ``epsilon > 0``, ``gamma > 0``, ``k >= 0``
(``k = 0`` gives the plain surface ``s = e`` of the compared law).
"""
import numpy as np


class SlidingInputError(ValueError):
    """A sliding-surface input or parameter that is out of range or badly shaped."""


def _positive(value, name):
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise SlidingInputError(f'{name} must be finite and > 0, got {value!r}')
    return value


def sat(s, eps):
    """Saturation of Sec. IV-A with boundary layer ``eps`` (elementwise).

    Parameters
    ----------
    s : float or array_like
    eps : float, > 0
        Boundary-layer half width.

    Returns
    -------
    float or numpy.ndarray
        ``clip(s / eps, -1, 1)``.
    """
    eps = _positive(eps, 'epsilon')
    return np.clip(np.asarray(s, dtype=float) / eps, -1.0, 1.0)


def sn_gamma(e, gamma, eps):
    """``sn^gamma(e) = |e|^gamma sat(e)`` elementwise (definition under eq. 21).

    Parameters
    ----------
    e : float or array_like
        Tracking error.
    gamma : float, > 0
        Exponent (the theory of eqs. 21/39 asks for 0 < gamma < 1).
    eps : float, > 0
        Boundary layer of ``sat``.
    """
    gamma = _positive(gamma, 'gamma')
    e = np.asarray(e, dtype=float)
    return np.abs(e) ** gamma * sat(e, eps)


class FastTerminalSurface:
    """Stateful surface ``s = e + k * integral(sn^gamma(e))`` of eqs. (21)/(39).

    Parameters
    ----------
    k : float, >= 0
        Gain k_Omega / k_omega of the integral term (0: plain surface s = e).
    gamma, epsilon : float, > 0
        Exponent and boundary layer of sn^gamma.
    dim : int
        Dimension of e (3 for the vehicle).
    """

    def __init__(self, k, gamma, epsilon, dim=3):
        k = float(k)
        if not np.isfinite(k) or k < 0.0:
            raise SlidingInputError(f'k must be finite and >= 0, got {k!r}')
        self.k = k
        self.gamma = _positive(gamma, 'gamma')
        self.epsilon = _positive(epsilon, 'epsilon')
        self.dim = int(dim)
        self.reset()

    def reset(self):
        """Zero the integral (s = e at the first step)."""
        self.integral = np.zeros(self.dim)

    def sn(self, e):
        """``sn^gamma(e)`` with this surface's gamma and epsilon."""
        return sn_gamma(e, self.gamma, self.epsilon)

    def value(self, e):
        """Surface value s at the current integral, for error ``e`` (shape (dim,))."""
        e = np.asarray(e, dtype=float)
        if e.shape != (self.dim,):
            raise SlidingInputError(f'error must have shape ({self.dim},), got {e.shape}')
        return e + self.k * self.integral

    def advance(self, e, dt, hold=None):
        """Forward-Euler step of the integral; axes where ``hold`` is True are frozen."""
        increment = dt * self.sn(e)
        if hold is not None:
            increment = np.where(hold, 0.0, increment)
        self.integral = self.integral + increment
        return self.integral
