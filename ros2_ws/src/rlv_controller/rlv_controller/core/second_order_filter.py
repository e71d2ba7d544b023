"""Second-order linear filter ``x'' = wn^2 (u - x) - 2 zeta wn x'``, per axis, discretised.

Used twice by the outer law (docs/controllers.md, "Rate-command derivative" and "Shaping"):

* the *command filter* of the rate command: u = omega_c (limited), output the smooth
  omega_c = x and its derivative x' (the feed-forward of eq. 41), both from one linear
  filter, so the derivative is the exact derivative of the command the inner loop gets;
* the *reference model* of the attitude command (homogeneous, u = 0, on the initial error).

Discretisation: the trapezoidal (Tustin) rule with the input held over the step,
``z+ = z + dt/2 (A z + A z+) + dt B u``, i.e. ``z+ = F z + G u`` with
``F = (I - A dt/2)^-1 (I + A dt/2)``, ``G = (I - A dt/2)^-1 B dt``. It is A-stable (stable
for every wn dt, unlike forward Euler, which needs ``wn dt < 2 zeta``), keeps the DC gain 1
exactly, and maps the continuous poles to ``|z| < 1``; at wn the phase is -90 deg plus the
half-step delay of the held input (``wn dt/2`` rad), to within the frequency warping (about
1 deg at wn dt = 0.4).

The coefficients ``(F00, F01, F10, F11, G0, G1)`` are 6 floats (:func:`coefficients`), the
state of each axis ``(x, x')``; :func:`filter_step` is compiled.
"""
import math

from rlv_common.core.jit import compiled


def check_filter(natural_frequency, damping, where):
    """Raise ValueError naming ``where`` unless wn > 0 and zeta > 0 (finite)."""
    wn, zeta = float(natural_frequency), float(damping)
    if not (0.0 < wn < math.inf and 0.0 < zeta < math.inf):
        raise ValueError(f'{where}: second-order filter needs natural frequency > 0 and '
                         f'damping > 0, got {natural_frequency!r}, {damping!r}')


@compiled
def coefficients(wn, zeta, dt):
    """``(F00, F01, F10, F11, G0, G1)`` of the Tustin step for wn [rad/s], zeta, dt [s]."""
    half = 0.5 * dt
    # M = I - A dt/2 with A = [[0, 1], [-wn^2, -2 zeta wn]].
    m00, m01, m10, m11 = 1.0, -half, wn * wn * half, 1.0 + 2.0 * zeta * wn * half
    det = m00 * m11 - m01 * m10
    i00, i01, i10, i11 = m11 / det, -m01 / det, -m10 / det, m00 / det
    # N = I + A dt/2; B dt = (0, wn^2 dt).
    n00, n01, n10, n11 = 1.0, half, -wn * wn * half, 1.0 - 2.0 * zeta * wn * half
    b1 = wn * wn * dt
    return (i00 * n00 + i01 * n10, i00 * n01 + i01 * n11,
            i10 * n00 + i11 * n10, i10 * n01 + i11 * n11,
            i01 * b1, i11 * b1)


@compiled
def filter_step(x, rate, u, c):
    """One step of one axis: ``(x+, x'+)`` from ``(x, x')``, the held input u, coefficients c."""
    return (c[0] * x + c[1] * rate + c[4] * u, c[2] * x + c[3] * rate + c[5] * u)
