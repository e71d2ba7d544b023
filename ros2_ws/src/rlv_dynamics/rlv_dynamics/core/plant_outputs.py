"""What the truth model publishes for one step: :class:`PlantOutputs` from the state.

Every angle is derived from the 13-scalar state ``(r_L, v_L, q_LB, omega_B)`` with the
named functions of :mod:`rlv_common.core.frames` (docs/plant.md sec. 2).
"""
import dataclasses
import math

import numpy as np
from rlv_common.core import frames


@dataclasses.dataclass(frozen=True)
class PlantOutputs:
    """Everything the plant publishes for one step (SI units, radians, float64).

    Attributes
    ----------
    step : int
    time : float
        [s]
    attitude : ndarray (3,)
        Omega = (alpha, beta, gamma): angle of attack, sideslip, Euler roll (continuous,
        unwrapped from the initial roll).
    angular_velocity : ndarray (3,)
        (wx roll, wy yaw, wz pitch) [rad/s], body frame.
    euler_angles : ndarray (3,)
        (pitch phi, yaw psi, roll gamma); phi and gamma are unwrapped (continuous).
    position_L, velocity_L : ndarray (3,)
        Launch frame [m], [m/s].
    velocity_B : ndarray (3,)
        Body-frame velocity [m/s].
    orientation_q_LB : ndarray (4,)
        (w, x, y, z), rotates body vectors into L.
    mach, dynamic_pressure, altitude, speed : float
        [-], [Pa], [m], [m/s].
    flight_path_angle, heading, bank_angle : float
        theta w.r.t. the local horizontal, heading (pi = towards the launch site along -x_L),
        velocity bank gamma_v [rad].
    """

    step: int
    time: float
    attitude: np.ndarray
    angular_velocity: np.ndarray
    euler_angles: np.ndarray
    position_L: np.ndarray
    velocity_L: np.ndarray
    velocity_B: np.ndarray
    orientation_q_LB: np.ndarray
    mach: float
    dynamic_pressure: float
    altitude: float
    speed: float
    flight_path_angle: float
    heading: float
    bank_angle: float


def plant_outputs(state, euler_angles, step, time, earth_radius, atmosphere):
    """:class:`PlantOutputs` of a state.

    Parameters
    ----------
    state : sequence of 13 floats
        ``(r_L, v_L, q_LB, omega_B)``.
    euler_angles : tuple of 3 floats
        (phi, psi, gamma), unwrapped by the caller (continuous over the flight).
    step, time : int, float
    earth_radius : float
        [m]
    atmosphere : US76Atmosphere
        Its ``density_sound_speed`` may raise ``AtmosphereRangeError``.
    """
    position, velocity, q_lb = tuple(state[0:3]), tuple(state[3:6]), tuple(state[6:10])
    centre_to_vehicle = frames.geocentric(position, earth_radius)
    altitude = frames.norm(centre_to_vehicle) - earth_radius
    up = frames.unit(centre_to_vehicle, 'position_L')
    speed = frames.norm(velocity)
    rho, sound = atmosphere.density_sound_speed(altitude)
    c_lb = frames.dcm_from_quaternion(q_lb)
    v_b = frames.transpose_times(c_lb, velocity)
    alpha, beta = frames.alpha_beta(v_b, speed)
    phi, psi, gamma = euler_angles
    x_h, _, z_h = frames.horizontal_axes_about(up)
    sin_theta = frames.dot(velocity, up) / speed
    theta = math.asin(frames.clamp_unit(sin_theta))
    heading = frames.heading_in(velocity, x_h, z_h)
    _, y_v, z_v = frames.velocity_axes_about(frames.unit(velocity, 'velocity_L'), up,
                                             sin_theta)
    bank = frames.bank_about(c_lb, alpha, y_v, z_v)
    array = np.array
    return PlantOutputs(
        step=step, time=time,
        attitude=array((alpha, beta, gamma)),
        angular_velocity=array(state[10:13]),
        euler_angles=array((phi, psi, gamma)),
        position_L=array(position), velocity_L=array(velocity),
        velocity_B=array(v_b), orientation_q_LB=array(q_lb),
        mach=speed / sound, dynamic_pressure=0.5 * rho * speed * speed,
        altitude=altitude, speed=speed, flight_path_angle=theta, heading=heading,
        bank_angle=bank)
