"""One decorator for every compiled per-step function of the flight software.

``compiled`` is ``numba.njit`` with the on-disk cache: a function is compiled once per
machine (``scripts/setup.sh`` warms the cache, ``NUMBA_CACHE_DIR`` in ``scripts/env.sh``
puts it under the venv) and every later process loads the machine code. No fast-math: the
compiled code keeps IEEE float64 semantics and the operation order of the source, so every
caller of a compiled function (reference loop, nodes, campaigns) gets the same bits.
``error_model='numpy'``: a division by zero gives inf/NaN (caught by the divergence checks)
instead of a Python exception from inside compiled code.

``NUMBA_DISABLE_JIT=1`` runs the same source as plain Python (the benchmark's base).
"""
import numba

compiled = numba.njit(cache=True, error_model='numpy')
