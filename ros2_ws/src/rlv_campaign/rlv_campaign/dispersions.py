"""Drawing the dispersed values of each run, reproducibly and paired across scenarios.

Executive summary
-----------------
Run ``i`` of a campaign with seed ``S`` draws from its own generator,
``numpy.random.default_rng(run_seed(S, i))`` where ``run_seed`` is the first 64-bit word of
``SeedSequence(S, spawn_key=(i,))`` (the i-th child of ``SeedSequence(S).spawn``): runs are
statistically independent, a run's values do not depend on how many runs the campaign has,
and the ``seed`` column of the results table alone reproduces the draw. The values depend on
the run only, never on the scenario: every scenario flies the same vehicles (common random
numbers), so scheme differences are paired.

The dispersions are drawn in the order of the campaign file, one uniform variate each:

* ``normal``: truncated to [mean - 3 sigma, mean + 3 sigma] intersected with the bounds, by
  inverse transform, ``x = mean + sigma Phi^-1(Phi(a) + u (Phi(b) - Phi(a)))`` (exact, one
  variate per value, so adding a dispersion at the end never changes the earlier ones);
* ``uniform``: ``x = low + u (high - low)``;
* ``log_uniform``: ``x = low (high / low)^u`` (uniform in log x: a sweep over decades);
* ``list``: ``values[floor(u n)]``.
"""
import math

import numpy as np
from scipy import special


def run_seed(campaign_seed, run):
    """The 64-bit seed of run ``run`` (int), spawned from the campaign seed."""
    sequence = np.random.SeedSequence(campaign_seed, spawn_key=(int(run),))
    return int(sequence.generate_state(1, np.uint64)[0])


def draw_one(dispersion, uniform):
    """The value of one `Dispersion` for the uniform variate ``uniform`` in [0, 1)."""
    if dispersion.distribution == 'uniform':
        return dispersion.low + uniform * (dispersion.high - dispersion.low)
    if dispersion.distribution == 'log_uniform':
        return dispersion.low * (dispersion.high / dispersion.low) ** uniform
    if dispersion.distribution == 'list':
        values = dispersion.values
        return values[min(int(uniform * len(values)), len(values) - 1)]
    lo = special.ndtr((dispersion.low - dispersion.mean) / dispersion.sigma)
    hi = special.ndtr((dispersion.high - dispersion.mean) / dispersion.sigma)
    z = float(special.ndtri(lo + uniform * (hi - lo)))
    value = dispersion.mean + dispersion.sigma * z
    # The inverse CDF may round a hair outside the interval at its ends.
    return min(max(value, dispersion.low), dispersion.high)


def draw(dispersions, seed):
    """``{key: value}`` of every dispersion for a run seeded with ``seed`` (see `run_seed`)."""
    rng = np.random.default_rng(seed)
    uniforms = rng.random(len(dispersions))
    return {d.key: float(draw_one(d, float(u))) for d, u in zip(dispersions, uniforms)}


def sensor_seed(seed):
    """The plant's sensor-noise seed of a run seeded with ``seed`` (a 31-bit integer)."""
    return int(seed) & 0x7FFFFFFF


def draw_run(spec, run):
    """``(seed, {key: value})`` of run ``run`` of a `CampaignSpec`."""
    seed = run_seed(spec.seed, run)
    values = draw(spec.dispersions, seed)
    if not all(math.isfinite(v) for v in values.values()):
        raise ValueError(f'run {run}: a dispersed value is not finite: {values}')
    return seed, values
