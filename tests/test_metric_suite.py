"""The integral, set-point and effort metrics, on synthetic runs with known answers."""

import numpy as np
import pytest

from fxtrbf import metrics
from fxtrbf.errors import InvalidParameter
from fxtrbf.sim.result import Result


def run(q, q_d=None, tau=None, s=None, dt=0.5):
    samples, n = q.shape
    zeros = np.zeros((samples, n))
    return Result(
        t=np.arange(samples) * dt, q=q, v=zeros, q_d=zeros if q_d is None else q_d, qd_d=zeros,
        qdd_d=zeros, tau=zeros if tau is None else tau, tau_commanded=zeros if tau is None else tau,
        s=zeros if s is None else s, weight_norm=np.zeros(samples), ee=np.zeros((samples, 3)),
        ee_reference=np.zeros((samples, 3)), saturated=np.zeros(samples, bool), metadata={"dt": dt},
    )


def test_integrals_of_the_error_and_the_effort():
    e = np.array([[1.0, 0.0], [-2.0, 0.5], [0.0, 0.5], [3.0, 0.0]])
    result = run(e, tau=2 * e)
    np.testing.assert_allclose(metrics.mae(result), [1.5, 0.25])
    np.testing.assert_allclose(metrics.ise(result), [0.5 * 14, 0.5 * 0.5])      # sum e^2 dt
    np.testing.assert_allclose(metrics.iae(result), [0.5 * 6, 0.5 * 1.0])       # sum |e| dt
    np.testing.assert_allclose(metrics.itae(result), [0.5 * (0 + 0.5 * 2 + 0 + 1.5 * 3),
                                                      0.5 * (0.5 * 0.5 + 1.0 * 0.5)])
    np.testing.assert_allclose(metrics.control_effort(result), 4 * metrics.ise(result))
    # a window counts its own time: ITAE from the window's start
    np.testing.assert_allclose(metrics.itae(result, (1.0, 2.0)), [0.5 * 0.5 * 3, 0.0])


def test_steady_state_error_is_the_tail():
    e = np.concatenate([np.full((90, 1), 1.0), np.full((10, 1), 0.01)])
    np.testing.assert_allclose(metrics.steady_state_error(run(e)), [0.01])
    np.testing.assert_allclose(metrics.steady_state_error(run(e), fraction=0.2), [0.505])
    with pytest.raises(InvalidParameter, match="fraction"):
        metrics.steady_state_error(run(e), fraction=0.0)


def test_overshoot_of_a_move_and_nan_for_tracking():
    q_d = np.array([[0.0, 1.0], [0.5, 1.0], [1.0, 1.0], [1.0, 1.0]])
    q = np.array([[0.0, 1.0], [0.6, 1.2], [1.2, 1.1], [1.05, 1.0]])
    value = metrics.overshoot(run(q, q_d))
    assert value[0] == pytest.approx(0.2)  # 1.2 past a 1.0 move
    assert np.isnan(value[1])              # this joint's reference does not move
    down = metrics.overshoot(run(-q, -q_d))
    assert down[0] == pytest.approx(0.2)   # the same below a negative move


def test_reaching_time_of_the_sliding_variable():
    s = np.array([[5.0, 0.0], [1.0, 0.0], [0.05, 2.0], [0.01, 0.0], [0.0, 0.0]])
    times = metrics.reaching_time(run(np.zeros((5, 2)), s=s), band=0.1)
    np.testing.assert_allclose(times, [1.0, 1.5])
    never = metrics.reaching_time(run(np.zeros((3, 1)), s=np.ones((3, 1))), band=0.1)
    assert never[0] == np.inf
    with pytest.raises(InvalidParameter, match="band"):
        metrics.reaching_time(run(np.zeros((3, 1))), band=0.0)


def test_summary_holds_the_whole_suite_per_joint():
    e = np.array([[1.0, 0.0], [-2.0, 0.5], [0.0, 0.5], [3.0, 0.0]])
    summary = metrics.summary(run(e, tau=e))
    for key in ("rmse", "mae", "ise", "iae", "itae", "overshoot", "steady_state_error",
                "reaching_time", "rms_torque", "control_effort", "total_variation_rate"):
        assert len(summary[key]) == 2, key


def test_the_table_reduces_every_metric_as_its_column_says(paper_arm):
    from fxtrbf import FixedTimeSMC, simulate
    from fxtrbf.sim.reference import default_sinusoid

    runs = {name: simulate(paper_arm, FixedTimeSMC(paper_arm, period=period),
                           default_sinusoid(paper_arm), duration=1.0)
            for name, period in (("fast", 1e-3), ("slow", 4e-3))}
    rows = metrics.table(runs, window=(0.5, 1.0))
    assert [row["run"] for row in rows] == ["fast", "slow"]
    for row, result in zip(rows, runs.values()):
        found = metrics.summary(result, (0.5, 1.0))
        assert set(row) == {"run", "controller"} | {m for m, _, _ in metrics.TABLE_COLUMNS}
        assert row["rmse"] == pytest.approx(np.sqrt(np.mean(np.square(found["rmse"]))))
        assert row["iae"] == pytest.approx(sum(found["iae"]))
        assert row["mae"] == pytest.approx(np.mean(found["mae"]))
        assert row["max_error"] == pytest.approx(max(found["max_error"]))
        assert row["control_effort"] == pytest.approx(sum(found["control_effort"]))
    assert rows[0]["rmse"] != rows[1]["rmse"]  # the rows are each run's own
    for bad in ([runs["fast"]], {"a": "not a result"}, None):
        with pytest.raises(InvalidParameter, match="dict of run name to Result"):
            metrics.table(bad)
