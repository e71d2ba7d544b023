"""Controller adapters: THE functions the controller nodes and the reference loop call.

Signatures are part of the interface contract (docs/architecture.md); keep them stable.
All vector arguments are float64 arrays of shape (3,), SI units and radians:
``attitude`` = Omega = (alpha, beta, gamma), ``euler_angles`` = (pitch phi, yaw psi,
roll gamma), ``angular_velocity`` = omega = (wx, wy, wz) in the body frame.

Each call computes the output of step k and advances the controller's integrators to k+1.
"""
import numpy as np

from rlv_common.core.com_model import attitude_kinematics_matrix

from .super_twisting import as_vector3, ControllerInputError


def wrap_angle(angle):
    """Wrap angles to [-pi, pi) (a roll error near +-180 deg must not jump by 2 pi)."""
    return np.remainder(np.asarray(angle, dtype=float) + np.pi, 2.0 * np.pi) - np.pi


def outer_control_step(ctrl, attitude, euler_angles, attitude_command, attitude_command_rate,
                       disturbance_estimate, dt):
    """Rate command of step k from the outer controller (eq. 24 or the compared law).

    Parameters
    ----------
    ctrl : rlv_controller.core.super_twisting.OuterLoopController
    attitude : array_like, shape (3,)
        Omega = (alpha, beta, gamma) at step k [rad].
    euler_angles : array_like, shape (3,)
        (phi, psi, gamma) at step k [rad]; psi enters R.
    attitude_command, attitude_command_rate : array_like, shape (3,)
        Omega_d [rad] and dOmega_d/dt [rad/s] for step k.
    disturbance_estimate : array_like, shape (3,)
        Outer observer's Delta f estimate for step k [rad/s].
    dt : float
        Step [s].

    Returns
    -------
    tuple of numpy.ndarray
        ``(rate_command, rate_command_rate)``: omega_c [rad/s] and its backward difference
        [rad/s^2] (0 at the first step after reset).
    """
    attitude = as_vector3(attitude, 'attitude')
    euler_angles = as_vector3(euler_angles, 'euler_angles')
    attitude_command = as_vector3(attitude_command, 'attitude_command')
    error = wrap_angle(attitude - attitude_command)
    r_matrix = attitude_kinematics_matrix(attitude[0], attitude[1], attitude[2],
                                          euler_angles[1])
    return ctrl.step(error, attitude_command_rate, r_matrix, disturbance_estimate, dt)


def inner_control_step(ctrl, angular_velocity, rate_command, rate_command_rate,
                       disturbance_estimate, dt):
    """Saturated control torque of step k from the inner controller (eq. 41 corrected).

    Parameters
    ----------
    ctrl : rlv_controller.core.super_twisting.InnerLoopController
    angular_velocity : array_like, shape (3,)
        omega at step k [rad/s].
    rate_command, rate_command_rate : array_like, shape (3,)
        omega_c [rad/s] and d omega_c/dt [rad/s^2] from :func:`outer_control_step`.
    disturbance_estimate : array_like, shape (3,)
        Inner observer's Delta d estimate for step k [rad/s^2].
    dt : float
        Step [s].

    Returns
    -------
    numpy.ndarray, shape (3,)
        Torque M [N m], limited per axis to the controller's torque_limit.
    """
    return ctrl.step(angular_velocity, rate_command, rate_command_rate, disturbance_estimate,
                     dt)


__all__ = ['outer_control_step', 'inner_control_step', 'wrap_angle', 'ControllerInputError']
