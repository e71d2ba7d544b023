"""Parameter declarations of the observer nodes: every key, its default.

SESO (eq. 5/15) and STESO (eq. 42) gains are the Sec. V SISO values reused per axis
(docs/observers.md); a node block holds both sets, the node's observer class reads its own.
A key that is not declared here is refused (``rlv_common.core.params.check_known_keys``).
"""
from rlv_common.core.vehicle_defaults import INERTIA_J0

SESO_DEFAULTS = {
    'seso.beta_1': 4.0,
    'seso.beta_2': 18.0,
    'seso.a': 2.0,                  # E11a of eq. (8)
    'seso.b': 18.0,                 # E11b of eq. (8)
}
STESO_DEFAULTS = {
    'steso.beta_1': 5.0,
    'steso.beta_2': 20.0,
    'steso.beta_3': 1.5,
    'steso.beta_4': 150.0,
    'steso.a': 0.5,
}
OUTER_OBSERVER_DEFAULTS = {**SESO_DEFAULTS, **STESO_DEFAULTS}
INNER_OBSERVER_DEFAULTS = {'inertia': list(INERTIA_J0), **SESO_DEFAULTS, **STESO_DEFAULTS}
