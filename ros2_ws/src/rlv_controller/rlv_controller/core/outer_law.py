"""Outer (attitude) loop: the rate command omega_c of eq. (24) corrected, or the compared law.

With ``e = Omega - Omega_d``, the surface (21) and the reaching law (23), substituting (23)
into the corrected (22) gives (docs/errata.md, eqs. 22/24)

.. math::

    \\omega_c = R^{-1}\\left[\\dot\\Omega_d - k\\,\\mathrm{sn}^\\gamma(e)
        - k_1\\frac{s}{\\|s\\|^{1/2}} - k_2 s - \\widehat{\\Delta f} + \\chi\\right]

(the linear law, ``law: linear``: ``omega_c = R^-1 [dOmega_d/dt - k e - Df_hat]``).

``d omega_c / dt`` (``rate_command_derivative``): the backward difference of the (limited)
rate command, 0 at the first step after ``reset()``; or the second-order command filter
(:mod:`.second_order_filter`), whose output replaces omega_c; or Levant's differentiator
(:mod:`.levant`). omega_c may be limited (:mod:`.rate_limiter`), with conditional
integration of chi and the surface integral while limited. ``shaping``: the acceleration
limit (default), none, or the shaped reference: the error is formed against
``Omega_d + eps`` with ``eps'' = -wn^2 eps - 2 zeta wn eps'`` started at the initial error.
"""
import numpy as np
from rlv_common.core.jit import compiled

from .gains import DERIVATIVE_CODES, NO_LIMIT, OuterControllerGains
from .inputs import check_dt, ControllerInputError, floats3
from .levant import levant_gains, levant_step
from .linear3 import cramer_solve3, SINGULAR_DET, singular_error
from .loop_base import (
    commit,
    G_ANTI_WINDUP,
    G_K,
    G_LAW_A,
    G_LAW_B,
    G_LAW_EXTRA,
    G_LAW_FLAG,
    NO_HOLD,
    S_CHI,
    S_LAW,
    SuperTwistingLoop,
    surface_terms,
)
from .rate_limiter import limit_rate_command, outer_holds
from .second_order_filter import coefficients, filter_step

# The outer law's slots of the gains vector (loop_base): rate limit, acceleration limit,
# limits active.
G_RATE_LIMIT, G_ACCELERATION_LIMIT, G_LIMITS_ACTIVE = G_LAW_A, G_LAW_B, G_LAW_FLAG
# Its slots of the state vector: previous rate command (3) and whether there is one, the
# rate command and its rate of the last step, the unlimited rate command, limited (1/0).
S_PREVIOUS, S_HAS_PREVIOUS, S_RATE_COMMAND, S_RATE_COMMAND_RATE, S_UNLIMITED, S_LIMITED = (
    S_LAW, S_LAW + 3, S_LAW + 4, S_LAW + 7, S_LAW + 10, S_LAW + 13)
# Variants: the derivative's state (x or z0 (3), x' or z1 (3)), the reference model's
# (eps (3), eps' (3), started 1/0).
S_DIFFERENTIATOR, S_REFERENCE, S_REFERENCE_STARTED = S_LAW + 14, S_LAW + 20, S_LAW + 26
OUTER_STATE_SIZE = S_LAW + 27
# Variant slots of the gains vector: derivative code (DERIVATIVE_CODES), command filter
# (wn, zeta), Levant (k1, k3), shaped reference (1/0), reference model (wn, zeta).
(G_DERIVATIVE, G_FILTER, G_LEVANT, G_SHAPED_REFERENCE, G_REFERENCE) = (
    G_LAW_EXTRA, G_LAW_EXTRA + 1, G_LAW_EXTRA + 3, G_LAW_EXTRA + 5, G_LAW_EXTRA + 6)
DERIVATIVE_BACKWARD, DERIVATIVE_FILTER, DERIVATIVE_LEVANT = 0.0, 1.0, 2.0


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

    STATE_SIZE = OUTER_STATE_SIZE

    def __init__(self, gains, law=None):
        if not isinstance(gains, OuterControllerGains):
            raise TypeError(f'gains must be OuterControllerGains, got {type(gains).__name__}')
        super().__init__(gains, law)
        acceleration_limit = (gains.acceleration_limit if gains.shaping == 'acceleration_limit'
                              else NO_LIMIT)
        limits_active = (gains.rate_limit != NO_LIMIT or acceleration_limit != NO_LIMIT)
        vector = self.gains_vector
        vector[G_RATE_LIMIT:G_RATE_LIMIT + 3] = gains.rate_limit
        vector[G_ACCELERATION_LIMIT:G_ACCELERATION_LIMIT + 3] = acceleration_limit
        vector[G_LIMITS_ACTIVE] = float(limits_active)
        vector[G_DERIVATIVE] = DERIVATIVE_CODES[gains.rate_command_derivative]
        vector[G_FILTER:G_FILTER + 2] = (gains.command_filter_frequency,
                                         gains.command_filter_damping)
        vector[G_LEVANT:G_LEVANT + 2] = levant_gains(gains.levant_lipschitz)
        vector[G_SHAPED_REFERENCE] = float(gains.shaping == 'shaped_reference')
        vector[G_REFERENCE:G_REFERENCE + 2] = (gains.reference_frequency,
                                               gains.reference_damping)
        self.reset()

    @property
    def limited(self):
        """Whether a limit changed omega_c at the last step."""
        return bool(self.state[S_LIMITED])

    @property
    def last_rate_command(self):
        """omega_c of the last step [rad/s], shape (3,)."""
        return self.state[S_RATE_COMMAND:S_RATE_COMMAND + 3].copy()

    @property
    def last_rate_command_rate(self):
        """d omega_c/dt of the last step [rad/s^2], shape (3,)."""
        return self.state[S_RATE_COMMAND_RATE:S_RATE_COMMAND_RATE + 3].copy()

    @property
    def last_unlimited_rate_command(self):
        """omega_c of the last step before the limits [rad/s], shape (3,)."""
        return self.state[S_UNLIMITED:S_UNLIMITED + 3].copy()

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
        omega_c, rate, det = outer_law_step(self.state, self.gains_vector, e, command_rate,
                                            tuple(r_matrix.ravel().tolist()), d_hat,
                                            check_dt(dt))
        if not abs(det) >= SINGULAR_DET:
            raise singular_error(det)
        return omega_c, rate


@compiled
def outer_law_step(state, gains, e, command_rate, r, d_hat, dt):
    """Eq. (24) at step k: ``(omega_c, d omega_c/dt, det R)``; then the integrators advance.

    ``R omega_c = nu = dOmega_d - k sn^gamma(e) + v - Df_hat`` (errata of eq. 24), solved
    with Cramer's rule (R row by row, 9 floats); then the rate and acceleration limits and,
    while limited, conditional integration. For ``|det R| < SINGULAR_DET`` nothing is
    committed (the caller raises).
    """
    eps = eps_rate = (0.0, 0.0, 0.0)
    if gains[G_SHAPED_REFERENCE] != 0.0:
        eps, eps_rate = reference_offset(state, e)
        e = (e[0] - eps[0], e[1] - eps[1], e[2] - eps[2])
        command_rate = (command_rate[0] + eps_rate[0], command_rate[1] + eps_rate[1],
                        command_rate[2] + eps_rate[2])
    s, v, chi_next, sn, branch = surface_terms(state, gains, e[0], e[1], e[2], dt)
    k = gains[G_K]
    nu = (command_rate[0] - k * sn[0] + v[0] - d_hat[0],
          command_rate[1] - k * sn[1] + v[1] - d_hat[1],
          command_rate[2] - k * sn[2] + v[2] - d_hat[2])
    omega, det = cramer_solve3(r, nu)
    omega_c = np.empty(3)
    rate = np.zeros(3)
    if not abs(det) >= SINGULAR_DET:
        return omega_c, rate, det
    has_previous = state[S_HAS_PREVIOUS] != 0.0
    previous = (state[S_PREVIOUS], state[S_PREVIOUS + 1], state[S_PREVIOUS + 2])
    state[S_UNLIMITED:S_UNLIMITED + 3] = omega
    hold_chi = hold_integral = NO_HOLD
    limited = False
    if gains[G_LIMITS_ACTIVE] != 0.0:
        rate_limit = (gains[G_RATE_LIMIT], gains[G_RATE_LIMIT + 1], gains[G_RATE_LIMIT + 2])
        acceleration_limit = (gains[G_ACCELERATION_LIMIT], gains[G_ACCELERATION_LIMIT + 1],
                              gains[G_ACCELERATION_LIMIT + 2])
        omega, limited = limit_rate_command(omega, previous, rate_limit, acceleration_limit,
                                            dt)
        if limited and gains[G_ANTI_WINDUP] != 0.0:
            chi = (state[S_CHI], state[S_CHI + 1], state[S_CHI + 2])
            hold_chi, hold_integral = outer_holds(r, nu, omega, chi_next, chi, sn)
    state[S_LIMITED] = 1.0 if limited else 0.0
    mode = gains[G_DERIVATIVE]
    for i in range(3):
        omega_c[i] = omega[i]
        state[S_PREVIOUS + i] = omega[i]
        if mode == DERIVATIVE_BACKWARD:
            if has_previous:
                rate[i] = (omega[i] - previous[i]) / dt
        else:
            omega_c[i], rate[i] = smooth_derivative(state, gains, i, omega[i], has_previous,
                                                    dt)
    state[S_RATE_COMMAND:S_RATE_COMMAND + 3] = omega_c
    state[S_RATE_COMMAND_RATE:S_RATE_COMMAND_RATE + 3] = rate
    state[S_HAS_PREVIOUS] = 1.0
    commit(state, gains, s, chi_next, sn, hold_chi, hold_integral, branch, dt)
    if gains[G_SHAPED_REFERENCE] != 0.0:
        advance_reference(state, gains, eps, eps_rate, dt)
    return omega_c, rate, det


@compiled
def smooth_derivative(state, gains, i, omega, has_previous, dt):
    """``(omega_c, d omega_c/dt)`` of axis i from the command filter or Levant's differentiator.

    Command filter: the filter (from rest at reset) advances with the limited omega_c held
    and its output and output rate are the command and its derivative. Levant: z0 starts at
    the first command with z1 = 0 (derivative 0 at the first step, as the backward
    difference); omega_c passes unchanged.
    """
    x, x_rate = state[S_DIFFERENTIATOR + i], state[S_DIFFERENTIATOR + 3 + i]
    if gains[G_DERIVATIVE] == DERIVATIVE_FILTER:
        x, x_rate = filter_step(x, x_rate, omega,
                                coefficients(gains[G_FILTER], gains[G_FILTER + 1], dt))
        output = x
    elif has_previous:
        x, x_rate = levant_step(x, x_rate, omega, gains[G_LEVANT], gains[G_LEVANT + 1], dt)
        output = omega
    else:
        x, x_rate = omega, 0.0
        output = omega
    state[S_DIFFERENTIATOR + i], state[S_DIFFERENTIATOR + 3 + i] = x, x_rate
    return output, x_rate


@compiled
def reference_offset(state, e):
    """``(eps, eps')`` of the shaped reference at step k: the reference is ``Omega_d + eps``;
    at the first step after reset ``eps = e`` (the initial error) and ``eps' = 0``."""
    if state[S_REFERENCE_STARTED] == 0.0:
        return (e[0], e[1], e[2]), (0.0, 0.0, 0.0)
    return ((state[S_REFERENCE], state[S_REFERENCE + 1], state[S_REFERENCE + 2]),
            (state[S_REFERENCE + 3], state[S_REFERENCE + 4], state[S_REFERENCE + 5]))


@compiled
def advance_reference(state, gains, eps, eps_rate, dt):
    """``eps'' = -wn^2 eps - 2 zeta wn eps'`` over one step (the Tustin filter, input 0)."""
    c = coefficients(gains[G_REFERENCE], gains[G_REFERENCE + 1], dt)
    for i in range(3):
        state[S_REFERENCE + i], state[S_REFERENCE + 3 + i] = filter_step(
            eps[i], eps_rate[i], 0.0, c)
    state[S_REFERENCE_STARTED] = 1.0
