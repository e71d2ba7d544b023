"""Rigid-body and point-mass building blocks of the truth model (docs/plant.md sec. 3).

.. math::

    \\dot r_L = v_L, \\qquad
    \\dot v_L = -\\frac{\\mu}{|r_c|^3} r_c + \\frac{C_{LB} F_B}{m}, \\qquad
    r_c = r_L + (0, R_E, 0)

    \\dot q_{LB} = \\tfrac12 q_{LB} \\otimes (0, \\omega), \\qquad
    J \\dot\\omega = M - \\omega \\times J \\omega

(spherical, non-rotating Earth: L is inertial; J diagonal in the body axes).
``J0^-1 Phi J0 omega`` of eq. (3) equals ``-J0^-1 (omega x J0 omega)``.
"""
import math

from rlv_common.core.frames import dcm_from_quaternion, mat_vec


def gravity_acceleration(position_l, mu, earth_radius):
    """Inverse-square gravity [m/s^2] in L at ``position_L`` (Earth centre at (0, -R_E, 0))."""
    x, y, z = position_l[0], position_l[1] + earth_radius, position_l[2]
    r = math.sqrt(x * x + y * y + z * z)
    k = -mu / (r * r * r)
    return k * x, k * y, k * z


def euler_rate(inertia, omega, torque):
    """``domega/dt = J^-1 (M - omega x J omega)`` for a diagonal J [kg m^2] (Euler's equations)."""
    jx, jy, jz = inertia
    wx, wy, wz = omega
    return ((torque[0] - (jz - jy) * wy * wz) / jx,
            (torque[1] - (jx - jz) * wz * wx) / jy,
            (torque[2] - (jy - jx) * wx * wy) / jz)


def angular_momentum_l(q_lb, inertia, omega):
    """Angular momentum about the centre of mass in the (inertial) launch frame [kg m^2/s]."""
    h_b = (inertia[0] * omega[0], inertia[1] * omega[1], inertia[2] * omega[2])
    return mat_vec(dcm_from_quaternion(q_lb), h_b)


def rotational_energy(inertia, omega):
    """Rotational kinetic energy ``0.5 omega^T J omega`` [J]."""
    return 0.5 * sum(j * w * w for j, w in zip(inertia, omega))


def specific_orbital_energy(position_l, velocity_l, mu, earth_radius):
    """``v^2/2 - mu/r`` [J/kg], conserved on a ballistic (aero-free) flight."""
    x, y, z = position_l[0], position_l[1] + earth_radius, position_l[2]
    v2 = velocity_l[0] ** 2 + velocity_l[1] ** 2 + velocity_l[2] ** 2
    return 0.5 * v2 - mu / math.sqrt(x * x + y * y + z * z)
