"""The summary and the time series on synthetic data with known answers (no simulation).

Each figure of ``docs/summary-schema.md`` is checked against a value computed by hand from a
constructed signal: a known peak, a known entry into the convergence band, a known
saturation duration, a known observer error. Tolerances are float64 round-off.
"""
import json
import math
import os

import numpy as np
import pytest
from rlv_bringup.core import closed_loop, scenarios
from rlv_bringup.core import summary as summary_mod
from rlv_bringup.core import timeseries as tsc
from rlv_bringup.core.summary.columns import SeriesColumns
from rlv_bringup.core.timeseries import TimeSeries, TimeSeriesError

DT = 0.01
EXACT = 1e-12
LIMIT = 4.0e5


def _synthetic(steps=2000, *, converge_at=1.0, spike_at=None, saturate_until=0.5):
    """Series with a decaying-then-zero attitude error, known torques and observer errors."""
    series = TimeSeries()
    for k in range(steps):
        t = k * DT
        error = 0.02 * max(0.0, 1.0 - t / converge_at)  # rad, linear decay to 0 at converge_at
        if spike_at is not None and abs(t - spike_at) < 0.5 * DT:
            error = math.radians(3.0)
        torque = LIMIT if t < saturate_until - 0.5 * DT else 1.0e5 * math.sin(t)
        row = {
            't': t, 'alpha': 0.5 + error, 'beta': -0.5 * error, 'gamma': math.pi,
            'alpha_d': 0.5, 'beta_d': 0.0, 'gamma_d': math.pi,
            'wx': -0.4 * math.sin(t), 'wy': 0.01, 'wz': 0.02,
            'omega_c_x': -0.4 * math.sin(t), 'omega_c_y': 0.01, 'omega_c_z': 0.02 + error,
            'M_x': torque, 'M_y': -0.5 * torque, 'M_z': 0.0,
            'M_demand_x': 10.0 * LIMIT if t < saturate_until - 0.5 * DT else torque,
            'M_demand_y': 0.0, 'M_demand_z': 0.0,
            'Df_hat_x': 0.1, 'Df_hat_y': 0.0, 'Df_hat_z': 0.0,
            'Df_true_x': 0.1 + (0.3 if k == 5 else 0.0), 'Df_true_y': 0.0, 'Df_true_z': 0.0,
            'Dd_hat_x': 0.0, 'Dd_hat_y': 0.0, 'Dd_hat_z': 0.0,
            'Dd_true_x': 0.0, 'Dd_true_y': 0.2, 'Dd_true_z': 0.0,
            'mach': 20.0 - t, 'altitude': 7.0e4 - t, 'qbar': 100.0 * t,
        }
        series.append(row)
    return series


def _scenario():
    return {'name': 'synthetic', 'dt': DT, 'torque_limit_Nm': LIMIT}


def test_peaks_and_signs():
    summary = summary_mod.summarize(_synthetic(), _scenario(), wall_time_s=2.0)
    assert summary['steps'] == 2000
    assert summary['duration_s'] == pytest.approx(20.0, abs=EXACT)
    assert summary['real_time_factor'] == pytest.approx(10.0, abs=EXACT)
    peak = summary['max_abs_attitude_error_deg']
    assert peak['alpha'] == pytest.approx(math.degrees(0.02), abs=EXACT)
    assert peak['beta'] == pytest.approx(math.degrees(0.01), abs=EXACT)
    assert peak['gamma'] == pytest.approx(0.0, abs=EXACT)
    rate = np.array([-0.4 * math.sin(k * DT) for k in range(2000)])
    assert summary['max_abs_rate_deg_s']['wx'] == pytest.approx(
        math.degrees(np.abs(rate).max()), abs=EXACT)
    # The paper reports the signed peak (-24.18 deg/s): the sign of the extreme is kept.
    assert summary['peak_rate_deg_s']['wx'] == pytest.approx(
        math.degrees(rate[np.argmax(np.abs(rate))]), abs=EXACT)
    assert summary['max_abs_torque_Nm'] == {'x': LIMIT, 'y': LIMIT / 2, 'z': 0.0}


def test_convergence_time_is_first_entry_held_for_the_hold_window():
    summary = summary_mod.summarize(_synthetic(), _scenario(), wall_time_s=1.0)
    # Error norm 0.02*sqrt(1.25)*(1 - t) rad is within 0.1 deg once t >= 1 - 0.1deg/(...).
    norm0 = math.degrees(0.02 * math.sqrt(1.25))
    t_enter = 1.0 - summary_mod.OUTER_BAND_DEG / norm0
    expected = math.ceil(t_enter / DT - 1e-9) * DT
    outer = summary['convergence_time_s']['outer']
    assert outer == pytest.approx(expected, abs=1e-9)
    assert summary['convergence']['outer']['settled_to_end_s'] == pytest.approx(outer, abs=1e-9)
    # Inner: rate error is the same error on wz only, band 0.5 deg/s.
    t_inner = 1.0 - summary_mod.INNER_BAND_DEG_S / math.degrees(0.02)
    assert summary['convergence_time_s']['inner'] == pytest.approx(
        math.ceil(t_inner / DT - 1e-9) * DT, abs=1e-9)


def test_a_late_spike_does_not_move_convergence_but_shows_after_it():
    summary = summary_mod.summarize(_synthetic(spike_at=15.0), _scenario(), wall_time_s=1.0)
    assert summary['convergence_time_s']['outer'] < 1.0
    assert summary['convergence']['outer']['settled_to_end_s'] == pytest.approx(15.01, abs=1e-9)
    after = summary['max_abs_attitude_error_after_convergence_deg']
    assert after['alpha'] == pytest.approx(3.0, abs=1e-9)


def test_never_converging_gives_none():
    series = _synthetic(steps=300, converge_at=100.0)
    summary = summary_mod.summarize(series, _scenario(), wall_time_s=1.0)
    assert summary['convergence_time_s']['outer'] is None
    assert all(v is None for v in
               summary['max_abs_attitude_error_after_convergence_deg'].values())


def test_convergence_needs_the_full_hold():
    t = np.arange(0, 10.0, DT)
    norm = np.where((t > 2.0) & (t < 4.0), 0.0, 1.0)      # 2 s inside: too short
    norm[t >= 6.0] = 0.0                                   # 4 s to the end: too short too
    assert summary_mod.convergence_time(t, norm, 0.5, hold_s=5.0) is None
    assert summary_mod.convergence_time(t, norm, 0.5, hold_s=1.5) == pytest.approx(2.01)
    assert summary_mod.settled_time(t, norm, 0.5) == pytest.approx(6.0)
    norm[-1] = 1.0
    assert summary_mod.settled_time(t, norm, 0.5) is None


def test_angle_wrap_of_the_roll_error():
    """Roll near 180 deg: -pi + 0.01 against a command of pi is an error of 0.01, not 2 pi."""
    series = _synthetic(steps=10)
    data = TimeSeries()
    for k in range(len(series)):
        row = dict(zip(series.columns, series.to_array()[k]))
        row['gamma'] = -math.pi + 0.01
        data.append(row)
    summary = summary_mod.summarize(data, _scenario(), wall_time_s=1.0)
    assert summary['max_abs_attitude_error_deg']['gamma'] == pytest.approx(
        math.degrees(0.01), abs=1e-9)


def test_torque_saturation_and_demand():
    summary = summary_mod.summarize(_synthetic(), _scenario(), wall_time_s=1.0)
    torque = summary['torque']
    assert torque['limit_Nm'] == {'x': LIMIT, 'y': LIMIT, 'z': LIMIT}
    assert torque['applied_over_limit'] == pytest.approx({'x': 1.0, 'y': 0.5, 'z': 0.0})
    assert torque['saturated_time_s'] == pytest.approx(0.5, abs=1e-9)
    assert torque['saturated_time_per_axis_s'] == pytest.approx(
        {'x': 0.5, 'y': 0.0, 'z': 0.0}, abs=1e-9)
    assert torque['last_saturated_t_s'] == pytest.approx(0.49, abs=1e-9)
    assert torque['max_abs_demand_Nm']['x'] == pytest.approx(10 * LIMIT)
    assert torque['demand_over_limit']['x'] == pytest.approx(10.0)


def test_per_axis_torque_limit():
    scenario = dict(_scenario(), torque_limit_Nm=[LIMIT, 2 * LIMIT, LIMIT])
    torque = summary_mod.summarize(_synthetic(), scenario, wall_time_s=1.0)['torque']
    assert torque['limit_Nm'] == {'x': LIMIT, 'y': 2 * LIMIT, 'z': LIMIT}
    assert torque['applied_over_limit']['y'] == pytest.approx(0.25)
    with pytest.raises(ValueError, match='torque limit'):
        summary_mod.summarize(_synthetic(steps=5), dict(scenario, torque_limit_Nm=[1, 0, 1]),
                              1.0)


def test_observer_errors():
    summary = summary_mod.summarize(_synthetic(), _scenario(), wall_time_s=1.0)
    outer = summary['observer_estimation_error']['outer']
    assert outer['max'] == pytest.approx(0.3, abs=EXACT)
    assert outer['rms'] == pytest.approx(math.sqrt(0.09 / (3 * 2000)), abs=EXACT)
    # The step-5 blip (t = 0.05 s) is before convergence: it is gone afterwards.
    assert outer['after_convergence']['max'] == pytest.approx(0.0, abs=EXACT)
    inner = summary['observer_estimation_error']['inner']
    assert inner['max'] == pytest.approx(0.2, abs=EXACT)
    assert inner['per_axis_rms'] == pytest.approx({'x': 0.0, 'y': 0.2, 'z': 0.0}, abs=EXACT)


def test_end_state_and_strict_json(tmp_path):
    series = _synthetic(steps=100)
    data = TimeSeries()
    for k, row in enumerate(series.to_array()):
        values = dict(zip(series.columns, row))
        if k == 99:
            values['alpha'] = math.nan                  # a run that blew up at its last step
            values['mach'] = math.nan
        data.append(values)
    summary = summary_mod.summarize(data, _scenario(), 1.0, status='diverged', message='NaN')
    assert summary['status'] == 'diverged' and summary['finite'] is False
    assert summary['end']['mach'] == pytest.approx(20.0 - 0.98, abs=EXACT)
    path = tmp_path / 'summary.json'
    summary_mod.write_summary(summary, path)
    assert json.loads(path.read_text())['message'] == 'NaN'
    assert summary_mod.read_summary(path) == json.loads(json.dumps(summary))


def test_missing_required_column_is_named():
    series = TimeSeries(('t', 'alpha'))
    series.append({'t': 0.0, 'alpha': 0.0})
    with pytest.raises(TimeSeriesError, match='beta'):
        summary_mod.summarize(series, _scenario(), 1.0)
    with pytest.raises(ValueError, match='dt'):
        summary_mod.summarize(_synthetic(steps=3), {'name': 'x'}, 1.0)


def test_timeseries_csv_round_trip_is_exact(tmp_path):
    series = _synthetic(steps=50)
    path = tmp_path / 'run.csv'
    series.to_csv(path)
    back = TimeSeries.from_csv(path)
    assert back.columns == series.columns
    np.testing.assert_array_equal(back.to_array(), series.to_array())
    assert set(tsc.REQUIRED_COLUMNS) <= set(back.columns)


def test_timeseries_rejects_bad_input(tmp_path):
    series = TimeSeries(('t', 'a'))
    with pytest.raises(TimeSeriesError, match="'b'"):
        series.append({'t': 0.0, 'b': 1.0})
    assert len(series) == 0
    with pytest.raises(TimeSeriesError, match='2 columns'):
        series.append_array([1.0])
    with pytest.raises(TimeSeriesError, match='duplicate'):
        TimeSeries(('t', 't'))
    with pytest.raises(TimeSeriesError, match='no column'):
        series.column('zz')
    bad = tmp_path / 'bad.csv'
    bad.write_text('t,alpha\n0.0,0.1\n')
    with pytest.raises(TimeSeriesError, match='lacks column'):
        TimeSeries.from_csv(bad)
    with pytest.raises(TimeSeriesError, match='cannot read'):
        TimeSeries.from_csv(tmp_path / 'missing.csv')
    bad.write_text(','.join(tsc.REQUIRED_COLUMNS) + '\n' + ','.join(['x'] * 16) + '\n')
    with pytest.raises(TimeSeriesError, match='line 2'):
        TimeSeries.from_csv(bad)


def test_timeseries_grows_past_its_capacity():
    series = TimeSeries(('t',), capacity=2)
    for k in range(100):
        series.append({'t': float(k)})
    np.testing.assert_array_equal(series['t'], np.arange(100.0))


def test_peak_relative_convergence_on_a_known_pulse():
    # Norm rises linearly to 2.0 at t = 1 s, decays linearly to 0 at t = 3 s, then stays 0.
    t = np.arange(0, 1001) * DT
    norm = np.where(t <= 1.0, 2.0 * t, np.maximum(0.0, 2.0 - (t - 1.0)))
    peak, t_peak, converged = summary_mod.peak_relative_convergence(t, norm, 0.1, 5.0)
    assert peak == pytest.approx(2.0, abs=EXACT)
    assert t_peak == pytest.approx(1.0, abs=EXACT)
    # 10 % of the peak = 0.2, reached on the decay at t = 2.8 s (first sample <= 0.2).
    first = t[(t > 1.0) & (norm <= 0.2 + 1e-12)][0]
    assert converged == pytest.approx(first, abs=EXACT)
    assert 2.79 < converged < 2.81
    # The rise before the peak is below 10 % too, but it does not count (it is before t_peak).
    assert summary_mod.peak_relative_convergence(t, norm, 0.1, 8.0)[2] is None


def test_peak_relative_convergence_degenerate_inputs():
    t = np.arange(0, 10) * DT
    assert summary_mod.peak_relative_convergence(t, np.full(10, np.nan)) == (None, None, None)
    assert summary_mod.peak_relative_convergence(t, np.zeros(10))[2] is None


def test_inner_error_inside_the_band_gets_a_peak_relative_time():
    # The synthetic rate error is omega_c_z - wz = error: at most 0.02 rad = 1.15 deg/s, so it
    # leaves the 0.5 deg/s band; its peak is at t = 0 and it is 0 from t = 1 s.
    summary = summary_mod.summarize(_synthetic(), _scenario(), wall_time_s=1.0)
    inner = summary['convergence']['inner']
    assert inner['peak_deg_s'] == pytest.approx(math.degrees(0.02), abs=EXACT)
    assert inner['peak_t_s'] == pytest.approx(0.0, abs=EXACT)
    assert inner['peak_fraction'] == summary_mod.PEAK_FRACTION
    # error <= 0.1 * 0.02 from 0.02 (1 - t) <= 0.002, i.e. t >= 0.9 s.
    assert inner['below_fraction_of_peak_s'] == pytest.approx(0.9, abs=DT + EXACT)
    end = summary['torque']['after_transient_from_s']
    assert end == pytest.approx(max(summary['convergence']['outer']['converged_s'],
                                    inner['below_fraction_of_peak_s']), abs=EXACT)


def test_torque_after_the_transient():
    # Saturated (M_x = LIMIT) until 0.5 s, then 1e5 sin(t): after the transient the peak is
    # that of the sine over the remaining rows, the step change that of its difference.
    series = _synthetic(saturate_until=0.5)
    summary = summary_mod.summarize(series, _scenario(), wall_time_s=1.0)
    start = summary['torque']['after_transient_from_s']
    assert start is not None and start > 0.5
    t = series.column('t')
    m_x = series.column('M_x')[t >= start]
    assert summary['torque']['max_abs_after_transient_Nm']['x'] == pytest.approx(
        np.abs(m_x).max(), abs=EXACT)
    assert summary['torque']['max_abs_step_change_after_transient_Nm']['x'] == pytest.approx(
        np.abs(np.diff(m_x)).max(), abs=EXACT)
    assert summary['torque']['max_abs_after_transient_Nm']['x'] < LIMIT


# --- Transients: overshoot after the first zero crossing, times and origins of the maxima ---

def _tracking_series(t, error_deg, command_deg=None, torque=None, rate_error=None):
    """Rows whose attitude error is ``error_deg`` (n, 3) about ``command_deg`` (n, 3), with a
    roll-rate error ``rate_error`` (n,) [rad/s] (default none)."""
    n = len(t)
    rate_error = np.zeros(n) if rate_error is None else rate_error
    if command_deg is None:
        command_deg = np.tile([51.0, 0.0, 180.0], (n, 1))
    if torque is None:
        torque = np.zeros((n, 3))
    command = np.radians(command_deg)
    attitude = command + np.radians(error_deg)
    series = TimeSeries()
    for k in range(n):
        row = {'t': t[k], 'wx': 0.0, 'wy': 0.0, 'wz': 0.0,
               'omega_c_x': -rate_error[k], 'omega_c_y': 0.0, 'omega_c_z': 0.0}
        row.update(zip(tsc.ATTITUDE_COLUMNS, attitude[k]))
        row.update(zip(tsc.COMMAND_COLUMNS, command[k]))
        row.update(zip(tsc.TORQUE_COLUMNS, torque[k]))
        series.append(row)
    return series


def _damped_cosine(t, amplitude, tau, omega):
    return -amplitude * np.exp(-t / tau) * np.cos(omega * t)


def test_overshoot_of_a_damped_cosine_has_its_closed_form():
    """e = -A exp(-t/tau) cos(w t): first zero at pi/(2w); the lobe after it peaks where
    tan(w t) = -1/(w tau), i.e. t* = (pi - atan(1/(w tau)))/w, at
    e(t*) = A exp(-t*/tau) w tau / sqrt(1 + (w tau)^2)."""
    amplitude, tau, omega = 2.05, 1.0, 2.0
    t = np.arange(3000) * DT
    error = np.zeros((len(t), 3))
    error[:, 1] = _damped_cosine(t, amplitude, tau, omega)
    summary = summary_mod.summarize(_tracking_series(t, error), _scenario(), 1.0)
    beta = summary['attitude_overshoot']['beta']
    t_star = (math.pi - math.atan(1.0 / (omega * tau))) / omega
    exact = amplitude * math.exp(-t_star / tau) * omega * tau / math.hypot(1.0, omega * tau)
    # A sampled extreme is within max|e''| dt^2 / 8 of the continuous one, its time within dt.
    sampling = amplitude * (omega + 1.0 / tau) ** 2 * DT ** 2 / 8.0 + 1e-9
    assert beta['overshoot_deg'] == pytest.approx(exact, abs=sampling)
    assert beta['overshoot_t_s'] == pytest.approx(t_star, abs=DT)
    assert beta['first_peak_deg'] == pytest.approx(-amplitude, abs=1e-9)
    assert beta['overshoot_ratio'] == pytest.approx(exact / amplitude,
                                                    abs=sampling / amplitude)
    first_zero = math.pi / (2.0 * omega)
    assert first_zero <= beta['first_zero_crossing_s'] < first_zero + DT
    # Settling: the sample after the last one outside 0.1 deg (the run ends well inside).
    outside = np.flatnonzero(np.abs(error[:, 1]) > summary_mod.OUTER_BAND_DEG)
    assert beta['settling_time_s'] == pytest.approx(t[outside[-1] + 1], abs=1e-12)


def test_a_decay_that_never_crosses_zero_has_no_overshoot():
    """e = A exp(-t/tau) > 0: overshoot 0, no crossing, settled at tau ln(A / 0.1 deg)."""
    amplitude, tau = 1.0, 0.5
    t = np.arange(1500) * DT
    error = np.zeros((len(t), 3))
    error[:, 0] = amplitude * np.exp(-t / tau)
    summary = summary_mod.summarize(_tracking_series(t, error), _scenario(), 1.0)
    alpha = summary['attitude_overshoot']['alpha']
    assert alpha['overshoot_deg'] == 0.0 and alpha['overshoot_ratio'] == 0.0
    assert alpha['first_zero_crossing_s'] is None and alpha['overshoot_t_s'] is None
    assert alpha['first_peak_deg'] == pytest.approx(amplitude, abs=1e-12)
    entry = tau * math.log(amplitude / summary_mod.OUTER_BAND_DEG)
    assert alpha['settling_time_s'] == pytest.approx(math.ceil(entry / DT - 1e-9) * DT,
                                                     abs=1e-9)
    # An axis that never leaves the band: no first peak, settled from the start.
    beta = summary['attitude_overshoot']['beta']
    assert beta['overshoot_deg'] == 0.0 and beta['first_peak_deg'] is None
    assert beta['settling_time_s'] == 0.0


def test_sub_band_noise_before_the_excursion_does_not_set_the_sign():
    """An error that starts at +0.01 deg (inside the band), then swings to -1 and back
    through zero to +0.5 deg: the reference sign is the swing's, the overshoot +0.5."""
    t = np.arange(2000) * DT
    swing = np.where(t < 1.0, -np.sin(math.pi * t), 0.5 * np.sin(math.pi * (t - 1.0)))
    swing[t >= 2.0] = 0.0
    error = np.zeros((len(t), 3))
    error[:, 2] = np.where(t < 0.05, 0.01, swing)
    gamma = summary_mod.summarize(_tracking_series(t, error), _scenario(),
                                  1.0)['attitude_overshoot']['gamma']
    assert gamma['first_peak_deg'] == pytest.approx(-1.0, abs=1e-12)
    assert gamma['overshoot_deg'] == pytest.approx(0.5, abs=1e-12)
    assert gamma['overshoot_t_s'] == pytest.approx(1.5, abs=1e-9)
    assert gamma['overshoot_ratio'] == pytest.approx(0.5, abs=1e-12)
    assert 1.0 < gamma['first_zero_crossing_s'] <= 1.0 + DT + 1e-9


def test_a_later_excursion_is_not_the_transient_overshoot():
    """After the axis has settled, a manoeuvre error of either sign is not an overshoot."""
    t = np.arange(4000) * DT
    error = np.zeros((len(t), 3))
    error[:, 1] = -2.0 * np.exp(-t / 0.3)
    error[(t > 20.0) & (t < 21.0), 1] = 1.5           # opposite sign, long after settling
    beta = summary_mod.summarize(_tracking_series(t, error), _scenario(),
                                 1.0)['attitude_overshoot']['beta']
    assert beta['overshoot_deg'] == 0.0 and beta['first_zero_crossing_s'] is None
    assert beta['settling_time_s'] < 2.0


def _manoeuvre_case():
    """A roll command ramping at 10 deg/s over 20-25 s across +-180 deg (wrapped), a beta
    initial error decaying from -2.05 deg, spikes in alpha inside and in gamma after the
    manoeuvre, torque peaks at the start (x), inside the manoeuvre (y) and in cruise (z)."""
    t = np.arange(5000) * DT
    roll = 170.0 + 10.0 * np.clip(t - 20.0, 0.0, 5.0)
    command = np.column_stack([np.full(len(t), 51.0), np.zeros(len(t)),
                               np.degrees(summary_mod.wrap_angle(np.radians(roll)))])
    error = np.zeros((len(t), 3))
    error[:, 1] = -2.05 * np.exp(-t / 0.3)
    error[np.isclose(t, 22.0), 0] = 0.5
    error[np.isclose(t, 40.0), 2] = 0.3
    torque = np.zeros((len(t), 3))
    torque[t < 0.5, 0] = LIMIT
    torque[np.isclose(t, 27.0), 1] = 2.0e5
    torque[np.isclose(t, 33.0), 2] = -1.0e5
    rate_error = 0.01 * np.exp(-t / 0.3)      # so that the inner loop has a transient too
    return t, _tracking_series(t, error, command, torque, rate_error)


def test_manoeuvre_windows_from_the_command_rate():
    t, series = _manoeuvre_case()
    summary = summary_mod.summarize(series, _scenario(), 1.0)
    windows = summary['peak_origin']['manoeuvre_windows_s']
    # Backward differences are 10 deg/s from the sample after 20 s to 25 s (the wrap at
    # 180 deg is not a jump); the window is that stretch with the margin on both sides.
    margin = summary_mod.MANOEUVRE_MARGIN_S
    assert len(windows) == 1
    assert windows[0][0] == pytest.approx(20.0 + DT - margin, abs=1e-9)
    assert windows[0][1] == pytest.approx(25.0 + margin, abs=1e-9)
    # Two stretches closer than two margins merge; the margin stops at the ends of the run.
    command = np.zeros((len(t), 3))
    command[:, 2] = np.radians(2.0 * sum(np.clip(t - start, 0.0, 0.5)
                                         for start in (1.0, 8.0, 48.0)))   # 2 deg/s, 0.5 s
    np.testing.assert_allclose(summary_mod.manoeuvre_windows(t, command),
                               [[0.0, 8.5 + margin], [48.01 - margin, t[-1]]], atol=1e-9)
    rate = summary_mod.command_rate_norm(t, series.columns_array(tsc.COMMAND_COLUMNS))
    assert rate.max() == pytest.approx(math.radians(10.0), rel=1e-6)


def test_each_maximum_is_timed_and_classified():
    _, series = _manoeuvre_case()
    summary = summary_mod.summarize(series, _scenario(), 1.0)
    origin = summary['peak_origin']
    end = summary['convergence']['outer']['converged_s']
    assert origin['attitude_transient_end_s'] == end and 0.5 < end < 2.0
    whole = origin['max_abs_attitude_error']
    assert whole['t_s'] == pytest.approx({'alpha': 22.0, 'beta': 0.0, 'gamma': 40.0},
                                         abs=1e-9)
    assert whole['origin'] == {'alpha': 'manoeuvre', 'beta': 'initial_transient',
                               'gamma': 'cruise'}
    after = origin['max_abs_attitude_error_after_convergence']
    assert after['t_s']['alpha'] == pytest.approx(22.0, abs=1e-9)
    assert after['origin']['alpha'] == 'manoeuvre' and after['origin']['gamma'] == 'cruise'
    # The after-convergence maximum of beta is the decay's first sample at or after `end`.
    assert after['t_s']['beta'] == pytest.approx(end, abs=1e-9)
    torque = origin['max_abs_torque']
    assert origin['torque_transient_end_s'] == summary['torque']['after_transient_from_s']
    assert torque['t_s'] == pytest.approx({'x': 0.0, 'y': 27.0, 'z': 33.0}, abs=1e-9)
    assert torque['origin'] == {'x': 'initial_transient', 'y': 'manoeuvre', 'z': 'cruise'}


def test_maxima_by_origin():
    """Per origin the largest error of its own samples: the initial beta error, the alpha
    spike inside the manoeuvre, the gamma spike in cruise; an axis with no error in an
    origin has 0 there (at the first sample of that origin)."""
    t, series = _manoeuvre_case()
    summary = summary_mod.summarize(series, _scenario(), 1.0)
    origin = summary['peak_origin']
    end = origin['attitude_transient_end_s']
    errors = origin['max_abs_attitude_error_by_origin_deg']
    assert errors['initial_transient']['max']['beta'] == pytest.approx(2.05, abs=1e-9)
    assert errors['initial_transient']['t_s']['beta'] == 0.0
    assert errors['manoeuvre']['max']['alpha'] == pytest.approx(0.5, abs=1e-9)
    assert errors['manoeuvre']['t_s']['alpha'] == pytest.approx(22.0, abs=1e-9)
    assert errors['cruise']['max']['gamma'] == pytest.approx(0.3, abs=1e-9)
    assert errors['cruise']['max']['alpha'] == 0.0
    assert errors['cruise']['t_s']['alpha'] == pytest.approx(end, abs=1e-9)
    # The beta decay goes on after the transient: its cruise maximum is the first sample.
    assert errors['cruise']['max']['beta'] == pytest.approx(
        2.05 * math.exp(-errors['cruise']['t_s']['beta'] / 0.3), rel=1e-9)
    torques = origin['max_abs_torque_by_origin_Nm']
    assert torques['initial_transient']['max'] == {'x': LIMIT, 'y': 0.0, 'z': 0.0}
    assert torques['manoeuvre']['max']['y'] == 2.0e5
    assert torques['cruise']['max']['z'] == 1.0e5
    assert torques['cruise']['t_s']['z'] == pytest.approx(33.0, abs=1e-9)


def test_maxima_per_manoeuvre_window():
    """Three roll manoeuvres (0.5-1.5 s, 20-25 s, 40-42 s): per window the largest error of
    its samples after the initial transient, so a spike inside the transient (0.6 s) is not
    window 0's figure."""
    t, series = _manoeuvre_case()
    data = TimeSeries()
    for row in series.to_array():
        values = dict(zip(series.columns, row))
        extra_roll = math.radians(10.0 * (np.clip(values['t'] - 0.5, 0.0, 1.0)
                                          + np.clip(values['t'] - 40.0, 0.0, 2.0)))
        values['gamma_d'] += extra_roll
        values['gamma'] += extra_roll
        if abs(values['t'] - 0.6) < 0.5 * DT:
            values['alpha'] += math.radians(5.0)
        if abs(values['t'] - 41.0) < 0.5 * DT:
            values['alpha'] += math.radians(0.2)
        data.append(values)
    summary = summary_mod.summarize(data, _scenario(), 1.0)
    origin = summary['peak_origin']
    end = origin['attitude_transient_end_s']
    assert 0.6 < end < 6.5
    margin = summary_mod.MANOEUVRE_MARGIN_S
    np.testing.assert_allclose(origin['manoeuvre_windows_s'],
                               [[0.0, 1.5 + margin], [20.01 - margin, 25.0 + margin],
                                [40.01 - margin, 42.0 + margin]], atol=1e-9)
    per_window = origin['max_abs_attitude_error_per_manoeuvre_deg']
    assert per_window[0]['max']['alpha'] == 0.0
    assert per_window[0]['t_s']['alpha'] == pytest.approx(end, abs=1e-9)
    assert per_window[1]['max']['alpha'] == pytest.approx(0.5, abs=1e-9)
    assert per_window[1]['t_s']['alpha'] == pytest.approx(22.0, abs=1e-9)
    assert per_window[2]['max']['alpha'] == pytest.approx(0.2, abs=1e-9)
    assert per_window[2]['max']['gamma'] == pytest.approx(0.3, abs=1e-9)   # the 40 s spike
    # The whole-run alpha maximum is the transient spike.
    assert origin['max_abs_attitude_error']['t_s']['alpha'] == pytest.approx(0.6, abs=1e-9)
    assert origin['max_abs_attitude_error']['origin']['alpha'] == 'initial_transient'


def test_origins_without_a_converged_transient():
    t = np.arange(300) * DT
    error = np.full((len(t), 3), 1.0)
    summary = summary_mod.summarize(_tracking_series(t, error), _scenario(), 1.0)
    origin = summary['peak_origin']
    assert set(origin['max_abs_attitude_error']['origin'].values()) == {'not_converged'}
    assert set(origin['max_abs_attitude_error_after_convergence']['t_s'].values()) == {None}
    assert summary_mod.peak_origin(None, 1.0, []) is None
    by_origin = origin['max_abs_attitude_error_by_origin_deg']
    assert all(v is None for block in by_origin.values() for v in block['max'].values())


def test_headline_names_the_overshoot_and_the_origin():
    t = np.arange(3000) * DT
    error = np.zeros((len(t), 3))
    error[:, 0] = 0.5 * np.exp(-t / 0.2)                  # leaves the band, never crosses
    error[:, 1] = _damped_cosine(t, 2.05, 1.0, 2.0)
    error[np.isclose(t, 25.0), 2] = 0.05                   # a cruise blip inside the band
    summary = summary_mod.summarize(_tracking_series(t, error), _scenario(), 1.0)
    line = summary_mod.overshoot_headline(summary)
    beta = summary['attitude_overshoot']['beta']
    assert (f"beta {beta['overshoot_deg']:+.3g} ({100 * beta['overshoot_ratio']:.0f} % at "
            f"{beta['overshoot_t_s']:.2f} s)") in line
    assert 'alpha 0 (no crossing)' in line and 'gamma 0 (within 0.1 deg)' in line
    assert line.endswith('Table 4 maxima from transient, transient, cruise')
    assert '\n' not in line
    assert summary_mod.overshoot_headline({}).endswith(': n/a')


def test_schema_version_matches_the_documented_one(repo_root):
    """docs/summary-schema.md states the version and every top-level field of the summary."""
    with open(os.path.join(repo_root, 'docs', 'summary-schema.md'), encoding='utf-8') as stream:
        text = stream.read()
    summary = summary_mod.summarize(_synthetic(steps=50), _scenario(), 1.0)
    assert f"| `schema_version` | {summary_mod.SCHEMA_VERSION} (" in text
    assert summary['schema_version'] == summary_mod.SCHEMA_VERSION
    undocumented = [key for key in summary if f'`{key}' not in text]
    assert undocumented == []


@pytest.fixture(scope='module')
def short_reference_flight():
    spec = scenarios.resolve(duration_s=20.0)
    # The acceleration limit: the shaping with a beta swing to analyse (the shipped shaped
    # reference has none).
    spec.params['outer_controller']['shaping'] = 'acceleration_limit'
    result = closed_loop.ClosedLoop(spec).run()
    summary = summary_mod.summarize(result.timeseries, spec.as_dict(), result.wall_time_s,
                                    result.status, result.message)
    return result.timeseries, summary


def test_reference_flight_beta_maximum_is_the_initial_transient(short_reference_flight):
    """The flight starts at a sideslip of -2.05 deg with beta_d = 0: the whole-run beta
    maximum is that initial error, at t = 0, and its origin is the initial transient; the
    swing after the first zero crossing is positive and is where the error peaks after its
    sign changes."""
    series, summary = short_reference_flight
    assert summary['status'] == 'ok'
    beta_error = np.degrees(summary_mod.wrap_angle(series['beta'] - series['beta_d']))
    assert beta_error[0] == pytest.approx(-2.05, abs=0.01)
    origin = summary['peak_origin']['max_abs_attitude_error']
    assert origin['t_s']['beta'] == 0.0
    assert origin['origin']['beta'] == 'initial_transient'
    assert summary['max_abs_attitude_error_deg']['beta'] == pytest.approx(-beta_error[0])
    beta = summary['attitude_overshoot']['beta']
    assert beta['first_peak_deg'] == pytest.approx(beta_error[0])
    crossing = beta['first_zero_crossing_s']
    assert crossing is not None and beta['overshoot_deg'] > 0.0
    t = series['t']
    start = int(np.flatnonzero(t == crossing)[0])
    back = np.flatnonzero(beta_error[start:] < 0.0)
    lobe = beta_error[start:start + (back[0] if back.size else len(t))]
    assert beta['overshoot_deg'] == pytest.approx(lobe.max())
    assert crossing < beta['overshoot_t_s'] < beta['settling_time_s']
    # Every maximum before the outer loop's convergence is classified as initial transient.
    end = summary['convergence']['outer']['converged_s']
    for axis, when in origin['t_s'].items():
        assert (origin['origin'][axis] == 'initial_transient') == (when < end)


def test_summary_columns_are_read_once_and_read_only():
    series = TimeSeries(['t', 'a', 'b'])
    series.append({'t': 0.0, 'a': 1.0, 'b': float('nan')})
    series.append({'t': 0.01, 'a': 2.0, 'b': float('nan')})
    view = SeriesColumns(series)
    stack = view.columns_array(['a', 't'])
    assert stack is view.columns_array(('a', 't'))
    np.testing.assert_array_equal(stack, [[1.0, 0.0], [2.0, 0.01]])
    assert view.has_data('a') and not view.has_data('b') and not view.has_data('c')
    assert 'a' in view and 'c' not in view and len(view) == 2
    with pytest.raises(ValueError):
        view.column('a')[0] = 5.0                # a block cannot change what others read
    assert series.column('a')[0] == 1.0
