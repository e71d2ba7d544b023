"""Discretisations of the super-twisting reaching law (23) on plain floats.

Both laws impose ``s' = v = -k1 s/||s||^0.5 - k2 s + chi``, ``chi' = -k3 s/||s|| - k4 s`` on
their surface (docs/controllers.md, "discretisation"):

* :func:`implicit_reaching_step`: the backward-Euler (implicit) step, in closed form; no
  numerical chattering. The default.
* :func:`explicit_reaching_step`: forward Euler, every term at step k (the literal reading of
  the paper); its period-2 orbit of ``|s| = (k1 dt / (2 - k2 dt))^2`` chatters.

``s/||s||^p`` is 0 at ``s = 0`` (its limit for p = 1/2; sign(0) = 0 for p = 1). Pure
functions of floats returning tuples, compiled (:mod:`rlv_common.core.jit`).
"""
import math

from rlv_common.core.jit import compiled


@compiled
def explicit_reaching_step(s, chi, k1, k2, k3, k4, dt):
    """Forward-Euler step of the reaching law (23) on floats.

    Parameters
    ----------
    s, chi : tuple of 3 floats
        Surface and super-twisting state at step k.
    k1, k2, k3, k4, dt : float

    Returns
    -------
    tuple
        ``(v, chi_next)``: ``v`` = (23) at step k, ``chi_next = chi + dt chi'(s_k)``.
    """
    s0, s1, s2 = s
    c0, c1, c2 = chi
    norm = math.sqrt(s0 * s0 + s1 * s1 + s2 * s2)
    if norm == 0.0:
        a0 = a1 = a2 = b0 = b1 = b2 = 0.0
    else:
        root = norm ** 0.5
        a0, a1, a2 = s0 / root, s1 / root, s2 / root
        b0, b1, b2 = s0 / norm, s1 / norm, s2 / norm
    v = (-k1 * a0 - k2 * s0 + c0, -k1 * a1 - k2 * s1 + c1, -k1 * a2 - k2 * s2 + c2)
    chi_next = (c0 + dt * (-k3 * b0 - k4 * s0), c1 + dt * (-k3 * b1 - k4 * s1),
                c2 + dt * (-k3 * b2 - k4 * s2))
    return v, chi_next


@compiled
def implicit_reaching_step(s, chi, k1, k2, k3, k4, dt):
    """Backward-Euler (implicit) step of the reaching law (23), in closed form.

    Solves ``s+ = s + dt (-k1 s+/||s+||^0.5 - k2 s+ + chi+)``,
    ``chi+ = chi + dt (-k3 s+/||s+|| - k4 s+)`` (the unit vector set-valued at 0, as in the
    implicit discretisation of sliding-mode laws of Acary & Brogliato, and Brogliato,
    Polyakov & Efimov, IEEE TAC 2020). With ``w = s + dt chi`` the solution is parallel to w:

    * ``||w|| <= dt^2 k3``: ``s+ = 0``, ``chi+ = -s / dt``;
    * else ``s+ = x^2 w/||w||`` with ``x > 0`` the root of
      ``(1 + dt k2 + dt^2 k4) x^2 + dt k1 x + dt^2 k3 - ||w|| = 0``.

    Returns
    -------
    tuple
        ``(v, chi_next)`` with ``v = (s+ - s) / dt``, the value of (23) at step k+1.
    """
    s0, s1, s2 = s
    c0, c1, c2 = chi
    w0, w1, w2, norm_w, dt2k3 = deadbeat_ball(s, chi, k3, dt)
    if norm_w <= dt2k3:
        return (-s0 / dt, -s1 / dt, -s2 / dt), (-s0 / dt, -s1 / dt, -s2 / dt)
    quad = 1.0 + dt * k2 + dt * dt * k4
    lin = dt * k1
    excess = norm_w - dt2k3
    # Stable form of the positive root (no cancellation when lin^2 >> 4 quad excess).
    x = 2.0 * excess / (lin + math.sqrt(lin * lin + 4.0 * quad * excess))
    rho = x * x
    u0, u1, u2 = w0 / norm_w, w1 / norm_w, w2 / norm_w
    n0, n1, n2 = rho * u0, rho * u1, rho * u2
    chi_next = (c0 - dt * (k3 * u0 + k4 * n0), c1 - dt * (k3 * u1 + k4 * n1),
                c2 - dt * (k3 * u2 + k4 * n2))
    return ((n0 - s0) / dt, (n1 - s1) / dt, (n2 - s2) / dt), chi_next


@compiled
def deadbeat_ball(s, chi, k3, dt):
    """``(w0, w1, w2, ||w||, dt^2 k3)`` with ``w = s + dt chi``: the implicit step is the
    deadbeat ``v = -s/dt`` exactly when ``||w|| <= dt^2 k3``."""
    w0, w1, w2 = s[0] + dt * chi[0], s[1] + dt * chi[1], s[2] + dt * chi[2]
    return w0, w1, w2, math.sqrt(w0 * w0 + w1 * w1 + w2 * w2), dt * dt * k3


@compiled
def deadbeat_branch(s, chi, k3, dt):
    """Which parts of the implicit step (23) over ``dt`` are in the deadbeat ball.

    Returns ``(x, y, z, all)`` as 1.0/0.0: ``all`` is the branch the step takes,
    ``||s + dt chi|| <= dt^2 k3`` (then ``v = -s/dt`` on every axis, whatever chi); axis i
    is 1 when its component alone is inside, ``|s_i + dt chi_i| <= dt^2 k3`` (necessary for
    ``all``: the multivariable step has one ball, not one per axis).
    """
    w0, w1, w2, norm_w, radius = deadbeat_ball(s, chi, k3, dt)
    return (1.0 if abs(w0) <= radius else 0.0, 1.0 if abs(w1) <= radius else 0.0,
            1.0 if abs(w2) <= radius else 0.0, 1.0 if norm_w <= radius else 0.0)
