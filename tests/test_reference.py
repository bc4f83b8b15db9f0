"""References are consistent: qd_d and qdd_d are the derivatives of q_d (finite differences)."""

import numpy as np
import pytest

from fxtrbf.errors import InvalidParameter
from fxtrbf.robot.model import RobotModel
from fxtrbf.sim.reference import JointSinusoid, QuinticMove, Tabulated, TwoLinkCircle

REFERENCES = {
    "circle": lambda: TwoLinkCircle(hold=1.0, duration=4.0),
    "sinusoid": lambda: JointSinusoid([0.1, -0.2, 0.3], [0.3, 0.2, 0.1], [0.5, 0.8, 1.1], fade_in=0.7),
    "quintic": lambda: QuinticMove([0.0, 1.0], [1.0, -0.5], t0=0.5, duration=2.0),
}


@pytest.mark.parametrize("name", REFERENCES)
def test_derivatives_match_finite_differences(name):
    reference = REFERENCES[name]()
    times = np.linspace(0.05, 5.5, 400)
    h = 1e-5
    q, qd, qdd = reference.tabulate(times)
    q_plus, qd_plus, _ = reference.tabulate(times + h)
    q_minus, qd_minus, _ = reference.tabulate(times - h)
    np.testing.assert_allclose((q_plus - q_minus) / (2 * h), qd, atol=1e-6)
    np.testing.assert_allclose((qd_plus - qd_minus) / (2 * h), qdd, atol=1e-5)


def test_circle_end_effector_follows_the_circle(paper_arm):
    reference = TwoLinkCircle(hold=1.0, duration=4.0)
    times = np.linspace(0, 6, 61)
    q, _, _ = reference.tabulate(times)
    points = np.array([paper_arm.frame_position(x)[:2] for x in q])
    np.testing.assert_allclose(np.linalg.norm(points - [0.5, 0.5], axis=1), 0.2, atol=1e-12)
    # held still before the circle starts, and after it ends, with zero velocity
    np.testing.assert_allclose(points[times <= 1.0], [[0.7, 0.5]] * np.sum(times <= 1.0), atol=1e-12)
    _, qd, qdd = reference.tabulate(np.array([0.5, 5.5]))
    np.testing.assert_allclose(qd, 0.0, atol=1e-12)
    np.testing.assert_allclose(qdd, 0.0, atol=1e-12)


def test_circle_outside_the_workspace():
    with pytest.raises(InvalidParameter, match="workspace"):
        TwoLinkCircle(centre=(0.9, 0.5), radius=0.3)


def test_reference_outside_joint_limits_is_refused():
    robot = RobotModel.load("ur5")
    centre = robot.neutral()
    reference = JointSinusoid(centre, 7.0, 0.2)
    with pytest.raises(InvalidParameter, match="position limit of elbow_joint at t="):
        reference.check_limits(robot, np.linspace(0, 10, 1001))


def test_reference_too_fast_is_refused():
    robot = RobotModel.load("ur5")
    reference = JointSinusoid(robot.neutral(), 1.0, 2.0, fade_in=0.0)
    with pytest.raises(InvalidParameter, match="speed limit"):
        reference.check_limits(robot, np.linspace(0, 2, 2001))


# ------------------------------------------------------------ tables kept for the next run
def _fresh_table(reference, times):
    """The table computed block by block, past the tables kept."""
    blocks = [reference._tabulate_block(times[i:i + 4096]) for i in range(0, len(times), 4096)]
    return tuple(np.concatenate(column) for column in zip(*blocks))


@pytest.mark.parametrize("build", [lambda: TwoLinkCircle(hold=1.0, duration=20.0),
                                   lambda: JointSinusoid([0.1, 0.2, 0.3], 0.2, 0.5)])
def test_an_equal_reference_gets_the_kept_table_as_new_arrays(build):
    times = np.arange(25001) * 1e-3
    first = build().tabulate(times)
    for column in first:
        column[:] = 99.0  # what a caller does with its table never reaches the next one
    second, third = build().tabulate(times), build().tabulate(times)
    for got, again, want in zip(second, third, _fresh_table(build(), times)):
        np.testing.assert_array_equal(got, want)
        assert got is not again and not np.shares_memory(got, again)
        assert got.flags.writeable


def test_a_changed_reference_or_other_times_get_their_own_table():
    times = np.arange(20000) * 1e-3
    reference = JointSinusoid([0.1, 0.2], 0.2, 0.5)
    before = reference.tabulate(times)
    reference.amplitude = np.array([0.3, 0.1])  # changed in place after its first table
    for got, want in zip(reference.tabulate(times), _fresh_table(reference, times)):
        np.testing.assert_array_equal(got, want)
    assert not np.array_equal(before[0], reference.tabulate(times)[0])
    later = times + 0.5
    for got, want in zip(reference.tabulate(later), _fresh_table(reference, later)):
        np.testing.assert_array_equal(got, want)


def test_only_the_last_few_tables_are_kept_and_never_a_large_one():
    from fxtrbf.sim import reference as module

    times = np.arange(5000) * 1e-3
    for k in range(module.KEPT_TABLES + 3):
        JointSinusoid([0.1 * k, 0.2], 0.2, 0.5).tabulate(times)
    assert len(module._kept) == module.KEPT_TABLES
    newest = list(module._kept.values())[-1]
    assert not any(column.flags.writeable for column in newest)
    big = np.arange(module.KEPT_TABLE_BYTES // (3 * 8 * 60) + 1) * 1e-3  # over the cap, 60 joints
    before = list(module._kept)
    JointSinusoid(np.zeros(60), 0.1, 0.5).tabulate(big)
    assert list(module._kept) == before


def test_a_table_is_kept_once_and_found_again(monkeypatch):
    from fxtrbf.sim import reference as module

    times = np.arange(9000) * 1e-3
    JointSinusoid([0.3, 0.1], 0.25, 0.4).tabulate(times)  # computed, and kept
    keys = list(module._kept)
    found = JointSinusoid([0.3, 0.1], 0.25, 0.4).tabulate(times)
    assert list(module._kept) == keys  # found again: no new table computed and kept
    np.testing.assert_array_equal(found[0], _fresh_table(JointSinusoid([0.3, 0.1], 0.25, 0.4),
                                                         times)[0])
    calls = []
    original = JointSinusoid._tabulate_block

    def counted(self, block_times):
        calls.append(len(block_times))
        return original(self, block_times)

    monkeypatch.setattr(JointSinusoid, "_tabulate_block", counted)
    JointSinusoid([0.3, 0.1], 0.25, 0.4).tabulate(times)
    assert calls  # a replaced block function is another key: the old table is not served


def test_two_classes_with_equal_attributes_never_share_a_table():
    class Faster(JointSinusoid):
        def _tabulate_block(self, times):
            q, qd, qdd = super()._tabulate_block(2.0 * times)
            return q, 2.0 * qd, 4.0 * qdd

    times = np.arange(9000) * 1e-3
    plain = JointSinusoid([0.3, 0.1], 0.25, 0.4).tabulate(times)
    faster = Faster([0.3, 0.1], 0.25, 0.4).tabulate(times)
    np.testing.assert_array_equal(faster[0], _fresh_table(Faster([0.3, 0.1], 0.25, 0.4), times)[0])
    assert not np.array_equal(plain[0], faster[0])


@pytest.mark.parametrize("name", [*REFERENCES, "tabulated"])
@pytest.mark.parametrize("jitter", [0.0, 2e-4])
def test_the_period_check_points_are_the_run_table_s_rows(name, jitter):
    """check_points tabulates the rows simulate checks: the same numbers, bit for bit.

    Else a scenario's controller, built on them, would have its period checked twice.
    """
    from fxtrbf.sim.sensing import SensorModel
    from fxtrbf.sim.simulator import check_points, operating_points, tick_count

    reference = (Tabulated(0.01, np.sin(np.linspace(0.0, 3.0, 300))[:, None] * [1.0, -0.5])
                 if name == "tabulated" else REFERENCES[name]())
    times = SensorModel(jitter=jitter, seed=3).tick_times(tick_count(5.5, 1e-3), 1e-3)
    for ours, simulate_s in zip(check_points(reference, times),
                                operating_points(reference.tabulate(times))):
        np.testing.assert_array_equal(ours, simulate_s)
