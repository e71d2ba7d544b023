"""One decorator for every compiled per-step function of the flight software.

``compiled`` is ``numba.njit`` with the on-disk cache: a function is compiled once per
machine (``scripts/setup.sh`` warms the cache, ``NUMBA_CACHE_DIR`` in ``scripts/env.sh``
puts it under the venv) and every later process loads the machine code. No fast-math: the
compiled code keeps IEEE float64 semantics and the operation order of the source, so every
caller of a compiled function (reference loop, nodes, campaigns) gets the same bits.
``error_model='numpy'``: a division by zero gives inf/NaN (caught by the divergence checks)
instead of a Python exception from inside compiled code.

``NUMBA_DISABLE_JIT=1`` runs the same source as plain Python (the benchmark's base).
A process started without ``NUMBA_CACHE_DIR`` (not through the scripts) uses the same cache
when its interpreter is the venv's (``<venv>/numba-cache``).
"""
import copy
import os
import sys

import numba

_VENV_CACHE = os.path.join(sys.prefix, 'numba-cache')
if not numba.config.CACHE_DIR and os.path.isdir(_VENV_CACHE):
    numba.config.CACHE_DIR = _VENV_CACHE

compiled = numba.njit(cache=True, error_model='numpy')


def warm_up(step, core, *args):
    """Run ``step(copy of core, *args)`` once and discard the copy.

    Loads (or compiles) the compiled functions of a per-step path before a run starts, so
    that a node's first input costs neither a compilation nor a cache load (its watchdog
    starts on the first input). Values do not matter, only the argument types: pass what the
    step receives at run time (float64 arrays or 3-tuples of floats, float dt).
    """
    return step(copy.deepcopy(core), *args)
