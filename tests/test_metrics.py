"""Metrics are pure functions with known answers on synthetic results."""

import numpy as np
import pytest

from fxtrbf import metrics
from fxtrbf.errors import InvalidParameter
from fxtrbf.result import Result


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
