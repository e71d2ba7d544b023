"""Finite-time multivariable super-twisting laws, eqs. (24) and (41), derived with the errata.

Executive summary
-----------------
Outer loop: with ``e = Omega - Omega_d``, the surface (21) and the reaching law (23),
substituting (23) into the corrected (22) gives (docs/errata.md, eqs. 22/24):

.. math::

    \\omega_c = R^{-1}\\left[\\dot\\Omega_d - k\\,\\mathrm{sn}^\\gamma(e)
        - k_1\\frac{s}{\\|s\\|^{1/2}} - k_2 s - \\widehat{\\Delta f} + \\chi\\right],\\qquad
    \\dot\\chi = -k_3\\frac{s}{\\|s\\|} - k_4 s

Inner loop: with ``e_w = omega - omega_c``, (39), (40) and (23) give (errata, eq. 41):

.. math::

    M = J_0\\left[-J_0^{-1}\\Phi J_0\\omega + \\dot\\omega_c - k_\\omega\\mathrm{sn}^\\gamma(e_w)
        - k_{\\omega1}\\frac{s_w}{\\|s_w\\|^{1/2}} - k_{\\omega2}s_w - \\widehat{\\Delta d}
        + \\chi_w\\right]

Both laws impose the reaching law (23), ``s' = v = -k1 s/||s||^0.5 - k2 s + chi``, on their
surface. Discretisation at the flight-software step dt (docs/controllers.md):

* ``discretization='implicit'`` (default): v and chi' are the backward-Euler (implicit) step
  of (23) over the horizon ``h = implicit_horizon * dt``, ``s+ = s + h v(s+, chi+)``,
  ``chi+ = chi + h chi'(s+)``, solved in closed form (:func:`implicit_reaching_step`); chi
  advances by ``dt chi'(s+)``; for gamma < 1 (sn^gamma not Lipschitz at 0) the
  ``sn^gamma`` term uses the implicit error ``e~ + h k sn(e~) = e + h v``
  (:func:`rlv_controller.core.sliding.implicit_sn`), for gamma >= 1 the error of step k. As
  dt -> 0 it is the same law; it has no numerical chattering. h = 4 dt (outer), dt (inner).
* ``discretization='explicit'``: every term at step k (forward Euler), the literal reading of
  the paper. Its period-2 orbit of ``|s| = (k1 dt / (2 - k2 dt))^2`` makes omega_c alternate
  by ~k1^2 dt per step, and the fed-forward backward difference by ~k1^2 rad/s^2.

Other decisions (docs/controllers.md):

* ``s/||s||^p`` is defined as 0 at ``s = 0`` (its limit for p = 1/2; for p = 1 the
  discontinuous unit vector is given the value 0, as sign(0) = 0).
* ``step(..., dt)`` returns the output of step k and then advances the integrators (the
  surface integral and chi) to k+1.
* ``d omega_c / dt`` is the backward difference ``(omega_c_k - omega_c_{k-1}) / dt`` of the
  (limited) rate command, 0 at the first step after ``reset()``.
* The outer law optionally limits omega_c (``rate_limit`` per axis, direction-preserving)
  and its step-to-step change (``acceleration_limit``, rad/s^2); while limited, and with
  ``anti_windup``, chi and the surface integral are conditionally integrated.
* The inner law saturates M per axis at ``torque_limit`` and, with ``anti_windup``, uses
  conditional integration (clamping): on a saturated axis an integrator component is held
  when its increment would drive the unsaturated torque further into saturation.
* ``law='compared'`` replaces the fast-terminal surface by ``s = e`` (compared.py).

Implementation: the per-step path works on plain floats (``math``), validates its inputs
cheaply once at the entry and allocates only the returned arrays; the NumPy re-derivation of
each law lives in tests/test_super_twisting.py and agrees to 1e-12.
"""
import array
from dataclasses import dataclass
import math

import numpy as np

from rlv_common.core.params import ParamFileError, require_number
from rlv_common.core.vectors import floats3 as _floats3

from .compared import PlainSurface
from .sliding import FastTerminalSurface, implicit_sn, sn_scalar

LAWS = ('proposed', 'compared')
DISCRETIZATIONS = ('implicit', 'explicit')
_GAIN_KEYS = ('k', 'k1', 'k2', 'k3', 'k4', 'gamma', 'epsilon')
# |det R| below this means the attitude kinematics are singular (|psi| -> 90 deg).
_SINGULAR_DET = 1e-9
_INF3 = (math.inf, math.inf, math.inf)
_ZERO3 = (0.0, 0.0, 0.0)
# Implicit horizon h = n dt of the reaching-law step (docs/controllers.md): the outer loop
# sees the inner loop as a one-step delay, and its implicit law behaves near s = 0 like the
# deadbeat gain 1/h; z^2 - z + dt/h = 0 is critically damped for h = 4 dt (h = dt: period-6
# oscillation on |z| = 1). The inner loop acts on the plant without delay: h = dt.
OUTER_IMPLICIT_HORIZON = 4.0
INNER_IMPLICIT_HORIZON = 1.0


class ControllerInputError(ValueError):
    """A controller input with the wrong shape, a non-finite value or a bad parameter."""


class UnknownLawError(ControllerInputError):
    """A control law name other than 'proposed' or 'compared'."""


class SingularKinematicsError(ControllerInputError):
    """The attitude kinematics matrix R of eq. (3) cannot be inverted."""


def check_law(law):
    """Return ``law`` if it is one of :data:`LAWS`, else raise :class:`UnknownLawError`."""
    if law not in LAWS:
        raise UnknownLawError(f'unknown control law {law!r}; expected one of {LAWS}')
    return law


def check_discretization(name):
    """Return ``name`` if it is one of :data:`DISCRETIZATIONS`, else raise."""
    if name not in DISCRETIZATIONS:
        raise ControllerInputError(
            f'unknown discretization {name!r}; expected one of {DISCRETIZATIONS}')
    return name


def as_vector3(value, name):
    """float64 array of shape (3,), finite, or a :class:`ControllerInputError` naming it."""
    values = np.asarray(value, dtype=float)
    if values.shape != (3,):
        raise ControllerInputError(f'{name} must have shape (3,), got shape {values.shape}')
    if not np.all(np.isfinite(values)):
        raise ControllerInputError(f'{name} must be finite, got {values!r}')
    return values


def floats3(value, name):
    """Three finite floats from a length-3 sequence, or :class:`ControllerInputError`."""
    return _floats3(value, name, ControllerInputError)


def check_dt(dt):
    """A finite step > 0 [s] as a float, or :class:`ControllerInputError`."""
    try:
        valid = not isinstance(dt, bool) and 0.0 < dt < math.inf
    except TypeError:
        valid = False
    if not valid:
        raise ControllerInputError(f'dt must be a finite step > 0 s, got {dt!r}')
    return float(dt)


_check_dt = check_dt


def unit_power(s, power):
    """``s / ||s||^power`` with the value 0 at ``s = 0`` (Euclidean norm)."""
    norm = float(np.linalg.norm(s))
    if norm == 0.0:
        return np.zeros_like(s)
    return s / norm ** power


def super_twisting_terms(s, chi, k1, k2, k3, k4):
    """Reaching law (23): ``v = -k1 s/||s||^0.5 - k2 s + chi`` and ``chi' = -k3 s/||s|| - k4 s``.

    Returns
    -------
    tuple of numpy.ndarray
        ``(v, chi_rate)``.
    """
    v = -k1 * unit_power(s, 0.5) - k2 * s + chi
    chi_rate = -k3 * unit_power(s, 1.0) - k4 * s
    return v, chi_rate


def explicit_reaching_step(s, chi, k1, k2, k3, k4, dt):
    """Forward-Euler step of the reaching law (23) on floats.

    Parameters
    ----------
    s, chi : tuple of 3 floats
        Surface and super-twisting state at step k.
    k1, k2, k3, k4, dt : float

    Returns
    -------
    tuple
        ``(v, chi_next)``: ``v`` = (23) at step k, ``chi_next = chi + dt chi'(s_k)``.
    """
    s0, s1, s2 = s
    c0, c1, c2 = chi
    norm = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    if norm == 0.0:
        a0 = a1 = a2 = b0 = b1 = b2 = 0.0
    else:
        root = norm ** 0.5
        a0, a1, a2 = s0 / root, s1 / root, s2 / root
        b0, b1, b2 = s0 / norm, s1 / norm, s2 / norm
    v = (-k1 * a0 - k2 * s0 + c0, -k1 * a1 - k2 * s1 + c1, -k1 * a2 - k2 * s2 + c2)
    chi_next = (c0 + dt * (-k3 * b0 - k4 * s0), c1 + dt * (-k3 * b1 - k4 * s1),
                c2 + dt * (-k3 * b2 - k4 * s2))
    return v, chi_next


def implicit_reaching_step(s, chi, k1, k2, k3, k4, dt):
    """Backward-Euler (implicit) step of the reaching law (23), in closed form.

    Solves ``s+ = s + dt (-k1 s+/||s+||^0.5 - k2 s+ + chi+)``,
    ``chi+ = chi + dt (-k3 s+/||s+|| - k4 s+)`` (the unit vector set-valued at 0, as in the
    implicit discretisation of sliding-mode laws of Acary & Brogliato, and Brogliato,
    Polyakov & Efimov, IEEE TAC 2020). With ``w = s + dt chi`` the solution is parallel to w:

    * ``||w|| <= dt^2 k3``: ``s+ = 0``, ``chi+ = -s / dt``;
    * else ``s+ = x^2 w/||w||`` with ``x > 0`` the root of
      ``(1 + dt k2 + dt^2 k4) x^2 + dt k1 x + dt^2 k3 - ||w|| = 0``.

    Returns
    -------
    tuple
        ``(v, chi_next)`` with ``v = (s+ - s) / dt``, the value of (23) at step k+1.
    """
    s0, s1, s2 = s
    c0, c1, c2 = chi
    w0, w1, w2 = s0 + dt * c0, s1 + dt * c1, s2 + dt * c2
    norm_w = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
    dt2k3 = dt * dt * k3
    if norm_w <= dt2k3:
        return (-s0 / dt, -s1 / dt, -s2 / dt), (-s0 / dt, -s1 / dt, -s2 / dt)
    quad = 1.0 + dt * k2 + dt * dt * k4
    lin = dt * k1
    excess = norm_w - dt2k3
    # Stable form of the positive root (no cancellation when lin^2 >> 4 quad excess).
    x = 2.0 * excess / (lin + math.sqrt(lin * lin + 4.0 * quad * excess))
    rho = x * x
    u0, u1, u2 = w0 / norm_w, w1 / norm_w, w2 / norm_w
    n0, n1, n2 = rho * u0, rho * u1, rho * u2
    chi_next = (c0 - dt * (k3 * u0 + k4 * n0), c1 - dt * (k3 * u1 + k4 * n1),
                c2 - dt * (k3 * u2 + k4 * n2))
    return ((n0 - s0) / dt, (n1 - s1) / dt, (n2 - s2) / dt), chi_next


def _gain_values(params, where):
    values = {}
    for key in _GAIN_KEYS:
        values[key] = require_number(params, key, strictly_positive=True, where=where)
    return values


def _law_from_params(params, where):
    law = params.get('law', 'proposed')
    if law not in LAWS:
        raise ParamFileError(f'parameter {where}.law: unknown control law {law!r}; '
                             f'expected one of {LAWS}')
    return law


def _discretization_from_params(params, where):
    name = params.get('discretization', 'implicit')
    if name not in DISCRETIZATIONS:
        raise ParamFileError(f'parameter {where}.discretization: unknown discretization '
                             f'{name!r}; expected one of {DISCRETIZATIONS}')
    return name


def _vector_param(params, key, where, allow_inf=False):
    label = f'{where}.{key}'
    if key not in params:
        raise ParamFileError(f'missing parameter {label}')
    value = params[key]
    # rclpy hands double arrays over as array.array('d'); YAML gives lists.
    if isinstance(value, (array.array, np.ndarray)):
        value = value.tolist()
    if not isinstance(value, (list, tuple)) or len(value) != 3 or any(
            isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
        raise ParamFileError(f'parameter {label} must be a list of 3 numbers, got {value!r}')
    values = np.asarray(value, dtype=float)
    finite_ok = np.all(np.isfinite(values) | (allow_inf & np.isposinf(values)))
    if np.any(np.isnan(values)) or not finite_ok or np.any(values <= 0.0):
        raise ParamFileError(f'parameter {label} must hold 3 values > 0, got {value!r}')
    return tuple(float(v) for v in values)


def _horizon_param(params, where, default):
    if 'implicit_horizon' not in params:
        return default
    return require_number(params, 'implicit_horizon', minimum=1.0, where=where)


def _optional_limit(params, key, where):
    if key not in params:
        return _INF3
    return _vector_param(params, key, where, allow_inf=True)


def _bool_param(params, key, where, default):
    value = params.get(key, default)
    if not isinstance(value, bool):
        raise ParamFileError(f'parameter {where}.{key} must be true or false, got {value!r}')
    return value


def _check_gains(gains):
    check_law(gains.law)
    check_discretization(gains.discretization)
    horizon = gains.implicit_horizon
    if isinstance(horizon, bool) or not isinstance(horizon, (int, float)) or not (
            1.0 <= horizon < math.inf):
        raise ControllerInputError(
            f'implicit_horizon must be a number of steps >= 1, got {horizon!r}')
    for key in _GAIN_KEYS:
        require_number({key: getattr(gains, key)}, key, strictly_positive=True,
                       where=type(gains).__name__)


@dataclass(frozen=True)
class OuterControllerGains:
    """Gains of eqs. (21)/(24): k_Omega, k_Omega1..4, gamma_Omega, boundary layer epsilon [rad].

    ``law`` is 'proposed' (eq. 24) or 'compared' (compared.py); ``discretization``
    'implicit' (default) or 'explicit', ``implicit_horizon`` its step in units of dt.
    ``rate_limit`` [rad/s] and ``acceleration_limit``
    [rad/s^2] (per body axis, ``inf`` = none, the defaults) bound omega_c and its
    step-to-step change; ``anti_windup`` conditionally integrates chi and the surface
    integral while a limit is active.
    """

    k: float
    k1: float
    k2: float
    k3: float
    k4: float
    gamma: float
    epsilon: float
    law: str = 'proposed'
    discretization: str = 'implicit'
    rate_limit: tuple = _INF3
    acceleration_limit: tuple = _INF3
    anti_windup: bool = True
    implicit_horizon: float = OUTER_IMPLICIT_HORIZON

    def __post_init__(self):
        _check_gains(self)
        where = type(self).__name__
        for key in ('rate_limit', 'acceleration_limit'):
            object.__setattr__(self, key, _vector_param(
                {key: list(getattr(self, key))}, key, where, allow_inf=True))

    @classmethod
    def from_params(cls, params, where='outer_controller'):
        """Build from the flat ``outer_controller`` parameter block.

        Keys: law, k, k1..k4, gamma, epsilon; optional discretization (default implicit),
        rate_limit [3] and acceleration_limit [3] (default ``.inf``), anti_windup (default
        true), implicit_horizon (steps, default 4).
        """
        return cls(law=_law_from_params(params, where),
                   discretization=_discretization_from_params(params, where),
                   rate_limit=_optional_limit(params, 'rate_limit', where),
                   acceleration_limit=_optional_limit(params, 'acceleration_limit', where),
                   anti_windup=_bool_param(params, 'anti_windup', where, True),
                   implicit_horizon=_horizon_param(params, where, OUTER_IMPLICIT_HORIZON),
                   **_gain_values(params, where))


@dataclass(frozen=True)
class InnerControllerGains:
    """Gains of eqs. (39)/(41) plus J0 [kg m^2], the torque limit [N m] and the switches."""

    k: float
    k1: float
    k2: float
    k3: float
    k4: float
    gamma: float
    epsilon: float
    inertia: tuple
    torque_limit: tuple
    law: str = 'proposed'
    use_rate_command_derivative: bool = True
    anti_windup: bool = True
    discretization: str = 'implicit'
    implicit_horizon: float = INNER_IMPLICIT_HORIZON

    def __post_init__(self):
        _check_gains(self)
        where = type(self).__name__
        object.__setattr__(self, 'inertia', _vector_param(
            {'inertia': list(self.inertia)}, 'inertia', where))
        object.__setattr__(self, 'torque_limit', _vector_param(
            {'torque_limit': list(self.torque_limit)}, 'torque_limit', where, allow_inf=True))

    @classmethod
    def from_params(cls, params, where='inner_controller'):
        """Build from the flat ``inner_controller`` block.

        Keys: law, k, k1..k4, gamma, epsilon, inertia [3], torque_limit [3] (``.inf``
        allowed), use_rate_command_derivative (default true), anti_windup (default true),
        discretization (default implicit), implicit_horizon (steps, default 1).
        """
        return cls(
            law=_law_from_params(params, where),
            inertia=_vector_param(params, 'inertia', where),
            torque_limit=_vector_param(params, 'torque_limit', where, allow_inf=True),
            use_rate_command_derivative=_bool_param(
                params, 'use_rate_command_derivative', where, True),
            anti_windup=_bool_param(params, 'anti_windup', where, True),
            discretization=_discretization_from_params(params, where),
            implicit_horizon=_horizon_param(params, where, INNER_IMPLICIT_HORIZON),
            **_gain_values(params, where))


def _make_surface(law, gains):
    if law == 'compared':
        return PlainSurface(3)
    return FastTerminalSurface(gains.k, gains.gamma, gains.epsilon, 3)


class _SuperTwistingLoop:
    """State and the per-step surface / reaching-law / sn^gamma terms shared by both loops."""

    def __init__(self, gains, law):
        self.gains = gains
        self.law = check_law(gains.law if law is None else law)
        self.surface = _make_surface(self.law, gains)
        self._k = self.surface.k
        self._gains4 = (gains.k1, gains.k2, gains.k3, gains.k4)
        self._gamma, self._epsilon = gains.gamma, gains.epsilon
        self._reaching = (implicit_reaching_step if gains.discretization == 'implicit'
                          else explicit_reaching_step)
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
            sn = _ZERO3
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
        if hold_chi is _NO_HOLD:
            self._chi = chi_next
        else:
            self._chi = tuple(chi[i] if hold_chi[i] else chi_next[i] for i in range(3))
        if self._k != 0.0:
            integral = self.surface._values
            for i in range(3):
                if not hold_integral[i]:
                    integral[i] = integral[i] + dt * sn[i]


_NO_HOLD = (False, False, False)


class OuterLoopController(_SuperTwistingLoop):
    """Attitude loop: eq. (24) (proposed) or the compared law; outputs omega_c [rad/s].

    Parameters
    ----------
    gains : OuterControllerGains
    law : {'proposed', 'compared'}, optional
        Defaults to ``gains.law``.

    Attributes
    ----------
    last_surface, last_chi : numpy.ndarray
        s and chi used at the last step (values of step k, before the advance).
    last_rate_command, last_rate_command_rate : numpy.ndarray
    last_unlimited_rate_command : numpy.ndarray
        omega_c before the rate and acceleration limits.
    limited : bool
        Whether a limit changed omega_c at the last step.
    held_axes : numpy.ndarray of bool
        Integrator components frozen by anti-windup at the last step, rows (chi, integral).
    """

    def __init__(self, gains, law=None):
        if not isinstance(gains, OuterControllerGains):
            raise TypeError(f'gains must be OuterControllerGains, got {type(gains).__name__}')
        super().__init__(gains, law)
        self._rate_limit = gains.rate_limit
        self._acceleration_limit = gains.acceleration_limit
        self._limits_active = (gains.rate_limit != _INF3 or gains.acceleration_limit != _INF3)
        self.reset()

    def reset(self):
        """Zero the integrators and forget the previous rate command."""
        self.surface.reset()
        self._chi = _ZERO3
        self._previous_rate_command = None
        self._last_surface = self._last_chi = _ZERO3
        self._last_rate_command = self._last_rate_command_rate = _ZERO3
        self._last_unlimited = _ZERO3
        self.limited = False
        self._held = (_NO_HOLD, _NO_HOLD)

    @property
    def last_rate_command(self):
        """omega_c of the last step [rad/s], shape (3,)."""
        return np.array(self._last_rate_command)

    @property
    def last_rate_command_rate(self):
        """d omega_c/dt of the last step [rad/s^2], shape (3,)."""
        return np.array(self._last_rate_command_rate)

    @property
    def last_unlimited_rate_command(self):
        """omega_c of the last step before the limits [rad/s], shape (3,)."""
        return np.array(self._last_unlimited)

    @property
    def held_axes(self):
        """Rows (chi, surface integral) of the components held at the last step."""
        return np.array(self._held, dtype=bool)

    def step(self, attitude_error, attitude_command_rate, kinematics_matrix,
             disturbance_estimate, dt):
        """Rate command of step k (eq. 24), then advance chi and the surface integral.

        Parameters
        ----------
        attitude_error : array_like, shape (3,)
            ``e = Omega - Omega_d`` [rad] (wrapped to (-pi, pi] by the loops adapter).
        attitude_command_rate : array_like, shape (3,)
            ``dOmega_d/dt`` [rad/s].
        kinematics_matrix : array_like, shape (3, 3)
            R of eq. (3) at step k.
        disturbance_estimate : array_like, shape (3,)
            ``Delta f`` estimate [rad/s] for step k.
        dt : float
            Step [s].

        Returns
        -------
        tuple of numpy.ndarray
            ``(omega_c, domega_c_dt)``: rate command [rad/s] and its backward difference
            [rad/s^2] (0 at the first step).
        """
        e = floats3(attitude_error, 'attitude_error')
        command_rate = floats3(attitude_command_rate, 'attitude_command_rate')
        d_hat = floats3(disturbance_estimate, 'disturbance_estimate')
        r_matrix = np.asarray(kinematics_matrix, dtype=float)
        if r_matrix.shape != (3, 3) or not np.all(np.isfinite(r_matrix)):
            raise ControllerInputError(
                f'kinematics_matrix must be a finite (3, 3) array, got {r_matrix!r}')
        omega_c, rate = self.step_floats(e, command_rate, tuple(r_matrix.ravel().tolist()),
                                         d_hat, check_dt(dt))
        return np.array(omega_c), np.array(rate)

    def step_floats(self, e, command_rate, r, d_hat, dt):
        """:meth:`step` on validated floats; ``r`` is R row by row (9 floats).

        Returns
        -------
        tuple
            ``(omega_c, domega_c_dt)`` as tuples of 3 floats.
        """
        e0, e1, e2 = e
        s, v, chi_next, sn = self._terms(e0, e1, e2, dt)
        k = self._k
        # Eq. (24) corrected: R omega_c = nu = dOmega_d - k sn(e) + v - Df_hat.
        nu = (command_rate[0] - k * sn[0] + v[0] - d_hat[0],
              command_rate[1] - k * sn[1] + v[1] - d_hat[1],
              command_rate[2] - k * sn[2] + v[2] - d_hat[2])
        omega = _solve3(r, nu)
        previous = self._previous_rate_command
        self._last_unlimited = omega
        hold_chi = hold_integral = _NO_HOLD
        limited = False
        if self._limits_active:
            omega, limited = self._limit(omega, previous, dt)
            if limited and self.gains.anti_windup:
                hold_chi, hold_integral = _outer_holds(r, nu, omega, chi_next, self._chi, sn)
        self.limited = limited
        if previous is None:
            rate = _ZERO3
        else:
            rate = ((omega[0] - previous[0]) / dt, (omega[1] - previous[1]) / dt,
                    (omega[2] - previous[2]) / dt)
        self._last_rate_command, self._last_rate_command_rate = omega, rate
        self._previous_rate_command = omega
        self._held = (hold_chi, hold_integral)
        self._advance(s, chi_next, sn, dt, hold_chi, hold_integral)
        return omega, rate

    def _limit(self, omega, previous, dt):
        """Apply the rate limit, then the acceleration limit; both keep the direction.

        The step change is measured from the previous command (from 0 at the first step:
        the vehicle starts at rest in rate, Sec. V).
        """
        limits = self._rate_limit
        scale = 1.0
        for i in range(3):
            if abs(omega[i]) * scale > limits[i]:
                scale = limits[i] / abs(omega[i])
        if scale < 1.0:
            omega = (scale * omega[0], scale * omega[1], scale * omega[2])
        base = _ZERO3 if previous is None else previous
        change = (omega[0] - base[0], omega[1] - base[1], omega[2] - base[2])
        accel = self._acceleration_limit
        change_scale = 1.0
        for i in range(3):
            if abs(change[i]) * change_scale > accel[i] * dt:
                change_scale = accel[i] * dt / abs(change[i])
        if change_scale < 1.0:
            omega = (base[0] + change_scale * change[0], base[1] + change_scale * change[1],
                     base[2] + change_scale * change[2])
        return omega, scale < 1.0 or change_scale < 1.0


def _outer_holds(r, nu, omega, chi_next, chi, sn):
    """Conditional integration of the outer law while omega_c is limited.

    In attitude-rate space the law asked for ``nu`` and obtains ``R omega`` (limited); the
    excess is ``nu - R omega``. chi_j raises nu_j, a growing surface integral lowers it
    (s enters as ``-k1 s/||s||^.5 - k2 s``): a component is held when its increment has the
    direction of the excess.
    """
    applied = _matvec3(r, omega)
    hold_chi = []
    hold_integral = []
    for j in range(3):
        excess = nu[j] - applied[j]
        hold_chi.append((chi_next[j] - chi[j]) * excess > 0.0)
        hold_integral.append(-sn[j] * excess > 0.0)
    return tuple(hold_chi), tuple(hold_integral)


def _matvec3(r, x):
    return (r[0] * x[0] + r[1] * x[1] + r[2] * x[2], r[3] * x[0] + r[4] * x[1] + r[5] * x[2],
            r[6] * x[0] + r[7] * x[1] + r[8] * x[2])


def _solve3(r, b):
    """Solve ``R x = b`` for a 3x3 R given row by row (Cramer's rule via cofactors)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    c00 = r11 * r22 - r12 * r21
    c01 = r12 * r20 - r10 * r22
    c02 = r10 * r21 - r11 * r20
    det = r00 * c00 + r01 * c01 + r02 * c02
    if not abs(det) >= _SINGULAR_DET:
        raise SingularKinematicsError(
            f'kinematics matrix R is singular (det {det:.3g}); '
            'the Euler yaw angle is near +-90 deg')
    b0, b1, b2 = b
    x0 = (c00 * b0 + (r02 * r21 - r01 * r22) * b1 + (r01 * r12 - r02 * r11) * b2) / det
    x1 = (c01 * b0 + (r00 * r22 - r02 * r20) * b1 + (r02 * r10 - r00 * r12) * b2) / det
    x2 = (c02 * b0 + (r01 * r20 - r00 * r21) * b1 + (r00 * r11 - r01 * r10) * b2) / det
    return x0, x1, x2


class InnerLoopController(_SuperTwistingLoop):
    """Rate loop: eq. (41) corrected (proposed) or the compared law; outputs M [N m].

    Parameters
    ----------
    gains : InnerControllerGains
    inertia_diag : array_like, shape (3,), optional
        Diagonal of J0 [kg m^2]; defaults to ``gains.inertia``.
    torque_limit : array_like, shape (3,), optional
        Per-axis |M| limit [N m] (``inf`` for none); defaults to ``gains.torque_limit``.
    law : {'proposed', 'compared'}, optional
        Defaults to ``gains.law``.

    Attributes
    ----------
    last_surface, last_chi : numpy.ndarray
        s_w and chi_w of step k.
    last_unsaturated_torque : tuple of 3 floats
        M before the limit [N m].
    saturated_axes : numpy.ndarray of bool; saturated : bool
        Whether the limit was active at step k (per axis / on any axis).
    held_axes : numpy.ndarray of bool
        Integrator components frozen by anti-windup at step k, rows (chi, surface integral).
    """

    def __init__(self, gains, inertia_diag=None, torque_limit=None, law=None):
        if not isinstance(gains, InnerControllerGains):
            raise TypeError(f'gains must be InnerControllerGains, got {type(gains).__name__}')
        super().__init__(gains, law)
        inertia = gains.inertia if inertia_diag is None else inertia_diag
        limit = gains.torque_limit if torque_limit is None else torque_limit
        self._inertia = _vector_param(
            {'inertia': list(np.asarray(inertia, float))}, 'inertia', 'InnerLoopController')
        self._torque_limit = _vector_param(
            {'torque_limit': list(np.asarray(limit, float))}, 'torque_limit',
            'InnerLoopController', allow_inf=True)
        self.inertia_diag = np.array(self._inertia)
        self.torque_limit = np.array(self._torque_limit)
        self._feed_forward = gains.use_rate_command_derivative
        self.reset()

    def reset(self):
        """Zero the integrators and the diagnostics."""
        self.surface.reset()
        self._chi = _ZERO3
        self._last_surface = self._last_chi = _ZERO3
        self.last_unsaturated_torque = _ZERO3
        self._saturated_axes = _NO_HOLD
        self.saturated = False
        self._held = (_NO_HOLD, _NO_HOLD)

    @property
    def saturated_axes(self):
        """Axes at the torque limit at the last step, shape (3,) bool."""
        return np.array(self._saturated_axes, dtype=bool)

    @property
    def held_axes(self):
        """Rows (chi, surface integral) of the components held at the last step."""
        return np.array(self._held, dtype=bool)

    def step(self, angular_velocity, rate_command, rate_command_rate, disturbance_estimate, dt):
        """Saturated torque of step k (eq. 41 corrected), then advance the integrators.

        Parameters
        ----------
        angular_velocity : array_like, shape (3,)
            omega = [wx, wy, wz] [rad/s; body frame].
        rate_command : array_like, shape (3,)
            omega_c [rad/s] (omega_d of the paper).
        rate_command_rate : array_like, shape (3,)
            d omega_c/dt [rad/s^2]; ignored when ``use_rate_command_derivative`` is false.
        disturbance_estimate : array_like, shape (3,)
            ``Delta d`` estimate [rad/s^2] for step k.
        dt : float
            Step [s].

        Returns
        -------
        numpy.ndarray, shape (3,)
            Control torque M [N m], limited to ``+-torque_limit``.
        """
        return np.array(self.step_floats(
            floats3(angular_velocity, 'angular_velocity'), floats3(rate_command, 'rate_command'),
            floats3(rate_command_rate, 'rate_command_rate'),
            floats3(disturbance_estimate, 'disturbance_estimate'), check_dt(dt)))

    def step_floats(self, omega, omega_c, omega_c_rate, d_hat, dt):
        """:meth:`step` on validated floats; returns M as a tuple of 3 floats [N m]."""
        w0, w1, w2 = omega
        s, v, chi_next, sn = self._terms(w0 - omega_c[0], w1 - omega_c[1], w2 - omega_c[2],
                                         dt)
        feed_forward = omega_c_rate if self._feed_forward else _ZERO3
        j0, j1, j2 = self._inertia
        h0, h1, h2 = j0 * w0, j1 * w1, j2 * w2
        # J0^-1 Phi J0 omega, Phi v = v x omega (eq. 3): the gyroscopic term of (1).
        gyro = ((w2 * h1 - w1 * h2) / j0, (w0 * h2 - w2 * h0) / j1, (w1 * h0 - w0 * h1) / j2)
        k = self._k
        unsaturated = tuple(
            self._inertia[i] * ((-gyro[i] + feed_forward[i]) - k * sn[i] + v[i] - d_hat[i])
            for i in range(3))
        limits = self._torque_limit
        torque = []
        saturated = []
        for i in range(3):
            m, limit = unsaturated[i], limits[i]
            saturated.append(m > limit or m < -limit)
            torque.append(limit if m > limit else (-limit if m < -limit else m))
        hold_chi = hold_integral = _NO_HOLD
        if self.gains.anti_windup and (saturated[0] or saturated[1] or saturated[2]):
            hold_chi, hold_integral = _inner_holds(saturated, unsaturated, chi_next,
                                                   self._chi, sn)
        self.last_unsaturated_torque = unsaturated
        self._saturated_axes = tuple(saturated)
        self.saturated = saturated[0] or saturated[1] or saturated[2]
        self._held = (hold_chi, hold_integral)
        self._advance(s, chi_next, sn, dt, hold_chi, hold_integral)
        return tuple(torque)


def _inner_holds(saturated, unsaturated, chi_next, chi, sn):
    """Hold chi_i when its increment has the sign of M_unsat,i, I_i when -sn_i has it."""
    hold_chi = tuple(saturated[i] and (chi_next[i] - chi[i]) * unsaturated[i] > 0.0
                     for i in range(3))
    hold_integral = tuple(saturated[i] and -sn[i] * unsaturated[i] > 0.0 for i in range(3))
    return hold_chi, hold_integral
