"""Metrics are pure functions with known answers on synthetic results."""

import json

import numpy as np
import pytest

from fxtrbf import metrics
from fxtrbf.errors import InvalidParameter
from fxtrbf.sim.result import Result


def synthetic(e, tau, saturated=None, dt=0.1):
    n_samples, n = e.shape
    zeros = np.zeros((n_samples, n))
    return Result(
        t=np.arange(n_samples) * dt, q=e, v=zeros, q_d=zeros, qd_d=zeros, qdd_d=zeros, tau=tau,
        tau_commanded=tau, s=zeros, weight_norm=np.zeros(n_samples), ee=np.zeros((n_samples, 3)),
        ee_reference=np.zeros((n_samples, 3)),
        saturated=np.zeros(n_samples, bool) if saturated is None else saturated,
        metadata={"dt": dt},
    )


def test_rmse_max_and_window():
    e = np.array([[3.0, 0.0], [-4.0, 1.0], [0.0, 1.0], [0.0, 1.0]])
    result = synthetic(e, np.zeros_like(e))
    np.testing.assert_allclose(metrics.rmse(result), [np.sqrt(25 / 4), np.sqrt(3 / 4)])
    np.testing.assert_allclose(metrics.rmse(result, (0.2, 1.0)), [0.0, 1.0])
    np.testing.assert_allclose(metrics.max_error(result), [4.0, 1.0])
    with pytest.raises(InvalidParameter, match="no sample"):
        metrics.rmse(result, (10.0, 20.0))


def test_settling_time():
    e = np.array([[1.0], [0.5], [0.01], [0.2], [0.001], [0.0]])
    result = synthetic(e, np.zeros_like(e))
    assert metrics.settling_time(result, 0.1) == pytest.approx(0.4)
    assert metrics.settling_time(result, 2.0) == 0.0
    assert metrics.settling_time(synthetic(np.ones((3, 1)), np.zeros((3, 1))), 0.1) == np.inf


def test_torque_metrics():
    tau = np.array([[1.0, 0.0], [-1.0, 0.0], [1.0, 2.0]])
    sat = np.array([False, True, True])
    result = synthetic(np.zeros_like(tau), tau, sat)
    np.testing.assert_allclose(metrics.rms_torque(result), [1.0, np.sqrt(4 / 3)])
    np.testing.assert_allclose(metrics.chattering_index(result), [2.0, 1.0])
    assert metrics.time_saturated(result) == pytest.approx(0.2)


# ------------------------------------------------------------------ chattering measures
DT = 1e-3  # s, the 1 kHz control period of the shipped scenarios (Nyquist 500 Hz)


def torque_run(tau, dt=DT):
    tau = np.asarray(tau, float)
    tau = tau[:, None] if tau.ndim == 1 else tau
    return synthetic(np.zeros_like(tau), tau, dt=dt)


def test_chattering_index_is_an_alias_of_torque_change_per_tick():
    assert metrics.chattering_index is metrics.torque_change_per_tick


def test_square_wave_switching_every_tick():
    amplitude = 1.5
    tau = amplitude * (-1.0) ** np.arange(1000)  # even length: zero mean, all power at Nyquist
    result = torque_run(tau)
    np.testing.assert_allclose(metrics.torque_change_per_tick(result), [2 * amplitude], rtol=1e-12)
    np.testing.assert_allclose(metrics.chattering_index(result), [2 * amplitude], rtol=1e-12)
    np.testing.assert_allclose(metrics.total_variation_rate(result), [2 * amplitude / DT], rtol=1e-9)
    # all the power is at 500 Hz; the Hann main lobe spans +-2 bins (+-2 Hz), far above 20 Hz
    np.testing.assert_allclose(metrics.high_frequency_power_fraction(result), [1.0], atol=1e-12)


def test_total_variation_rate_of_a_sinusoid_is_4_a_f():
    amplitude, frequency, phase = 3.0, 2.0, 0.3  # the phase puts the peaks between samples
    t = np.arange(5001) * DT  # 0 to 5 s: exactly 10 periods, first and last sample in phase
    result = torque_run(amplitude * np.sin(2 * np.pi * frequency * t + phase))
    # Over whole periods the sampled sine only misses the tops of its peaks: a sample is at most
    # pi f dt in phase from a peak, so each of the 2 extrema per period loses at most
    # 2 A (1 - cos(pi f dt)), a relative deficit <= 1 - cos(pi f dt) ~ (pi f dt)^2 / 2 = 2e-5.
    # Twice that bound stays well below the 2e-4 error of dividing by N dt instead of (N - 1) dt.
    rtol = (np.pi * frequency * DT) ** 2
    np.testing.assert_allclose(
        metrics.total_variation_rate(result), [4 * amplitude * frequency], rtol=rtol
    )
    np.testing.assert_allclose(
        metrics.total_variation_rate(result), metrics.torque_change_per_tick(result) / DT, rtol=1e-9
    )


def test_high_frequency_power_fraction_of_two_sinusoids():
    big, small = 2.0, 0.1  # N m, at 2 Hz and 200 Hz
    t = np.arange(5125) * DT  # 5.125 s: 10.25 periods of 2 Hz, ends at a peak, starts at 0
    low = big * np.sin(2 * np.pi * 2.0 * t)
    high = small * np.sin(2 * np.pi * 200.0 * t + 0.7)
    gravity = 5.0  # a static torque, which the mean removal takes out
    result = torque_run(np.column_stack([gravity + low + high, gravity + low, np.full_like(t, gravity)]))
    fraction = metrics.high_frequency_power_fraction(result, cutoff=20.0)
    expected = small**2 / (big**2 + small**2)
    # The window holds no whole number of 2 Hz periods, so the mean removed is not only the 5 N m
    # but also the sine's own mean c, |c| <= A / (pi f T); the Hann-weighted DC offset it leaves
    # adds at most ~2 (c / A)^2 = 2 / (pi f T)^2 = 1.9e-3 to the low-band share. Without the
    # Hann taper the jump A between the segment's end and start leaks ~1/(pi^2 f_c T) of the
    # power above 20 Hz: +39 % here; without the mean removal, the 5 N m gives -93 %.
    rtol = 2 / (np.pi * 2.0 * t[-1]) ** 2
    np.testing.assert_allclose(fraction[0], expected, rtol=rtol)
    assert 0.0 <= fraction[1] < 1e-6  # the 2 Hz sine alone: Hann sidelobes at 18 Hz away
    assert fraction[2] == 0.0


def test_high_frequency_power_fraction_counts_each_bin_once():
    # Power b^2 of b (-1)^k at the Nyquist bin (no mirror image) against c^2 / 2 of a 100 Hz sine
    # (a bin with a mirror image): the one-sided spectrum must give b^2 / (b^2 + c^2 / 2) = 2/3.
    t = np.arange(2000) * DT
    result = torque_run((-1.0) ** np.arange(2000) + np.sin(2 * np.pi * 100.0 * t))
    np.testing.assert_allclose(metrics.high_frequency_power_fraction(result, cutoff=200.0), [2 / 3],
                               rtol=1e-6)


def test_a_bin_at_the_cutoff_counts_as_low():
    # 20 whole periods of 20 Hz in 1 s (1 Hz bins): the Hann taper puts the power in the 19, 20
    # and 21 Hz bins as 1/6, 2/3, 1/6 (coefficients -1/4, 1/2, -1/4 squared). Only 21 Hz is
    # strictly above 20 Hz. np.hanning is the symmetric taper, off the periodic one by O(1/N).
    t = np.arange(1000) * DT
    result = torque_run(np.sin(2 * np.pi * 20.0 * t))
    np.testing.assert_allclose(metrics.high_frequency_power_fraction(result, cutoff=20.0), [1 / 6],
                               rtol=1e-2)
    np.testing.assert_allclose(metrics.high_frequency_power_fraction(result, cutoff=19.5), [5 / 6],
                               rtol=1e-2)


def test_constant_torque_gives_zero_everywhere():
    tau = np.column_stack([np.full(1000, 0.1), np.zeros(1000), np.full(1000, -7.3)])
    result = torque_run(tau)
    for measure in (metrics.torque_change_per_tick, metrics.total_variation_rate,
                    metrics.high_frequency_power_fraction):
        values = measure(result)
        assert values.shape == (3,)
        np.testing.assert_array_equal(values, 0.0)


def test_window_selects_the_chattering_burst_and_short_windows():
    t = np.arange(3000) * DT
    tau = np.where((t >= 1.0) & (t < 2.0), 0.5 * (-1.0) ** np.arange(3000), 0.0)
    result = torque_run(tau)
    np.testing.assert_allclose(metrics.torque_change_per_tick(result, (1.0, 2.0)), [1.0])
    np.testing.assert_allclose(metrics.total_variation_rate(result, (1.0, 2.0)), [1.0 / DT])
    np.testing.assert_array_equal(metrics.torque_change_per_tick(result, (0.0, 0.9)), [0.0])
    one_sample = (1.0, 1.0 + DT / 2)
    for measure in (metrics.torque_change_per_tick, metrics.total_variation_rate,
                    metrics.high_frequency_power_fraction):
        np.testing.assert_array_equal(measure(result, one_sample), [0.0])
        with pytest.raises(InvalidParameter, match="no sample"):
            measure(result, (10.0, 20.0))


@pytest.mark.parametrize("cutoff", [500.0, 501.0, 1e4, np.inf])
def test_cutoff_at_or_above_nyquist_raises(cutoff):
    result = torque_run(np.sin(np.arange(100)))
    with pytest.raises(InvalidParameter, match="Nyquist"):
        metrics.high_frequency_power_fraction(result, cutoff=cutoff)


@pytest.mark.parametrize("cutoff", [0.0, -20.0, np.nan])
def test_non_positive_cutoff_raises(cutoff):
    result = torque_run(np.sin(np.arange(100)))
    with pytest.raises(InvalidParameter, match="positive"):
        metrics.high_frequency_power_fraction(result, cutoff=cutoff)


def test_cutoff_just_below_nyquist_is_accepted():
    result = torque_run((-1.0) ** np.arange(1000))  # 1 Hz bins; Hann main lobe 498 to 500 Hz
    np.testing.assert_allclose(metrics.high_frequency_power_fraction(result, cutoff=497.5), [1.0])
    fraction = metrics.high_frequency_power_fraction(result, cutoff=499.999)  # only the 500 Hz bin
    assert 0.0 < fraction[0] < 1.0


def test_summary_has_the_chattering_measures():
    tau = np.column_stack([(-1.0) ** np.arange(1000), np.full(1000, 2.0)])
    result = torque_run(tau)
    report = metrics.summary(result, (0.0, 0.5))
    assert report["chattering"] == report["torque_change_per_tick"] == [2.0, 0.0]
    np.testing.assert_allclose(report["total_variation_rate"], [2.0 / DT, 0.0])
    np.testing.assert_allclose(report["high_frequency_power_fraction"], [1.0, 0.0], atol=1e-12)
    json.dumps(report)
    # at dt = 0.1 s the Nyquist frequency (5 Hz) is below the default 20 Hz cutoff
    coarse = metrics.summary(synthetic(np.zeros((4, 1)), np.ones((4, 1))))
    assert coarse["high_frequency_power_fraction"] is None
    assert coarse["chattering"] == [0.0]
    with pytest.raises(InvalidParameter, match="no sample"):
        metrics.summary(result, (10.0, 20.0))


@pytest.mark.parametrize("window", [None, (0.0, 1.0), (0.2, 0.5), (0.25, 0.45), (0.3, np.inf),
                                    (-1.0, 0.1), (0.9, 2.0)])
def test_a_window_takes_the_samples_start_to_before_end(window):
    rng = np.random.default_rng(0)
    result = synthetic(rng.normal(size=(10, 2)), rng.normal(size=(10, 2)))
    chosen = metrics.window_index(result, window)
    expected = np.ones(10, bool) if window is None else \
        (result.t >= window[0]) & (result.t < window[1])
    np.testing.assert_array_equal(result.e[chosen], result.e[expected])
    if window is not None:  # and every metric of the window is the one of those samples
        np.testing.assert_allclose(metrics.rmse(result, window),
                                   np.sqrt(np.mean(result.e[expected] ** 2, axis=0)), rtol=1e-14)


def test_a_window_of_times_that_do_not_increase_is_a_mask():
    result = synthetic(np.arange(8.0)[:, None], np.zeros((8, 1)))
    result.t[:] = [0.0, 0.3, 0.1, 0.2, 0.7, 0.4, 0.5, 0.6]
    chosen = metrics.window_index(result, (0.15, 0.45))
    np.testing.assert_array_equal(result.e[chosen][:, 0], [1.0, 3.0, 5.0])
    with pytest.raises(InvalidParameter, match="no sample"):
        metrics.window_index(result, (0.8, 0.9))
