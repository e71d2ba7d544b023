"""Vehicle file (YAML) of the truth model: mass, geometry, inertia, aerodynamic data.

The packaged ``data/horus2b.yaml`` describes HORUS-2B with the paper's J0; a user replaces it
with their own file of the same keys (docs/plant.md sec. 5). Every missing or invalid entry
raises ``VehicleFileError`` naming the file and the key.
"""
import dataclasses
from importlib import resources
import math
import os

import yaml

DEFAULT_VEHICLE_FILE = 'horus2b.yaml'
COEFFICIENT_ROLES = ('lift', 'drag', 'pitch_moment', 'side_force_beta', 'roll_moment_beta',
                     'yaw_moment_beta')
DAMPING_KEYS = ('Clp', 'Clr', 'Cnp', 'Cnr', 'Cmq')
PITCH_TRIM_MODES = ('schedule', 'untrimmed', 'none')


class VehicleFileError(ValueError):
    """A vehicle file (or its aerodynamic table) that is missing, incomplete or invalid."""


def default_vehicle_path():
    """Path of the packaged HORUS-2B vehicle file."""
    return str(resources.files('rlv_dynamics').joinpath('data', DEFAULT_VEHICLE_FILE))


@dataclasses.dataclass(frozen=True)
class VehicleData:
    """Contents of a vehicle file (SI units).

    Attributes
    ----------
    mass : float
        [kg]
    reference_area : float
        S [m^2].
    span : float
        Lateral reference length b [m] (roll, yaw).
    chord : float
        Longitudinal reference length c [m] (pitch).
    inertia : tuple of float
        J0 diagonal (Jx, Jy, Jz) [kg m^2] in the paper's body axes.
    aero_table_path : str
        Absolute path of the coefficient table.
    coefficient_names : dict
        Role (``lift``, ``drag``, ...) -> column name in the table.
    beta_per_degree : bool
        True when the *_beta coefficients are per degree of sideslip.
    damping : dict
        Clp, Clr, Cnp, Cnr, Cmq per rad of ``omega L / (2 V)``.
    pitch_trim_mode : str
        ``schedule``, ``untrimmed`` or ``none``.
    untrimmed_fraction : float
        Part of the trim-schedule Cm the flaps do not cancel.
    trim_mach, trim_alpha : tuple of float
        Trim angle-of-attack schedule (Mach, alpha [rad]).
    name, path : str
    """

    name: str
    path: str
    mass: float
    reference_area: float
    span: float
    chord: float
    inertia: tuple
    aero_table_path: str
    coefficient_names: dict
    beta_per_degree: bool
    damping: dict
    pitch_trim_mode: str
    untrimmed_fraction: float
    trim_mach: tuple
    trim_alpha: tuple


def _positive(doc, key, path):
    if key not in doc:
        raise VehicleFileError(f'vehicle file {path}: missing key {key!r}')
    value = _to_float(doc[key])
    if isinstance(value, bool) or not isinstance(value, (int, float)) \
            or not math.isfinite(value) or value <= 0:
        raise VehicleFileError(f'vehicle file {path}: {key} must be a positive number, '
                               f'got {value!r}')
    return float(value)


def _to_float(value):
    # PyYAML (YAML 1.1) reads '1.0e6' (no exponent sign) as a string: accept numeric strings.
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    return value


def _number_list(value, key, path, length=None):
    if isinstance(value, (list, tuple)):
        value = [_to_float(v) for v in value]
    if not isinstance(value, (list, tuple)) or (length is not None and len(value) != length) \
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool)
                       and math.isfinite(v) for v in value):
        size = f'{length} ' if length else ''
        raise VehicleFileError(f'vehicle file {path}: {key} must be a list of {size}finite '
                               f'numbers, got {value!r}')
    return tuple(float(v) for v in value)


def _pitch_trim(doc, path):
    trim = doc.get('pitch_trim', {'mode': 'untrimmed'})
    if not isinstance(trim, dict):
        raise VehicleFileError(f'vehicle file {path}: pitch_trim must be a mapping')
    mode = trim.get('mode', 'schedule')
    if mode not in PITCH_TRIM_MODES:
        raise VehicleFileError(f'vehicle file {path}: pitch_trim.mode must be one of '
                               f'{PITCH_TRIM_MODES}, got {mode!r}')
    fraction = float(trim.get('untrimmed_fraction', 0.0))
    if mode != 'schedule':
        return mode, fraction, (), ()
    mach = _number_list(trim.get('mach'), 'pitch_trim.mach', path)
    alpha = _number_list(trim.get('alpha_deg'), 'pitch_trim.alpha_deg', path, len(mach))
    if len(mach) < 2 or any(b <= a for a, b in zip(mach, mach[1:])):
        raise VehicleFileError(f'vehicle file {path}: pitch_trim.mach must be increasing '
                               f'with >= 2 entries, got {mach!r}')
    return mode, fraction, mach, tuple(math.radians(a) for a in alpha)


def load_vehicle(path=None):
    """Read and validate a vehicle file (default: the packaged HORUS-2B file).

    Raises
    ------
    VehicleFileError
        Missing file, malformed YAML, or a missing/invalid key (named in the message).
    """
    path = os.path.abspath(path or default_vehicle_path())
    if not os.path.isfile(path):
        raise VehicleFileError(f'vehicle file not found: {path}')
    try:
        with open(path, encoding='utf-8') as stream:
            doc = yaml.safe_load(stream)
    except yaml.YAMLError as err:
        raise VehicleFileError(f'vehicle file {path} is not valid YAML: {err}') from None
    if not isinstance(doc, dict):
        raise VehicleFileError(f'vehicle file {path}: top level must be a mapping')
    inertia = _number_list(doc.get('inertia'), 'inertia', path, 3)
    if min(inertia) <= 0.0:
        raise VehicleFileError(f'vehicle file {path}: inertia must be positive, got {inertia}')
    if 'aero_table' not in doc:
        raise VehicleFileError(f'vehicle file {path}: missing key \'aero_table\'')
    table = os.path.join(os.path.dirname(path), str(doc['aero_table']))
    names = doc.get('coefficients')
    if not isinstance(names, dict):
        raise VehicleFileError(f'vehicle file {path}: missing mapping \'coefficients\'')
    for role in COEFFICIENT_ROLES:
        if role not in names:
            raise VehicleFileError(f'vehicle file {path}: missing coefficient coefficients.{role}')
    damping = doc.get('damping', {})
    for key in DAMPING_KEYS:
        if key not in damping:
            raise VehicleFileError(f'vehicle file {path}: missing damping derivative {key}')
    beta_unit = doc.get('beta_unit', 'deg')
    if beta_unit not in ('deg', 'rad'):
        raise VehicleFileError(f'vehicle file {path}: beta_unit must be deg or rad')
    mode, fraction, trim_mach, trim_alpha = _pitch_trim(doc, path)
    return VehicleData(
        name=str(doc.get('name', os.path.basename(path))), path=path,
        mass=_positive(doc, 'mass', path),
        reference_area=_positive(doc, 'reference_area', path),
        span=_positive(doc, 'lateral_reference_length', path),
        chord=_positive(doc, 'longitudinal_reference_length', path),
        inertia=inertia, aero_table_path=table,
        coefficient_names={role: str(names[role]) for role in COEFFICIENT_ROLES},
        beta_per_degree=beta_unit == 'deg',
        damping={key: float(damping[key]) for key in DAMPING_KEYS},
        pitch_trim_mode=mode, untrimmed_fraction=fraction,
        trim_mach=trim_mach, trim_alpha=trim_alpha)
