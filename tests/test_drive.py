"""The drive loop and its safety layer on a simulated robot: tracking, limits, and every fault injected.

Each fault is injected where it would happen on a real robot (the measured state, the
controller, the robot's clock, the connection) and the test checks the stop it causes: the event
(kind, tick), that no exception left the tick, that the arm came to rest and was held, and that
every command respected the effort and torque-rate limits.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from fxtrbf import FixedTimeSMCRBF, RobotModel, add_payload, default_sinusoid, metrics, simulate
from fxtrbf.errors import InvalidParameter, RobotConnectionLost
from fxtrbf.hardware.drive import approach_time, drive
from fxtrbf.hardware.interface import Command, RobotLimits, RobotState
from fxtrbf.hardware.safety import SafetySettings
from fxtrbf.hardware.simulated import SimulatedRobot
from fxtrbf.sim.reference import QuinticMove


@pytest.fixture(scope="module")
def arm() -> RobotModel:
    return RobotModel.paper_arm()


def limits_of(model: RobotModel, rate: float = 1000.0) -> RobotLimits:
    return RobotLimits.of_model(model, torque_rate=rate)


def commands_respect_limits(result, robot, nominal) -> None:
    """Every recorded command within the effort limits and the torque-rate limit."""
    sent = result.tau - (np.array([nominal.gravity(q) for q in result.q])
                         if robot.adds_gravity else 0.0)
    effort, rate = robot.limits.effort, robot.limits.torque_rate
    assert np.all(np.abs(sent) <= effort + 1e-9)
    assert np.all(np.abs(np.diff(sent, axis=0)) <= rate * robot.period + 1e-6)


def assert_held(result, safety: dict) -> None:
    """The stop decelerated, held, and finished with the arm at rest."""
    assert safety["stopped"]
    assert safety["hold_tick"] is not None and safety["done_tick"] is not None
    assert safety["stop_tick"] <= safety["hold_tick"] <= safety["done_tick"]
    assert np.all(np.abs(result.v[-1]) < 0.05)


def test_drive_on_a_simulated_robot_is_simulate(arm):
    plant = add_payload(arm, "ee_link", 1.0)
    reference = default_sinusoid(arm)
    simulated = simulate(plant, FixedTimeSMCRBF(arm), reference, duration=2.0, loop="python")
    robot = SimulatedRobot(plant, q0=reference.sample(0.0)[0])
    driven = drive(robot, FixedTimeSMCRBF(arm), reference, duration=2.0)
    n = len(simulated.t)
    assert driven.metadata["approach"] == 0.0 and driven.metadata["loop"] == "robot"
    np.testing.assert_allclose(driven.t[:n], simulated.t, atol=1e-9)
    np.testing.assert_allclose(driven.q[:n], simulated.q, atol=1e-10)
    np.testing.assert_allclose(driven.tau[:n], simulated.tau, atol=1e-8)
    # the motion ends with the controlled stop: decelerate, hold, hand back
    events = driven.metadata["safety"]["events"]
    assert [e["kind"] for e in events] == ["finished"] and events[0]["tick"] == n
    assert "stopped" not in driven.metadata
    assert_held(driven, driven.metadata["safety"])


def test_a_robot_that_adds_gravity_gets_commands_without_it(arm):
    plant = add_payload(arm, "ee_link", 1.0)
    reference = default_sinusoid(arm)
    robot = SimulatedRobot(plant, q0=reference.sample(0.0)[0], adds_gravity=True,
                           limits=limits_of(arm))
    result = drive(robot, FixedTimeSMCRBF(arm), reference, duration=2.0)
    commands_respect_limits(result, robot, arm)
    assert metrics.rmse(result, window=(1.0, 2.0)).max() < 1e-3
    # the recorded torque is the whole joint torque: gravity is most of it on this arm
    assert np.abs(result.tau).max() > 20


def test_the_approach_moves_the_robot_to_the_reference_first(arm):
    reference = default_sinusoid(arm)
    start = reference.sample(0.0)[0] + np.array([0.3, -0.2])
    robot = SimulatedRobot(arm, q0=start)
    result = drive(robot, FixedTimeSMCRBF(arm), reference, duration=1.5)
    lead = result.metadata["approach"]
    assert lead == pytest.approx(approach_time(start, reference.sample(0.0)[0]), abs=1e-3)
    assert result.t[0] == pytest.approx(-lead) and np.any(np.isclose(result.t, 0.0))
    np.testing.assert_allclose(result.q_d[0], start)
    tracked = result.t >= 0.5
    assert np.abs(result.e[tracked & (result.t < 1.5)]).max() < 1e-3


def test_torque_rate_limit_and_clipping_hold_every_tick(arm):
    reference = default_sinusoid(arm)
    limits = RobotLimits(effort=np.array([150.0, 55.0]), torque_rate=np.array([200.0, 200.0]),
                         lower=arm.lower_position_limit, upper=arm.upper_position_limit,
                         velocity=arm.velocity_limit)
    robot = SimulatedRobot(arm, q0=reference.sample(0.0)[0], limits=limits)
    result = drive(robot, FixedTimeSMCRBF(arm), reference, duration=0.5,
                   safety=SafetySettings(max_stop_time=0.3))
    commands_respect_limits(result, robot, arm)
    safety = result.metadata["safety"]
    assert safety["clipped_ticks"] > 0 and safety["rate_limited_ticks"] > 0


# ---------------------------------------------------------------------- faults, injected
class FaultyRobot(SimulatedRobot):
    """A simulated robot with a fault at tick ``at``: a NaN measurement, a clock jump, a drop."""

    def __init__(self, plant, fault: str, at: int, **options) -> None:
        super().__init__(plant, **options)
        self.fault, self.at = fault, at

    def state(self) -> RobotState:
        state = super().state()
        if self.fault == "nan" and self.ticks == self.at:
            return RobotState(state.time, state.q, np.full(len(state.v), np.nan))
        if self.fault == "garbage" and self.ticks == self.at:
            return RobotState("late", "q", None)  # type: ignore[arg-type]
        return state

    def apply(self, command: Command) -> None:
        if self.fault == "clock" and self.ticks == self.at:
            self.time += 0.05  # the robot's clock jumps: 50 ticks missed
        if self.fault == "drop" and self.ticks == self.at:
            raise RobotConnectionLost("the robot closed the connection (injected)")
        if self.fault == "interrupt" and self.ticks == self.at:
            self.fault = None  # once
            raise KeyboardInterrupt  # Ctrl-C while the robot holds the command
        super().apply(command)


class FaultyController(FixedTimeSMCRBF):
    """FxTSMC-RBF that fails at tick ``at``: NaN torque, an exception, Ctrl-C, or slow ticks."""

    def __init__(self, model, fault: str, at: int) -> None:
        super().__init__(model)
        self.fault, self.at, self.calls = fault, at, 0

    def step(self, t, q, v, q_d, qd_d, qdd_d):
        self.calls += 1
        if self.calls > self.at:
            if self.fault == "nan":
                return super().step(t, q, np.full(len(v), np.nan), q_d, qd_d, qdd_d)
            if self.fault == "raise":
                raise RuntimeError("estimator failed (injected)")
            if self.fault == "interrupt":
                raise KeyboardInterrupt
            if self.fault == "slow":
                time.sleep(0.003)
        return super().step(t, q, v, q_d, qd_d, qdd_d)


def run_with(arm, robot_fault=None, controller_fault=None, at=300, **options):
    reference = default_sinusoid(arm)
    q0 = reference.sample(0.0)[0]
    plant = add_payload(arm, "ee_link", 0.5)
    robot = (FaultyRobot(plant, robot_fault, at, q0=q0, limits=limits_of(arm))
             if robot_fault else SimulatedRobot(plant, q0=q0, limits=limits_of(arm)))
    controller = FaultyController(arm, controller_fault, at) if controller_fault else \
        FixedTimeSMCRBF(arm)
    result = drive(robot, controller, reference, duration=1.0, **options)
    return robot, result, result.metadata["safety"]


@pytest.mark.parametrize(("where", "fault", "kind", "seen"), [
    ("robot", "nan", "non_finite", 0),
    ("robot", "garbage", "exception", 0),
    ("robot", "clock", "missed_ticks", 1),  # the jump shows at the tick after it
    ("robot", "interrupt", "stop_requested", 1),  # Ctrl-C between two ticks: at the next
    ("controller", "nan", "non_finite", 0),
    ("controller", "raise", "exception", 0),
    ("controller", "interrupt", "stop_requested", 0),
])
def test_each_fault_stops_the_arm_in_a_controlled_way(arm, where, fault, kind, seen):
    robot, result, safety = run_with(arm, **{f"{where}_fault": fault})
    first = safety["events"][0]
    assert first["kind"] == kind
    assert first["tick"] == safety["stop_tick"] == 300 + seen
    assert "stopped" in result.metadata and kind in result.metadata["stopped"]
    assert "finished" not in [e["kind"] for e in safety["events"]]
    assert_held(result, safety)
    commands_respect_limits(result, robot, arm)


def test_late_ticks_stop_after_the_allowed_number(arm):
    _, result, safety = run_with(arm, controller_fault="slow", at=100,
                                 safety=SafetySettings(max_late_ticks=5))
    first = safety["events"][0]
    assert first["kind"] == "late_ticks"
    # ticks 100..104 are slow, each seen at the next tick: the fifth at 105
    assert first["tick"] == 100 + 5
    assert safety["late_ticks"] >= 5
    assert_held(result, safety)


def test_a_dropped_connection_returns_the_record_with_its_reason(arm):
    _, result, safety = run_with(arm, robot_fault="drop", at=400)
    assert [e["kind"] for e in safety["events"]] == ["connection_lost"]
    # tick 400 was computed and recorded; its command never reached the robot
    assert safety["events"][0]["tick"] == 400
    assert len(result.t) == 401 and np.all(np.isfinite(result.q))
    assert "connection_lost" in result.metadata["stopped"]


def test_a_stop_asked_from_outside(arm):
    ticks = {"n": 0}

    def after_200() -> bool:
        ticks["n"] += 1
        return ticks["n"] > 200

    _, result, safety = run_with(arm, stop_requested=after_200)
    assert safety["events"][0]["kind"] == "stop_requested"
    assert safety["events"][0]["tick"] == 200
    assert_held(result, safety)


def test_a_joint_at_its_limit_stops_before_passing_it(arm):
    upper = arm.upper_position_limit
    start = np.array([0.0, upper[1] - 0.3])
    beyond = QuinticMove(start, [0.0, upper[1] + 0.5], 0.0, 1.0)
    robot = SimulatedRobot(arm, q0=start, limits=limits_of(arm))
    result = drive(robot, FixedTimeSMCRBF(arm), beyond, duration=1.0, check_limits=False)
    safety = result.metadata["safety"]
    first = safety["events"][0]
    assert first["kind"] == "position_limit" and first["joint"] == arm.joint_names[1]
    assert result.q[:, 1].max() < upper[1]
    assert_held(result, safety)


def test_a_joint_too_fast_stops(arm):
    reference = default_sinusoid(arm)
    slow = RobotLimits(effort=arm.effort_limit, torque_rate=np.full(2, np.inf),
                       lower=arm.lower_position_limit, upper=arm.upper_position_limit,
                       velocity=np.full(2, 0.05))
    robot = SimulatedRobot(arm, q0=reference.sample(0.0)[0], limits=slow)
    result = drive(robot, FixedTimeSMCRBF(arm), reference, duration=1.0, check_limits=False)
    first = result.metadata["safety"]["events"][0]
    assert first["kind"] == "velocity_limit"
    assert result.metadata["safety"]["hold_tick"] is not None


def test_the_tick_never_raises_even_when_the_stop_cannot_be_computed(arm):
    robot, result, safety = run_with(arm, robot_fault="garbage")
    # the garbage state could not be used: the command ramped towards zero, then the stop ran
    assert safety["events"][0]["reason"].startswith(("TypeError", "ValueError"))
    assert np.all(np.isfinite(result.tau))


def test_bad_inputs_are_refused_before_any_motion(arm):
    reference = default_sinusoid(arm)
    robot = SimulatedRobot(arm, q0=reference.sample(0.0)[0])
    controller = FixedTimeSMCRBF(arm)
    ur5 = RobotModel.load("ur5")
    cases = [
        (dict(robot="franka"), "RobotInterface"),
        (dict(controller=lambda *a: 0), "Controller"),
        (dict(reference=[0, 0]), "Reference"),
        (dict(controller=FixedTimeSMCRBF(ur5)), "joints"),
        (dict(controller=FixedTimeSMCRBF(arm, period=2e-3)), "period"),
        (dict(duration=0), "duration"),
        (dict(duration=math.nan), "duration"),
        (dict(duration=1e9), "duration"),
        (dict(safety={"stop_gain": 5}), "SafetySettings"),
        (dict(approach_speed=-1), "approach_speed"),
        (dict(stop_requested=True), "stop_requested"),
    ]
    for change, word in cases:
        arguments = dict(robot=robot, controller=controller, reference=reference, duration=1.0)
        arguments.update(change)
        with pytest.raises(InvalidParameter, match=word):
            drive(**arguments)
    assert robot.ticks == 0  # nothing moved


@pytest.mark.parametrize(("field", "value"), [
    ("position_margin", -0.1), ("velocity_fraction", 0.0), ("velocity_fraction", 1.5),
    ("watchdog_ticks", 1.0), ("late_tick", 0.0), ("max_late_ticks", 0), ("stop_gain", math.inf),
    ("stop_speed", "fast"), ("hold_time", -1.0), ("max_stop_time", 0.0), ("max_late_ticks", True),
])
def test_safety_settings_refuse_what_makes_no_sense(field, value):
    with pytest.raises(InvalidParameter, match=field):
        SafetySettings(**{field: value})


def test_limits_refuse_what_makes_no_sense(arm):
    good = dict(effort=[1.0, 1.0], torque_rate=[1.0, 1.0], lower=[-1.0, -1.0], upper=[1.0, 1.0],
                velocity=[1.0, 1.0])
    for field, value in (("effort", [1.0]), ("torque_rate", [0.0, 1.0]), ("upper", [-2.0, 1.0]),
                         ("velocity", [np.nan, 1.0])):
        with pytest.raises(InvalidParameter, match=field.split("_")[0]):
            RobotLimits(**{**good, field: value})
