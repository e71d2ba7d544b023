"""What the truth model publishes for one step: :class:`PlantOutputs` from the state.

Every angle is derived from the 13-scalar state ``(r_L, v_L, q_LB, omega_B)`` with the
named functions of :mod:`rlv_common.core.frames` (docs/plant.md sec. 2), in the compiled
:func:`output_vector` (layout ``O_*``); :func:`outputs_from_vector` names its entries.
"""
import dataclasses
import math

import numpy as np
from rlv_common.core import frames
from rlv_common.core.jit import compiled

from rlv_dynamics.core.atmosphere import table_lookup
from rlv_dynamics.core.fast_dynamics import M_RE

# Layout of the output vector.
(O_ALPHA, O_BETA, O_GAMMA, O_WX, O_WY, O_WZ, O_PHI, O_PSI, O_ROLL) = range(9)
O_POSITION, O_VELOCITY_L, O_VELOCITY_B, O_Q = 9, 12, 15, 18
O_MACH, O_QBAR, O_ALTITUDE, O_SPEED, O_THETA, O_HEADING, O_BANK, OUTPUT_SIZE = range(22, 30)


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


@compiled
def output_vector(state, euler, model, tables):
    """``(out, inside)``: the outputs of a state as a vector (layout ``O_*``).

    Parameters
    ----------
    state : ndarray (13,)
        ``(r_L, v_L, q_LB, omega_B)``.
    euler : ndarray (>= 3,)
        (phi, psi, gamma), unwrapped by the caller (continuous over the flight).
    model, tables
        The compiled plant's model vector and ``PlantTables`` (fast_dynamics).

    ``inside`` is False when the altitude is outside the atmosphere model (Mach and the
    dynamic pressure are then NaN).
    """
    earth_radius = model[M_RE]
    position = (state[0], state[1], state[2])
    velocity = (state[3], state[4], state[5])
    q_lb = (state[6], state[7], state[8], state[9])
    centre_to_vehicle = frames.geocentric(position, earth_radius)
    altitude = frames.norm(centre_to_vehicle) - earth_radius
    up = frames.normalized(centre_to_vehicle)
    speed = frames.norm(velocity)
    rho, sound, inside = table_lookup(altitude, tables.ln_rho, tables.sound,
                                      tables.atmosphere_scalars)
    c_lb = frames.dcm_from_quaternion(q_lb)
    v_b = frames.transpose_times(c_lb, velocity)
    alpha, beta = frames.alpha_beta(v_b, speed)
    x_h, _, z_h = frames.horizontal_axes_about(up)
    sin_theta = frames.dot(velocity, up) / speed
    theta = math.asin(frames.clamp_unit(sin_theta))
    heading = frames.heading_in(velocity, x_h, z_h)
    _, y_v, z_v = frames.velocity_axes_about(frames.normalized(velocity), up, sin_theta)
    bank = frames.bank_about(c_lb, alpha, y_v, z_v)
    out = np.empty(OUTPUT_SIZE)
    out[O_ALPHA], out[O_BETA], out[O_GAMMA] = alpha, beta, euler[2]
    out[O_PHI], out[O_PSI], out[O_ROLL] = euler[0], euler[1], euler[2]
    for i in range(3):
        out[O_WX + i] = state[10 + i]
        out[O_POSITION + i] = position[i]
        out[O_VELOCITY_L + i] = velocity[i]
        out[O_VELOCITY_B + i] = v_b[i]
    for i in range(4):
        out[O_Q + i] = q_lb[i]
    out[O_MACH] = speed / sound
    out[O_QBAR] = 0.5 * rho * speed * speed
    out[O_ALTITUDE], out[O_SPEED], out[O_THETA] = altitude, speed, theta
    out[O_HEADING], out[O_BANK] = heading, bank
    return out, inside


def outputs_from_vector(out, step, time):
    """:class:`PlantOutputs` of an output vector (copies of its slices)."""
    values = out.tolist()
    array = np.array
    return PlantOutputs(
        step=step, time=time,
        attitude=array(values[O_ALPHA:O_ALPHA + 3]),
        angular_velocity=array(values[O_WX:O_WX + 3]),
        euler_angles=array(values[O_PHI:O_PHI + 3]),
        position_L=array(values[O_POSITION:O_POSITION + 3]),
        velocity_L=array(values[O_VELOCITY_L:O_VELOCITY_L + 3]),
        velocity_B=array(values[O_VELOCITY_B:O_VELOCITY_B + 3]),
        orientation_q_LB=array(values[O_Q:O_Q + 4]),
        mach=values[O_MACH], dynamic_pressure=values[O_QBAR], altitude=values[O_ALTITUDE],
        speed=values[O_SPEED], flight_path_angle=values[O_THETA],
        heading=values[O_HEADING], bank_angle=values[O_BANK])
