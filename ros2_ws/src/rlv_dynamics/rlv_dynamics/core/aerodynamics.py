"""Aerodynamic forces and moments of the RLV from tabulated coefficients (docs/plant.md sec. 5).

Executive summary
-----------------
Coefficient tables over (alpha [deg], Mach) are interpolated bilinearly; outside the grid the
inputs are clamped (alpha above the last row, 45 deg for HORUS-2B, holds that row; Mach is
clamped to the grid of each coefficient). Forces and moments are returned in the paper's body
frame (x forward, y up, z starboard), mapped from the table's conventional axes (x forward,
y right, z down):

.. math::

    F_B &= \\bar q S \\left[-C_D \\hat v_B + C_L (\\sin\\alpha, \\cos\\alpha, 0)
           + C_{Y\\beta}\\beta\\,(0, 0, 1)\\right] \\\\
    M_x &= \\bar q S b \\left[C_{l\\beta}\\beta + \\frac{b}{2V}(C_{lp}\\,\\omega_x
           - C_{lr}\\,\\omega_y)\\right] \\\\
    M_y &= -\\bar q S b \\left[C_{n\\beta}\\beta + \\frac{b}{2V}(C_{np}\\,\\omega_x
           - C_{nr}\\,\\omega_y)\\right] \\\\
    M_z &= \\bar q S c \\left[C_{m,\\rm eff}(\\alpha, M) + \\frac{c}{2V} C_{mq}\\,\\omega_z\\right]

(conventional p = wx, q = wz, r = -wy, yaw moment N = -My; lift along the wind y axis,
drag against the air velocity, side force along body z). These are the moment terms of
eq. (1), read as in docs/errata.md (the printed terms lack beta and garble the pitch
term), with c for the pitch channel.

``C_m,eff`` is the pitching moment the plant sees (``pitch_trim.mode`` of the vehicle file):
``schedule``: ``Cm(alpha, M) - (1 - f) Cm_trim(M)`` with ``Cm_trim`` = Cm on the trim
schedule ``alpha_trim(M)``, tabulated every 0.1 Mach and linear in Mach between (the
flaps trim the vehicle on the schedule; the fraction ``f`` of the trim moment is left
over); ``untrimmed``: ``Cm``; ``none``: 0.
"""
import bisect
import csv
import functools
import math
import os

from rlv_dynamics.core.vehicle import VehicleFileError

DEG = math.pi / 180.0
TRIM_TABLE_STEP = 0.1  # Mach, spacing of the trim-moment table


class CoefficientTable:
    """One coefficient on a rectangular (alpha [deg], Mach) grid, bilinear, clamped.

    Parameters
    ----------
    name : str
    alpha_deg, mach : sequence of float
        Strictly increasing grids.
    values : sequence of sequence of float
        ``values[i][j]`` at ``(alpha_deg[i], mach[j])``.
    """

    def __init__(self, name, alpha_deg, mach, values):
        self.name = name
        self.alpha_deg = tuple(float(a) for a in alpha_deg)
        self.mach = tuple(float(m) for m in mach)
        self.values = tuple(tuple(float(v) for v in row) for row in values)
        for grid, label in ((self.alpha_deg, 'alpha'), (self.mach, 'Mach')):
            if len(grid) < 2 or any(b <= a for a, b in zip(grid, grid[1:])):
                raise ValueError(f'coefficient {name}: {label} grid must be increasing')

    @property
    def grid(self):
        """``(alpha_deg, mach)`` grid tuples (a hashable key for shared weights)."""
        return self.alpha_deg, self.mach

    def value(self, alpha_deg, mach):
        """Bilinear value at (alpha [deg], Mach), inputs clamped to the grid."""
        i, fa = locate(self.alpha_deg, alpha_deg)
        j, fm = locate(self.mach, mach)
        return bilinear(self.values, i, fa, j, fm)


def locate(grid, x):
    """Cell index and fraction of ``x`` in an increasing grid, clamped to its ends."""
    if x <= grid[0]:
        return 0, 0.0
    if x >= grid[-1]:
        return len(grid) - 2, 1.0
    i = bisect.bisect_right(grid, x) - 1
    return i, (x - grid[i]) / (grid[i + 1] - grid[i])


def bilinear(values, i, fa, j, fm):
    """Bilinear interpolation in cell (i, j) with fractions (fa, fm)."""
    # Weighted form: exact node values at fractions 0 and 1.
    row0, row1 = values[i], values[i + 1]
    low = (1.0 - fm) * row0[j] + fm * row0[j + 1]
    high = (1.0 - fm) * row1[j] + fm * row1[j + 1]
    return (1.0 - fa) * low + fa * high


def load_coefficient_tables(path, names):
    """Read a long-format CSV (coefficient, alpha_deg, mach, value) into tables.

    The tables are immutable and kept per process, keyed by the file's path, modification
    time and size: a Monte Carlo campaign reads the same file once, not once per flight.

    Raises
    ------
    VehicleFileError
        Missing file, a required coefficient absent, or an incomplete grid.
    """
    if not os.path.isfile(path):
        raise VehicleFileError(f'aerodynamic table not found: {path}')
    info = os.stat(path)
    return dict(_read_coefficient_tables(os.path.abspath(path), info.st_mtime_ns, info.st_size,
                                         tuple(names)))


@functools.lru_cache(maxsize=8)
def _read_coefficient_tables(path, _mtime_ns, _size, names):
    points = {}
    with open(path, encoding='utf-8') as stream:
        reader = csv.DictReader(line for line in stream if not line.startswith('#'))
        missing = {'coefficient', 'alpha_deg', 'mach', 'value'} - set(reader.fieldnames or ())
        if missing:
            raise VehicleFileError(f'aerodynamic table {path}: missing columns {sorted(missing)}')
        for row in reader:
            points.setdefault(row['coefficient'], {})[
                (float(row['alpha_deg']), float(row['mach']))] = float(row['value'])
    tables = {}
    for name in names:
        if name not in points:
            raise VehicleFileError(f'aerodynamic table {path}: missing coefficient {name!r}')
        alphas = sorted({a for a, _ in points[name]})
        machs = sorted({m for _, m in points[name]})
        try:
            values = [[points[name][(a, m)] for m in machs] for a in alphas]
        except KeyError as err:
            raise VehicleFileError(f'aerodynamic table {path}: coefficient {name} has no value '
                                   f'at (alpha_deg, mach) = {err.args[0]}') from None
        tables[name] = CoefficientTable(name, alphas, machs, values)
    return tables


def interp1(grid, values, x):
    """Piecewise-linear interpolation, clamped at the ends."""
    i, f = locate(grid, x)
    return (1.0 - f) * values[i] + f * values[i + 1]


def merged_node_table(tables, extra_mach=()):
    """Resample tables onto the union of their grids; node values are tuples.

    Exact: on the union grid the bilinear interpolant of the resampled nodes equals each
    original (clamped) bilinear interpolant, because every original cell is split only along
    lines where the original is linear. Used by the plant's fast derivative: one cell search
    serves every coefficient. ``extra_mach`` adds Mach nodes (the trim schedule's).

    Returns
    -------
    tuple
        ``(alpha_grid, mach_grid, nodes)`` with ``nodes[i][j]`` the tuple of the tables'
        values at ``(alpha_grid[i], mach_grid[j])``.
    """
    return _merged_nodes(tuple(tables), tuple(extra_mach))


@functools.lru_cache(maxsize=8)
def _merged_nodes(tables, extra_mach):
    # Keyed by the (immutable, cached) table objects themselves and the extra nodes.
    alpha_grid = tuple(sorted({a for t in tables for a in t.alpha_deg}))
    mach_grid = tuple(sorted({m for t in tables for m in t.mach} | set(extra_mach)))
    nodes = tuple(tuple(tuple(t.value(a, m) for t in tables) for m in mach_grid)
                  for a in alpha_grid)
    return alpha_grid, mach_grid, nodes


class AeroModel:
    """Aerodynamic forces and moments in the paper's body frame.

    Parameters
    ----------
    vehicle : rlv_dynamics.core.vehicle.VehicleData
    scales : dict, optional
        Uncertainty factors ``cl, cd, cy, roll, pitch, yaw, damping`` (default 1).
    """

    ROLE_ORDER = ('lift', 'drag', 'pitch_moment', 'side_force_beta', 'roll_moment_beta',
                  'yaw_moment_beta')

    def __init__(self, vehicle, scales=None):
        self.vehicle = vehicle
        names = [vehicle.coefficient_names[role] for role in self.ROLE_ORDER]
        tables = load_coefficient_tables(vehicle.aero_table_path, names)
        self.tables = {role: tables[name] for role, name in zip(self.ROLE_ORDER, names)}
        scales = dict(scales or {})
        unknown = set(scales) - {'cl', 'cd', 'cy', 'roll', 'pitch', 'yaw', 'damping'}
        if unknown:
            raise ValueError(f'unknown aerodynamic scale factors {sorted(unknown)}')
        self.scales = {k: float(scales.get(k, 1.0))
                       for k in ('cl', 'cd', 'cy', 'roll', 'pitch', 'yaw', 'damping')}
        self._build_fast_path()

    def _build_fast_path(self):
        # Group the coefficients by grid so that each grid's weights are computed once.
        groups = {}
        for k, role in enumerate(self.ROLE_ORDER):
            table = self.tables[role]
            groups.setdefault(table.grid, []).append((k, table.values))
        self._groups = tuple((grid[0], grid[1], tuple(members))
                             for grid, members in groups.items())
        v = self.vehicle
        self._qs = v.reference_area
        self._beta_unit = 1.0 / DEG if v.beta_per_degree else 1.0
        self._mode = v.pitch_trim_mode
        self._trim_keep = 1.0 - v.untrimmed_fraction
        self._trim_grid = tuple(v.trim_mach)
        self._trim_alpha_deg = tuple(a / DEG for a in v.trim_alpha)
        # Trim moment table: Cm on the trim schedule at the Mach nodes of the Cm table, of
        # the schedule and every TRIM_TABLE_STEP in the schedule's range, linear in Mach in
        # between (a flap trim table; docs/plant.md sec. 5).
        cm_table = self.tables['pitch_moment']
        if self._mode == 'schedule':
            lo, hi = self._trim_grid[0], self._trim_grid[-1]
            fine = {round(lo + k * TRIM_TABLE_STEP, 9)
                    for k in range(int((hi - lo) / TRIM_TABLE_STEP) + 1)}
            self.trim_mach_nodes = tuple(sorted(set(cm_table.mach) | set(self._trim_grid)
                                                | fine))
            self.trim_cm_nodes = tuple(
                cm_table.value(interp1(self._trim_grid, self._trim_alpha_deg, m), m)
                for m in self.trim_mach_nodes)
        else:
            self.trim_mach_nodes, self.trim_cm_nodes = (), ()

    def coefficients(self, alpha, mach):
        """Table coefficients ``(CL, CD, Cm, CY_beta, Cl_beta, Cn_beta)`` at alpha [rad], Mach.

        The *_beta entries are per unit of the table's sideslip (degrees for HORUS-2B).
        """
        alpha_deg = alpha / DEG
        out = [0.0] * 6
        for alpha_grid, mach_grid, members in self._groups:
            i, fa = locate(alpha_grid, alpha_deg)
            j, fm = locate(mach_grid, mach)
            for k, values in members:
                out[k] = bilinear(values, i, fa, j, fm)
        return tuple(out)

    def trim_moment(self, mach):
        """Pitching-moment coefficient of the trim schedule, ``Cm(alpha_trim(M), M)``.

        Tabulated at the Mach nodes of the Cm table and of the schedule (exact there) and
        linear in Mach in between (schedule mode only).
        """
        return interp1(self.trim_mach_nodes, self.trim_cm_nodes, mach)

    def trim_alpha(self, mach):
        """Trim angle of attack [rad] of the flap schedule at ``mach`` (schedule mode)."""
        return interp1(self._trim_grid, self._trim_alpha_deg, mach) * DEG

    def pitch_coefficient(self, alpha, mach, cm_table=None):
        """``C_m,eff``: the static pitching-moment coefficient the plant applies."""
        if self._mode == 'none':
            return 0.0
        cm = self.tables['pitch_moment'].value(alpha / DEG, mach) if cm_table is None \
            else cm_table
        if self._mode == 'untrimmed':
            return cm
        return cm - self._trim_keep * self.trim_moment(mach)

    def forces_moments(self, alpha, beta, mach, qbar, speed, omega):
        """Force [N] and moment [N m] in the body frame (x fwd, y up, z starboard).

        Parameters
        ----------
        alpha, beta : float
            Aerodynamic angles [rad].
        mach, qbar, speed : float
            Mach number, dynamic pressure [Pa], airspeed [m/s].
        omega : sequence of 3 float
            Body rates (wx, wy, wz) [rad/s].

        Returns
        -------
        tuple
            ``(Fx, Fy, Fz, Mx, My, Mz)``.
        """
        cl, cd, cm, cy_b, cl_b, cn_b = self.coefficients(alpha, mach)
        sc = self.scales
        cm_eff = self.pitch_coefficient(alpha, mach, cm)
        v = self.vehicle
        sa, ca = math.sin(alpha), math.cos(alpha)
        sb, cb = math.sin(beta), math.cos(beta)
        beta_u = beta * self._beta_unit
        qs = qbar * v.reference_area
        lift = qs * cl * sc['cl']
        drag = qs * cd * sc['cd']
        side = qs * cy_b * beta_u * sc['cy']
        fx = -drag * ca * cb + lift * sa
        fy = drag * sa * cb + lift * ca
        fz = -drag * sb + side
        wx, wy, wz = omega
        damp = v.damping
        kb = v.span / (2.0 * speed) * sc['damping']
        kc = v.chord / (2.0 * speed) * sc['damping']
        # conventional p = wx, r = -wy; yaw moment N (nose right) = -My
        roll = cl_b * beta_u + kb * (damp['Clp'] * wx - damp['Clr'] * wy)
        yaw = cn_b * beta_u + kb * (damp['Cnp'] * wx - damp['Cnr'] * wy)
        mx = qs * v.span * sc['roll'] * roll
        my = -qs * v.span * sc['yaw'] * yaw
        mz = qs * v.chord * (sc['pitch'] * cm_eff + kc * damp['Cmq'] * wz)
        return fx, fy, fz, mx, my, mz
