"""Validation of single parameter values (numbers, 3-vectors, switches) with clear errors.

Shared by the cores that build themselves from a flat parameter block (the controllers'
gains, the truth model's configuration). Each function names the parameter (``label``,
e.g. ``inner_controller.inertia``) in a :class:`ParamFileError`.

YAML 1.1 (PyYAML) reads a float written without a sign in its exponent (``5.0e5``) as a
string, so numeric strings are accepted and converted.
"""
import array
import math

import numpy as np

from rlv_common.core.params import ParamFileError


def _to_float(value):
    if isinstance(value, bool):
        raise TypeError('a boolean is not a number')
    if isinstance(value, str):
        return float(value)
    if not isinstance(value, (int, float)):
        raise TypeError(f'{type(value).__name__} is not a number')
    return float(value)


def number(value, label, *, positive=False):
    """A finite float (``> 0`` with ``positive``), or :class:`ParamFileError` naming it."""
    try:
        result = _to_float(value)
    except (TypeError, ValueError):
        result = math.nan
    if not math.isfinite(result) or (positive and result <= 0.0):
        kind = 'a positive' if positive else 'a finite'
        raise ParamFileError(f'parameter {label} must be {kind} number, got {value!r}')
    return result


def vector3(value, label, *, positive=False, allow_inf=False):
    """Three floats from a list of 3 numbers, or :class:`ParamFileError` naming it.

    Every value must be finite (``+inf`` too with ``allow_inf``: "no limit") and, with
    ``positive``, > 0. rclpy hands double arrays over as ``array.array('d')``.
    """
    if isinstance(value, (array.array, np.ndarray)):
        value = value.tolist()
    values = None
    if isinstance(value, (list, tuple)) and len(value) == 3:
        try:
            values = tuple(_to_float(v) for v in value)
        except (TypeError, ValueError):
            values = None
    if values is None:
        raise ParamFileError(f'parameter {label} must be a list of 3 numbers, got {value!r}')
    for v in values:
        if not (math.isfinite(v) or (allow_inf and v == math.inf)) or (positive and v <= 0.0):
            kind = 'values > 0' if positive else 'finite values'
            raise ParamFileError(f'parameter {label} must hold 3 {kind}, got {value!r}')
    return values


def boolean(value, label):
    """``value`` if it is a bool, else :class:`ParamFileError` naming it."""
    if not isinstance(value, bool):
        raise ParamFileError(f'parameter {label} must be true or false, got {value!r}')
    return value
