"""Observers and J0 from an observer node's flat parameter block (nodes and reference loop).

The observer nodes and the in-process reference loop build their observers with these
functions, so both read the same keys the same way.
"""
import numpy as np
from rlv_common.core import param_values
from rlv_common.core.params import ParamFileError

from .seso import SESO, SESOGains
from .steso import STESO, STESOGains

OBSERVER_KINDS = ('seso', 'steso')


def make_observer(kind, params):
    """A 3-dimensional SESO (eqs. 5/15) or STESO (eq. 42) from the keys ``<kind>.*``.

    Raises
    ------
    ValueError
        ``kind`` is not one of :data:`OBSERVER_KINDS`.
    rlv_common.core.params.ParamFileError
        A gain is missing or invalid.
    """
    if kind == 'seso':
        return SESO(SESOGains.from_params(params))
    if kind == 'steso':
        return STESO(STESOGains.from_params(params))
    raise ValueError(f'unknown observer {kind!r}; expected one of {OBSERVER_KINDS}')


def inertia_from_params(params, where='inner_observer'):
    """J0's diagonal [kg m^2] from the key ``inertia`` of the inner observer's block."""
    if 'inertia' not in params:
        raise ParamFileError(f'missing parameter {where}.inertia (J0 diagonal)')
    return np.array(param_values.vector3(params['inertia'], f'{where}.inertia',
                                         positive=True))
