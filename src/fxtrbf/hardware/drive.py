"""One loop for every robot: a controller and a reference on a :class:`RobotInterface`.

:func:`drive` is :func:`fxtrbf.sim.simulator.simulate` for a robot fxtrbf does not own. The
robot calls the tick once per period with its measured state; the tick

1. checks the robot's clock (watchdog) and the state (position and velocity guards);
2. asks the controller for its torque at the reference sample (``controller.update``: the
   adaptation integrates the robot's real time between ticks);
3. removes gravity when the robot adds it itself (a Franka does);
4. passes the command through the :class:`~fxtrbf.hardware.safety.SafetyLayer` (effort clip,
   torque-rate limit);
5. records the tick.

Any fault (a guard, a non-finite value, an exception from anything in the tick, Ctrl-C) starts
the controlled stop of the safety layer, whose torques go through the same limits; **no
exception ever leaves the tick**. The run returns a :class:`~fxtrbf.sim.result.Result` in the
format of ``simulate``, so metrics, plots, playback and campaign reports read robot runs
unchanged; ``metadata["safety"]`` holds every event with its tick, and ``metadata["timing"]``
the computation time of the ticks.

The reference starts where the robot is: when the robot is not at the reference's start, an
**approach** (a quintic move to it, at most ``approach_speed``) runs first, at negative times,
so ``t >= 0`` is the reference as in ``simulate`` and a metric window ``(1, T)`` means the same.
"""

from __future__ import annotations

import gc
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from ..control.base import Controller
from ..errors import InvalidParameter, InvalidState, RobotConnectionLost
from ..sim.reference import QuinticMove, Reference
from ..sim.result import Result
from ..sim.simulator import Recorder, operating_points
from ..validation import finite_real
from .interface import Command, RobotInterface, RobotState
from .safety import SafetyLayer, SafetySettings, limit_command, state_guard

#: Longest run :func:`drive` records [s] (a day at 1 kHz is 86.4 M ticks).
MAX_DURATION = 3600.0
#: Fastest joint speed of the approach to the reference's start [rad/s].
APPROACH_SPEED = 0.3
#: A robot this close to the reference's start [rad] needs no approach.
START_TOLERANCE = 1e-3


class Approached(Reference):
    """``reference`` preceded by a quintic move from ``start`` over ``[-lead, 0]`` (t < 0)."""

    def __init__(self, reference: Reference, start: np.ndarray, lead: float) -> None:
        self.reference, self.lead, self.n = reference, float(lead), reference.n
        first = reference.sample(0.0)[0]
        self.move = QuinticMove(list(start), list(first), -lead, lead) if lead > 0 else None

    def tabulate(self, times):
        """The approach before 0, the reference from 0."""
        times = np.asarray(times, dtype=float)
        out = [table.copy() for table in self.reference.tabulate(np.maximum(times, 0.0))]
        before = times < 0
        if self.move is not None and np.any(before):
            for table, approach in zip(out, self.move.tabulate(times[before])):
                table[before] = approach
        return tuple(out)


def approach_time(start: np.ndarray, goal: np.ndarray, speed: float = APPROACH_SPEED) -> float:
    """How long a quintic move ``start -> goal`` takes at a peak joint speed ``speed`` [s].

    0 when the robot is within :data:`START_TOLERANCE` of the goal; else at least 1 s (a quintic
    move's peak speed is 1.875 times its mean speed).
    """
    distance = float(np.max(np.abs(goal - start)))
    if distance <= START_TOLERANCE:
        return 0.0
    return max(1.0, 1.875 * distance / speed)


class _Tick:
    """The function the robot calls each period: never raises, always returns a command.

    The reference is tabulated before the motion on the period grid; a tick at robot time ``t``
    uses the row nearest to ``t`` (the same row as ``simulate`` when the clock is regular).
    """

    def __init__(self, robot: RobotInterface, controller: Controller, table: tuple,
                 safety: SafetyLayer, recorder: Recorder, times: np.ndarray, ticks: int,
                 lead: float, stop_requested: Callable[[], bool] | None) -> None:
        self.robot, self.controller, self.safety = robot, controller, safety
        self.recorder, self.times, self.ticks, self.lead = recorder, times, ticks, lead
        self.rows = [list(column) for column in table]  # a list lookup beats slicing
        self.stop_requested = stop_requested
        self.asked_to_stop = False
        self.dynamics = controller.model.unchecked
        self.adds_gravity = robot.adds_gravity
        self.period = robot.period
        self.count = 0
        self.origin: float | None = None
        self.previous_time = 0.0
        self.compute = np.zeros(len(times))
        self.last_compute = 0.0
        self.table = table
        self.reference_rows = np.zeros(len(times), dtype=np.int64)
        self.zero = np.zeros(controller.n)

    def request_stop(self) -> None:
        """Start the controlled stop at the next tick."""
        self.asked_to_stop = True

    def __call__(self, state: RobotState) -> Command:
        started = time.perf_counter()
        k = self.count
        try:
            command = self._tick(k, state)
        except BaseException as error:  # noqa: BLE001 - nothing may leave a real-time callback
            command = self._after_fault(k, state, error)
        self.last_compute = time.perf_counter() - started
        if k < len(self.compute):
            self.compute[k] = self.last_compute
        return command

    def _tick(self, k: int, state: RobotState) -> Command:
        safety = self.safety
        now = float(state.time)
        if self.origin is None:
            self.origin = self.previous_time = now
        t = now - self.origin - self.lead
        q = np.array(state.q, dtype=float)
        v = np.array(state.v, dtype=float)
        if k:
            safety.check_clock(k, t, now - self.previous_time)
            safety.check_compute_time(k, t, self.last_compute)
        self.previous_time = now
        if not safety.check_state(k, t, q, v):
            return self._without_state(k, t)
        if not safety.stopping and (self.asked_to_stop or (self.stop_requested is not None
                                                           and self.stop_requested())):
            safety.trip(k, t, "stop_requested", "a stop was asked for (Ctrl-C or stop_requested)")
        row = min(max(int(round((t + self.lead) / self.period)), 0), len(self.rows[0]) - 1)
        q_d, qd_d, qdd_d = self.rows[0][row], self.rows[1][row], self.rows[2][row]
        out = None
        if not safety.stopping:
            if k >= self.ticks:
                safety.trip(k, t, "finished", "the reference's duration has passed")
            else:
                try:
                    out = self.controller.step(t, q, v, q_d, qd_d, qdd_d)
                except InvalidState as error:  # a non-finite torque
                    safety.trip(k, t, "non_finite", str(error))
        if out is None:
            torque, done = safety.stop_torque(k, t, q, v)
            commanded, s, weight_norm, saturated = torque, self.zero, 0.0, False
        else:
            torque, commanded, s = out.torque, out.commanded, out.sliding_variable
            weight_norm, saturated, done = out.weight_norm, out.saturated, False
        gravity = self._gravity(q) if self.adds_gravity else None
        command, limited = safety.command(torque if gravity is None else torque - gravity)
        self._record(k, t, q, v, command if gravity is None else command + gravity, commanded, s,
                     weight_norm, saturated or limited, row)
        return Command(command, done)

    def _record(self, k: int, t: float, q, v, applied, commanded, s, weight_norm: float,
                saturated: bool, row: int) -> None:
        """Store tick ``k`` (a stop that outlasts the record keeps stopping, unrecorded)."""
        self.count = k + 1
        if k >= len(self.times):
            return
        rec = self.recorder
        rec.q[k], rec.v[k], rec.tau[k], rec.tau_commanded[k], rec.s[k] = q, v, applied, commanded, s
        rec.weight_norm[k], rec.saturated[k] = weight_norm, saturated
        self.times[k] = t
        self.reference_rows[k] = row  # the reference samples are filled in after the motion

    def _gravity(self, q: np.ndarray) -> np.ndarray:
        return self.dynamics.rigid_inverse_dynamics(q, self.zero, self.zero)

    def _after_fault(self, k: int, state: RobotState, error: BaseException) -> Command:
        """A fault inside the tick: record it, start the stop, send its torque (or ramp down)."""
        kind = "stop_requested" if isinstance(error, KeyboardInterrupt) else "exception"
        try:
            t = float(state.time) - (self.origin or 0.0) - self.lead
        except BaseException:  # noqa: BLE001 - no usable clock: one period after the last tick
            t = self.previous_time - (self.origin or 0.0) - self.lead + self.period
        row = min(max(int(round((t + self.lead) / self.period)), 0), len(self.rows[0]) - 1)
        try:
            self.safety.trip(k, t, kind, f"{type(error).__name__}: {error}")
            q = np.array(state.q, dtype=float)
            v = np.array(state.v, dtype=float)
            if q.shape == v.shape == self.zero.shape and np.all(np.isfinite(q)) \
                    and np.all(np.isfinite(v)):
                torque, done = self.safety.stop_torque(k, t, q, v)
                gravity = self._gravity(q) if self.adds_gravity else self.zero
                command = self.safety.command(torque - gravity)[0]
                self._record(k, t, q, v, command + gravity, torque, self.zero, 0.0, True, row)
                return Command(command, done)
        except BaseException:  # noqa: BLE001, S110 - the stop itself failed: ramp down below
            pass
        try:
            return self._without_state(k, t)
        except BaseException:  # noqa: BLE001 - last resort: the last command, unchanged
            return Command(self.safety.last_command, False)

    def _without_state(self, k: int, t: float) -> Command:
        """A tick without a usable state: the command ramps towards zero at the rate limit.

        A robot that adds gravity then holds its own weight; the braking path starts at the
        next tick with a usable state. The record keeps the last known state.
        """
        row = min(max(int(round((t + self.lead) / self.period)), 0), len(self.rows[0]) - 1)
        previous = min(k, len(self.times)) - 1
        command = self.safety.command(self.zero)[0]
        if previous >= 0:
            rec = self.recorder
            gravity = self._gravity(rec.q[previous]) if self.adds_gravity else self.zero
            self._record(k, t, rec.q[previous], rec.v[previous], command + gravity,
                         command + gravity, self.zero, 0.0, True, row)
        return Command(command, False)


def drive(
    robot: RobotInterface,
    controller: Controller,
    reference: Reference,
    *,
    duration: float,
    safety: SafetySettings | None = None,
    check_limits: bool = True,
    approach_speed: float = APPROACH_SPEED,
    stop_requested: Callable[[], bool] | None = None,
    metadata: dict[str, Any] | None = None,
    record_end_effector: bool = True,
) -> Result:
    """Run ``controller`` along ``reference`` on ``robot`` for ``duration`` seconds.

    Args:
        robot: Any :class:`~fxtrbf.hardware.interface.RobotInterface` (a Franka, a simulated
            plant).
        controller: Any controller built on the robot's nominal model, at the robot's period;
            its joints must be the robot's, in the same order.
        reference: The joint reference; ``t = 0`` is its start (after the approach).
        duration: Time to track the reference [s] (the approach and a stop come on top).
        safety: The safety layer's settings (default: :class:`SafetySettings`, on).
        check_limits: Refuse a reference that leaves the model's position or speed limits.
        approach_speed: Peak joint speed of the approach to the reference's start [rad/s].
        stop_requested: Polled every tick; True starts the controlled stop (Ctrl-C does too).
        metadata: Extra metadata stored in the result.
        record_end_effector: Compute the end-effector paths after the run.

    Returns:
        The record, as :func:`~fxtrbf.sim.simulator.simulate` returns it. A run that stopped
        early (a guard, a fault, a lost connection) is returned too: ``metadata["safety"]``
        says why, at which tick, and the record holds the stop.

    Raises:
        InvalidParameter: Inputs that do not fit together, before any motion.
        RobotUnreachable: The robot cannot be reached (raised by the interface).
    """
    if not isinstance(robot, RobotInterface):
        raise InvalidParameter(f"robot must be a RobotInterface (FrankaRobot, SimulatedRobot), "
                               f"got {type(robot).__name__}")
    if not isinstance(controller, Controller):
        raise InvalidParameter(f"controller must be an fxtrbf Controller, got "
                               f"{type(controller).__name__}")
    if not isinstance(reference, Reference):
        raise InvalidParameter(f"reference must be an fxtrbf Reference, got "
                               f"{type(reference).__name__}")
    model = controller.model
    if tuple(model.joint_names) != tuple(robot.joint_names):
        raise InvalidParameter(
            f"the controller's model has joints {list(model.joint_names)}, the robot "
            f"{list(robot.joint_names)}: build the controller on the robot's own model "
            "(robot.model) or a URDF with the same joints in the same order")
    if reference.n != robot.n:
        raise InvalidParameter(f"the reference has {reference.n} joints, the robot {robot.n}")
    if not math.isclose(controller.period, robot.period, rel_tol=1e-9):
        raise InvalidParameter(f"the controller runs at a {controller.period:g} s period, the robot "
                               f"at {robot.period:g} s: build the controller with "
                               f"period={robot.period:g}")
    if not (finite_real(duration) and 0 < duration <= MAX_DURATION):
        raise InvalidParameter(f"duration must be a number of seconds in (0, {MAX_DURATION:g}], "
                               f"got {duration!r}")
    if not (finite_real(approach_speed) and approach_speed > 0):
        raise InvalidParameter(f"approach_speed must be a number > 0 [rad/s], got {approach_speed!r}")
    safety = SafetySettings() if safety is None else safety
    if not isinstance(safety, SafetySettings):
        raise InvalidParameter(f"safety must be a SafetySettings, got {type(safety).__name__}")
    if stop_requested is not None and not callable(stop_requested):
        raise InvalidParameter("stop_requested must be a function returning True to stop")
    if metadata is not None and not isinstance(metadata, dict):
        raise InvalidParameter(f"metadata must be a dict, got {type(metadata).__name__}")

    dt = robot.period
    start = robot.current_state()
    lead = approach_time(np.asarray(start.q, dtype=float), reference.sample(0.0)[0], approach_speed)
    lead = math.ceil(lead / dt - 1e-9) * dt
    tracked = Approached(reference, np.asarray(start.q, dtype=float), lead)
    ticks = int(round((lead + duration) / dt))
    nominal_times = -lead + dt * np.arange(ticks)
    table = tracked.tabulate(nominal_times)
    if check_limits:
        tracked.check_limits(model, nominal_times, table=table)
    controller.check_period(operating_points(table))

    # room for the controlled stop after the last tick (deceleration plus hold)
    spare = int(math.ceil((safety.max_stop_time + safety.hold_time) / dt)) + 2
    recorder = Recorder(ticks + spare, robot.n)
    layer = SafetyLayer(model, robot.limits, safety, dt)
    tick = _Tick(robot, controller, table, layer, recorder, np.empty(ticks + spare), ticks, lead,
                 stop_requested)
    controller.reset()
    _warm_up(controller, layer, start, table)  # compile or load every kernel before the motion
    q_start = np.array(start.q, dtype=float)
    layer.begin(np.zeros(robot.n) if robot.adds_gravity else model.gravity(q_start))
    started = time.perf_counter()
    connection: str | None = None
    collecting = gc.isenabled()
    gc.disable()  # no cyclic collection pause inside a 1 kHz motion (nothing here makes cycles)
    try:
        robot.run(tick)
    except RobotConnectionLost as error:
        connection = str(error)
    finally:
        if collecting:
            gc.enable()
    wall = time.perf_counter() - started
    if connection is not None:  # the last tick's command never reached the robot
        layer.events.append(_event(layer, max(tick.count - 1, 0), tick, "connection_lost",
                                   connection))
    return _result(robot, controller, tick, layer, wall, lead, duration, metadata,
                   record_end_effector)


def _warm_up(controller: Controller, layer: SafetyLayer, start: RobotState, table: tuple) -> None:
    """One tick's work on copies, so that no kernel compiles inside the first real-time tick."""
    q, v = np.array(start.q, dtype=float), np.array(start.v, dtype=float)
    controller.preview(0.0, q, v, table[0][0], table[1][0], table[2][0])
    state_guard(q, v, layer.limits.lower, layer.limits.upper, layer.limits.velocity, 0.0)
    limit_command(np.zeros(len(q)), np.zeros(len(q)), layer.limits.effort, layer.limits.effort,
                  np.zeros(len(q)))
    controller.model.unchecked.rigid_inverse_dynamics(q, v, v)


def _event(layer: SafetyLayer, k: int, tick: _Tick, kind: str, reason: str):
    from .safety import SafetyEvent

    t = float(tick.times[k]) if k < tick.count else -tick.lead
    if layer.stop_tick is None:
        layer.stop_tick = k
    return SafetyEvent(k, t, kind, reason)


def _result(robot: RobotInterface, controller: Controller, tick: _Tick, layer: SafetyLayer,
            wall: float, lead: float, duration: float, metadata: dict[str, Any] | None,
            record_end_effector: bool) -> Result:
    count = tick.count
    model = controller.model
    rec = tick.recorder
    compute = tick.compute[:count] * 1e6
    info: dict[str, Any] = {
        "robot": model.source.to_dict(),
        "robot_name": model.name,
        "joint_names": list(model.joint_names),
        "ee_frame": model.ee_frame,
        "dt": robot.period,
        "substeps": 1,
        "duration": duration,
        "approach": lead,
        "wall_time": wall,
        "controller": controller.kind,
        "controller_label": controller.label,
        "mode": getattr(controller, "mode", None),
        "adaptation_gain": getattr(controller, "adaptation_gain", None),
        "plant": robot.name,
        "saturated_ticks": int(rec.saturated[:count].sum()),
        "loop": "robot",
        "loop_fallback": None,
        "sensing": None,
        "adds_gravity": robot.adds_gravity,
        "safety": layer.summary(),
        "timing": _timing(compute),
    }
    stops = [e for e in layer.events if e.kind != "finished"]
    if stops:
        first = stops[0]
        info["stopped"] = f"{first.kind} at tick {first.tick} (t={first.time:.4f} s): {first.reason}"
    info.update(metadata or {})
    rows = tick.reference_rows[:min(count, len(tick.times))]
    q_d, qd_d, qdd_d = (np.ascontiguousarray(column[rows]) for column in tick.table)
    if record_end_effector and count:
        ee = model.frame_path(rec.q[:count])
        ee_reference = model.frame_path(q_d)
    else:
        ee = ee_reference = np.full((count, 3), np.nan)
    return Result(
        t=tick.times[:count].copy(), q=rec.q[:count], v=rec.v[:count], q_d=q_d,
        qd_d=qd_d, qdd_d=qdd_d, tau=rec.tau[:count],
        tau_commanded=rec.tau_commanded[:count], s=rec.s[:count],
        weight_norm=rec.weight_norm[:count], ee=ee, ee_reference=ee_reference,
        saturated=rec.saturated[:count], metadata=info)


def _timing(compute_us: np.ndarray) -> dict[str, float]:
    """Percentiles of the ticks' computation time [us]."""
    if not len(compute_us):
        return {}
    p50, p99, p999 = np.percentile(compute_us, [50, 99, 99.9])
    return {"p50_us": float(p50), "p99_us": float(p99), "p999_us": float(p999),
            "max_us": float(compute_us.max()), "ticks": int(len(compute_us))}


__all__ = ["Approached", "approach_time", "drive"]
