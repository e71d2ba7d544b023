"""6-DOF truth model of the RLV in re-entry (docs/plant.md): the stepper.

Executive summary
-----------------
A rigid body over a spherical, non-rotating Earth (inverse-square gravity), US76 atmosphere,
tabulated aerodynamics (HORUS-2B by default), an external disturbance torque and a per-axis
actuator torque limit, integrated in the inertial launch frame L with fixed-step RK4 (the
control torque held over the step). State (13 scalars): ``r_L, v_L, q_LB (w, x, y, z),
omega_B = (wx roll, wy yaw, wz pitch)``. Every angle is derived from the state, so the plant
does not depend on the control-oriented model (COM) of eq. (3); the COM's lumped terms get a
true value (:mod:`.truth_terms`).

Modules: :mod:`.plant_config` (the ``rlv_plant`` parameters), :mod:`.initial_conditions`,
this stepper, :mod:`.plant_outputs` (what is published), :mod:`.truth_terms`,
:mod:`.plant_benchmark`.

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
from rlv_common.core import frames
from rlv_common.core.angles import unwrap_near

from rlv_dynamics.core.aerodynamics import AeroModel
from rlv_dynamics.core.atmosphere import AtmosphereRangeError, US76Atmosphere
from rlv_dynamics.core.fast_dynamics import make_derivative, OutOfAtmosphere
from rlv_dynamics.core.initial_conditions import initial_state
from rlv_dynamics.core.plant_config import DEG, PARAMETER_DEFAULTS, PlantConfig  # noqa: F401
from rlv_dynamics.core.plant_outputs import plant_outputs, PlantOutputs  # noqa: F401
from rlv_dynamics.core.truth_terms import attitude_rates, lumped_terms
from rlv_dynamics.core.vehicle import load_vehicle, VehicleFileError  # noqa: F401 (re-export)


class PlantError(ValueError):
    """Bad input to the plant or a state the model cannot continue from (named in the message)."""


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
        # Pitch and roll are kept continuous step to step: the paper's initial roll sits
        # exactly at +-180 deg, where atan2 would jump by 360 deg.
        phi, psi, gamma = frames.euler_from_quaternion(self._state[6:10])
        if self._phi_ref is not None:
            phi = unwrap_near(phi, self._phi_ref)
        gamma = unwrap_near(gamma, self._gamma_ref)
        self._phi_ref, self._gamma_ref = phi, gamma
        self._euler = (phi, psi, gamma)

    # ------------------------------------------------------------------ outputs
    def outputs(self):
        """``PlantOutputs`` of the current step (computed once per step, then cached)."""
        if self._outputs is None:
            try:
                self._outputs = plant_outputs(self._state, self._euler, self.step_index,
                                              self._time, self._re, self.atmosphere)
            except AtmosphereRangeError as err:
                raise PlantError(f'step {self.step_index}: {err}') from None
        return self._outputs

    def attitude_rate(self, torque=(0.0, 0.0, 0.0)):
        """Analytic ``dOmega/dt`` and ``domega/dt`` at the current state for ``torque``.

        See :func:`rlv_dynamics.core.truth_terms.attitude_rates`.

        Returns
        -------
        tuple of ndarray
            ``(dOmega_dt, domega_dt)``.
        """
        mc = self.clamp_torque(torque)
        d_att, d_omega, _ = attitude_rates(self._state, self._first_stage(mc))
        return np.array(d_att), np.array(d_omega)

    def truth_lumped_terms(self, torque):
        """True lumped terms of the COM (eq. 3) at the current step for ``torque`` [N m].

        ``Df_true = dOmega/dt - R omega``; ``Dd_true = domega/dt - J0^-1 Phi J0 omega
        - J0^-1 M`` with M the clamped (applied) torque and J0 the nominal inertia
        (:func:`rlv_dynamics.core.truth_terms.lumped_terms`).

        Returns
        -------
        tuple of ndarray
            ``(df_true, dd_true)``, shape (3,) each.
        """
        mc = self.clamp_torque(torque)
        df_true, dd_true = lumped_terms(self._state, self._first_stage(mc), self._euler,
                                        self.inertia_nominal, mc)
        return np.array(df_true), np.array(dd_true)
