"""Frames, quaternions, Euler angles and aerodynamic angles of the RLV (docs/plant.md sec. 2).

Executive summary
-----------------
Plain-``math`` geometry shared by the truth model, the guidance and the analysis tools. All
matrices are nested tuples ``((r00, r01, r02), (r10, ...), ...)``. The functions of the
per-step path are compiled (``@compiled``, :mod:`rlv_common.core.jit`): the plant and the
guidance call them from their compiled steps; from Python they accept tuples or NumPy
arrays. Compiled code cannot raise a message with values, so the compiled functions that
normalise use :func:`normalized` (a zero vector gives NaN, which the callers' finiteness
checks catch); :func:`unit` is the checked form for Python callers.

Conventions (docs/architecture.md, Sec. II of Mu et al. 2019)
---------------------------------------------------------------
* Launch frame L: x launch direction, y up at the launch point, z = x cross y. The Earth's
  centre is at ``(0, -R_E, 0)``.
* Body frame B: x forward, y up in the symmetry plane, z starboard.
* Quaternion ``q_LB = (w, x, y, z)``, scalar first, rotates body-frame vectors into L:
  ``v_L = C_LB v_B`` with ``C_LB = dcm_from_quaternion(q_LB)``.
* Euler angles pitch phi (about z), yaw psi (about y), roll gamma (about x):
  ``C_BL = Rx(gamma) Ry(psi) Rz(phi)`` with the *frame* (passive) elementary rotations
  ``Rx(a) = [[1, 0, 0], [0, c, s], [0, -s, c]]`` etc. The kinematics of this order give
  exactly the third row of R in eq. (3): ``dgamma/dt = wx + tan(psi) (sin(gamma) wy +
  cos(gamma) wz)``.
* Aerodynamic angles from the body-frame air velocity
  ``v_B = V [cos(a) cos(b), -sin(a) cos(b), sin(b)]``.
* Wind frame W: ``C_BW = Rz(alpha) Ry(beta)`` (passive), so that W's x axis is the velocity
  and W's y axis, body ``[sin a, cos a, 0]``, is the lift direction.
* Bank angle gamma_v: rotation of W's y axis about the velocity, measured from the local
  vertical plane that contains the velocity; positive when the lift tilts to starboard.

Limitations: the Euler extraction is singular at ``|psi| = 90 deg`` and the heading at the two
points of the sphere where the launch x axis is vertical; neither is reached in re-entry
along the launch plane.
"""
import math

from rlv_common.core.angles import unwrap_near
from rlv_common.core.jit import compiled


@compiled
def rot_x(angle):
    """Frame rotation about x: ``[[1, 0, 0], [0, c, s], [0, -s, c]]``."""
    c, s = math.cos(angle), math.sin(angle)
    return ((1.0, 0.0, 0.0), (0.0, c, s), (0.0, -s, c))


@compiled
def rot_y(angle):
    """Frame rotation about y: ``[[c, 0, -s], [0, 1, 0], [s, 0, c]]``."""
    c, s = math.cos(angle), math.sin(angle)
    return ((c, 0.0, -s), (0.0, 1.0, 0.0), (s, 0.0, c))


@compiled
def rot_z(angle):
    """Frame rotation about z: ``[[c, s, 0], [-s, c, 0], [0, 0, 1]]``."""
    c, s = math.cos(angle), math.sin(angle)
    return ((c, s, 0.0), (-s, c, 0.0), (0.0, 0.0, 1.0))


@compiled
def mat_mul(a, b):
    """Product of two 3x3 matrices given as nested sequences."""
    return (_row_times(a[0], b), _row_times(a[1], b), _row_times(a[2], b))


@compiled
def _row_times(row, b):
    """Row vector ``row`` times the 3x3 matrix ``b``."""
    return (row[0] * b[0][0] + row[1] * b[1][0] + row[2] * b[2][0],
            row[0] * b[0][1] + row[1] * b[1][1] + row[2] * b[2][1],
            row[0] * b[0][2] + row[1] * b[1][2] + row[2] * b[2][2])


@compiled
def transpose(a):
    """Transpose of a 3x3 matrix."""
    return ((a[0][0], a[1][0], a[2][0]), (a[0][1], a[1][1], a[2][1]),
            (a[0][2], a[1][2], a[2][2]))


@compiled
def mat_vec(a, v):
    """``a @ v`` for a 3x3 matrix and a 3-vector."""
    return (a[0][0] * v[0] + a[0][1] * v[1] + a[0][2] * v[2],
            a[1][0] * v[0] + a[1][1] * v[1] + a[1][2] * v[2],
            a[2][0] * v[0] + a[2][1] * v[1] + a[2][2] * v[2])


@compiled
def cross(a, b):
    """Cross product of two 3-vectors."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@compiled
def dot(a, b):
    """Dot product of two 3-vectors."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@compiled
def norm(v):
    """Euclidean norm of a 3-vector."""
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


@compiled
def clamp_unit(x):
    """``x`` limited to [-1, 1] (the argument of asin after rounding); NaN stays NaN."""
    return 1.0 if x > 1.0 else -1.0 if x < -1.0 else x


@compiled
def transpose_times(a, v):
    """``a^T @ v`` for a 3x3 matrix and a 3-vector (e.g. ``v_B = C_LB^T v_L``)."""
    return (a[0][0] * v[0] + a[1][0] * v[1] + a[2][0] * v[2],
            a[0][1] * v[0] + a[1][1] * v[1] + a[2][1] * v[2],
            a[0][2] * v[0] + a[1][2] * v[1] + a[2][2] * v[2])


@compiled
def normalized(v):
    """``v / |v|`` unchecked (NaN for a zero vector): the compiled callers' form of unit."""
    length = norm(v)
    return (v[0] / length, v[1] / length, v[2] / length)


def unit(v, name='vector'):
    """``v / |v|``; raises ValueError naming ``name`` for a zero or non-finite vector."""
    length = norm(v)
    if not length > 0.0 or not math.isfinite(length):
        raise ValueError(f'{name} must be a finite non-zero 3-vector, got {tuple(v)!r}')
    return (v[0] / length, v[1] / length, v[2] / length)


# --------------------------------------------------------------------------- quaternions
@compiled
def dcm_from_quaternion(q):
    """``C_LB`` (body -> launch) of the unit quaternion ``q_LB = (w, x, y, z)``."""
    w, x, y, z = q
    return ((1.0 - 2.0 * (y * y + z * z), 2.0 * (x * y - w * z), 2.0 * (x * z + w * y)),
            (2.0 * (x * y + w * z), 1.0 - 2.0 * (x * x + z * z), 2.0 * (y * z - w * x)),
            (2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)))


def quaternion_from_dcm(c_lb):
    """Unit quaternion ``q_LB`` (w >= 0) of the rotation matrix ``C_LB`` (Shepperd's method)."""
    m = c_lb
    trace = m[0][0] + m[1][1] + m[2][2]
    # Pick the largest of w, x, y, z to divide by (numerically safest branch).
    if trace >= max(m[0][0], m[1][1], m[2][2]):
        s = 2.0 * math.sqrt(1.0 + trace)
        q = (0.25 * s, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s)
    elif m[0][0] >= m[1][1] and m[0][0] >= m[2][2]:
        s = 2.0 * math.sqrt(1.0 + m[0][0] - m[1][1] - m[2][2])
        q = ((m[2][1] - m[1][2]) / s, 0.25 * s, (m[0][1] + m[1][0]) / s, (m[0][2] + m[2][0]) / s)
    elif m[1][1] >= m[2][2]:
        s = 2.0 * math.sqrt(1.0 + m[1][1] - m[0][0] - m[2][2])
        q = ((m[0][2] - m[2][0]) / s, (m[0][1] + m[1][0]) / s, 0.25 * s, (m[1][2] + m[2][1]) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + m[2][2] - m[0][0] - m[1][1])
        q = ((m[1][0] - m[0][1]) / s, (m[0][2] + m[2][0]) / s, (m[1][2] + m[2][1]) / s, 0.25 * s)
    if q[0] < 0.0:
        q = tuple(-c for c in q)
    n = math.sqrt(sum(c * c for c in q))
    return tuple(c / n for c in q)


def quaternion_multiply(p, q):
    """Hamilton product ``p (x) q`` of scalar-first quaternions."""
    pw, px, py, pz = p
    qw, qx, qy, qz = q
    return (pw * qw - px * qx - py * qy - pz * qz,
            pw * qx + px * qw + py * qz - pz * qy,
            pw * qy - px * qz + py * qw + pz * qx,
            pw * qz + px * qy - py * qx + pz * qw)


@compiled
def quaternion_derivative(q, omega_b):
    """``dq_LB/dt = 0.5 q_LB (x) (0, omega_B)`` for body rates ``omega_B`` [rad/s]."""
    w, x, y, z = q
    p, r, s = omega_b
    return (0.5 * (-x * p - y * r - z * s),
            0.5 * (w * p + y * s - z * r),
            0.5 * (w * r - x * s + z * p),
            0.5 * (w * s + x * r - y * p))


# --------------------------------------------------------------------------- Euler angles
def dcm_bl_from_euler(phi, psi, gamma):
    """``C_BL = Rx(gamma) Ry(psi) Rz(phi)`` (launch -> body) for pitch, yaw, roll [rad]."""
    return mat_mul(rot_x(gamma), mat_mul(rot_y(psi), rot_z(phi)))


@compiled
def euler_from_dcm_bl(c_bl):
    """Pitch phi, yaw psi, roll gamma [rad] of ``C_BL = Rx(gamma) Ry(psi) Rz(phi)``.

    ``psi`` is in [-pi/2, pi/2]; ``phi`` and ``gamma`` in (-pi, pi].
    """
    sin_psi = -c_bl[0][2]
    psi = math.asin(clamp_unit(sin_psi))
    phi = math.atan2(c_bl[0][1], c_bl[0][0])
    gamma = math.atan2(c_bl[1][2], c_bl[2][2])
    return phi, psi, gamma


@compiled
def euler_from_quaternion(q_lb):
    """Pitch phi, yaw psi, roll gamma [rad] of the attitude ``q_LB``."""
    return euler_from_dcm_bl(transpose(dcm_from_quaternion(q_lb)))


@compiled
def euler_roll_rate(c_lb, omega_b):
    """d(gamma)/dt of the Euler roll ``gamma = atan2(C_BL[1][2], C_BL[2][2])``.

    ``dC_BL/dt = -[omega x] C_BL``, so the third column of dC_BL/dt is
    ``-omega x (C_BL[0][2], C_BL[1][2], C_BL[2][2])`` (the third row of ``C_LB``).
    """
    wx, wy, wz = omega_b
    b02, b12, b22 = c_lb[2]
    d12 = -(wz * b02 - wx * b22)
    d22 = -(wx * b12 - wy * b02)
    return (b22 * d12 - b12 * d22) / (b12 * b12 + b22 * b22)


def quaternion_from_euler(phi, psi, gamma):
    """``q_LB`` of the Euler angles (pitch, yaw, roll) [rad]."""
    return quaternion_from_dcm(transpose(dcm_bl_from_euler(phi, psi, gamma)))


# --------------------------------------------------------------------------- aero angles
def aero_angles(v_b):
    """Angle of attack and sideslip [rad] from ``v_B = V [ca cb, -sa cb, sb]``.

    Returns ``(alpha, beta, speed)``; raises ValueError for a zero velocity.
    """
    speed = norm(v_b)
    if not speed > 0.0:
        raise ValueError(f'velocity_B must be non-zero to define alpha and beta, got {v_b!r}')
    alpha, beta = alpha_beta(v_b, speed)
    return alpha, beta, speed


@compiled
def alpha_beta(v_b, speed):
    """``(alpha, beta)`` [rad] of ``v_B`` whose norm ``speed`` > 0 the caller already has."""
    return math.atan2(-v_b[1], v_b[0]), math.asin(clamp_unit(v_b[2] / speed))


@compiled
def aero_angle_rates(v_b, dv_b):
    """``(dalpha/dt, dbeta/dt)`` from ``v_B`` and ``dv_B/dt``.

    ``alpha = atan2(w, u)`` with ``u = v_Bx``, ``w = -v_By``; ``beta = asin(v_Bz / V)``.
    """
    ub, vb, wb = v_b
    dub, dvb, dwb = dv_b
    u, w = ub, -vb
    d_alpha = (-u * dvb - w * dub) / (u * u + w * w)
    speed2 = ub * ub + vb * vb + wb * wb
    speed = math.sqrt(speed2)
    d_speed = (ub * dub + vb * dvb + wb * dwb) / speed
    cos_beta = math.sqrt(max(0.0, 1.0 - wb * wb / speed2))
    d_beta = (dwb / speed - wb * d_speed / speed2) / cos_beta
    return d_alpha, d_beta


def velocity_body_from_aero(speed, alpha, beta):
    """``v_B = V [cos a cos b, -sin a cos b, sin b]``."""
    cb = math.cos(beta)
    return (speed * math.cos(alpha) * cb, -speed * math.sin(alpha) * cb, speed * math.sin(beta))


@compiled
def dcm_bw(alpha, beta):
    """``C_BW = Rz(alpha) Ry(beta)``: wind-frame components -> body-frame components."""
    return mat_mul(rot_z(alpha), rot_y(beta))


# --------------------------------------------------------------------------- local frames
def local_up(position_l, earth_radius):
    """Unit local vertical at ``position_L`` (from the Earth's centre ``(0, -R_E, 0)``)."""
    return unit(geocentric(position_l, earth_radius), 'position_L')


@compiled
def geocentric(position_l, earth_radius):
    """Vector from the Earth's centre ``(0, -R_E, 0)`` to ``position_L``, in L [m]."""
    return (position_l[0], position_l[1] + earth_radius, position_l[2])


def local_horizontal_axes(position_l, earth_radius):
    """Local frame at the vehicle, axes in L: ``(x_h, y_h = up, z_h = x_h cross y_h)``.

    ``x_h`` is the launch x axis projected on the local horizontal plane, so at the launch
    point the local frame is L itself. Heading is measured in this frame.
    """
    return horizontal_axes_about(local_up(position_l, earth_radius))


@compiled
def horizontal_axes_about(up):
    """:func:`local_horizontal_axes` for a given unit local vertical ``up``."""
    ex = (1.0 - up[0] * up[0], -up[0] * up[1], -up[0] * up[2])
    x_h = normalized(ex)
    return x_h, up, cross(x_h, up)


def flight_path_angle(velocity_l, position_l, earth_radius):
    """Flight-path angle theta [rad]: elevation of the velocity above the local horizontal."""
    up = local_up(position_l, earth_radius)
    return math.asin(clamp_unit(dot(velocity_l, up) / norm(velocity_l)))


def heading_angle(velocity_l, position_l, earth_radius):
    """Heading [rad] of the horizontal velocity from ``x_h``, positive towards ``-z_h``.

    The sign follows the Euler yaw psi (a positive rotation about up): heading pi is
    flying back along the launch direction, towards the launch site.
    """
    x_h, _, z_h = local_horizontal_axes(position_l, earth_radius)
    return heading_in(velocity_l, x_h, z_h)


@compiled
def heading_in(velocity_l, x_h, z_h):
    """:func:`heading_angle` from the local horizontal axes ``x_h``, ``z_h``."""
    return math.atan2(-dot(velocity_l, z_h), dot(velocity_l, x_h))


@compiled
def velocity_frame_axes(velocity_l, position_l, earth_radius):
    """Unbanked wind axes in L: ``(x = v/|v|, y = up perpendicular to v, z = x cross y)``."""
    x_v = normalized(velocity_l)
    up = normalized(geocentric(position_l, earth_radius))
    return velocity_axes_about(x_v, up, dot(up, x_v))


@compiled
def velocity_axes_about(x_v, up, along):
    """Unbanked wind axes from the velocity direction ``x_v``, ``up`` and ``along = up . x_v``.

    ``y_v`` is ``up`` without its component along the velocity, normalised.
    """
    y_v = normalized((up[0] - along * x_v[0], up[1] - along * x_v[1],
                      up[2] - along * x_v[2]))
    return x_v, y_v, cross(x_v, y_v)


def bank_angle(c_lb, alpha, beta, velocity_l, position_l, earth_radius):
    """Velocity bank angle gamma_v [rad] of the wind y axis (lift) about the velocity."""
    _, y_v, z_v = velocity_frame_axes(velocity_l, position_l, earth_radius)
    return bank_about(c_lb, alpha, y_v, z_v)


@compiled
def lift_axis(c_lb, alpha):
    """The lift direction, body ``[sin a, cos a, 0]`` (W's y axis), in L."""
    sa, ca = math.sin(alpha), math.cos(alpha)
    return (c_lb[0][0] * sa + c_lb[0][1] * ca, c_lb[1][0] * sa + c_lb[1][1] * ca,
            c_lb[2][0] * sa + c_lb[2][1] * ca)


@compiled
def bank_about(c_lb, alpha, y_v, z_v):
    """:func:`bank_angle` from the unbanked wind axes ``y_v``, ``z_v``."""
    lift_l = lift_axis(c_lb, alpha)
    return math.atan2(dot(lift_l, z_v), dot(lift_l, y_v))


@compiled
def dcm_lb_from_aero_bank(alpha, beta, bank, velocity_l, position_l, earth_radius):
    """``C_LB`` of the attitude with aero angles (alpha, beta) and bank for a velocity.

    The banked wind frame is the unbanked one rotated by ``bank`` about the velocity
    (``y = cos(bank) y_v + sin(bank) z_v``); then ``C_LB = C_LW C_BW^T``.
    """
    x_v, y_v, z_v = velocity_frame_axes(velocity_l, position_l, earth_radius)
    cs, sn = math.cos(bank), math.sin(bank)
    y_w = (cs * y_v[0] + sn * z_v[0], cs * y_v[1] + sn * z_v[1], cs * y_v[2] + sn * z_v[2])
    z_w = (-sn * y_v[0] + cs * z_v[0], -sn * y_v[1] + cs * z_v[1],
           -sn * y_v[2] + cs * z_v[2])
    c_lw = ((x_v[0], y_w[0], z_w[0]), (x_v[1], y_w[1], z_w[1]), (x_v[2], y_w[2], z_w[2]))
    return mat_mul(c_lw, transpose(dcm_bw(alpha, beta)))


def attitude_from_aero_roll(alpha, beta, gamma, velocity_l):
    """Solve for ``C_BL`` with the given aero angles and Euler roll for a velocity direction.

    With ``C_BL = Rx(gamma) Ry(psi) Rz(phi)`` and ``v_B = C_BL v_L`` prescribed, the roll is
    known and ``Ry(psi) Rz(phi) u = w`` with ``u = v_L/|v_L|``, ``w = Rx(gamma)^T v_B/|v|``.
    Its y row, ``rho sin(delta - phi) = w_y`` (``u_xy = rho (cos delta, sin delta)``), has two
    roots for phi; each fixes psi. The root with ``|psi| <= pi/2`` is the Euler solution
    (the other one has ``|psi| > pi/2``), so pitch and yaw are unique.

    Returns
    -------
    tuple
        ``(c_bl, phi, psi)``.

    Raises
    ------
    ValueError
        If no attitude realises the request (``|w_y| > rho``: roll incompatible with the
        velocity direction).
    """
    u = unit(velocity_l, 'velocity_L')
    w = mat_vec(transpose(rot_x(gamma)), velocity_body_from_aero(1.0, alpha, beta))
    rho = math.hypot(u[0], u[1])
    if rho <= 0.0 or abs(w[1]) > rho * (1.0 + 1e-12):
        raise ValueError(
            f'no attitude with alpha={alpha!r}, beta={beta!r}, roll={gamma!r} rad '
            f'for the velocity direction {u!r}')
    delta = math.atan2(u[1], u[0])
    root = math.asin(clamp_unit(w[1] / rho))
    best = None
    for delta_minus_phi in (root, math.pi - root):
        phi = delta - delta_minus_phi
        p0 = rho * math.cos(delta_minus_phi)
        psi = math.atan2(w[2], w[0]) - math.atan2(u[2], p0)
        psi = unwrap_near(psi, 0.0)
        if best is None or abs(psi) < abs(best[1]):
            best = (unwrap_near(phi, 0.0), psi)
    phi, psi = best
    return dcm_bl_from_euler(phi, psi, gamma), phi, psi
