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
from rlv_common.core.com_model import attitude_kinematics_matrix, gyroscopic_acceleration
from rlv_common.core.params import ParamFileError

from rlv_dynamics.core import frames
from rlv_dynamics.core.aerodynamics import AeroModel
from rlv_dynamics.core.atmosphere import AtmosphereRangeError, US76Atmosphere
from rlv_dynamics.core.disturbance import SinusoidalDisturbance
from rlv_dynamics.core.vehicle import load_vehicle, VehicleFileError  # noqa: F401 (re-export)

DEG = math.pi / 180.0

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
        self.atmosphere = US76Atmosphere(extrapolation_ceiling=c.extrapolation_ceiling)
        self.inertia_nominal = tuple(self.vehicle.inertia)           # J0 (the COM's)
        self.inertia = tuple(j * s for j, s in zip(self.inertia_nominal, c.inertia_scale))
        self.mass = self.vehicle.mass * c.mass_scale
        self.torque_limit = np.array(c.torque_limit, dtype=float)
        self._mu = c.earth_mu if c.gravity else 0.0
        self._re = c.earth_radius
        self.reset()

    # ------------------------------------------------------------------ state handling
    def reset(self):
        """Set the initial conditions of the configuration (step 0)."""
        position, velocity, q_lb = initial_state(self.config)
        self._state = (*position, *velocity, *q_lb, *self.config.initial_angular_velocity)
        self.step_index = 0
        self._time = 0.0
        self._dt_uniform = None
        self.applied_torque = np.zeros(3)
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
        self._unwrap_euler()

    def is_finite(self):
        """True when every state scalar is finite."""
        return all(math.isfinite(v) for v in self._state)

    def clamp_torque(self, torque):
        """The torque the actuators apply: ``torque`` clipped to +-torque_limit per axis.

        Raises
        ------
        PlantError
            If ``torque`` is not 3 finite numbers.
        """
        try:
            m = np.asarray(torque, dtype=float).reshape(3)
        except (TypeError, ValueError):
            raise PlantError(f'torque must be 3 numbers [N m], got {torque!r}') from None
        if not np.all(np.isfinite(m)):
            raise PlantError(f'torque command is not finite: {m.tolist()!r} N m')
        return np.clip(m, -self.torque_limit, self.torque_limit)

    # ------------------------------------------------------------------ dynamics
    def _derivative(self, t, s, mc, details=False):
        """Time derivative of the 13-scalar state for the control torque ``mc`` [N m]."""
        rx, ry, rz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz = s
        # C_LB of q_LB (body -> launch); columns are the body axes in L.
        xx, yy, zz = qx * qx, qy * qy, qz * qz
        xy, xz, yz = qx * qy, qx * qz, qy * qz
        wqx, wqy, wqz = qw * qx, qw * qy, qw * qz
        c00, c01, c02 = 1.0 - 2.0 * (yy + zz), 2.0 * (xy - wqz), 2.0 * (xz + wqy)
        c10, c11, c12 = 2.0 * (xy + wqz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wqx)
        c20, c21, c22 = 2.0 * (xz - wqy), 2.0 * (yz + wqx), 1.0 - 2.0 * (xx + yy)
        # Body-frame velocity v_B = C_LB^T v_L (no wind: air velocity = inertial velocity).
        ub = c00 * vx + c10 * vy + c20 * vz
        vb = c01 * vx + c11 * vy + c21 * vz
        wb = c02 * vx + c12 * vy + c22 * vz
        ycen = ry + self._re
        r2 = rx * rx + ycen * ycen + rz * rz
        r = math.sqrt(r2)
        kg = -self._mu / (r2 * r)
        ax, ay, az = kg * rx, kg * ycen, kg * rz
        mx = my = mz = 0.0
        aux = None
        if self.config.aero_enabled:
            altitude = r - self._re
            try:
                rho, sound = self.atmosphere.density_sound_speed(altitude)
            except AtmosphereRangeError as err:
                raise PlantError(f'step {self.step_index}: {err}') from None
            speed = math.sqrt(vx * vx + vy * vy + vz * vz)
            alpha = math.atan2(-vb, ub)
            beta = math.asin(max(-1.0, min(1.0, wb / speed)))
            mach = speed / sound
            qbar = 0.5 * rho * speed * speed
            fx, fy, fz, mx, my, mz = self.aero.forces_moments(
                alpha, beta, mach, qbar, speed, (wx, wy, wz))
            inv_m = 1.0 / self.mass
            ax += (c00 * fx + c01 * fy + c02 * fz) * inv_m
            ay += (c10 * fx + c11 * fy + c12 * fz) * inv_m
            az += (c20 * fx + c21 * fy + c22 * fz) * inv_m
            if details:
                aux = (alpha, beta, mach, qbar, altitude, speed)
        dx, dy, dz = self.config.disturbance.torque(t)
        jx, jy, jz = self.inertia
        dwx = (mx + dx + mc[0] - (jz - jy) * wy * wz) / jx
        dwy = (my + dy + mc[1] - (jx - jz) * wz * wx) / jy
        dwz = (mz + dz + mc[2] - (jy - jx) * wx * wy) / jz
        deriv = (vx, vy, vz, ax, ay, az,
                 0.5 * (-qx * wx - qy * wy - qz * wz),
                 0.5 * (qw * wx + qy * wz - qz * wy),
                 0.5 * (qw * wy - qx * wz + qz * wx),
                 0.5 * (qw * wz + qx * wy - qy * wx),
                 dwx, dwy, dwz)
        if details:
            return deriv, aux
        return deriv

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
        applied = self.clamp_torque(torque)
        mc = tuple(applied.tolist())
        s, t, f = self._state, self._time, self._derivative
        h2 = 0.5 * dt
        k1 = f(t, s, mc)
        k2 = f(t + h2, tuple(a + h2 * b for a, b in zip(s, k1)), mc)
        k3 = f(t + h2, tuple(a + h2 * b for a, b in zip(s, k2)), mc)
        k4 = f(t + dt, tuple(a + dt * b for a, b in zip(s, k3)), mc)
        h6 = dt / 6.0
        new = [a + h6 * (b1 + 2.0 * (b2 + b3) + b4)
               for a, b1, b2, b3, b4 in zip(s, k1, k2, k3, k4)]
        qn = math.sqrt(new[6] ** 2 + new[7] ** 2 + new[8] ** 2 + new[9] ** 2)
        if not qn > 0.0 or not all(math.isfinite(v) for v in new):
            raise PlantError(f'step {self.step_index}: the state became non-finite')
        # Renormalise the quaternion (RK4 drifts off the unit sphere by O(dt^5) per step).
        new[6] /= qn
        new[7] /= qn
        new[8] /= qn
        new[9] /= qn
        self._state = tuple(new)
        self.applied_torque = applied
        self.step_index += 1
        # Time as k * dt while the step is uniform (no accumulated rounding), else summed.
        if self._dt_uniform is None and self.step_index == 1:
            self._dt_uniform = dt
        if self._dt_uniform == dt:
            self._time = self.step_index * dt
        else:
            self._dt_uniform = float('nan')
            self._time = t + dt
        self._outputs = None
        self._unwrap_euler()

    def _unwrap_euler(self):
        # Euler pitch and roll are kept continuous step to step (the paper's initial roll
        # sits exactly at +-180 deg, where atan2 would jump by 360 deg).
        phi, psi, gamma = frames.euler_from_quaternion(self._state[6:10])
        self._phi_ref = phi if self._phi_ref is None else frames.unwrap_near(phi, self._phi_ref)
        self._gamma_ref = frames.unwrap_near(gamma, self._gamma_ref)
        self._euler = (self._phi_ref, psi, self._gamma_ref)

    # ------------------------------------------------------------------ outputs
    def outputs(self):
        """``PlantOutputs`` of the current step (computed once per step, then cached)."""
        if self._outputs is None:
            self._outputs = self._compute_outputs()
        return self._outputs

    def _flight_condition(self):
        s = self._state
        position, velocity = s[0:3], s[3:6]
        altitude = frames.norm((s[0], s[1] + self._re, s[2])) - self._re
        speed = frames.norm(velocity)
        rho, sound = self.atmosphere.density_sound_speed(altitude)
        return position, velocity, altitude, speed, rho, sound

    def _compute_outputs(self):
        s = self._state
        position, velocity, altitude, speed, rho, sound = self._flight_condition()
        q_lb = s[6:10]
        c_lb = frames.dcm_from_quaternion(q_lb)
        v_b = frames.mat_vec(frames.transpose(c_lb), velocity)
        alpha, beta, _ = frames.aero_angles(v_b)
        phi, psi, gamma = self._euler
        return PlantOutputs(
            step=self.step_index, time=self._time,
            attitude=np.array([alpha, beta, gamma]),
            angular_velocity=np.array(s[10:13]),
            euler_angles=np.array([phi, psi, gamma]),
            position_L=np.array(position), velocity_L=np.array(velocity),
            velocity_B=np.array(v_b), orientation_q_LB=np.array(q_lb),
            mach=speed / sound, dynamic_pressure=0.5 * rho * speed * speed,
            altitude=altitude, speed=speed,
            flight_path_angle=frames.flight_path_angle(velocity, position, self._re),
            heading=frames.heading_angle(velocity, position, self._re),
            bank_angle=frames.bank_angle(c_lb, alpha, beta, velocity, position, self._re))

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
        mc = tuple(self.clamp_torque(torque).tolist())
        s = self._state
        deriv = self._derivative(self._time, s, mc)
        c_lb = frames.dcm_from_quaternion(s[6:10])
        c_bl = frames.transpose(c_lb)
        omega = s[10:13]
        v_b = frames.mat_vec(c_bl, s[3:6])
        a_b = frames.mat_vec(c_bl, deriv[3:6])
        w_x_v = frames.cross(omega, v_b)
        dv_b = tuple(a - c for a, c in zip(a_b, w_x_v))
        u, w = v_b[0], -v_b[1]
        d_alpha = (u * -dv_b[1] - w * dv_b[0]) / (u * u + w * w)
        speed = frames.norm(v_b)
        d_speed = frames.dot(v_b, dv_b) / speed
        cos_beta = math.sqrt(max(0.0, 1.0 - (v_b[2] / speed) ** 2))
        d_beta = (dv_b[2] / speed - v_b[2] * d_speed / speed ** 2) / cos_beta
        # dC_BL/dt = -[omega x] C_BL, column by column: dC[:, j] = -omega x C[:, j].
        col1 = (c_bl[0][1], c_bl[1][1], c_bl[2][1])
        col2 = (c_bl[0][2], c_bl[1][2], c_bl[2][2])
        dcol2 = frames.cross(omega, col2)
        d12, d22 = -dcol2[1], -dcol2[2]
        del col1
        n12, n22 = c_bl[1][2], c_bl[2][2]
        d_gamma = (n22 * d12 - n12 * d22) / (n12 * n12 + n22 * n22)
        return np.array([d_alpha, d_beta, d_gamma]), np.array(deriv[10:13])

    def truth_lumped_terms(self, torque):
        """True lumped terms of the COM (eq. 3) at the current step for ``torque`` [N m].

        ``Df_true = dOmega/dt - R omega``; ``Dd_true = domega/dt - J0^-1 Phi J0 omega
        - J0^-1 M`` with M the clamped (applied) torque and J0 the nominal inertia.

        Returns
        -------
        tuple of ndarray
            ``(df_true, dd_true)``, shape (3,) each.
        """
        applied = self.clamp_torque(torque)
        d_attitude, d_omega = self.attitude_rate(applied)
        out = self.outputs()
        alpha, beta, gamma = out.attitude
        psi = out.euler_angles[1]
        omega = out.angular_velocity
        df_true = d_attitude - attitude_kinematics_matrix(alpha, beta, gamma, psi) @ omega
        j0 = np.array(self.inertia_nominal)
        dd_true = d_omega - gyroscopic_acceleration(j0, omega) - applied / j0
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
