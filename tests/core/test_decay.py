"""The finite-time criterion of the summary (`rlv_bringup.core.summary.decay`) on systems
whose kind is known, and the fixed windows and sensor-floor bands of the summary.

The decay criterion must call the scalar super-twisting loop and the terminal attractor
``de/dt = -c |e|^(1/2) sgn e`` finite-time, the first-order linear loop exponential and
``g = 1.5`` slower than exponential, whatever floor cuts the decay (each system is
integrated with a step 100 times finer than its sample time, so the classification sees the
system, not its integrator). The windows must hold exactly the rows of their interval, and
nothing for a window the flight did not cover; a band below the sensor floor is raised to
it, and an error that never leaves its band says so.
"""
import math

import numpy as np
import pytest
from rlv_bringup.core import scenarios
from rlv_bringup.core.summary import decay, settling, windows

SAMPLE_S = 1e-3
SUBSTEPS = 10


def super_twisting(k1=0.5, k3=1.0, s0=1.0, duration=20.0):
    """|s| of ds/dt = -k1 |s|^(1/2) sgn s + v, dv/dt = -k3 sgn s (Levant's scalar loop)."""
    n = int(duration / SAMPLE_S)
    s, v, h = s0, 0.0, SAMPLE_S / SUBSTEPS
    out = np.empty(n)
    for i in range(n):
        out[i] = abs(s)
        for _ in range(SUBSTEPS):
            s, v = s + h * (-k1 * math.sqrt(abs(s)) * np.sign(s) + v), v - h * k3 * np.sign(s)
    return np.arange(n) * SAMPLE_S, out


def power_law(g, c=2.0, e0=1.0, duration=10.0):
    """|e| of de/dt = -c |e|^g sgn e (g = 1: the first-order linear loop)."""
    n = int(duration / SAMPLE_S)
    e, h = e0, SAMPLE_S / SUBSTEPS
    out = np.empty(n)
    for i in range(n):
        out[i] = abs(e)
        for _ in range(SUBSTEPS):
            e -= h * c * abs(e) ** g * np.sign(e)
    return np.arange(n) * SAMPLE_S, out


# Floors 2.5 to 4 decades below the peak, as in the flights (2 deg down to about 0.005 deg of
# cruise residual). With Levant's gains (k1 = 1.5, k3 = 1.1) super-twisting contracts |s| by
# 1.6 decades per twist: a floor above 3e-4 leaves fewer than two twists to judge.
@pytest.mark.parametrize('floor', [3e-5, 1e-4, 3e-4])
@pytest.mark.parametrize('system, kind', [
    (lambda: super_twisting(), decay.FINITE_TIME),
    (lambda: super_twisting(k1=1.5, k3=1.1, duration=10.0), decay.FINITE_TIME),
    (lambda: power_law(0.5), decay.FINITE_TIME),
    (lambda: power_law(1.0), decay.EXPONENTIAL),
    (lambda: power_law(1.5, duration=60.0), decay.SLOWER)])
def test_decay_kind_of_systems_of_known_kind(system, kind, floor):
    t, error = system()
    result = decay.decay_kind(t, error, floor)
    assert result['kind'] == kind, result
    assert result['levels'] >= decay.MIN_LEVELS


def test_exponent_is_one_minus_the_power():
    for g in (0.5, 1.0, 1.5):
        t, error = power_law(g, duration=60.0)
        assert decay.decay_kind(t, error, 1e-4)['slope'] == pytest.approx(1.0 - g, abs=0.02)
    t, error = super_twisting()                    # s of super-twisting: g = 1/2
    assert decay.decay_kind(t, error, 1e-4)['slope'] == pytest.approx(0.5, abs=0.1)


def test_decay_within_one_decade_of_the_floor_is_undetermined():
    t, error = power_law(1.0)
    assert decay.decay_kind(t, error, 0.1)['kind'] == decay.UNDETERMINED


def test_windows_hold_their_rows_and_nothing_uncovered():
    dt = 0.01
    t = np.arange(0.0, 100.0, dt)
    error = np.zeros((t.size, 3))
    error[(t >= 77.0) & (t < 77.5), 1] = math.radians(0.3)      # inside the manoeuvre
    error[t < 20.0, 0] = math.radians(2.0)                     # the transient
    torque = np.zeros((t.size, 3))

    class Series:
        def has_data(self, name):
            return False

    block = windows.windows_block(Series(), t, dt, 100.0, error, torque, [4e5] * 3)
    assert block['transient']['attitude_max_deg']['alpha'] == pytest.approx(2.0)
    assert block['cruise']['attitude_norm_max_deg'] == 0.0
    assert block['manoeuvre']['covered'] is False           # the flight ends at 100 s
    assert block['manoeuvre']['attitude_norm_max_deg'] is None
    block = windows.windows_block(Series(), t, dt, 90.0, error, torque, [4e5] * 3)
    assert block['manoeuvre']['covered'] is False           # [77, 150) needs 150 s
    short = windows.window_figures(Series(), t, dt, 100.0, error, torque, [4e5] * 3, 70.0, 80.0)
    assert short['attitude_max_deg']['beta'] == pytest.approx(0.3)
    assert short['saturated_s'] == 0.0


def test_band_is_raised_to_the_sensor_floor_and_never_left_says_so():
    spec = scenarios.resolve(gains='shaped_proportional', profile='realistic', duration_s=1.0)
    attitude_floor, rate_floor = scenarios.sensor_floors(spec.params)
    sigma = math.hypot(1.7453e-4, 8.7266e-4)                 # realistic.yaml, noise_scale 1
    assert attitude_floor == pytest.approx(math.degrees(3 * math.sqrt(3) * sigma), rel=1e-6)
    assert scenarios.sensor_floors(scenarios.resolve(duration_s=1.0).params) == (0.0, 0.0)
    t = np.arange(0.0, 30.0, 0.01)
    attitude = np.zeros((t.size, 3))
    attitude[:, 0] = 0.2 * np.exp(-t)                        # above 0.1, below the floor
    rates = np.full((t.size, 3), 0.01)                       # never leaves 0.5 deg/s
    block = settling.settling_block(t, attitude, rates, attitude_floor, rate_floor)
    assert block['outer']['band_deg'] == pytest.approx(attitude_floor)
    assert block['outer']['left_band'] is False and block['outer']['converged_s'] == 0.0
    assert block['inner']['band_deg_s'] == 0.5 and block['inner']['left_band'] is False
    ideal = settling.settling_block(t, attitude, rates, 0.0, 0.0)
    assert ideal['outer']['left_band'] is True
    assert ideal['outer']['converged_s'] == pytest.approx(math.log(2.0), abs=0.011)


def _box_cox_by_lstsq(times, levels):
    """The definition of `decay.box_cox_exponent`, one least-squares fit per exponent."""
    x = np.log(levels / levels[0])
    design = np.column_stack((times - times[0], np.ones_like(times)))
    best, best_r2 = 0.0, -math.inf
    for b in decay.BOX_COX_GRID:
        y = x if b == 0.0 else np.expm1(b * x) / b
        coefficients, *_ = np.linalg.lstsq(design, y, rcond=None)
        spread = np.sum((y - y.mean()) ** 2)
        if spread > 0.0:
            r2 = 1.0 - np.sum((y - design @ coefficients) ** 2) / spread
            if r2 > best_r2:
                best, best_r2 = float(b), r2
    return best


def test_box_cox_exponent_is_the_best_least_squares_line_over_the_grid():
    # Quarter-decade record lows (what decay_kind fits) of power-law decays with noise.
    rng = np.random.default_rng(20261218)
    for _ in range(50):
        points = int(rng.integers(decay.MIN_LEVELS + 1, decay.FIT_POINTS + 1))
        g = rng.uniform(-0.5, 2.5)
        drops = 10.0 ** (-(1.0 + rng.uniform(0.0, 1.5, points - 1)) / decay.LEVELS_PER_DECADE)
        levels = rng.uniform(0.1, 10.0) * np.cumprod(np.concatenate(([1.0], drops)))
        gaps = levels[1:] ** (1.0 - g) * rng.uniform(0.5, 1.5, points - 1)
        times = np.concatenate(([0.0], np.cumsum(gaps / gaps.max())))
        assert decay.box_cox_exponent(times, levels) == _box_cox_by_lstsq(times, levels)
