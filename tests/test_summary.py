"""The summary and the time series on synthetic data with known answers (no simulation).

Each figure of ``docs/summary-schema.md`` is checked against a value computed by hand from a
constructed signal: a known peak, a known entry into the convergence band, a known
saturation duration, a known observer error. Tolerances are float64 round-off.
"""
import json
import math

import numpy as np
import pytest
from rlv_bringup.core import summary as summary_mod
from rlv_bringup.core import timeseries as tsc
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
