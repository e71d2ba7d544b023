"""Observer input adapters: THE functions the observer nodes and the reference loop call.

They turn the vehicle signals of step k into the ``(z_measured, model_rate)`` pair of the
observer (eqs. 4, 5, 15 of Mu et al. 2019, eq. 15 as corrected in docs/errata.md) and advance
the observer to step k+1. Signatures are part of the interface contract
(docs/architecture.md); keep them stable.

All vector arguments are float64 arrays of shape (3,) in SI units and radians:
``attitude`` = Omega = (alpha, beta, gamma), ``euler_angles`` = (pitch phi, yaw psi,
roll gamma), ``angular_velocity`` = omega = (wx, wy, wz) in the body frame.

The adapters validate their inputs once (shape 3, finite) and compute R omega and the
known inner-loop rate on plain floats (``rlv_common.core.com_model``), then call the
observer's ``update`` (which takes the float path for dim 3).
"""
from rlv_common.core.angles import wrap_angle, wrap_pi
from rlv_common.core.com_model import (
    attitude_kinematics_matrix,
    inner_known_rate,
    kinematics_times,
)

from .eso import as_vector, floats3


def attitude_error(attitude, attitude_command):
    """``z1 = e_Omega = Omega - Omega_d`` (eqs. 4, 16), each component wrapped to [-pi, pi)."""
    attitude = as_vector(attitude, 3, 'attitude')
    attitude_command = as_vector(attitude_command, 3, 'attitude_command')
    return wrap_angle(attitude - attitude_command)


def kinematics_matrix(attitude, euler_angles):
    """R of eq. (3) from Omega = (alpha, beta, gamma) and the Euler yaw psi = euler_angles[1].

    The roll angle is taken from ``attitude[2]`` (Omega's gamma is the Euler roll).
    """
    attitude = as_vector(attitude, 3, 'attitude')
    euler_angles = as_vector(euler_angles, 3, 'euler_angles')
    alpha, beta, gamma = attitude
    return attitude_kinematics_matrix(alpha, beta, gamma, euler_angles[1])


def outer_observer_update(obs, attitude, angular_velocity, euler_angles, attitude_command,
                          attitude_command_rate, dt):
    """Advance the outer-loop observer (SESO eq. 5 or STESO eq. 42) from step k to k+1.

    ``z_measured = wrap(Omega - Omega_d)`` and ``model_rate = R omega - dOmega_d/dt``.

    Parameters
    ----------
    obs : rlv_observer.core.eso.ExtendedStateObserver
        A 3-dimensional SESO or STESO.
    attitude : array_like, shape (3,)
        Omega = (alpha, beta, gamma) at step k [rad].
    angular_velocity : array_like, shape (3,)
        omega = (wx, wy, wz) at step k [rad/s].
    euler_angles : array_like, shape (3,)
        (phi, psi, gamma) at step k [rad].
    attitude_command, attitude_command_rate : array_like, shape (3,)
        Omega_d [rad] and dOmega_d/dt [rad/s] of step k.
    dt : float
        Step [s].

    Returns
    -------
    numpy.ndarray, shape (3,)
        ``Delta f`` estimate for step k+1 [rad/s].
    """
    alpha, beta, gamma = floats3(attitude, 'attitude')
    w0, w1, w2 = floats3(angular_velocity, 'angular_velocity')
    psi = floats3(euler_angles, 'euler_angles')[1]
    cmd = floats3(attitude_command, 'attitude_command')
    rate = floats3(attitude_command_rate, 'attitude_command_rate')
    z_measured = (wrap_pi(alpha - cmd[0]), wrap_pi(beta - cmd[1]), wrap_pi(gamma - cmd[2]))
    r0, r1, r2 = kinematics_times(alpha, beta, gamma, psi, w0, w1, w2)
    model_rate = (r0 - rate[0], r1 - rate[1], r2 - rate[2])
    return obs.update(z_measured, model_rate, dt)


def inner_observer_update(obs, angular_velocity, rate_command, rate_command_rate, torque,
                          inertia_diag, dt):
    """Advance the inner-loop observer (SESO eq. 15 corrected or STESO) from k to k+1.

    ``z_measured = omega - omega_c`` and
    ``model_rate = J0^-1 Phi J0 omega + J0^-1 M - d omega_c/dt``.

    Parameters
    ----------
    obs : rlv_observer.core.eso.ExtendedStateObserver
        A 3-dimensional SESO or STESO.
    angular_velocity : array_like, shape (3,)
        omega at step k [rad/s].
    rate_command, rate_command_rate : array_like, shape (3,)
        omega_c [rad/s] and its backward difference [rad/s^2] of step k.
    torque : array_like, shape (3,)
        Applied (saturated) control torque M of step k [N m].
    inertia_diag : array_like, shape (3,)
        Diagonal of J0 [kg m^2].
    dt : float
        Step [s].

    Returns
    -------
    numpy.ndarray, shape (3,)
        ``Delta d`` estimate for step k+1 [rad/s^2].
    """
    w0, w1, w2 = floats3(angular_velocity, 'angular_velocity')
    c0, c1, c2 = floats3(rate_command, 'rate_command')
    r0, r1, r2 = floats3(rate_command_rate, 'rate_command_rate')
    m0, m1, m2 = floats3(torque, 'torque')
    j0, j1, j2 = floats3(inertia_diag, 'inertia_diag')
    if not (j0 > 0.0 and j1 > 0.0 and j2 > 0.0):
        raise ValueError(f'inertia_diag must be > 0, got {inertia_diag!r}')
    # J0^-1 Phi J0 omega + J0^-1 M - d omega_c/dt.
    k0, k1, k2 = inner_known_rate(j0, j1, j2, w0, w1, w2, m0, m1, m2)
    model_rate = (k0 - r0, k1 - r1, k2 - r2)
    return obs.update((w0 - c0, w1 - c1, w2 - c2), model_rate, dt)
