"""Inner (rate) loop: the torque M of eq. (41) corrected, or the compared law.

With ``e_w = omega - omega_c``, (39), (40) and (23) give (docs/errata.md, eq. 41)

.. math::

    M = J_0\\left[-J_0^{-1}\\Phi J_0\\omega + \\dot\\omega_c
        - k_\\omega\\mathrm{sn}^\\gamma(e_w) - k_{\\omega1}\\frac{s_w}{\\|s_w\\|^{1/2}}
        - k_{\\omega2}s_w - \\widehat{\\Delta d} + \\chi_w\\right]

saturated per axis at ``torque_limit``; with ``anti_windup`` an integrator component of a
saturated axis is held when its increment would drive the unsaturated torque further into
saturation (conditional integration).
"""
import numpy as np
from rlv_common.core import param_values
from rlv_common.core.com_model import gyroscopic_terms

from .gains import InnerControllerGains
from .inputs import check_dt, floats3
from .loop_base import NO_HOLD, SuperTwistingLoop, ZERO3


class InnerLoopController(SuperTwistingLoop):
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
        self._inertia = param_values.vector3(
            list(np.asarray(inertia, float)), 'InnerLoopController.inertia', positive=True)
        self._torque_limit = param_values.vector3(
            list(np.asarray(limit, float)), 'InnerLoopController.torque_limit', positive=True,
            allow_inf=True)
        self.inertia_diag = np.array(self._inertia)
        self.torque_limit = np.array(self._torque_limit)
        self._feed_forward = gains.use_rate_command_derivative
        self.reset()

    def reset(self):
        """Zero the integrators and the diagnostics."""
        self.surface.reset()
        self._chi = ZERO3
        self._last_surface = self._last_chi = ZERO3
        self.last_unsaturated_torque = ZERO3
        self._saturated_axes = NO_HOLD
        self.saturated = False
        self._held = (NO_HOLD, NO_HOLD)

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
        feed_forward = omega_c_rate if self._feed_forward else ZERO3
        j0, j1, j2 = self._inertia
        gyro = gyroscopic_terms(j0, j1, j2, w0, w1, w2)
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
        hold_chi = hold_integral = NO_HOLD
        if self.gains.anti_windup and (saturated[0] or saturated[1] or saturated[2]):
            hold_chi, hold_integral = inner_holds(saturated, unsaturated, chi_next,
                                                   self._chi, sn)
        self.last_unsaturated_torque = unsaturated
        self._saturated_axes = tuple(saturated)
        self.saturated = saturated[0] or saturated[1] or saturated[2]
        self._held = (hold_chi, hold_integral)
        self._advance(s, chi_next, sn, dt, hold_chi, hold_integral)
        return tuple(torque)


def inner_holds(saturated, unsaturated, chi_next, chi, sn):
    """Hold chi_i when its increment has the sign of M_unsat,i, I_i when -sn_i has it."""
    hold_chi = tuple(saturated[i] and (chi_next[i] - chi[i]) * unsaturated[i] > 0.0
                     for i in range(3))
    hold_integral = tuple(saturated[i] and -sn[i] * unsaturated[i] > 0.0 for i in range(3))
    return hold_chi, hold_integral
