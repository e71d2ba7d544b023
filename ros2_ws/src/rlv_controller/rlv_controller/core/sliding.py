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
may be frozen per axis by the caller (anti-windup, see loop_base.py).

:class:`PlainSurface` is ``s = e``, the surface of the compared law (compared.py).

:func:`implicit_sn` solves the implicit (backward-Euler) equation of the error dynamics on the
surface, ``y + c sn^gamma(y) = b`` (docs/controllers.md, "discretisation").

Assumptions: elementwise (decoupled) saturation; ``epsilon > 0``, ``gamma > 0``, ``k >= 0``
(``k = 0`` gives the plain surface ``s = e`` of the compared law).

The NumPy functions (:func:`sat`, :func:`sn_gamma`) are the readable reference; the
controllers' hot path uses the scalar :func:`sn_scalar` on plain floats (identical values).
"""
import math

import numpy as np
from rlv_common.core.jit import compiled

# Newton iterations of implicit_sn stop when the step is below this relative size.
_NEWTON_RTOL = 1e-15
_NEWTON_MAX_ITER = 60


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


@compiled
def sn_scalar(e, gamma, eps):
    """:func:`sn_gamma` of one float (no validation; the hot path of the controllers)."""
    ratio = e / eps
    if ratio > 1.0:
        ratio = 1.0
    elif ratio < -1.0:
        ratio = -1.0
    return abs(e) ** gamma * ratio


@compiled
def implicit_sn(b, c, gamma, eps):
    """Solve ``y + c sn^gamma(y) = b`` for y (the backward-Euler step of ``e' = -k sn(e)``).

    With ``c = k dt`` and ``b = e_k + dt v_k`` the solution is the error of step k+1 of the
    implicit discretisation; ``sn^gamma`` is odd and increasing, so the solution is unique,
    has the sign of b and ``|y| <= |b|``.

    Parameters
    ----------
    b : float
    c : float, >= 0
    gamma, eps : float, > 0

    Returns
    -------
    float
        y (``b`` itself when ``c = 0``).

    Notes
    -----
    For ``x = |y|``: outside the boundary layer (``x >= eps``) ``x + c x^gamma = |b|``, inside
    ``x + (c / eps) x^(gamma + 1) = |b|``. Newton's method converges monotonically from the
    right on the convex branches (gamma >= 1 outside, always inside) and from the left on the
    concave one (gamma < 1 outside); gamma = 1 and 0.5 outside have closed forms.
    """
    if c == 0.0 or b == 0.0:
        return b
    target = abs(b)
    if target >= eps + c * eps ** gamma:
        if gamma == 1.0:
            x = target / (1.0 + c)
        elif gamma == 0.5:
            root = 0.5 * (-c + math.sqrt(c * c + 4.0 * target))
            x = root * root
        else:
            x = _newton(target, c, gamma, eps if gamma < 1.0 else target)
    else:
        x = _newton(target, c / eps, gamma + 1.0, min(target, eps))
    return math.copysign(x, b)


@compiled
def _newton(target, coefficient, power, x):
    """Root of ``x + coefficient x^power = target`` on x > 0 from the start ``x``."""
    for _ in range(_NEWTON_MAX_ITER):
        x_pow = x ** power
        residual = x + coefficient * x_pow - target
        slope = 1.0 + coefficient * power * x_pow / x
        step = residual / slope
        x -= step
        if abs(step) <= _NEWTON_RTOL * x:
            break
    return x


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

    Notes
    -----
    The integral is a float64 array (``_values``; ``values`` given: that array, e.g. a view
    of a controller's state vector, which the compiled law updates in place);
    :attr:`integral` returns a copy.
    """

    def __init__(self, k, gamma, epsilon, dim=3, values=None):
        k = float(k)
        if not np.isfinite(k) or k < 0.0:
            raise SlidingInputError(f'k must be finite and >= 0, got {k!r}')
        self.k = k
        self.gamma = _positive(gamma, 'gamma')
        self.epsilon = _positive(epsilon, 'epsilon')
        self.dim = int(dim)
        self._values = np.zeros(self.dim) if values is None else values
        self.reset()

    def reset(self):
        """Zero the integral (s = e at the first step)."""
        self._values[:] = 0.0

    @property
    def integral(self):
        """The integral of sn^gamma(e), shape (dim,)."""
        return self._values.copy()

    @integral.setter
    def integral(self, value):
        self._values[:] = np.asarray(value, dtype=float).reshape(self.dim)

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


class PlainSurface:
    """Sliding variable ``s = e``: the interface of ``sliding.FastTerminalSurface``, k = 0."""

    k = 0.0

    def __init__(self, dim=3, values=None):
        self.dim = int(dim)
        self._values = np.zeros(self.dim) if values is None else values
        self.reset()

    def reset(self):
        """Nothing to integrate; ``integral`` stays zero (kept for diagnostics symmetry)."""
        self._values[:] = 0.0

    @property
    def integral(self):
        """Always zeros, shape (dim,)."""
        return np.zeros(self.dim)

    def sn(self, e):
        """No fast-terminal term: zeros."""
        return np.zeros(self.dim)

    def value(self, e):
        """``s = e``."""
        e = np.asarray(e, dtype=float)
        if e.shape != (self.dim,):
            raise SlidingInputError(f'error must have shape ({self.dim},), got {e.shape}')
        return e.copy()

    def advance(self, e, dt, hold=None):
        """No state to advance."""
        return self.integral
