"""True values of the lumped terms of the COM (eq. 3) from the truth model's state.

.. math::

    \\Delta f_{true} = \\dot\\Omega - R\\,\\omega, \\qquad
    \\Delta d_{true} = \\dot\\omega - J_0^{-1}\\Phi J_0\\,\\omega - J_0^{-1} M

with ``dOmega/dt`` differentiated analytically from the state derivative:
``alpha = atan2(-v_By, v_Bx)``, ``beta = asin(v_Bz / V)`` and
``gamma = atan2(C_BL[1][2], C_BL[2][2])`` with ``dv_B/dt = C_BL dv_L/dt - omega x v_B`` and
``dC_BL/dt = -[omega x] C_BL``. R and the gyroscopic term are those of
:mod:`rlv_common.core.com_model`.
"""
from rlv_common.core import frames
from rlv_common.core.com_model import gyroscopic_terms, kinematics_times


def attitude_rates(state, derivative):
    """Analytic ``dOmega/dt``, ``domega/dt`` and ``(alpha, beta)`` of a state.

    Parameters
    ----------
    state, derivative : sequence of 13 floats
        The state ``(r_L, v_L, q_LB, omega_B)`` and its time derivative.

    Returns
    -------
    tuple
        ``((dalpha, dbeta, dgamma), (dwx, dwy, dwz), (alpha, beta))``.
    """
    c_lb = frames.dcm_from_quaternion(state[6:10])
    omega = state[10:13]
    v_b = frames.transpose_times(c_lb, state[3:6])
    a_b = frames.transpose_times(c_lb, derivative[3:6])
    transport = frames.cross(omega, v_b)
    dv_b = (a_b[0] - transport[0], a_b[1] - transport[1], a_b[2] - transport[2])
    d_alpha, d_beta = frames.aero_angle_rates(v_b, dv_b)
    d_gamma = frames.euler_roll_rate(c_lb, omega)
    alpha_beta = frames.alpha_beta(v_b, frames.norm(v_b))
    return (d_alpha, d_beta, d_gamma), derivative[10:13], alpha_beta


def lumped_terms(state, derivative, euler_angles, inertia_nominal, torque):
    """``(Df_true, Dd_true)`` as tuples of 3 floats.

    Parameters
    ----------
    state, derivative : sequence of 13 floats
    euler_angles : tuple of 3 floats
        (phi, psi, gamma) of the state; psi and gamma enter R.
    inertia_nominal : tuple of 3 floats
        J0, the COM's inertia [kg m^2].
    torque : tuple of 3 floats
        The applied (clamped) control torque M [N m].
    """
    (da, db, dg), (dwx, dwy, dwz), (alpha, beta) = attitude_rates(state, derivative)
    wx, wy, wz = state[10:13]
    _, psi, gamma = euler_angles
    r0, r1, r2 = kinematics_times(alpha, beta, gamma, psi, wx, wy, wz)
    jx, jy, jz = inertia_nominal
    g0, g1, g2 = gyroscopic_terms(jx, jy, jz, wx, wy, wz)
    m0, m1, m2 = torque
    df_true = (da - r0, db - r1, dg - r2)
    dd_true = (dwx - g0 - m0 / jx, dwy - g1 - m1 / jy, dwz - g2 - m2 / jz)
    return df_true, dd_true
