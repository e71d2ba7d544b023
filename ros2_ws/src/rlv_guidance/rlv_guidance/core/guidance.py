"""Attitude guidance of the re-entry: Omega_d = (alpha_d, beta_d, gamma_d) and its rate.

Executive summary
-----------------
At step k the raw command is

* ``alpha_raw = alpha_schedule(Mach_k)`` (the Mach corridor of docs/guidance.md),
* ``beta_raw = beta_d`` (0 by default),
* ``gamma_raw``: the Euler roll (pitch-yaw-roll order of docs/architecture.md) of the
  attitude that has ``alpha_raw``, ``beta_raw`` and the bank ``bank_schedule(t_k)`` for the
  current velocity direction and local vertical (``rlv_common.core.frames``), unwrapped to
  the 2*pi-branch nearest the previous roll (the first one nearest ``roll_reference``,
  180 deg, the paper's initial roll), so gamma_d is continuous across +-180 deg.

The raw vector goes through a critically damped 2nd-order filter (``command_filter``) whose
state gives Omega_d and dOmega_d/dt (bounded, continuous). The guidance keeps its own step
counter, ``t_k = k dt``, for the time-based bank profile (docs/guidance.md).

API::

    guidance = Guidance(GuidanceConfig.from_params(params))
    guidance.reset(mach, position_L, orientation_q_LB, velocity_B)   # command of step 0
    attitude_command, attitude_command_rate = guidance.command      # of step k
    guidance.update(mach, position_L, orientation_q_LB, velocity_B, dt)  # step k -> k+1
"""
import dataclasses
import math

import numpy as np
from rlv_common.core import frames
from rlv_common.core.angles import unwrap_near
from rlv_common.core.params import ParamFileError

from rlv_guidance.core.command_filter import CommandFilter
from rlv_guidance.core.profile import (
    alpha_schedule,
    bank_schedule,
    DEFAULT_ALPHA_DEG,
    DEFAULT_ALPHA_MACH,
    DEFAULT_BANK_DEG,
    DEFAULT_BANK_TIME,
    ScheduleError,
)

PARAMETER_DEFAULTS = {
    'dt': 0.01,                                         # s
    'alpha_schedule.mach': list(DEFAULT_ALPHA_MACH),    # -
    'alpha_schedule.alpha_deg': list(DEFAULT_ALPHA_DEG),  # deg
    'beta_deg': 0.0,                                    # deg
    'bank_schedule.time': list(DEFAULT_BANK_TIME),      # s
    'bank_schedule.bank_deg': list(DEFAULT_BANK_DEG),   # deg, + = lift to starboard
    'filter.natural_frequency': [1.0, 1.0, 1.0],        # rad/s (alpha, beta, roll)
    'roll_reference_deg': 180.0,                        # deg, branch of the first gamma_d
    'earth_radius': 6371000.0,                          # m, as the plant's earth.radius
}
_NAMESPACES = ('alpha_schedule.', 'bank_schedule.', 'filter.')
_TOP_LEVEL = ('beta_deg', 'roll_reference_deg', 'earth_radius')


class GuidanceError(ValueError):
    """Bad guidance input (named in the message)."""


@dataclasses.dataclass(frozen=True)
class GuidanceConfig:
    """Guidance configuration (SI, radians inside; the YAML keys are in degrees)."""

    dt: float = 0.01
    alpha_mach: tuple = DEFAULT_ALPHA_MACH
    alpha_deg: tuple = DEFAULT_ALPHA_DEG
    beta: float = 0.0
    bank_time: tuple = DEFAULT_BANK_TIME
    bank_deg: tuple = DEFAULT_BANK_DEG
    natural_frequency: tuple = (1.0, 1.0, 1.0)
    roll_reference: float = math.pi
    earth_radius: float = 6371000.0

    @classmethod
    def from_params(cls, params=None):
        """Build from the flat ``rlv_guidance`` block; missing keys take the defaults.

        Unknown keys inside the guidance's namespaces (typos) raise ``ParamFileError``.
        """
        params = dict(params or {})
        unknown = [k for k in params if (k.startswith(_NAMESPACES) or k in _TOP_LEVEL)
                   and k not in PARAMETER_DEFAULTS]
        if unknown:
            raise ParamFileError(f'unknown rlv_guidance parameters: {sorted(unknown)}')
        p = {**PARAMETER_DEFAULTS, **params}

        def numbers(key, count=None):
            try:
                values = tuple(float(v) for v in p[key])
            except (TypeError, ValueError):
                raise ParamFileError(f'rlv_guidance.{key} must be a list of numbers, '
                                     f'got {p[key]!r}') from None
            if count is not None and len(values) != count:
                raise ParamFileError(f'rlv_guidance.{key} needs {count} values, got {values}')
            return values

        def number(key):
            try:
                value = float(p[key])
            except (TypeError, ValueError):
                raise ParamFileError(f'rlv_guidance.{key} must be a number, got {p[key]!r}') \
                    from None
            if not math.isfinite(value):
                raise ParamFileError(f'rlv_guidance.{key} must be finite, got {value!r}')
            return value

        config = cls(dt=number('dt'), alpha_mach=numbers('alpha_schedule.mach'),
                     alpha_deg=numbers('alpha_schedule.alpha_deg'),
                     beta=math.radians(number('beta_deg')),
                     bank_time=numbers('bank_schedule.time'),
                     bank_deg=numbers('bank_schedule.bank_deg'),
                     natural_frequency=numbers('filter.natural_frequency', 3),
                     roll_reference=math.radians(number('roll_reference_deg')),
                     earth_radius=number('earth_radius'))
        try:  # validate the tables now, with the parameter names in the message
            alpha_schedule(config.alpha_mach, config.alpha_deg)
            bank_schedule(config.bank_time, config.bank_deg)
        except ScheduleError as err:
            raise ParamFileError(f'rlv_guidance: {err}') from None
        if config.dt <= 0.0 or config.earth_radius <= 0.0 or min(config.natural_frequency) <= 0:
            raise ParamFileError('rlv_guidance: dt, earth_radius and filter.natural_frequency '
                                 'must be positive')
        return config


def _vector(value, size, name):
    array = np.asarray(value, dtype=float).reshape(-1)
    if array.shape != (size,) or not np.all(np.isfinite(array)):
        raise GuidanceError(f'{name} must be {size} finite numbers, got {value!r}')
    return array


def _floats(value, size, name):
    """``value`` as a tuple of ``size`` finite floats (the per-step path: no ndarray work)."""
    try:
        values = tuple(float(v) for v in (value.tolist() if hasattr(value, 'tolist')
                                          else value))
    except (TypeError, ValueError):
        values = ()
    if len(values) != size or not all(math.isfinite(v) for v in values):
        raise GuidanceError(f'{name} must be {size} finite numbers, got {value!r}')
    return values


class Guidance:
    """Attitude command generator (see the module docstring).

    Parameters
    ----------
    config : GuidanceConfig, optional
    """

    def __init__(self, config=None):
        self.config = config if config is not None else GuidanceConfig()
        c = self.config
        self.alpha_of_mach = alpha_schedule(c.alpha_mach, c.alpha_deg)
        self.bank_of_time = bank_schedule(c.bank_time, c.bank_deg)
        self.filter = CommandFilter(c.natural_frequency)
        self.step_index = 0
        self._roll_ref = c.roll_reference
        self._raw = (0.0, 0.0, 0.0)

    @property
    def time(self):
        """Guidance time of the current step, ``k dt`` [s]."""
        return self.step_index * self.config.dt

    @property
    def command(self):
        """``(attitude_command, attitude_command_rate)`` of the current step, ndarrays (3,)."""
        return self.filter.value, self.filter.rate

    def raw(self, mach, position_l, orientation_q_lb, velocity_b, time):
        """Unfiltered command ``[alpha, beta, gamma]`` [rad] for the inputs at ``time``.

        Also returns the bank command [rad] used for gamma.
        """
        command, bank = self._raw_floats(mach, position_l, orientation_q_lb, velocity_b, time)
        return np.array(command), bank

    def _raw_floats(self, mach, position_l, orientation_q_lb, velocity_b, time):
        """`raw` on plain floats: ``((alpha, beta, gamma), bank)``."""
        mach = float(mach)
        if not math.isfinite(mach):
            raise GuidanceError(f'mach must be finite, got {mach!r}')
        position = _floats(position_l, 3, 'position_L')
        w, x, y, z = _floats(orientation_q_lb, 4, 'orientation_q_LB')
        v_b = _floats(velocity_b, 3, 'velocity_B')
        q_norm = math.sqrt(w * w + x * x + y * y + z * z)
        if not q_norm > 0.0:
            raise GuidanceError(f'orientation_q_LB must be non-zero, got {orientation_q_lb!r}')
        q_lb = (w / q_norm, x / q_norm, y / q_norm, z / q_norm)
        velocity_l = frames.mat_vec(frames.dcm_from_quaternion(q_lb), v_b)
        alpha = self.alpha_of_mach(mach)
        beta = self.config.beta
        bank = self.bank_of_time(time)
        c_lb = frames.dcm_lb_from_aero_bank(alpha, beta, bank, velocity_l, position,
                                            self.config.earth_radius)
        # Roll of C_BL = C_LB^T (frames.euler_from_dcm_bl): atan2(C_BL[1][2], C_BL[2][2]).
        gamma = math.atan2(c_lb[2][1], c_lb[2][2])
        gamma = unwrap_near(gamma, self._roll_ref)
        return (alpha, beta, gamma), bank

    def reset(self, mach, position_l, orientation_q_lb, velocity_b):
        """Restart at step 0: the filter starts on the raw command (zero rate)."""
        self.step_index = 0
        self._roll_ref = self.config.roll_reference
        raw, _ = self._raw_floats(mach, position_l, orientation_q_lb, velocity_b, 0.0)
        self._roll_ref = raw[2]
        self._raw = raw
        self.filter.reset(raw)

    def update(self, mach, position_l, orientation_q_lb, velocity_b, dt):
        """Advance from step k to k+1 with the plant outputs of step k (odometry, Mach)."""
        if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0.0):
            raise GuidanceError(f'dt must be a positive number of seconds, got {dt!r}')
        raw, _ = self._raw_floats(mach, position_l, orientation_q_lb, velocity_b, self.time)
        self._roll_ref = raw[2]
        self._raw = raw
        self.filter.update_floats(raw, dt)
        self.step_index += 1

    @property
    def raw_command(self):
        """The raw command of the last reset/update, ndarray (3,) [rad]."""
        return np.array(self._raw)

    @raw_command.setter
    def raw_command(self, value):
        self._raw = tuple(float(v) for v in value)
