"""6-DOF truth model of the RLV in re-entry (docs/plant.md).

Executive summary
-----------------
A rigid body over a spherical, non-rotating Earth (inverse-square gravity), US76 atmosphere,
tabulated aerodynamics (HORUS-2B by default), an external disturbance torque and a per-axis
actuator torque limit, integrated in the inertial launch frame L with fixed-step RK4 (the
control torque held over the step). State (13 scalars): ``r_L, v_L, q_LB (w, x, y, z),
omega_B = (wx roll, wy yaw, wz pitch)``. Every angle is derived from the state, so the plant
does not depend on the control-oriented model (COM) of eq. (3); the COM's lumped terms get a
true value:

.. math::

    \\Delta f_{true} = \\dot\\Omega - R\\,\\omega, \\qquad
    \\Delta d_{true} = \\dot\\omega - J_0^{-1}\\Phi J_0\\,\\omega - J_0^{-1} M

with ``dOmega/dt`` computed analytically from the state derivative (eq. (3)).

Usage
-----
>>> config = PlantConfig.from_params(params)   # flat rlv_plant block, defaults for all
>>> plant = RLVPlant(config); plant.reset()
>>> out = plant.outputs()
>>> df_true, dd_true = plant.truth_lumped_terms(torque)
>>> plant.step(torque, dt)

Parameters (keys of the ``rlv_plant`` block) are listed in ``PARAMETER_DEFAULTS`` and in
docs/plant.md sec. 9.
"""
import dataclasses
import math

import numpy as np
from rlv_common.core.params import ParamFileError

from rlv_dynamics.core import frames
from rlv_dynamics.core.aerodynamics import AeroModel
from rlv_dynamics.core.atmosphere import AtmosphereRangeError, US76Atmosphere
from rlv_dynamics.core.disturbance import SinusoidalDisturbance
from rlv_dynamics.core.fast_dynamics import make_derivative, OutOfAtmosphere
from rlv_dynamics.core.vehicle import load_vehicle, VehicleFileError  # noqa: F401 (re-export)

DEG = math.pi / 180.0
TWO_PI = 2.0 * math.pi

# Flat parameter keys of the rlv_plant block with their defaults (docs/plant.md sec. 9).
PARAMETER_DEFAULTS = {
    'vehicle_file': '',                      # '' = packaged data/horus2b.yaml
    'dt': 0.01,                              # s, nominal step
    'torque_limit': [5.0e5, 5.0e5, 5.0e5],   # N m per body axis (x roll, y yaw, z pitch)
    'initial.altitude': 70000.0,             # m
    'initial.speed': 5941.0,                 # m/s (Mach 20 at 70 km)
    'initial.flight_path_angle_deg': -0.5,   # deg
    'initial.heading_deg': 180.0,            # deg, 180 = back along -x_L to the launch site
    'initial.downrange': 1.6e6,              # m, great-circle distance along +x_L
    'initial.crossrange': 0.0,               # m, great-circle distance towards +z_L
    'initial.attitude_deg': [51.2452, -2.0498, 180.0],  # alpha, beta, Euler roll (paper)
    'initial.angular_velocity_deg_s': [0.0, 0.0, 0.0],  # wx, wy, wz (paper)
    'earth.radius': 6371000.0,               # m, mean radius
    'earth.mu': 3.986004418e14,              # m^3/s^2
    'earth.gravity': True,
    'aero.enabled': True,
    'aero.pitch_trim_mode': '',              # '' = vehicle file; schedule|untrimmed|none
    'aero.untrimmed_fraction': -1.0,         # < 0 = vehicle file
    'atmosphere.extrapolation_ceiling': 100000.0,  # m
    'atmosphere.density_scale': 1.0,         # rho = rho_US76 * scale (1 = the table itself)
    'uncertainty.inertia_scale': [1.0, 1.0, 1.0],  # J = J0 * scale (the COM keeps J0)
    'uncertainty.mass_scale': 1.0,
    'uncertainty.cl_scale': 1.0,
    'uncertainty.cd_scale': 1.0,
    'uncertainty.cy_scale': 1.0,
    'uncertainty.roll_moment_scale': 1.0,
    'uncertainty.yaw_moment_scale': 1.0,
    'uncertainty.pitch_moment_scale': 1.0,
    'uncertainty.damping_scale': 1.0,
    'disturbance.enabled': True,
    'disturbance.amplitude': [1.0e4, 2.0e4, 2.0e4],        # N m
    'disturbance.angular_frequency': [0.5, 0.3, 0.4],      # rad/s
    'disturbance.phase': [0.0, 0.5, 1.0],                  # rad
    'disturbance.bias': [0.0, 0.0, 0.0],                   # N m
}
_NAMESPACES = ('initial.', 'earth.', 'aero.', 'atmosphere.', 'uncertainty.', 'disturbance.')


class PlantError(ValueError):
    """Bad input to the plant or a state the model cannot continue from (named in the message)."""


def _as_triple(value, key, positive=False):
    try:
        values = tuple(float(v) for v in value)
    except TypeError:
        raise ParamFileError(f'rlv_plant.{key} must be a list of 3 numbers, got {value!r}') \
            from None
    if len(values) != 3 or not all(math.isfinite(v) for v in values) \
            or (positive and min(values) <= 0.0):
        kind = 'positive ' if positive else ''
        raise ParamFileError(f'rlv_plant.{key} must be 3 {kind}finite numbers, got {value!r}')
    return values


def _as_float(value, key, positive=False):
    if isinstance(value, str):
        # PyYAML reads '5.0e5' (no exponent sign) as a string.
        try:
            value = float(value)
        except ValueError:
            pass
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or (positive and value <= 0.0):
        kind = 'a positive' if positive else 'a finite'
        raise ParamFileError(f'rlv_plant.{key} must be {kind} number, got {value!r}')
    return float(value)


@dataclasses.dataclass(frozen=True)
class PlantConfig:
    """Configuration of the truth model (SI units, radians); build with ``from_params``."""

    vehicle_file: str = ''
    dt: float = 0.01
    torque_limit: tuple = (5.0e5, 5.0e5, 5.0e5)
    initial_altitude: float = 70000.0
    initial_speed: float = 5941.0
    initial_flight_path_angle: float = -0.5 * DEG
    initial_heading: float = math.pi
    initial_downrange: float = 1.6e6
    initial_crossrange: float = 0.0
    initial_attitude: tuple = (51.2452 * DEG, -2.0498 * DEG, math.pi)
    initial_angular_velocity: tuple = (0.0, 0.0, 0.0)
    earth_radius: float = 6371000.0
    earth_mu: float = 3.986004418e14
    gravity: bool = True
    aero_enabled: bool = True
    pitch_trim_mode: str = ''
    untrimmed_fraction: float = -1.0
    extrapolation_ceiling: float = 100000.0
    density_scale: float = 1.0
    inertia_scale: tuple = (1.0, 1.0, 1.0)
    mass_scale: float = 1.0
    aero_scales: tuple = (('cl', 1.0), ('cd', 1.0), ('cy', 1.0), ('roll', 1.0),
                          ('yaw', 1.0), ('pitch', 1.0), ('damping', 1.0))
    disturbance: SinusoidalDisturbance = SinusoidalDisturbance()

    @classmethod
    def from_params(cls, params=None):
        """Build from the flat ``rlv_plant`` parameter block (missing keys take defaults).

        Keys outside the plant's namespaces (e.g. ``use_sim_time`` or node-only keys) are
        ignored; an unknown key inside them (a typo) raises ``ParamFileError``.
        """
        params = dict(params or {})
        unknown = [k for k in params if k.startswith(_NAMESPACES)
                   and k not in PARAMETER_DEFAULTS]
        if unknown:
            raise ParamFileError(f'unknown rlv_plant parameters: {sorted(unknown)}')
        p = {**PARAMETER_DEFAULTS, **params}
        trim_mode = str(p['aero.pitch_trim_mode'])
        if trim_mode not in ('', 'schedule', 'untrimmed', 'none'):
            raise ParamFileError(f'rlv_plant.aero.pitch_trim_mode must be schedule, untrimmed '
                                 f'or none, got {trim_mode!r}')
        scale_keys = (('cl', 'cl_scale'), ('cd', 'cd_scale'), ('cy', 'cy_scale'),
                      ('roll', 'roll_moment_scale'), ('yaw', 'yaw_moment_scale'),
                      ('pitch', 'pitch_moment_scale'), ('damping', 'damping_scale'))
        disturbance = SinusoidalDisturbance(
            enabled=bool(p['disturbance.enabled']),
            amplitude=_as_triple(p['disturbance.amplitude'], 'disturbance.amplitude'),
            angular_frequency=_as_triple(p['disturbance.angular_frequency'],
                                         'disturbance.angular_frequency'),
            phase=_as_triple(p['disturbance.phase'], 'disturbance.phase'),
            bias=_as_triple(p['disturbance.bias'], 'disturbance.bias'))
        attitude = _as_triple(p['initial.attitude_deg'], 'initial.attitude_deg')
        rates = _as_triple(p['initial.angular_velocity_deg_s'],
                           'initial.angular_velocity_deg_s')
        return cls(
            vehicle_file=str(p['vehicle_file'] or ''),
            dt=_as_float(p['dt'], 'dt', positive=True),
            torque_limit=_as_triple(p['torque_limit'], 'torque_limit', positive=True),
            initial_altitude=_as_float(p['initial.altitude'], 'initial.altitude'),
            initial_speed=_as_float(p['initial.speed'], 'initial.speed', positive=True),
            initial_flight_path_angle=_as_float(p['initial.flight_path_angle_deg'],
                                                'initial.flight_path_angle_deg') * DEG,
            initial_heading=_as_float(p['initial.heading_deg'], 'initial.heading_deg') * DEG,
            initial_downrange=_as_float(p['initial.downrange'], 'initial.downrange'),
            initial_crossrange=_as_float(p['initial.crossrange'], 'initial.crossrange'),
            initial_attitude=tuple(a * DEG for a in attitude),
            initial_angular_velocity=tuple(w * DEG for w in rates),
            earth_radius=_as_float(p['earth.radius'], 'earth.radius', positive=True),
            earth_mu=_as_float(p['earth.mu'], 'earth.mu', positive=True),
            gravity=bool(p['earth.gravity']),
            aero_enabled=bool(p['aero.enabled']),
            pitch_trim_mode=trim_mode,
            untrimmed_fraction=_as_float(p['aero.untrimmed_fraction'],
                                         'aero.untrimmed_fraction'),
            extrapolation_ceiling=_as_float(p['atmosphere.extrapolation_ceiling'],
                                            'atmosphere.extrapolation_ceiling'),
            density_scale=_as_float(p['atmosphere.density_scale'], 'atmosphere.density_scale',
                                    positive=True),
            inertia_scale=_as_triple(p['uncertainty.inertia_scale'],
                                     'uncertainty.inertia_scale', positive=True),
            mass_scale=_as_float(p['uncertainty.mass_scale'], 'uncertainty.mass_scale',
                                 positive=True),
            aero_scales=tuple((name, _as_float(p['uncertainty.' + key], 'uncertainty.' + key))
                              for name, key in scale_keys),
            disturbance=disturbance)


@dataclasses.dataclass(frozen=True)
class PlantOutputs:
    """Everything the plant publishes for one step (SI units, radians, float64).

    Attributes
    ----------
    step : int
    time : float
        [s]
    attitude : ndarray (3,)
        Omega = (alpha, beta, gamma): angle of attack, sideslip, Euler roll (continuous,
        unwrapped from the initial roll).
    angular_velocity : ndarray (3,)
        (wx roll, wy yaw, wz pitch) [rad/s], body frame.
    euler_angles : ndarray (3,)
        (pitch phi, yaw psi, roll gamma); phi and gamma are unwrapped (continuous).
    position_L, velocity_L : ndarray (3,)
        Launch frame [m], [m/s].
    velocity_B : ndarray (3,)
        Body-frame velocity [m/s].
    orientation_q_LB : ndarray (4,)
        (w, x, y, z), rotates body vectors into L.
    mach, dynamic_pressure, altitude, speed : float
        [-], [Pa], [m], [m/s].
    flight_path_angle, heading, bank_angle : float
        theta w.r.t. the local horizontal, heading (pi = towards the launch site along -x_L),
        velocity bank gamma_v [rad].
    """

    step: int
    time: float
    attitude: np.ndarray
    angular_velocity: np.ndarray
    euler_angles: np.ndarray
    position_L: np.ndarray
    velocity_L: np.ndarray
    velocity_B: np.ndarray
    orientation_q_LB: np.ndarray
    mach: float
    dynamic_pressure: float
    altitude: float
    speed: float
    flight_path_angle: float
    heading: float
    bank_angle: float


class RLVPlant:
    """The 6-DOF truth model; see the module docstring for the API.

    Parameters
    ----------
    config : PlantConfig, optional
        Default ``PlantConfig()`` (the packaged HORUS-2B vehicle, paper initial attitude).
    """

    def __init__(self, config=None):
        self.config = config if config is not None else PlantConfig()
        c = self.config
        self.vehicle = load_vehicle(c.vehicle_file or None)
        if c.pitch_trim_mode or c.untrimmed_fraction >= 0.0:
            self.vehicle = dataclasses.replace(
                self.vehicle,
                pitch_trim_mode=c.pitch_trim_mode or self.vehicle.pitch_trim_mode,
                untrimmed_fraction=(c.untrimmed_fraction if c.untrimmed_fraction >= 0.0
                                    else self.vehicle.untrimmed_fraction))
            if self.vehicle.pitch_trim_mode == 'schedule' and not self.vehicle.trim_mach:
                raise VehicleFileError(f'vehicle file {self.vehicle.path}: pitch trim mode '
                                       'schedule needs pitch_trim.mach and alpha_deg')
        self.aero = AeroModel(self.vehicle, dict(c.aero_scales))
        self.atmosphere = US76Atmosphere(extrapolation_ceiling=c.extrapolation_ceiling,
                                         density_scale=c.density_scale)
        self.inertia_nominal = tuple(self.vehicle.inertia)           # J0 (the COM's)
        self.inertia = tuple(j * s for j, s in zip(self.inertia_nominal, c.inertia_scale))
        self.mass = self.vehicle.mass * c.mass_scale
        self.torque_limit = np.array(c.torque_limit, dtype=float)
        self._limit = tuple(c.torque_limit)
        self._mu = c.earth_mu if c.gravity else 0.0
        self._re = c.earth_radius
        self._f = make_derivative(self.aero, self.atmosphere, c.disturbance, self.inertia,
                                  self.mass, self._mu, self._re, c.aero_enabled)
        self.reset()

    # ------------------------------------------------------------------ state handling
    def reset(self):
        """Set the initial conditions of the configuration (step 0)."""
        position, velocity, q_lb = initial_state(self.config)
        self._state = (*position, *velocity, *q_lb, *self.config.initial_angular_velocity)
        self.step_index = 0
        self._time = 0.0
        self._dt_uniform = None
        self._applied = (0.0, 0.0, 0.0)
        self._k1_cache = None
        self._phi_ref = None
        self._gamma_ref = self.config.initial_attitude[2]
        self._outputs = None
        self._unwrap_euler()
        return self.outputs()

    @property
    def state(self):
        """The 13 state scalars ``(r_L, v_L, q_LB, omega_B)`` as an ndarray (a copy)."""
        return np.array(self._state)

    @property
    def time(self):
        """Simulated time of the current step [s]."""
        return self._time

    def set_attitude(self, orientation_q_lb, angular_velocity=(0.0, 0.0, 0.0)):
        """Overwrite the attitude and body rates (perfect-tracking checks, tests).

        The quaternion is normalised; position, velocity, step and time are kept.
        """
        q = np.asarray(orientation_q_lb, dtype=float).reshape(4)
        w = np.asarray(angular_velocity, dtype=float).reshape(3)
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(w)) and np.linalg.norm(q) > 0):
            raise PlantError(f'set_attitude needs a finite non-zero quaternion and finite '
                             f'rates, got {q.tolist()!r}, {w.tolist()!r}')
        q = q / np.linalg.norm(q)
        self._state = (*self._state[0:6], *q.tolist(), *w.tolist())
        self._outputs = None
        self._k1_cache = None
        self._unwrap_euler()

    def is_finite(self):
        """True when every state scalar is finite."""
        return all(math.isfinite(v) for v in self._state)

    def clamp_torque(self, torque):
        """The torque the actuators apply: ``torque`` clipped to +-torque_limit per axis.

        Returns a 3-tuple of floats [N m].

        Raises
        ------
        PlantError
            If ``torque`` is not 3 finite numbers.
        """
        try:
            m0, m1, m2 = torque
            m0, m1, m2 = float(m0), float(m1), float(m2)
        except (TypeError, ValueError):
            raise PlantError(f'torque must be 3 numbers [N m], got {torque!r}') from None
        if not (math.isfinite(m0) and math.isfinite(m1) and math.isfinite(m2)):
            raise PlantError(f'torque command is not finite: {[m0, m1, m2]!r} N m')
        lx, ly, lz = self._limit
        return (lx if m0 > lx else -lx if m0 < -lx else m0,
                ly if m1 > ly else -ly if m1 < -ly else m1,
                lz if m2 > lz else -lz if m2 < -lz else m2)

    # ------------------------------------------------------------------ dynamics
    def _derivative(self, t, s, mc):
        """Time derivative of the 13-scalar state for the applied control torque ``mc``."""
        try:
            return self._f(t, s, mc)
        except OutOfAtmosphere as err:
            raise PlantError(f'step {self.step_index} (t = {t:.3f} s): {err}') from None

    def _first_stage(self, mc):
        # k1 of RK4 = the derivative at the current step; truth_lumped_terms computes the
        # same value, so it is cached per (step, torque).
        key = (self.step_index, mc)
        if self._k1_cache is not None and self._k1_cache[0] == key:
            return self._k1_cache[1]
        k1 = self._derivative(self._time, self._state, mc)
        self._k1_cache = (key, k1)
        return k1

    def step(self, torque, dt):
        """Advance one step of ``dt`` [s] with RK4, the clamped ``torque`` held constant.

        Raises
        ------
        PlantError
            Non-finite torque or dt, or a state that leaves the model's validity (altitude
            outside the atmosphere, NaN).
        """
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0.0):
            raise PlantError(f'dt must be a positive finite number of seconds, got {dt!r}')
        mc = self.clamp_torque(torque)
        s, t, f = self._state, self._time, self._f
        h2 = 0.5 * dt
        k1 = self._first_stage(mc)
        try:
            k2 = f(t + h2, [a + h2 * b for a, b in zip(s, k1)], mc)
            k3 = f(t + h2, [a + h2 * b for a, b in zip(s, k2)], mc)
            k4 = f(t + dt, [a + dt * b for a, b in zip(s, k3)], mc)
        except OutOfAtmosphere as err:
            raise PlantError(f'step {self.step_index} (t = {t:.3f} s): {err}') from None
        h6 = dt / 6.0
        new = [a + h6 * (b1 + 2.0 * (b2 + b3) + b4)
               for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4)]
        qw, qx, qy, qz = new[6:10]
        qn = math.sqrt(qw * qw + qx * qx + qy * qy + qz * qz)
        if not (qn > 0.0 and math.isfinite(sum(new))):
            raise PlantError(f'step {self.step_index} (t = {t:.3f} s): the state became '
                             'non-finite')
        # Renormalise the quaternion (RK4 leaves the unit sphere by O(dt^5) per step).
        new[6:10] = qw / qn, qx / qn, qy / qn, qz / qn
        self._state = tuple(new)
        self._applied = mc
        self.step_index += 1
        # Time as k * dt while the step is uniform (no accumulated rounding), else summed.
        if self.step_index == 1:
            self._dt_uniform = dt
        if self._dt_uniform == dt:
            self._time = self.step_index * dt
        else:
            self._dt_uniform = None
            self._time = t + dt
        self._outputs = None
        self._unwrap_euler()

    @property
    def applied_torque(self):
        """Control torque applied over the last step (clamped) [N m], ndarray (3,)."""
        return np.array(self._applied)

    def _unwrap_euler(self):
        # Euler angles of C_BL = C_LB^T straight from q_LB (frames.euler_from_dcm_bl inlined).
        # Pitch and roll are kept continuous step to step: the paper's initial roll sits
        # exactly at +-180 deg, where atan2 would jump by 360 deg.
        qw, qx, qy, qz = self._state[6:10]
        sin_psi = -2.0 * (qx * qz - qw * qy)
        psi = math.asin(1.0 if sin_psi > 1.0 else -1.0 if sin_psi < -1.0 else sin_psi)
        phi = math.atan2(2.0 * (qx * qy + qw * qz), 1.0 - 2.0 * (qy * qy + qz * qz))
        gamma = math.atan2(2.0 * (qy * qz + qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy))
        if self._phi_ref is not None:
            phi += TWO_PI * round((self._phi_ref - phi) / TWO_PI)
        gamma += TWO_PI * round((self._gamma_ref - gamma) / TWO_PI)
        self._phi_ref, self._gamma_ref = phi, gamma
        self._euler = (phi, psi, gamma)

    # ------------------------------------------------------------------ outputs
    def outputs(self):
        """``PlantOutputs`` of the current step (computed once per step, then cached)."""
        if self._outputs is None:
            self._outputs = self._compute_outputs()
        return self._outputs

    def _compute_outputs(self):
        # Plain math on scalars (this runs every step): frames.* written out.
        s = self._state
        re = self._re
        rx, ry, rz, vx, vy, vz, qw, qx, qy, qz = s[0:10]
        sqrt, atan2, asin = math.sqrt, math.atan2, math.asin
        ux, uy, uz = rx, ry + re, rz
        radius = sqrt(ux * ux + uy * uy + uz * uz)
        ux, uy, uz = ux / radius, uy / radius, uz / radius        # local up
        altitude = radius - re
        speed = sqrt(vx * vx + vy * vy + vz * vz)
        try:
            rho, sound = self.atmosphere.density_sound_speed(altitude)
        except AtmosphereRangeError as err:
            raise PlantError(f'step {self.step_index}: {err}') from None
        c00, c01, c02 = 1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy - qw * qz), \
            2.0 * (qx * qz + qw * qy)
        c10, c11, c12 = 2.0 * (qx * qy + qw * qz), 1.0 - 2.0 * (qx * qx + qz * qz), \
            2.0 * (qy * qz - qw * qx)
        c20, c21, c22 = 2.0 * (qx * qz - qw * qy), 2.0 * (qy * qz + qw * qx), \
            1.0 - 2.0 * (qx * qx + qy * qy)
        v_b = (c00 * vx + c10 * vy + c20 * vz, c01 * vx + c11 * vy + c21 * vz,
               c02 * vx + c12 * vy + c22 * vz)
        alpha = atan2(-v_b[1], v_b[0])
        sin_beta = v_b[2] / speed
        beta = asin(1.0 if sin_beta > 1.0 else -1.0 if sin_beta < -1.0 else sin_beta)
        phi, psi, gamma = self._euler
        # Local frame: x_h = launch x projected on the horizontal, z_h = x_h x up.
        hx, hy, hz = 1.0 - ux * ux, -ux * uy, -ux * uz
        hn = sqrt(hx * hx + hy * hy + hz * hz)
        hx, hy, hz = hx / hn, hy / hn, hz / hn
        zx, zy, zz = hy * uz - hz * uy, hz * ux - hx * uz, hx * uy - hy * ux
        v_up = vx * ux + vy * uy + vz * uz
        sin_theta = v_up / speed
        theta = asin(1.0 if sin_theta > 1.0 else -1.0 if sin_theta < -1.0 else sin_theta)
        heading = atan2(-(vx * zx + vy * zy + vz * zz), vx * hx + vy * hy + vz * hz)
        # Bank: lift axis (body [sin a, cos a, 0]) about the velocity from the vertical plane.
        ex, ey, ez = vx / speed, vy / speed, vz / speed
        ax, ay, az = ux - sin_theta * ex, uy - sin_theta * ey, uz - sin_theta * ez
        an = sqrt(ax * ax + ay * ay + az * az)
        ax, ay, az = ax / an, ay / an, az / an
        bx, by, bz = ey * az - ez * ay, ez * ax - ex * az, ex * ay - ey * ax
        sa, ca = math.sin(alpha), math.cos(alpha)
        lx, ly, lz = c00 * sa + c01 * ca, c10 * sa + c11 * ca, c20 * sa + c21 * ca
        bank = atan2(lx * bx + ly * by + lz * bz, lx * ax + ly * ay + lz * az)
        array = np.array
        return PlantOutputs(
            step=self.step_index, time=self._time,
            attitude=array((alpha, beta, gamma)),
            angular_velocity=array(s[10:13]),
            euler_angles=array((phi, psi, gamma)),
            position_L=array((rx, ry, rz)), velocity_L=array((vx, vy, vz)),
            velocity_B=array(v_b), orientation_q_LB=array((qw, qx, qy, qz)),
            mach=speed / sound, dynamic_pressure=0.5 * rho * speed * speed,
            altitude=altitude, speed=speed, flight_path_angle=theta, heading=heading,
            bank_angle=bank)

    def _attitude_rate(self, mc):
        # Analytic dOmega/dt, domega/dt (tuples) and (alpha, beta) for the applied torque mc.
        s = self._state
        deriv = self._first_stage(mc)
        qw, qx, qy, qz = s[6:10]
        # Rows of C_BL = C_LB^T (= columns of C_LB).
        b00, b01, b02 = 1.0 - 2.0 * (qy * qy + qz * qz), 2.0 * (qx * qy + qw * qz), \
            2.0 * (qx * qz - qw * qy)
        b10, b11, b12 = 2.0 * (qx * qy - qw * qz), 1.0 - 2.0 * (qx * qx + qz * qz), \
            2.0 * (qy * qz + qw * qx)
        b20, b21, b22 = 2.0 * (qx * qz + qw * qy), 2.0 * (qy * qz - qw * qx), \
            1.0 - 2.0 * (qx * qx + qy * qy)
        wx, wy, wz = s[10:13]
        vx, vy, vz = s[3:6]
        ax, ay, az = deriv[3:6]
        ub = b00 * vx + b01 * vy + b02 * vz
        vb = b10 * vx + b11 * vy + b12 * vz
        wb = b20 * vx + b21 * vy + b22 * vz
        # dv_B/dt = C_BL dv_L/dt - omega x v_B
        dub = b00 * ax + b01 * ay + b02 * az - (wy * wb - wz * vb)
        dvb = b10 * ax + b11 * ay + b12 * az - (wz * ub - wx * wb)
        dwb = b20 * ax + b21 * ay + b22 * az - (wx * vb - wy * ub)
        # alpha = atan2(w, u) with u = v_Bx, w = -v_By.
        u, w = ub, -vb
        d_alpha = (-u * dvb - w * dub) / (u * u + w * w)
        # beta = asin(v_Bz / V).
        speed2 = ub * ub + vb * vb + wb * wb
        speed = math.sqrt(speed2)
        d_speed = (ub * dub + vb * dvb + wb * dwb) / speed
        cos_beta = math.sqrt(max(0.0, 1.0 - wb * wb / speed2))
        d_beta = (dwb / speed - wb * d_speed / speed2) / cos_beta
        # gamma = atan2(C_BL[1][2], C_BL[2][2]); dC_BL/dt = -[omega x] C_BL, so the third
        # column of dC_BL/dt is -omega x (b02, b12, b22).
        d12 = -(wz * b02 - wx * b22)
        d22 = -(wx * b12 - wy * b02)
        d_gamma = (b22 * d12 - b12 * d22) / (b12 * b12 + b22 * b22)
        sin_beta = wb / speed
        alpha = math.atan2(-vb, ub)
        beta = math.asin(1.0 if sin_beta > 1.0 else -1.0 if sin_beta < -1.0 else sin_beta)
        return (d_alpha, d_beta, d_gamma), deriv[10:13], (alpha, beta)

    def attitude_rate(self, torque=(0.0, 0.0, 0.0)):
        """Analytic ``dOmega/dt`` and ``domega/dt`` at the current state for ``torque``.

        ``alpha = atan2(-v_By, v_Bx)``, ``beta = asin(v_Bz / V)`` and
        ``gamma = atan2(C_BL[1][2], C_BL[2][2])`` are differentiated with
        ``dv_B/dt = C_BL dv_L/dt - omega x v_B`` and ``dC_BL/dt = -[omega x] C_BL``.

        Returns
        -------
        tuple of ndarray
            ``(dOmega_dt, domega_dt)``.
        """
        d_att, d_omega, _ = self._attitude_rate(self.clamp_torque(torque))
        return np.array(d_att), np.array(d_omega)

    def truth_lumped_terms(self, torque):
        """True lumped terms of the COM (eq. 3) at the current step for ``torque`` [N m].

        ``Df_true = dOmega/dt - R omega``; ``Dd_true = domega/dt - J0^-1 Phi J0 omega
        - J0^-1 M`` with M the clamped (applied) torque and J0 the nominal inertia
        (R and Phi as in ``rlv_common.core.com_model``).

        Returns
        -------
        tuple of ndarray
            ``(df_true, dd_true)``, shape (3,) each.
        """
        mc = self.clamp_torque(torque)
        (da, db, dg), (dwx, dwy, dwz), (alpha, beta) = self._attitude_rate(mc)
        wx, wy, wz = self._state[10:13]
        _, psi, gamma = self._euler
        # R omega, eq. (3).
        tb, tp = math.tan(beta), math.tan(psi)
        sa, ca = math.sin(alpha), math.cos(alpha)
        r_omega = (-tb * ca * wx + tb * sa * wy + wz,
                   sa * wx + ca * wy,
                   wx + tp * (math.sin(gamma) * wy + math.cos(gamma) * wz))
        # J0^-1 Phi J0 omega = -J0^-1 (omega x J0 omega), eq. (3).
        jx, jy, jz = self.inertia_nominal
        gyro = (-(jz - jy) * wy * wz / jx, -(jx - jz) * wz * wx / jy, -(jy - jx) * wx * wy / jz)
        df_true = np.array((da - r_omega[0], db - r_omega[1], dg - r_omega[2]))
        dd_true = np.array((dwx - gyro[0] - mc[0] / jx, dwy - gyro[1] - mc[1] / jy,
                            dwz - gyro[2] - mc[2] / jz))
        return df_true, dd_true


def initial_state(config):
    """Initial ``(position_L, velocity_L, q_LB)`` of a configuration (docs/plant.md sec. 8).

    The vehicle starts on the great circle through the launch site at ``initial_downrange``
    along +x_L (and ``initial_crossrange`` towards +z_L), at ``initial_altitude``, with the
    velocity at ``initial_heading`` and ``initial_flight_path_angle`` in the local frame. The
    attitude is the unique one (|psi| <= 90 deg) with the initial alpha, beta and Euler roll
    for that velocity (``frames.attitude_from_aero_roll``).
    """
    re = config.earth_radius
    lam = config.initial_downrange / re
    mu = config.initial_crossrange / re
    radius = re + config.initial_altitude
    centre_to_vehicle = (radius * math.cos(mu) * math.sin(lam),
                         radius * math.cos(mu) * math.cos(lam), radius * math.sin(mu))
    position = (centre_to_vehicle[0], centre_to_vehicle[1] - re, centre_to_vehicle[2])
    x_h, up, z_h = frames.local_horizontal_axes(position, re)
    chi, theta, v = config.initial_heading, config.initial_flight_path_angle, \
        config.initial_speed
    horizontal = tuple(math.cos(chi) * x_h[i] - math.sin(chi) * z_h[i] for i in range(3))
    velocity = tuple(v * (math.cos(theta) * horizontal[i] + math.sin(theta) * up[i])
                     for i in range(3))
    alpha, beta, gamma = config.initial_attitude
    c_bl, _, _ = frames.attitude_from_aero_roll(alpha, beta, gamma, velocity)
    q_lb = frames.quaternion_from_dcm(frames.transpose(c_bl))
    return position, velocity, q_lb


def benchmark(steps=5000, repeats=5):
    """Per-call cost [us] of step(), outputs() and truth_lumped_terms() (best of repeats).

    The plant flies the default initial condition with a small constant torque; the best
    repeat is reported because the machine is shared (wall-clock noise only adds time).
    """
    import time
    plant = RLVPlant()
    torque = (1.0e3, -2.0e3, 3.0e3)
    best = {'step': math.inf, 'outputs': math.inf, 'truth_lumped_terms': math.inf}
    for _ in range(repeats):
        plant.reset()
        t0 = time.perf_counter()
        for _ in range(steps):
            plant.step(torque, 0.01)
        t1 = time.perf_counter()
        for _ in range(steps):
            plant._outputs = None
            plant.outputs()
        t2 = time.perf_counter()
        for _ in range(steps):
            plant._k1_cache = None
            plant.truth_lumped_terms(torque)
        t3 = time.perf_counter()
        for key, span in (('step', t1 - t0), ('outputs', t2 - t1),
                          ('truth_lumped_terms', t3 - t2)):
            best[key] = min(best[key], span / steps * 1e6)
    return best


if __name__ == '__main__':
    for name, cost in benchmark().items():
        print(f'{name:20s} {cost:7.2f} us per call')
