"""Control-oriented model (COM) of the RLV attitude dynamics, eq. (3) of Mu et al. (2019).

.. math::

    \\dot\\Omega = R\\,\\omega + \\Delta f, \\qquad
    \\dot\\omega = J_0^{-1}\\Phi J_0\\,\\omega + J_0^{-1} M + \\Delta d

with Omega = [alpha, beta, gamma] (angle of attack, sideslip, Euler roll) and
omega = [wx, wy, wz] (roll, yaw, pitch body rates).

Assumptions: the translational terms of eq. (1) are dropped into Delta f (assumption 1 of
Sec. II) and the Earth's rotation is neglected (assumption 2).

``J0^-1 Phi J0 omega = -J0^-1 (omega x J0 omega)``: the gyroscopic term of eq. (1)
(``Phi(omega) v = v x omega``, so ``Phi J0 omega = -(omega x J0 omega)``).

This module is the one implementation of R and of the gyroscopic term. The functions of
floats (:func:`kinematics_entries`, :func:`kinematics_rows`, :func:`kinematics_times`,
:func:`gyroscopic_terms`, :func:`inner_known_rate`) are the per-step path of the
controllers, the observers and the truth model: pure, scalar, tuple-returning, compiled
(:mod:`rlv_common.core.jit`). The NumPy functions below them wrap them for tests and
reports.
"""
import math

import numpy as np

from rlv_common.core.jit import compiled


@compiled
def kinematics_entries(alpha, beta, gamma, psi):
    """The six non-constant entries of R (eq. 3): ``(r00, r01, r10, r11, r21, r22)``.

    ``R = [[r00, r01, 1], [r10, r11, 0], [1, r21, r22]]`` with ``r00 = -tan(beta) cos(alpha)``,
    ``r01 = tan(beta) sin(alpha)``, ``r10 = sin(alpha)``, ``r11 = cos(alpha)``,
    ``r21 = tan(psi) sin(gamma)``, ``r22 = tan(psi) cos(gamma)``; gamma is the Euler roll,
    psi the Euler yaw (R is singular at |psi| = pi/2).
    """
    tan_beta = math.tan(beta)
    tan_psi = math.tan(psi)
    sin_a, cos_a = math.sin(alpha), math.cos(alpha)
    return (-tan_beta * cos_a, tan_beta * sin_a, sin_a, cos_a,
            tan_psi * math.sin(gamma), tan_psi * math.cos(gamma))


@compiled
def kinematics_rows(alpha, beta, gamma, psi):
    """R of eq. (3) row by row: 9 floats ``(R00, R01, R02, R10, ..., R22)``."""
    r00, r01, r10, r11, r21, r22 = kinematics_entries(alpha, beta, gamma, psi)
    return (r00, r01, 1.0, r10, r11, 0.0, 1.0, r21, r22)


@compiled
def kinematics_times(alpha, beta, gamma, psi, w0, w1, w2):
    """``R omega`` of eq. (3) (without the products by the constant entries 1 and 0)."""
    r00, r01, r10, r11, r21, r22 = kinematics_entries(alpha, beta, gamma, psi)
    return (r00 * w0 + r01 * w1 + w2, r10 * w0 + r11 * w1, w0 + r21 * w1 + r22 * w2)


@compiled
def gyroscopic_terms(j0, j1, j2, w0, w1, w2):
    """``J0^-1 Phi(omega) J0 omega`` for the diagonal ``J0 = diag(j0, j1, j2)`` [kg m^2].

    ``Phi v = v x omega``, so with ``h = J0 omega`` the term is ``(h x omega) / J0``.
    """
    h0, h1, h2 = j0 * w0, j1 * w1, j2 * w2
    return ((w2 * h1 - w1 * h2) / j0, (w0 * h2 - w2 * h0) / j1, (w1 * h0 - w0 * h1) / j2)


@compiled
def inner_known_rate(j0, j1, j2, w0, w1, w2, m0, m1, m2):
    """Known part of d omega/dt in eq. (3): ``J0^-1 Phi J0 omega + J0^-1 M``."""
    g0, g1, g2 = gyroscopic_terms(j0, j1, j2, w0, w1, w2)
    return (g0 + m0 / j0, g1 + m1 / j1, g2 + m2 / j2)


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
    return np.array(kinematics_rows(alpha, beta, gamma, psi)).reshape(3, 3)


def phi_matrix(omega):
    """Matrix Phi(omega) of eq. (3), so that ``Phi @ v == v x omega`` (= -omega x v)."""
    wx, wy, wz = omega
    return np.array([
        [0.0, wz, -wy],
        [-wz, 0.0, wx],
        [wy, -wx, 0.0],
    ])


def gyroscopic_acceleration(inertia_diag, omega):
    """:func:`gyroscopic_terms` on arrays: ``J0^-1 Phi J0 omega``, shape (3,)."""
    j0, j1, j2 = (float(j) for j in inertia_diag)
    w0, w1, w2 = (float(w) for w in omega)
    return np.array(gyroscopic_terms(j0, j1, j2, w0, w1, w2))


def inner_model_rate(inertia_diag, omega, torque):
    """:func:`inner_known_rate` on arrays: ``J0^-1 Phi J0 omega + J0^-1 M``, shape (3,)."""
    j0, j1, j2 = (float(j) for j in inertia_diag)
    w0, w1, w2 = (float(w) for w in omega)
    m0, m1, m2 = (float(m) for m in torque)
    return np.array(inner_known_rate(j0, j1, j2, w0, w1, w2, m0, m1, m2))
