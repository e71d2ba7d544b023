"""Cheap validation of 3-vectors on the flight software's hot paths."""
import math

import numpy as np


def floats3(value, name, error_type=ValueError):
    """Three finite Python floats from a length-3 sequence, or ``error_type`` naming ``name``.

    Used once per input per step, so it avoids NumPy calls on the common paths.
    """
    try:
        if type(value) is np.ndarray and value.shape == (3,):
            x, y, z = value.tolist()      # 2x faster than unpacking numpy scalars
        else:
            x, y, z = value
        x, y, z = float(x), float(y), float(z)
    except (TypeError, ValueError):
        raise error_type(
            f'{name} must have shape (3,), got shape {np.shape(value)}') from None
    # x - x is 0.0 for every finite float and NaN for inf and NaN.
    if x - x != 0.0 or y - y != 0.0 or z - z != 0.0:
        raise error_type(f'{name} must be finite, got {value!r}')
    return x, y, z


def array3(value, name, error_type=ValueError):
    """``value`` as a float64 array (3,) of finite values (the checks of `floats3`).

    A C-contiguous float64 array of shape (3,) is returned as it is (the compiled steps'
    argument type); anything else becomes a new array.
    """
    values = floats3(value, name, error_type)
    if type(value) is np.ndarray and value.dtype == np.float64 and value.shape == (3,) \
            and value.flags.c_contiguous:
        return value
    return np.array(values)


def step_size(dt, error):
    """A finite step > 0 [s] as a float, or ``error`` (an exception class) naming it."""
    try:
        valid = not isinstance(dt, bool) and 0.0 < dt < math.inf
    except TypeError:
        valid = False
    if not valid:
        raise error(f'dt must be a finite step > 0 s, got {dt!r}')
    return float(dt)
