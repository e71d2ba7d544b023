"""Controller adapters: THE functions the controller nodes and the reference loop call.

Signatures are part of the interface contract (docs/architecture.md); keep them stable.
All vector arguments are float64 arrays (or sequences) of shape (3,), SI units and radians:
``attitude`` = Omega = (alpha, beta, gamma), ``euler_angles`` = (pitch phi, yaw psi,
roll gamma), ``angular_velocity`` = omega = (wx, wy, wz) in the body frame.

Each call computes the output of step k and advances the controller's integrators to k+1.
The adapters validate their inputs once (shape 3, finite) and run the controllers' float
path (``step_floats``) with R of eq. (3) from ``rlv_common.core.com_model.kinematics_rows``.
"""
import numpy as np
from rlv_common.core.angles import wrap_angle, wrap_pi
from rlv_common.core.com_model import kinematics_rows

from .inputs import check_dt, ControllerInputError, floats3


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
    alpha, beta, gamma = floats3(attitude, 'attitude')
    psi = floats3(euler_angles, 'euler_angles')[1]
    cmd = floats3(attitude_command, 'attitude_command')
    command_rate = floats3(attitude_command_rate, 'attitude_command_rate')
    d_hat = floats3(disturbance_estimate, 'disturbance_estimate')
    error = (wrap_pi(alpha - cmd[0]), wrap_pi(beta - cmd[1]), wrap_pi(gamma - cmd[2]))
    r_rows = kinematics_rows(alpha, beta, gamma, psi)
    omega_c, rate = ctrl.step_floats(error, command_rate, r_rows, d_hat, check_dt(dt))
    return np.array(omega_c), np.array(rate)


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
    return np.array(ctrl.step_floats(
        floats3(angular_velocity, 'angular_velocity'), floats3(rate_command, 'rate_command'),
        floats3(rate_command_rate, 'rate_command_rate'),
        floats3(disturbance_estimate, 'disturbance_estimate'), check_dt(dt)))


__all__ = ['outer_control_step', 'inner_control_step', 'wrap_angle', 'ControllerInputError']
