"""Outer (attitude) loop: the rate command omega_c of eq. (24) corrected, or the compared law.

With ``e = Omega - Omega_d``, the surface (21) and the reaching law (23), substituting (23)
into the corrected (22) gives (docs/errata.md, eqs. 22/24)

.. math::

    \\omega_c = R^{-1}\\left[\\dot\\Omega_d - k\\,\\mathrm{sn}^\\gamma(e)
        - k_1\\frac{s}{\\|s\\|^{1/2}} - k_2 s - \\widehat{\\Delta f} + \\chi\\right]

``d omega_c / dt`` is the backward difference of the (limited) rate command, 0 at the first
step after ``reset()``. omega_c may be limited (:mod:`.rate_limiter`), with conditional
integration of chi and the surface integral while limited.
"""
import numpy as np

from .gains import NO_LIMIT, OuterControllerGains
from .inputs import check_dt, ControllerInputError, floats3
from .linear3 import solve3
from .loop_base import NO_HOLD, SuperTwistingLoop, ZERO3
from .rate_limiter import limit_rate_command, outer_holds


class OuterLoopController(SuperTwistingLoop):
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
        self._limits_active = (gains.rate_limit != NO_LIMIT
                               or gains.acceleration_limit != NO_LIMIT)
        self.reset()

    def reset(self):
        """Zero the integrators and forget the previous rate command."""
        self.surface.reset()
        self._chi = ZERO3
        self._previous_rate_command = None
        self._last_surface = self._last_chi = ZERO3
        self._last_rate_command = self._last_rate_command_rate = ZERO3
        self._last_unlimited = ZERO3
        self.limited = False
        self._held = (NO_HOLD, NO_HOLD)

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
        omega = solve3(r, nu)
        previous = self._previous_rate_command
        self._last_unlimited = omega
        hold_chi = hold_integral = NO_HOLD
        limited = False
        if self._limits_active:
            omega, limited = limit_rate_command(omega, previous, self._rate_limit,
                                                 self._acceleration_limit, dt)
            if limited and self.gains.anti_windup:
                hold_chi, hold_integral = outer_holds(r, nu, omega, chi_next, self._chi, sn)
        self.limited = limited
        if previous is None:
            rate = ZERO3
        else:
            rate = ((omega[0] - previous[0]) / dt, (omega[1] - previous[1]) / dt,
                    (omega[2] - previous[2]) / dt)
        self._last_rate_command, self._last_rate_command_rate = omega, rate
        self._previous_rate_command = omega
        self._held = (hold_chi, hold_integral)
        self._advance(s, chi_next, sn, dt, hold_chi, hold_integral)
        return omega, rate
