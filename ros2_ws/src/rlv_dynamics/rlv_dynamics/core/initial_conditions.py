"""Initial state of the truth model from its configuration (docs/plant.md sec. 8)."""
import math

from rlv_common.core import frames


def initial_state(config):
    """Initial ``(position_L, velocity_L, q_LB)`` of a configuration (docs/plant.md sec. 8).

    The vehicle starts on the great circle through the launch site at ``initial_downrange``
    along +x_L (and ``initial_crossrange`` towards +z_L), at ``initial_altitude``, with the
    velocity at ``initial_heading`` and ``initial_flight_path_angle`` in the local frame. The
    attitude is the unique one (|psi| <= 90 deg) with the initial alpha, beta and Euler roll
    for that velocity (``frames.attitude_from_aero_roll``).
    """
    re = config.earth_radius
    lam = config.initial_downrange / re
    mu = config.initial_crossrange / re
    radius = re + config.initial_altitude
    centre_to_vehicle = (radius * math.cos(mu) * math.sin(lam),
                         radius * math.cos(mu) * math.cos(lam), radius * math.sin(mu))
    position = (centre_to_vehicle[0], centre_to_vehicle[1] - re, centre_to_vehicle[2])
    x_h, up, z_h = frames.local_horizontal_axes(position, re)
    chi, theta, v = config.initial_heading, config.initial_flight_path_angle, \
        config.initial_speed
    horizontal = tuple(math.cos(chi) * x_h[i] - math.sin(chi) * z_h[i] for i in range(3))
    velocity = tuple(v * (math.cos(theta) * horizontal[i] + math.sin(theta) * up[i])
                     for i in range(3))
    alpha, beta, gamma = config.initial_attitude
    c_bl, _, _ = frames.attitude_from_aero_roll(alpha, beta, gamma, velocity)
    q_lb = frames.quaternion_from_dcm(frames.transpose(c_bl))
    return position, velocity, q_lb
