"""The period check: along the reference, and of the sampled adaptation of FxTSMC-RBF."""

import math
import re
import warnings

import numpy as np
import pytest

from fxtrbf import (
    FixedTimeGains,
    FixedTimeSMC,
    FixedTimeSMCRBF,
    RBFParameters,
    TorqueSaturationWarning,
    add_payload,
    simulate,
)
from fxtrbf.errors import InvalidParameter
from fxtrbf.sim.reference import QuinticMove

Q = np.array([0.3, 0.6])
MOVE = QuinticMove(Q, Q + 0.3, 0.5, 2.0)


class Unchecked(FixedTimeSMCRBF):
    """The same controller without the check, to see what the check prevents."""

    def check_period(self, operating_points=None):
        pass


def _largest_gain(robot, period, points):
    with pytest.raises(InvalidParameter, match="adaptation_gain F_W = 1e.06 is too large") as caught:
        FixedTimeSMCRBF(robot, rbf=RBFParameters(adaptation_gain=1e6), period=period,
                        operating_points=points)
    return float(re.search(r"use adaptation_gain below ([0-9.e+]+)", str(caught.value)).group(1))


def test_the_adaptation_limit_separates_a_quiet_loop_from_a_chattering_one(paper_arm):
    period = 8e-3
    limit = _largest_gain(paper_arm, period, MOVE.tabulate(np.linspace(0.0, 6.0, 60)))
    plant = add_payload(paper_arm, "ee_link", 2.0)
    runs = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TorqueSaturationWarning)
        for factor in (0.9, 3.0):
            controller = Unchecked(paper_arm, rbf=RBFParameters(adaptation_gain=factor * limit),
                                   period=period)
            runs[factor] = simulate(plant, controller, MOVE, duration=6.0)
    quiet, loud = runs[0.9], runs[3.0]
    assert not quiet.saturated.any() and np.abs(quiet.e[-100:]).max() < 1e-6
    assert np.abs(np.diff(loud.tau[-100:], axis=0)).mean() > 1e3 * np.abs(
        np.diff(quiet.tau[-100:], axis=0)).mean()  # an oscillating torque
    assert loud.weight_norm[-1] > 10 * quiet.weight_norm[-1]  # and weights that drift away
    FixedTimeSMCRBF(paper_arm, rbf=RBFParameters(adaptation_gain=0.9 * limit), period=period,
                    operating_points=MOVE.tabulate(np.linspace(0.0, 6.0, 60)))  # accepted


def test_the_period_is_checked_along_the_reference_not_only_at_the_neutral_pose(paper_arm):
    """Torque gains on the paper's arm are fastest stretched out (q2 = 0, the neutral pose): a
    period refused there is fine for a reference that keeps the elbow folded, and simulate
    refuses it again for one that stretches the arm."""
    gains = FixedTimeGains(k1=1.0, k2=1.0, k3=2.0, boundary_layer=0.02, scaling="none")
    period = 7.5e-3
    with pytest.raises(InvalidParameter, match="too long"):
        FixedTimeSMC(paper_arm, gains, period=period)
    folded = QuinticMove([0.0, 2.0], [0.2, 2.8], 0.5, 2.0)
    controller = FixedTimeSMC(paper_arm, gains, period=period,
                              operating_points=folded.tabulate(np.linspace(0.0, 3.0, 50)))
    result = simulate(paper_arm, controller, folded, duration=3.0)
    assert np.abs(result.e[-100:]).max() < 1e-2 and controller.fastest_rate * period < 2
    stretched = QuinticMove([0.0, 0.5], [0.2, 0.0], 0.5, 2.0)
    with pytest.raises(InvalidParameter, match="too long"):
        simulate(paper_arm, controller, stretched, duration=3.0)


@pytest.mark.parametrize("points, match", [
    ((np.zeros((3, 2)),), "operating_points must be"),
    ((np.zeros((3, 3)), np.zeros((3, 3)), np.zeros((3, 3))), r"shape \(N, 2\)"),
    ((np.full((3, 2), np.nan), np.zeros((3, 2)), np.zeros((3, 2))), "three finite arrays"),
])
def test_bad_operating_points_are_refused(paper_arm, points, match):
    with pytest.raises(InvalidParameter, match=match):
        FixedTimeSMCRBF(paper_arm, operating_points=points)


def test_the_default_adaptation_gain_is_lowered_where_the_loop_needs_it():
    """rbf.adaptation_gain = None: 400, or half the limit; an explicit gain is refused instead."""
    from fxtrbf import RobotModel, default_sinusoid

    z1 = RobotModel.load("z1")
    reference = default_sinusoid(z1)
    points = reference.tabulate(np.linspace(0.0, 4.0, 101))
    limit = _largest_gain(z1, 4e-3, points)
    automatic = FixedTimeSMCRBF(z1, period=4e-3, operating_points=points)
    assert automatic.adaptation_gain == pytest.approx(0.5 * limit, rel=0.01)
    assert automatic.adaptation_gain < 400.0
    with pytest.raises(InvalidParameter, match="adaptation_gain F_W = 400 is too large"):
        FixedTimeSMCRBF(z1, rbf=RBFParameters(adaptation_gain=400.0), period=4e-3,
                        operating_points=points)
    plant = add_payload(z1, z1.ee_frame, 0.5)
    result = simulate(plant, automatic, reference, duration=4.0, substeps=3)
    assert result.metadata["adaptation_gain"] == automatic.adaptation_gain
    assert np.abs(result.e[result.t > 2.0]).max() < 0.05
    assert FixedTimeSMCRBF(z1, period=1e-3).adaptation_gain == 400.0  # fast loop: the default


# ---------------------------------------------------------------- made once per set of inputs
def _counting_full_checks(monkeypatch):
    """A list that grows by one at each period check that is made, not found made already."""
    from fxtrbf.control.sliding_mode import SlidingMode

    made = []
    mode_rates = SlidingMode._mode_rates
    monkeypatch.setattr(SlidingMode, "_mode_rates",
                        lambda self, *args: made.append(1) or mode_rates(self, *args))
    return made


def test_the_period_check_is_made_once_per_set_of_inputs(paper_arm, monkeypatch):
    made = _counting_full_checks(monkeypatch)
    points = MOVE.tabulate(np.linspace(0.0, 2.0, 40))
    controller = FixedTimeSMCRBF(paper_arm, rbf=RBFParameters(adaptation_gain=2000.0),
                                 operating_points=points)
    rate = controller.fastest_rate
    controller.check_period(tuple(p.copy() for p in points))  # the same numbers: found made
    assert len(made) == 1 and controller.fastest_rate == rate
    controller.check_period(MOVE.tabulate(np.linspace(0.0, 2.0, 41)))  # other points
    assert len(made) == 2
    controller.network.set_adaptation_gain(2500.0)  # another gain: checked again
    controller.check_period(MOVE.tabulate(np.linspace(0.0, 2.0, 41)))
    assert len(made) == 3
    controller.period = 5e-4  # another period
    controller.check_period(MOVE.tabulate(np.linspace(0.0, 2.0, 41)))
    assert len(made) == 4
    controller.model = add_payload(paper_arm, "ee_link", 1.0)  # other masses along the points
    controller.check_period(MOVE.tabulate(np.linspace(0.0, 2.0, 41)))
    assert len(made) == 5


def test_a_refused_period_is_refused_again(paper_arm):
    controller = FixedTimeSMCRBF(paper_arm, rbf=RBFParameters(adaptation_gain=2000.0))
    controller.period = 0.2
    for _ in range(2):  # nothing of the first refusal is kept as passed
        with pytest.raises(InvalidParameter, match="too long|too large"):
            controller.check_period()


@pytest.mark.parametrize("sensing", ["exact", "jittered ticks", "noise"])
def test_a_scenario_run_checks_its_period_once(monkeypatch, sensing):
    """The scenario builds its controller on the points simulate checks: simulate finds it done
    (with the scenario's own sensing: jittered tick times move the points)."""
    import dataclasses

    from fxtrbf.app.scenario import load_scenario
    from fxtrbf.sim.sensing import MeasurementNoise, SensorModel

    scenario = load_scenario("section5")
    if sensing == "jittered ticks":
        scenario = dataclasses.replace(scenario, sensing=SensorModel(jitter=2e-4, seed=5))
    elif sensing == "noise":
        scenario = dataclasses.replace(scenario, noise=MeasurementNoise(1e-5, 1e-4, seed=2))
    made = _counting_full_checks(monkeypatch)
    scenario.run("fxtsmc_rbf", duration=0.5)
    assert len(made) == 1


def test_a_run_too_long_to_draw_its_tick_times_is_sampled_evenly():
    from fxtrbf.sim.simulator import MAX_CHECK_TICKS, period_check_points

    long = period_check_points(MOVE, (MAX_CHECK_TICKS + 1) * 1e-3, 1e-3)  # no 80 MB of times
    assert all(p.shape == (101, 2) for p in long)
    short = period_check_points(MOVE, 2.0, 1e-3)
    assert all(p.shape == (100, 2) for p in short)  # every 20th of the 2000 ticks


def test_the_rate_of_a_check_found_made_is_the_one_it_found(paper_arm):
    """A refused check in between leaves fastest_rate as the passed one found it."""
    gains = FixedTimeGains(k1=1.0, k2=1.0, k3=2.0, boundary_layer=0.02, scaling="none")
    folded = QuinticMove([0.0, 2.0], [0.2, 2.8], 0.5, 2.0)
    stretched = QuinticMove([0.0, 0.5], [0.2, 0.0], 0.5, 2.0)
    controller = FixedTimeSMC(paper_arm, gains, period=7.5e-3,
                              operating_points=folded.tabulate(np.linspace(0, 3, 50)))
    simulate(paper_arm, controller, folded, duration=3.0)
    rate = controller.fastest_rate
    with pytest.raises(InvalidParameter, match="too long"):
        simulate(paper_arm, controller, stretched, duration=3.0)
    simulate(paper_arm, controller, folded, duration=3.0)  # found made
    assert controller.fastest_rate == rate and controller.period * rate <= 2.0


def test_points_written_over_after_a_check_are_checked_again(paper_arm):
    """The check keeps copies of its points: a caller that reuses its buffers is checked anew."""
    move = QuinticMove([0.3, 0.6], [0.6, 0.9], 0.5, 2.0)
    near = move.tabulate(np.linspace(0, 2, 40))
    far = tuple(p.copy() for p in near)
    far[0][:, 0] += 3.0  # q1 only: the same M(q), another network input
    limits = [_largest_gain(paper_arm, 4e-3, points) for points in (near, far)]
    gain = 0.5 * (limits[0] + limits[1])
    passing, failing = (far, near) if limits[1] > limits[0] else (near, far)
    controller = FixedTimeSMCRBF(paper_arm, rbf=RBFParameters(adaptation_gain=gain), period=4e-3,
                                 operating_points=passing)
    for buffer, numbers in zip(passing, tuple(p.copy() for p in failing)):
        buffer[:] = numbers
    with pytest.raises(InvalidParameter, match="too large"):
        controller.check_period(passing)


def test_a_scenario_refuses_a_period_where_simulate_would():
    """The scenario checks its controller along simulate's points, naming the controller."""
    import dataclasses

    from fxtrbf.app.scenario import load_scenario
    from fxtrbf.errors import FxtrbfError, InvalidScenario
    from fxtrbf.sim.simulator import period_check_points

    scenario = load_scenario("section5")
    nominal = scenario.build_nominal()
    reference = scenario.build_reference(nominal)
    spec, duration = scenario.controller("fxtsmc_rbf"), 9.1

    def passes(dt):
        try:
            spec.build(nominal, dt, operating_points=period_check_points(reference, duration, dt))
            return True
        except FxtrbfError:
            return False

    low, high = 1e-3, 1e-2  # the longest period that passes, by bisection
    for _ in range(30):
        middle = math.sqrt(low * high)
        low, high = (middle, high) if passes(middle) else (low, middle)
    # 101 even samples of the reference (what the scenario checked along before) refuse it
    with pytest.raises(InvalidParameter, match="too long"):
        spec.build(nominal, 0.999 * low,
                   operating_points=reference.tabulate(np.linspace(0.0, duration, 101)))
    dataclasses.replace(scenario, dt=0.999 * low).run("fxtsmc_rbf", duration=duration)
    with pytest.raises(InvalidScenario, match="controllers.fxtsmc_rbf: control period"):
        dataclasses.replace(scenario, dt=1.001 * high).run("fxtsmc_rbf", duration=duration)

