"""Control-oriented model (COM) of the RLV attitude dynamics, eq. (3) of Mu et al. (2019).

.. math::

    \\dot\\Omega = R\\,\\omega + \\Delta f, \\qquad
    \\dot\\omega = J_0^{-1}\\Phi J_0\\,\\omega + J_0^{-1} M + \\Delta d

with Omega = [alpha, beta, gamma] (angle of attack, sideslip, Euler roll) and
omega = [wx, wy, wz] (roll, yaw, pitch body rates).

Assumptions: the translational terms of eq. (1) are dropped into Delta f (assumption 1 of
Sec. II) and the Earth's rotation is neglected (assumption 2).

Note ``J0^-1 Phi J0 omega = -J0^-1 (omega x J0 omega)``, the gyroscopic term of eq. (1)
(``Phi(omega) v = v x omega``, so ``Phi J0 omega = -(omega x J0 omega)``).
"""
import math

import numpy as np


def attitude_kinematics_matrix(alpha, beta, gamma, psi):
    """Matrix R of eq. (3): maps body rates to d[alpha, beta, gamma]/dt (without Delta f).

    Parameters
    ----------
    alpha, beta, gamma : float
        Angle of attack, sideslip angle, Euler roll angle [rad].
    psi : float
        Euler yaw angle [rad]; R is singular at |psi| = pi/2.

    Returns
    -------
    numpy.ndarray, shape (3, 3)
    """
    tan_beta = math.tan(beta)
    tan_psi = math.tan(psi)
    sin_a, cos_a = math.sin(alpha), math.cos(alpha)
    return np.array([
        [-tan_beta * cos_a, tan_beta * sin_a, 1.0],
        [sin_a, cos_a, 0.0],
        [1.0, tan_psi * math.sin(gamma), tan_psi * math.cos(gamma)],
    ])


def phi_matrix(omega):
    """Matrix Phi(omega) of eq. (3), so that ``Phi @ v == v x omega`` (= -omega x v)."""
    wx, wy, wz = omega
    return np.array([
        [0.0, wz, -wy],
        [-wz, 0.0, wx],
        [wy, -wx, 0.0],
    ])


def gyroscopic_acceleration(inertia_diag, omega):
    """``J0^-1 Phi(omega) J0 omega`` for a diagonal J0 given as its diagonal [kg m^2]."""
    inertia_diag = np.asarray(inertia_diag, dtype=float)
    omega = np.asarray(omega, dtype=float)
    return (phi_matrix(omega) @ (inertia_diag * omega)) / inertia_diag


def inner_model_rate(inertia_diag, omega, torque):
    """Known part of d omega/dt in eq. (3): ``J0^-1 Phi J0 omega + J0^-1 M``."""
    inertia_diag = np.asarray(inertia_diag, dtype=float)
    return gyroscopic_acceleration(inertia_diag, omega) + np.asarray(torque, float) / inertia_diag
