"""Rate and acceleration limits of the outer law's rate command, and its anti-windup rule."""
from rlv_common.core.jit import compiled

from .linear3 import matvec3


@compiled
def limit_rate_command(omega, previous, rate_limit, acceleration_limit, dt):
    """Apply the rate limit, then the acceleration limit; both keep the direction.

    Parameters
    ----------
    omega : tuple of 3 floats
        Unlimited rate command of step k [rad/s].
    previous : tuple of 3 floats
        Rate command of step k-1; zeros at the first step, where the change is measured
        from 0 (the vehicle starts at rest in rate, Sec. V).
    rate_limit, acceleration_limit : tuple of 3 floats
        Per-axis bounds [rad/s], [rad/s^2] (``inf`` for none).
    dt : float
        Step [s].

    Returns
    -------
    tuple
        ``(omega_limited, limited)``.
    """
    scale = 1.0
    for i in range(3):
        if abs(omega[i]) * scale > rate_limit[i]:
            scale = rate_limit[i] / abs(omega[i])
    if scale < 1.0:
        omega = (scale * omega[0], scale * omega[1], scale * omega[2])
    base = previous
    change = (omega[0] - base[0], omega[1] - base[1], omega[2] - base[2])
    change_scale = 1.0
    for i in range(3):
        if abs(change[i]) * change_scale > acceleration_limit[i] * dt:
            change_scale = acceleration_limit[i] * dt / abs(change[i])
    if change_scale < 1.0:
        omega = (base[0] + change_scale * change[0], base[1] + change_scale * change[1],
                 base[2] + change_scale * change[2])
    return omega, scale < 1.0 or change_scale < 1.0


@compiled
def outer_holds(r, nu, omega, chi_next, chi, sn):
    """Conditional integration of the outer law while omega_c is limited.

    In attitude-rate space the law asked for ``nu`` and obtains ``R omega`` (limited); the
    excess is ``nu - R omega``. chi_j raises nu_j, a growing surface integral lowers it
    (s enters as ``-k1 s/||s||^.5 - k2 s``): a component is held when its increment has the
    direction of the excess.

    Returns
    -------
    tuple
        ``(hold_chi, hold_integral)``, 3 bools each.
    """
    applied = matvec3(r, omega)
    excess = (nu[0] - applied[0], nu[1] - applied[1], nu[2] - applied[2])
    hold_chi = ((chi_next[0] - chi[0]) * excess[0] > 0.0, (chi_next[1] - chi[1]) * excess[1] > 0.0,
                (chi_next[2] - chi[2]) * excess[2] > 0.0)
    hold_integral = (-sn[0] * excess[0] > 0.0, -sn[1] * excess[1] > 0.0,
                     -sn[2] * excess[2] > 0.0)
    return hold_chi, hold_integral
