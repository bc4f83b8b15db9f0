"""Sensing and timing: velocity estimators, noise, quantisation, delay, jitter, seeds."""

import math

import numpy as np
import pytest

from fxtrbf import FixedTimeSMCRBF, MeasurementNoise, simulate
from fxtrbf.errors import InvalidParameter, InvalidState
from fxtrbf.sim.reference import QuinticMove
from fxtrbf.sim.sensing import SensorModel
from fxtrbf.sim.velocity import FiniteDifference, LevantDifferentiator, LowPassDifference

DT = 1e-3


def _sine(t):
    return np.array([0.3 * math.sin(2.0 * t), -0.2 * math.cos(3.0 * t)])


def _sine_rate(t):
    return np.array([0.6 * math.cos(2.0 * t), 0.6 * math.sin(3.0 * t)])


def test_finite_difference_is_exact_on_a_ramp_and_uses_the_real_intervals():
    estimator = FiniteDifference(2)
    rate = np.array([0.5, -2.0])
    times = [0.0, 1e-3, 2.5e-3, 3e-3]  # uneven, as with jitter
    estimates = [estimator.update(t, rate * t) for t in times]
    np.testing.assert_allclose(estimates[0], 0.0)  # no history yet
    for v in estimates[1:]:
        np.testing.assert_allclose(v, rate, rtol=1e-12)
    np.testing.assert_array_equal(estimator.update(3e-3, rate * 3e-3), estimates[-1])  # repeated


def test_low_pass_trades_noise_for_lag_as_its_cutoff_says():
    rng = np.random.default_rng(0)
    cutoff = 50.0
    plain, filtered = FiniteDifference(1), LowPassDifference(1, cutoff)
    errors_plain, errors_filtered = [], []
    for k in range(20000):
        q = np.array([1e-4 * rng.normal()])  # noise on a resting joint
        errors_plain.append(plain.update(k * DT, q)[0])
        errors_filtered.append(filtered.update(k * DT, q)[0])
    ratio = np.std(errors_filtered[100:]) / np.std(errors_plain[100:])
    # the difference of white noise is MA(1): autocovariances 2 s^2, -s^2 (s = sigma / dt).
    # Through y_k = (1 - a) y_(k-1) + a d_k its variance becomes 2 a^2 s^2 / (2 - a), so the
    # standard deviation shrinks by a / sqrt(2 - a), a = 1 - exp(-2 pi f_c dt).
    alpha = 1 - math.exp(-2 * math.pi * cutoff * DT)
    expected = alpha / math.sqrt(2 - alpha)
    assert ratio == pytest.approx(expected, rel=0.1)
    assert ratio < 0.5


def test_levant_differentiator_converges_to_the_derivative():
    estimator = LevantDifferentiator(2, lipschitz=5.0)  # |q_ddot| <= 1.8 here
    errors = []
    for k in range(20000):
        t = k * 1e-4
        errors.append(np.abs(estimator.update(t, _sine(t)) - _sine_rate(t)).max())
    assert errors[10] > 0.1  # it starts from zero velocity
    assert max(errors[-5000:]) < 10 * 5.0 * 1e-4  # O(L dt) after convergence, dt = 1e-4 s


@pytest.mark.parametrize("make", [lambda: FiniteDifference(2), lambda: LowPassDifference(2, 100.0),
                                  lambda: LevantDifferentiator(2, 10.0)])
def test_estimators_refuse_time_going_backward(make):
    estimator = make()
    estimator.update(1.0, np.zeros(2))
    with pytest.raises(InvalidState, match="time went backward"):
        estimator.update(0.5, np.zeros(2))
    estimator.reset()
    np.testing.assert_array_equal(estimator.update(0.5, np.ones(2)), 0.0)


def test_quantisation_noise_and_delay():
    model = SensorModel(counts_per_revolution=4096, delay=2)
    sensor = model.sensor(2)
    step = 2 * math.pi / 4096
    seen = [sensor.measure(k * DT, np.array([0.1 * k, -0.05 * k]), np.array([1.0, 2.0]))
            for k in range(5)]
    for q, _ in seen:
        np.testing.assert_allclose(np.round(q / step) * step, q, atol=1e-15)  # on the grid
    np.testing.assert_array_equal(seen[0][0], seen[2][0])  # until the delay fills: the first
    np.testing.assert_allclose(seen[4][0], np.round(np.array([0.2, -0.1]) / step) * step)
    noisy = [SensorModel(position_noise=1e-3, seed=s).sensor(2).measure(0.0, np.zeros(2), np.zeros(2))
             for s in (1, 1, 2)]
    np.testing.assert_array_equal(noisy[0][0], noisy[1][0])
    assert not np.array_equal(noisy[0][0], noisy[2][0])


def test_jitter_moves_the_ticks_within_its_bound_and_the_controller_sees_real_times(paper_arm):
    sensing = SensorModel(jitter=2e-4, seed=3)
    times = sensing.tick_times(1000, DT)
    deviation = times - np.arange(1000) * DT
    assert times[0] == 0.0 and np.abs(deviation).max() <= 2e-4 and np.abs(deviation).max() > 1e-4
    q = np.array([0.3, 0.6])
    result = simulate(paper_arm, FixedTimeSMCRBF(paper_arm), QuinticMove(q, q + 0.1, 0.0, 1.0),
                      duration=1.0, sensing=sensing)
    np.testing.assert_array_equal(result.t, times)
    assert np.abs(result.e).max() < 1e-3


def test_estimated_velocity_runs_track_and_repeat_with_their_seed(paper_arm):
    q = np.array([0.3, 0.6])
    reference = QuinticMove(q, q + 0.2, 0.2, 1.0)
    sensing = SensorModel(position_noise=1e-4, velocity="low_pass", seed=7)
    runs = [simulate(paper_arm, FixedTimeSMCRBF(paper_arm), reference, duration=1.5,
                     sensing=sensing) for _ in range(2)]
    np.testing.assert_array_equal(runs[0].q, runs[1].q)
    clean = simulate(paper_arm, FixedTimeSMCRBF(paper_arm), reference, duration=1.5)
    assert np.abs(runs[0].e).max() < 5e-3
    assert np.abs(runs[0].tau - clean.tau).max() > 0  # the sensor did something
    assert runs[0].metadata["sensing"]["velocity"] == "low_pass"


@pytest.mark.parametrize("kwargs, match", [
    ({"position_noise": -1.0}, "position_noise must be"),
    ({"velocity": "kalman"}, "velocity must be one of"),
    ({"cutoff": 0.0}, "cutoff must be"),
    ({"delay": -1}, "delay must be an integer"),
    ({"delay": 1.5}, "delay must be an integer"),
    ({"counts_per_revolution": True}, "counts_per_revolution must be"),
    ({"velocity": "difference", "velocity_noise": 0.1}, "velocity_noise applies to a measured"),
    ({"jitter": float("nan")}, "jitter must be"),
])
def test_bad_sensor_models_are_refused(kwargs, match):
    with pytest.raises(InvalidParameter, match=match):
        SensorModel(**kwargs)


def test_jitter_of_half_a_period_and_noise_with_sensing_are_refused(paper_arm):
    q = np.array([0.3, 0.6])
    hold = QuinticMove(q, q, 0.0, 1.0)
    with pytest.raises(InvalidParameter, match="below half the control period"):
        simulate(paper_arm, FixedTimeSMCRBF(paper_arm), hold, duration=0.1,
                 sensing=SensorModel(jitter=5e-4))
    with pytest.raises(InvalidParameter, match="not both"):
        simulate(paper_arm, FixedTimeSMCRBF(paper_arm), hold, duration=0.1,
                 noise=MeasurementNoise(1e-4), sensing=SensorModel())
