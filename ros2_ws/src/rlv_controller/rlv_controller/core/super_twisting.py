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

Decisions (docs/controllers.md):

* ``s/||s||^p`` is defined as 0 at ``s = 0`` (its limit for p = 1/2; for p = 1 the
  discontinuous unit vector is given the value 0, as sign(0) = 0).
* ``step(..., dt)`` returns the output of step k and then advances the integrators (the
  surface integral and chi) to k+1 by forward Euler.
* ``d omega_c / dt`` is the backward difference ``(omega_c_k - omega_c_{k-1}) / dt``, 0 at the
  first step after ``reset()``.
* The inner law saturates M per axis at ``torque_limit`` and, with ``anti_windup``, uses
  conditional integration (clamping): on a saturated axis an integrator component is held
  when its increment would drive the unsaturated torque further into saturation.
* ``law='compared'`` replaces the fast-terminal surface by ``s = e`` (compared.py).
"""
import array
from dataclasses import dataclass

import numpy as np

from rlv_common.core.com_model import gyroscopic_acceleration
from rlv_common.core.params import ParamFileError, require_number

from .compared import PlainSurface
from .sliding import FastTerminalSurface

LAWS = ('proposed', 'compared')
_GAIN_KEYS = ('k', 'k1', 'k2', 'k3', 'k4', 'gamma', 'epsilon')
# |det R| below this means the attitude kinematics are singular (|psi| -> 90 deg).
_SINGULAR_DET = 1e-9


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


def as_vector3(value, name):
    """float64 array of shape (3,), finite, or a :class:`ControllerInputError` naming it."""
    array = np.asarray(value, dtype=float)
    if array.shape != (3,):
        raise ControllerInputError(f'{name} must have shape (3,), got shape {array.shape}')
    if not np.all(np.isfinite(array)):
        raise ControllerInputError(f'{name} must be finite, got {array!r}')
    return array


def _check_dt(dt):
    if isinstance(dt, bool) or not np.isfinite(dt) or dt <= 0.0:
        raise ControllerInputError(f'dt must be a finite step > 0 s, got {dt!r}')
    return float(dt)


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


def _bool_param(params, key, where, default):
    value = params.get(key, default)
    if not isinstance(value, bool):
        raise ParamFileError(f'parameter {where}.{key} must be true or false, got {value!r}')
    return value


@dataclass(frozen=True)
class OuterControllerGains:
    """Gains of eqs. (21)/(24): k_Omega, k_Omega1..4, gamma_Omega, boundary layer epsilon [rad].

    ``law`` is 'proposed' (eq. 24) or 'compared' (compared.py).
    """

    k: float
    k1: float
    k2: float
    k3: float
    k4: float
    gamma: float
    epsilon: float
    law: str = 'proposed'

    def __post_init__(self):
        check_law(self.law)
        for key in _GAIN_KEYS:
            require_number({key: getattr(self, key)}, key, strictly_positive=True,
                           where=type(self).__name__)

    @classmethod
    def from_params(cls, params, where='outer_controller'):
        """Build from the flat ``outer_controller`` parameter block (keys law, k .. epsilon)."""
        return cls(law=_law_from_params(params, where), **_gain_values(params, where))


@dataclass(frozen=True)
class InnerControllerGains:
    """Gains of eqs. (39)/(41) plus J0 [kg m^2], the torque limit [N m] and two switches."""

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

    def __post_init__(self):
        check_law(self.law)
        for key in _GAIN_KEYS:
            require_number({key: getattr(self, key)}, key, strictly_positive=True,
                           where=type(self).__name__)
        where = type(self).__name__
        object.__setattr__(self, 'inertia', _vector_param(
            {'inertia': list(self.inertia)}, 'inertia', where))
        object.__setattr__(self, 'torque_limit', _vector_param(
            {'torque_limit': list(self.torque_limit)}, 'torque_limit', where, allow_inf=True))

    @classmethod
    def from_params(cls, params, where='inner_controller'):
        """Build from the flat ``inner_controller`` block.

        Keys: law, k, k1..k4, gamma, epsilon, inertia [3], torque_limit [3] (``.inf``
        allowed), use_rate_command_derivative (default true), anti_windup (default true).
        """
        return cls(
            law=_law_from_params(params, where),
            inertia=_vector_param(params, 'inertia', where),
            torque_limit=_vector_param(params, 'torque_limit', where, allow_inf=True),
            use_rate_command_derivative=_bool_param(
                params, 'use_rate_command_derivative', where, True),
            anti_windup=_bool_param(params, 'anti_windup', where, True),
            **_gain_values(params, where))


def _make_surface(law, gains):
    if law == 'compared':
        return PlainSurface(3)
    return FastTerminalSurface(gains.k, gains.gamma, gains.epsilon, 3)


class OuterLoopController:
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
    """

    def __init__(self, gains, law=None):
        if not isinstance(gains, OuterControllerGains):
            raise TypeError(f'gains must be OuterControllerGains, got {type(gains).__name__}')
        self.gains = gains
        self.law = check_law(gains.law if law is None else law)
        self.surface = _make_surface(self.law, gains)
        self.reset()

    def reset(self):
        """Zero the integrators and forget the previous rate command."""
        self.surface.reset()
        self.chi = np.zeros(3)
        self._previous_rate_command = None
        self.last_surface = np.zeros(3)
        self.last_chi = np.zeros(3)
        self.last_rate_command = np.zeros(3)
        self.last_rate_command_rate = np.zeros(3)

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
        e = as_vector3(attitude_error, 'attitude_error')
        command_rate = as_vector3(attitude_command_rate, 'attitude_command_rate')
        d_hat = as_vector3(disturbance_estimate, 'disturbance_estimate')
        r_matrix = np.asarray(kinematics_matrix, dtype=float)
        if r_matrix.shape != (3, 3) or not np.all(np.isfinite(r_matrix)):
            raise ControllerInputError(
                f'kinematics_matrix must be a finite (3, 3) array, got {r_matrix!r}')
        dt = _check_dt(dt)
        g = self.gains
        s = self.surface.value(e)
        v, chi_rate = super_twisting_terms(s, self.chi, g.k1, g.k2, g.k3, g.k4)
        # Eq. (24) corrected: R omega_c = dOmega_d - k sn(e) + v - Df_hat.
        rhs = command_rate - self.surface.k * self.surface.sn(e) + v - d_hat
        if abs(np.linalg.det(r_matrix)) < _SINGULAR_DET:
            raise SingularKinematicsError(
                f'kinematics matrix R is singular (det {np.linalg.det(r_matrix):.3g}); '
                'the Euler yaw angle is near +-90 deg')
        omega_c = np.linalg.solve(r_matrix, rhs)
        if self._previous_rate_command is None:
            omega_c_rate = np.zeros(3)
        else:
            omega_c_rate = (omega_c - self._previous_rate_command) / dt
        self.last_surface, self.last_chi = s, self.chi.copy()
        self.last_rate_command, self.last_rate_command_rate = omega_c, omega_c_rate
        self._previous_rate_command = omega_c
        self.surface.advance(e, dt)
        self.chi = self.chi + dt * chi_rate
        return omega_c.copy(), omega_c_rate.copy()


class InnerLoopController:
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
    last_unsaturated_torque : numpy.ndarray
        M before the limit [N m].
    saturated_axes : numpy.ndarray of bool; saturated : bool
        Whether the limit was active at step k (per axis / on any axis).
    held_axes : numpy.ndarray of bool
        Integrator components frozen by anti-windup at step k, rows (chi, surface integral).
    """

    def __init__(self, gains, inertia_diag=None, torque_limit=None, law=None):
        if not isinstance(gains, InnerControllerGains):
            raise TypeError(f'gains must be InnerControllerGains, got {type(gains).__name__}')
        self.gains = gains
        self.law = check_law(gains.law if law is None else law)
        inertia = gains.inertia if inertia_diag is None else inertia_diag
        limit = gains.torque_limit if torque_limit is None else torque_limit
        self.inertia_diag = np.array(_vector_param(
            {'inertia': list(np.asarray(inertia, float))}, 'inertia', 'InnerLoopController'))
        self.torque_limit = np.array(_vector_param(
            {'torque_limit': list(np.asarray(limit, float))}, 'torque_limit',
            'InnerLoopController', allow_inf=True))
        self.surface = _make_surface(self.law, gains)
        self.reset()

    def reset(self):
        """Zero the integrators and the diagnostics."""
        self.surface.reset()
        self.chi = np.zeros(3)
        self.last_surface = np.zeros(3)
        self.last_chi = np.zeros(3)
        self.last_unsaturated_torque = np.zeros(3)
        self.saturated_axes = np.zeros(3, dtype=bool)
        self.saturated = False
        self.held_axes = np.zeros((2, 3), dtype=bool)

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
        omega = as_vector3(angular_velocity, 'angular_velocity')
        omega_c = as_vector3(rate_command, 'rate_command')
        omega_c_rate = as_vector3(rate_command_rate, 'rate_command_rate')
        d_hat = as_vector3(disturbance_estimate, 'disturbance_estimate')
        dt = _check_dt(dt)
        g = self.gains
        e = omega - omega_c
        s = self.surface.value(e)
        v, chi_rate = super_twisting_terms(s, self.chi, g.k1, g.k2, g.k3, g.k4)
        feed_forward = omega_c_rate if g.use_rate_command_derivative else np.zeros(3)
        sn_term = self.surface.k * self.surface.sn(e)
        acceleration = (-gyroscopic_acceleration(self.inertia_diag, omega) + feed_forward
                        - sn_term + v - d_hat)
        unsaturated = self.inertia_diag * acceleration
        torque = np.clip(unsaturated, -self.torque_limit, self.torque_limit)
        saturated_axes = np.abs(unsaturated) > self.torque_limit
        hold_chi, hold_integral = self._anti_windup_holds(
            saturated_axes, unsaturated, chi_rate, self.surface.sn(e))
        self.last_surface, self.last_chi = s, self.chi.copy()
        self.last_unsaturated_torque = unsaturated
        self.saturated_axes, self.saturated = saturated_axes, bool(np.any(saturated_axes))
        self.held_axes = np.vstack([hold_chi, hold_integral])
        self.surface.advance(e, dt, hold=hold_integral)
        self.chi = self.chi + dt * np.where(hold_chi, 0.0, chi_rate)
        return torque

    def _anti_windup_holds(self, saturated_axes, unsaturated, chi_rate, sn_value):
        """Conditional integration: which (chi, integral) components to hold this step.

        dM_i/dchi_i = +J_i, and s_i enters M_i through ``-k1 s/||s||^.5 - k2 s``, so a
        growing integral term moves M_i like ``-sn_i``. A component is held on a saturated
        axis when its increment has the direction that deepens the saturation.
        """
        if not self.gains.anti_windup:
            none = np.zeros(3, dtype=bool)
            return none, none
        direction = np.sign(unsaturated)
        hold_chi = saturated_axes & (np.sign(chi_rate) == direction)
        hold_integral = saturated_axes & (-np.sign(sn_value) == direction)
        return hold_chi, hold_integral
