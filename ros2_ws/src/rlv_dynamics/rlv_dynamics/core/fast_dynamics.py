"""The plant's state derivative as one closure of plain ``math`` on scalars (docs/plant.md 10).

The same model as ``rigid_body`` + ``atmosphere`` + ``aerodynamics.AeroModel`` +
``disturbance``, written for speed: every constant is bound in the closure, the US76 table
lookup and the coefficient interpolation are inlined, and all coefficients share one cell
search on the merged grid (``aerodynamics.merged_node_table``, exact). NumPy calls on
3-vectors cost ~1 us each; this derivative costs a few us. ``tests/test_plant.py`` checks it
against the readable modules to round-off.

State ``s`` (13 floats): ``r_L (3), v_L (3), q_LB (w, x, y, z), omega_B (wx, wy, wz)``.
"""
import bisect
import math

from rlv_dynamics.core.aerodynamics import AeroModel, merged_node_table

RAD2DEG = 180.0 / math.pi


class OutOfAtmosphere(ValueError):
    """Raised by the derivative when the altitude leaves the atmosphere model's range."""


def make_derivative(aero, atmosphere, disturbance, inertia, mass, mu, earth_radius,
                    aero_enabled=True):
    """Build ``f(t, s, torque) -> ds/dt`` (13-tuple) for the given model parts.

    Parameters
    ----------
    aero : AeroModel
    atmosphere : US76Atmosphere
    disturbance : SinusoidalDisturbance
    inertia : tuple of 3 float
        Diagonal J of the truth model [kg m^2].
    mass, mu, earth_radius : float
        [kg], [m^3/s^2] (0 disables gravity), [m].
    aero_enabled : bool
        False: no aerodynamic force or moment (ballistic / torque-free tests).
    """
    tables = [aero.tables[role] for role in AeroModel.ROLE_ORDER]
    trim_mode = aero.vehicle.pitch_trim_mode
    alpha_grid, mach_grid, nodes = merged_node_table(tables, aero.trim_mach_nodes)
    # Node tuples: (CL, CD, Cm_eff-part, CY_beta, Cl_beta, Cn_beta); the trim moment (a
    # function of Mach only, linear between these nodes) is folded into the Cm entry.
    keep = 1.0 - aero.vehicle.untrimmed_fraction
    nodes = tuple(tuple(_fold_trim(node, trim_mode, keep, aero, mach)
                        for node, mach in zip(row, mach_grid)) for row in nodes)
    alpha_lo, alpha_hi = alpha_grid[0], alpha_grid[-1]
    mach_lo, mach_hi = mach_grid[0], mach_grid[-1]
    last_cell_a, last_cell_m = len(alpha_grid) - 2, len(mach_grid) - 2
    step_a = alpha_grid[1] - alpha_grid[0]
    uniform_alpha = all(abs(a - (alpha_lo + k * step_a)) <= 1e-9 * max(1.0, abs(a))
                        for k, a in enumerate(alpha_grid))
    inv_step_a = 1.0 / step_a
    vehicle = aero.vehicle
    sc = aero.scales
    ref_area = vehicle.reference_area
    span, chord = vehicle.span, vehicle.chord
    beta_unit = RAD2DEG if vehicle.beta_per_degree else 1.0
    clp, clr, cnp, cnr, cmq = (vehicle.damping[k] for k in ('Clp', 'Clr', 'Cnp', 'Cnr', 'Cmq'))
    sc_cl, sc_cd, sc_cy = sc['cl'], sc['cd'], sc['cy']
    k_roll = span * sc['roll']
    k_yaw = -span * sc['yaw']
    k_pitch = chord * sc['pitch']
    damp_b = 0.5 * span * sc['damping']
    damp_c = 0.5 * chord * chord * sc['damping'] * cmq
    ln_rho, sound_tab = atmosphere._ln_rho, atmosphere._sound
    inv_h_step = 1.0 / atmosphere._step
    last_row = atmosphere._last
    outside = atmosphere._outside
    dist_on = disturbance.enabled
    (ax0, ay0, az0), (fx0, fy0, fz0), (px0, py0, pz0), (bx0, by0, bz0) = (
        disturbance.amplitude, disturbance.angular_frequency, disturbance.phase,
        disturbance.bias)
    jx, jy, jz = inertia
    inv_m = 1.0 / mass
    re = earth_radius
    sin, cos, sqrt, atan2, asin, exp = math.sin, math.cos, math.sqrt, math.atan2, math.asin, \
        math.exp
    bisect_right = bisect.bisect_right

    def derivative(t, s, mc):
        rx, ry, rz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz = s
        # C_LB of q_LB (body -> launch).
        xx, yy, zz = qx * qx, qy * qy, qz * qz
        xy, xz, yz = qx * qy, qx * qz, qy * qz
        wqx, wqy, wqz = qw * qx, qw * qy, qw * qz
        c00, c01, c02 = 1.0 - 2.0 * (yy + zz), 2.0 * (xy - wqz), 2.0 * (xz + wqy)
        c10, c11, c12 = 2.0 * (xy + wqz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wqx)
        c20, c21, c22 = 2.0 * (xz - wqy), 2.0 * (yz + wqx), 1.0 - 2.0 * (xx + yy)
        ycen = ry + re
        r2 = rx * rx + ycen * ycen + rz * rz
        r = sqrt(r2)
        kg = -mu / (r2 * r)
        ax, ay, az = kg * rx, kg * ycen, kg * rz
        mx, my, mz = mc
        if aero_enabled:
            # US76 (inlined table lookup; outside the table: extrapolation or error).
            altitude = r - re
            x = altitude * inv_h_step
            k = int(x)
            if 0 <= k < last_row and altitude >= 0.0:
                f = x - k
                lr0 = ln_rho[k]
                rho = exp(lr0 + f * (ln_rho[k + 1] - lr0))
                a0 = sound_tab[k]
                sound = a0 + f * (sound_tab[k + 1] - a0)
            else:
                try:
                    rho, sound = outside(altitude)
                except ValueError as err:
                    raise OutOfAtmosphere(str(err)) from None
            # Body-frame air velocity v_B = C_LB^T v_L (no wind) and the aero angles.
            ub = c00 * vx + c10 * vy + c20 * vz
            vb = c01 * vx + c11 * vy + c21 * vz
            wb = c02 * vx + c12 * vy + c22 * vz
            speed = sqrt(vx * vx + vy * vy + vz * vz)
            alpha = atan2(-vb, ub)
            sin_beta = wb / speed
            beta = asin(1.0 if sin_beta > 1.0 else -1.0 if sin_beta < -1.0 else sin_beta)
            mach = speed / sound
            qs = 0.5 * rho * speed * speed * ref_area
            # Shared bilinear weights on the merged (alpha [deg], Mach) grid, clamped.
            ad = alpha * RAD2DEG
            if ad <= alpha_lo:
                i, fa = 0, 0.0
            elif ad >= alpha_hi:
                i, fa = last_cell_a, 1.0
            else:
                if uniform_alpha:
                    i = int((ad - alpha_lo) * inv_step_a)
                    if i > last_cell_a:
                        i = last_cell_a
                else:
                    i = bisect_right(alpha_grid, ad) - 1
                fa = (ad - alpha_grid[i]) / (alpha_grid[i + 1] - alpha_grid[i])
            if mach <= mach_lo:
                j, fm = 0, 0.0
            elif mach >= mach_hi:
                j, fm = last_cell_m, 1.0
            else:
                j = bisect_right(mach_grid, mach) - 1
                fm = (mach - mach_grid[j]) / (mach_grid[j + 1] - mach_grid[j])
            row0, row1 = nodes[i], nodes[i + 1]
            p00, p01, p10, p11 = row0[j], row0[j + 1], row1[j], row1[j + 1]
            w11 = fa * fm
            w10, w01 = fa - w11, fm - w11
            w00 = 1.0 - fa - fm + w11
            cl = w00 * p00[0] + w01 * p01[0] + w10 * p10[0] + w11 * p11[0]
            cd = w00 * p00[1] + w01 * p01[1] + w10 * p10[1] + w11 * p11[1]
            cm = w00 * p00[2] + w01 * p01[2] + w10 * p10[2] + w11 * p11[2]
            cy_b = w00 * p00[3] + w01 * p01[3] + w10 * p10[3] + w11 * p11[3]
            cl_b = w00 * p00[4] + w01 * p01[4] + w10 * p10[4] + w11 * p11[4]
            cn_b = w00 * p00[5] + w01 * p01[5] + w10 * p10[5] + w11 * p11[5]
            sa, ca, sb = sin(alpha), cos(alpha), sin_beta
            cb = cos(beta)
            beta_u = beta * beta_unit
            lift = qs * cl * sc_cl
            drag = qs * cd * sc_cd
            fx = -drag * ca * cb + lift * sa
            fy = drag * sa * cb + lift * ca
            fz = -drag * sb + qs * cy_b * beta_u * sc_cy
            inv_2v = 1.0 / speed
            kb = damp_b * inv_2v
            mx += qs * k_roll * (cl_b * beta_u + kb * (clp * wx - clr * wy))
            my += qs * k_yaw * (cn_b * beta_u + kb * (cnp * wx - cnr * wy))
            mz += qs * (k_pitch * cm + damp_c * inv_2v * wz)
            ax += (c00 * fx + c01 * fy + c02 * fz) * inv_m
            ay += (c10 * fx + c11 * fy + c12 * fz) * inv_m
            az += (c20 * fx + c21 * fy + c22 * fz) * inv_m
        if dist_on:
            mx += bx0 + ax0 * sin(fx0 * t + px0)
            my += by0 + ay0 * sin(fy0 * t + py0)
            mz += bz0 + az0 * sin(fz0 * t + pz0)
        return (vx, vy, vz, ax, ay, az,
                0.5 * (-qx * wx - qy * wy - qz * wz),
                0.5 * (qw * wx + qy * wz - qz * wy),
                0.5 * (qw * wy - qx * wz + qz * wx),
                0.5 * (qw * wz + qx * wy - qy * wx),
                (mx - (jz - jy) * wy * wz) / jx,
                (my - (jx - jz) * wz * wx) / jy,
                (mz - (jy - jx) * wx * wy) / jz)

    return derivative


def _fold_trim(node, trim_mode, keep, aero, mach):
    # Cm entry of a node becomes the static Cm the plant applies (C_m,eff of aerodynamics).
    cl, cd, cm, cy_b, cl_b, cn_b = node
    if trim_mode == 'schedule':
        cm = cm - keep * aero.trim_moment(mach)
    elif trim_mode == 'none':
        cm = 0.0
    return cl, cd, cm, cy_b, cl_b, cn_b
