"""The closed-loop simulator: any controller, any plant, a fixed control period, RK4.

At each control tick ``t_k = k dt`` the controller reads the (optionally noisy) state and the
reference sample and returns a torque, held constant until the next tick (zero-order hold). The
plant (a :class:`~fxtrbf.robot.model.RobotModel` or a time-varying one) is integrated over the tick
with ``substeps`` classical Runge-Kutta steps (:mod:`fxtrbf.sim.integrator`) of its forward dynamics
with friction, plus any disturbance torques (evaluated at each Runge-Kutta stage). A
time-varying plant is sampled as ``plant.at(t)`` at the start of each substep: its parameters
change over seconds, a tick lasts a millisecond. The simulator knows nothing of which controller
it runs: it calls :meth:`~fxtrbf.control.Controller.step` and records the
:class:`~fxtrbf.control.ControlOutput`.

That is the Python loop (``loop="python"``). By default the same run goes through the compiled
closed loop of :mod:`fxtrbf.sim.closed_loop` (one numba call, the same kernels, the plant's dynamics
from :mod:`fxtrbf.robot.rigid_body`) whenever every part has a compiled form; the result's metadata
says which loop ran and why.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from typing import Any, Literal, Protocol

import numpy as np
from numpy.typing import ArrayLike

from .. import jit
from ..control.base import Controller, ControlOutput, OperatingPoints
from ..errors import InvalidParameter, InvalidState, SimulationDiverged
from ..robot import rigid_body
from ..robot.model import RobotModel
from ..validation import check_memory, check_physical, check_vector
from . import closed_loop
from .disturbances import Disturbance
from .integrator import RungeKutta4, check_stiffness, state_error, stiff_substeps
from .reference import Reference
from .result import Result
from .sensing import MeasurementNoise, Sensor, SensorModel

#: Largest run simulate accepts: 1e8 control ticks (a day at 1 kHz, ~10 GB of records for 6
#: joints) and 1e9 RK4 steps.
MAX_TICKS = 100_000_000
MAX_STEPS = 1_000_000_000
#: Most RK4 steps per control period (a plant stiffer than that needs a shorter period).
MAX_SUBSTEPS = 1000
#: Most ticks of one compiled call (Python, and so Ctrl-C, runs between two calls).
CHUNK = 20_000
#: Which closed loop :func:`simulate` runs (its ``loop`` argument).
Loop = Literal["auto", "compiled", "python"]
LOOPS = ("auto", "compiled", "python")


class Plant(Protocol):
    """What the simulator needs of a plant: ``n`` and the model at a time.

    A plant that integrates itself (:class:`~fxtrbf.sim.mujoco_plant.MujocoPlant`) also has
    ``integrator(n, h, q0, v0)``, returning a stepper with RK4's interface (``q``, ``v``,
    ``step``); the simulator then steps it instead of its own RK4 (in the Python loop).
    """

    n: int

    def at(self, t: float) -> RobotModel:
        """The model valid at time ``t`` [s]."""
        ...


class Recorder:
    """The arrays of a run, one row per control tick, turned into a :class:`Result` at the end."""

    def __init__(self, ticks: int, n: int) -> None:
        self.q = np.empty((ticks, n))
        self.v = np.empty((ticks, n))
        self.tau = np.empty((ticks, n))
        self.tau_commanded = np.empty((ticks, n))
        self.s = np.empty((ticks, n))
        self.weight_norm = np.zeros(ticks)
        self.saturated = np.zeros(ticks, dtype=bool)

    def record(self, k: int, q: np.ndarray, v: np.ndarray, out: ControlOutput) -> None:
        """Store tick ``k``: the true state at the tick and what the controller gave back."""
        self.q[k] = q
        self.v[k] = v
        self.tau[k] = out.torque
        self.tau_commanded[k] = out.commanded
        self.s[k] = out.sliding_variable
        self.weight_norm[k] = out.weight_norm
        self.saturated[k] = out.saturated

    def result(self, count: int, times: np.ndarray, reference: tuple[np.ndarray, ...],
               ee: np.ndarray, ee_reference: np.ndarray, metadata: dict[str, Any]) -> Result:
        """The first ``count`` ticks as a :class:`Result`."""
        q_d, qd_d, qdd_d = (table[:count] for table in reference)
        return Result(
            t=times[:count], q=self.q[:count], v=self.v[:count], q_d=q_d, qd_d=qd_d,
            qdd_d=qdd_d, tau=self.tau[:count], tau_commanded=self.tau_commanded[:count],
            s=self.s[:count], weight_norm=self.weight_norm[:count], ee=ee,
            ee_reference=ee_reference, saturated=self.saturated[:count], metadata=metadata,
        )


def simulate(
    plant: RobotModel | Plant,
    controller: Controller,
    reference: Reference,
    *,
    duration: float,
    q0: ArrayLike | None = None,
    v0: ArrayLike | None = None,
    substeps: int | None = None,
    disturbances: Sequence[Disturbance] = (),
    noise: MeasurementNoise | None = None,
    sensing: SensorModel | None = None,
    error_bound: float = math.pi,
    frame: str | None = None,
    nominal: RobotModel | None = None,
    progress: Callable[[float], None] | None = None,
    metadata: dict[str, Any] | None = None,
    check_limits: bool = True,
    record_end_effector: bool = True,
    loop: Loop = "auto",
) -> Result:
    """Run ``controller`` on ``plant`` along ``reference`` for ``duration`` seconds.

    Args:
        plant: The "true" robot (a perturbed or time-varying copy of the nominal model).
        controller: Any controller; its period is the control period ``dt``.
        reference: The joint reference.
        duration: Simulated time [s]; ``round(duration / dt)`` ticks.
        q0: Initial positions [rad]; default: the reference at t = 0.
        v0: Initial velocities [rad/s]; default: the reference at t = 0.
        substeps: RK4 steps per control period, >= 1; None (default): 1, or as many as the
            plant's viscous friction needs for RK4 to stay stable (:func:`stiff_substeps`;
            ``metadata["substeps"]`` says how many ran, ``["substeps_reason"]`` why).
        disturbances: Additive torques ``d(t)`` [N m] on the plant.
        noise: Measurement noise seen by the controller (the record keeps the true state); a
            shorthand for ``sensing=noise.sensor_model()``.
        sensing: What the controller measures (:class:`~fxtrbf.sim.sensing.SensorModel`: noise,
            quantisation, velocity estimator, delay, tick jitter); default: the true state.
        error_bound: A run whose position error passes this bound [rad] is diverged.
        frame: End-effector frame to record (default: the plant's).
        nominal: Model for the reference end-effector path (default: the controller's).
        progress: Called with the fraction done, about a hundred times.
        metadata: Extra metadata stored in the result (overrides the simulator's keys).
        check_limits: Refuse a reference that leaves the controller model's joint position or
            speed limits (:class:`~fxtrbf.errors.InvalidParameter`), rather than track it.
        record_end_effector: Compute the end-effector paths (NaN when false, to save time).
        loop: ``"auto"`` (default): the compiled closed loop (:mod:`fxtrbf.sim.closed_loop`) when
            every part has a compiled form, else the Python loop; ``"compiled"``: refuse a run
            without one (:class:`~fxtrbf.errors.InvalidParameter` naming the part);
            ``"python"``: the Python loop (the reference). ``result.metadata["loop"]`` says
            which ran, ``["loop_fallback"]`` why the Python loop ran (None when compiled).

    Returns:
        The :class:`~fxtrbf.sim.result.Result`.

    Raises:
        InvalidParameter: Inputs that do not fit together or are out of range, before any work.
        SimulationDiverged: The state became non-finite or the error passed ``error_bound``;
            ``error.result`` holds the record up to the last good tick.
    """
    if not isinstance(controller, Controller):
        raise InvalidParameter(f"controller must be an fxtrbf Controller, got {type(controller).__name__}")
    if not isinstance(plant, RobotModel) and not (callable(getattr(plant, "at", None))
                                                  and isinstance(getattr(plant, "n", None), int)):
        raise InvalidParameter(f"plant must be a RobotModel or a time-varying plant (with n and "
                               f"at(t)), got {type(plant).__name__}: {plant!r}")
    if not isinstance(reference, Reference):
        raise InvalidParameter(f"reference must be an fxtrbf Reference (JointSinusoid, "
                               f"QuinticMove, ...), got {type(reference).__name__}: {reference!r}")
    dt = controller.period
    n = controller.n
    if plant.n != n or reference.n != n:
        raise InvalidParameter(
            f"plant ({plant.n}), controller ({n}) and reference ({reference.n}) need the same "
            "number of joints"
        )
    if substeps is not None and (isinstance(substeps, bool) or not (
            isinstance(substeps, int) and 1 <= substeps <= MAX_SUBSTEPS)):
        raise InvalidParameter(f"substeps must be an integer in [1, {MAX_SUBSTEPS}] or None (picked "
                               f"for the plant), got {substeps!r}")
    if isinstance(duration, bool) or not (isinstance(duration, (int, float))
                                          and _finite_number(duration) and duration > 0):
        raise InvalidParameter(f"duration must be a finite number of seconds > 0, got {duration!r}")
    if isinstance(error_bound, bool) or not (isinstance(error_bound, (int, float)) and error_bound > 0):
        raise InvalidParameter(f"error_bound must be > 0 [rad], got {error_bound!r}")
    if loop not in LOOPS:
        raise InvalidParameter(f"loop must be one of {', '.join(LOOPS)}, got {loop!r}")
    for name, flag in (("check_limits", check_limits), ("record_end_effector", record_end_effector)):
        if not isinstance(flag, bool):
            raise InvalidParameter(f"{name} must be True or False, got {flag!r}")
    if progress is not None and not callable(progress):
        raise InvalidParameter(f"progress must be a function of the fraction done, got {progress!r}")
    if metadata is not None and not (isinstance(metadata, dict)
                                     and all(isinstance(key, str) for key in metadata)):
        raise InvalidParameter(f"metadata must be a dict with string keys, got {metadata!r}")
    if nominal is not None and not (isinstance(nominal, RobotModel) and nominal.n == n):
        raise InvalidParameter(f"nominal must be a RobotModel of {n} joints (the model of the "
                               f"reference's end-effector path), got {nominal!r}")
    if noise is not None and sensing is not None:
        raise InvalidParameter("give noise or sensing, not both (noise is a SensorModel's "
                               "position_noise and velocity_noise)")
    if noise is not None:
        if not isinstance(noise, MeasurementNoise):
            raise InvalidParameter(f"noise must be a MeasurementNoise, got {type(noise).__name__}")
        sensing = noise.sensor_model()
    sensing = sensing or SensorModel()
    if not isinstance(sensing, SensorModel):
        raise InvalidParameter(f"sensing must be a SensorModel, got {type(sensing).__name__}")
    disturbances = check_disturbances(disturbances, n)
    model = plant if isinstance(plant, RobotModel) else plant.at(0.0)
    substeps_reason = None
    if substeps is None:  # as many as the plant's friction needs, at least 1
        q_start = reference.sample(0.0)[0] if q0 is None else check_vector("q0", q0, n)
        substeps = min(stiff_substeps(model, q_start, dt), MAX_SUBSTEPS)
        if substeps > 1:
            substeps_reason = (f"the plant's viscous friction needs RK4 steps of at most "
                               f"{dt / substeps * 1e3:.3g} ms")
    nominal = nominal or controller.model
    if record_end_effector:
        frame_name = frame or model.ee_frame
        model.frame_id(frame_name)  # an unknown frame fails now, not after the run
        nominal.frame_id(frame_name)
    ticks = tick_count(duration, dt)
    if ticks > MAX_TICKS or ticks * substeps > MAX_STEPS:
        raise InvalidParameter(
            f"duration {duration:g} s at a {dt:g} s period and {substeps} substeps asks for "
            f"{ticks:.3g} ticks ({ticks * substeps:.3g} RK4 steps, about "
            f"{ticks * controller.n * 8 * 9 / 1e9:.3g} GB of records); at most {MAX_TICKS:.0e} "
            f"ticks and {MAX_STEPS:.0e} steps: shorten the run")
    # the records (7 arrays of ticks x n), the reference table (3) and the paths: refused
    # before anything is allocated when they would not fit
    check_memory(8.0 * ticks * (10 * n + 8), f"a {duration:g} s run at a {dt:g} s period",
                 "shorten it, lengthen the period, or run it in pieces")
    times = sensing.tick_times(ticks, dt)
    table = reference.tabulate(times)
    if check_limits:
        reference.check_limits(controller.model, times, table=table)
    else:
        check_finite_table(table, times, controller.model)
    controller.check_period(operating_points(table))
    q = table[0][0].copy() if q0 is None else check_physical("q0", check_vector("q0", q0, n),
                                                             "rad").copy()
    v = table[1][0].copy() if v0 is None else check_physical("v0", check_vector("v0", v0, n),
                                                             "rad/s").copy()
    check_stiffness(model, q, dt / substeps, substeps)

    recorder = Recorder(ticks, n)
    controller.reset()
    sensor = sensing.sensor(n)
    compiled, fallback = None, "asked for (loop='python')"
    if loop != "python":
        try:
            compiled = closed_loop.plan(plant, controller, sensor, disturbances, q, v)
        except closed_loop.Unsupported as why:
            if loop == "compiled":
                raise InvalidParameter(f"loop='compiled' cannot run this simulation: {why}; "
                                       "use loop='auto' to fall back to the Python loop") from None
            fallback = str(why)
    if compiled is not None and loop == "auto" and not jit.cached(closed_loop.run_ticks):
        # a fresh install: compiling the closed loop costs tens of seconds; this run takes the
        # Python loop (its own kernels compile in seconds), the next ones the compiled loop
        compiled = None
        fallback = ("the compiled loop is not compiled yet (a first run after an install): "
                    + ("compiling it in the background for the next runs"
                       if jit.compile_in_background() else "loop='compiled' waits for it"))
    started = time.perf_counter()
    if compiled is not None:
        count, reason = _compiled_loop(compiled, controller, recorder, sensor, times, table,
                                       substeps, error_bound, progress)
    else:
        # a plant that integrates itself (MuJoCo) hands its own stepper; else RK4 on the model
        own = getattr(plant, "integrator", None)
        integrator = (own(n, dt / substeps, q, v) if callable(own)
                      else RungeKutta4(n, dt / substeps, q, v))
        count, reason = _closed_loop(plant, controller, integrator, recorder, times, table,
                                     substeps, disturbances, sensor, error_bound, progress)
    wall = time.perf_counter() - started

    info = _metadata(plant, controller, nominal, frame, substeps, count * dt, wall,
                     int(recorder.saturated[:count].sum()))
    info["sensing"] = None if sensing.is_exact else dataclasses.asdict(sensing)
    info["substeps_reason"] = substeps_reason
    info["loop"] = "python" if compiled is None else "compiled"
    info["loop_fallback"] = None if compiled is not None else fallback
    info.update(metadata or {})
    if record_end_effector:
        # the compiled loop's exported arrays, where they are the same model's (a mass change
        # moves no frame)
        plant_bodies = compiled.plant.bodies if compiled is not None else None
        nominal_bodies = compiled.nominal.bodies \
            if compiled is not None and nominal is controller.model else None
        ee = _frame_path(model, recorder.q[:count], frame_name, plant_bodies)
        ee_reference = _frame_path(nominal, table[0][:count], frame_name, nominal_bodies)
    else:
        ee = ee_reference = np.full((count, 3), np.nan)
    result = recorder.result(count, times, table, ee, ee_reference, info)
    if reason:
        result.metadata["diverged"] = reason
        raise SimulationDiverged(
            f"{controller.label} on {info['plant']} diverged: {reason}. The record up to then is "
            "in error.result; try a shorter control period, smaller gains, or check the scenario",
            result,
        )
    return result


def _finite_number(x: float) -> bool:
    try:
        return math.isfinite(x)
    except OverflowError:  # an int too large for a float
        return False


def check_disturbances(disturbances: Sequence[Disturbance], n: int) -> tuple[Disturbance, ...]:
    """The disturbances as a tuple, each checked at t = 0: a number or ``n`` finite torques.

    Raises:
        InvalidParameter: Not a list of callables, or one fails or returns anything else at t = 0.
    """
    if callable(disturbances) or not isinstance(disturbances, (list, tuple)):
        raise InvalidParameter(f"disturbances must be a list of functions of t returning torques "
                               f"[N m] (write [d] for one), got {disturbances!r}")
    for i, disturbance in enumerate(disturbances):
        if not callable(disturbance):
            raise InvalidParameter(f"disturbance {i} must be a function of t [s], got "
                                   f"{disturbance!r}")
        try:
            value = disturbance(0.0)
        except Exception as error:  # noqa: BLE001 - the user's function: say which one failed
            raise InvalidParameter(f"disturbance {i} fails at t = 0: {type(error).__name__}: "
                                   f"{error}") from error
        shape = np.shape(value) if isinstance(value, (np.ndarray, np.generic, float, int)) else None
        if (isinstance(value, bool) or shape not in ((), (n,))
                or np.asarray(value).dtype.kind not in "fiu"
                or not np.all(np.isfinite(value))):
            raise InvalidParameter(f"disturbance {i} must return a number or a numpy array of {n} "
                                   f"finite torques [N m]; at t = 0 it returns {value!r}")
    return tuple(disturbances)


def check_finite_table(table: tuple[np.ndarray, ...], times: np.ndarray, robot: RobotModel) -> None:
    """Raise :class:`InvalidParameter` where the tabulated reference is not finite."""
    for name, values in zip(("position", "velocity", "acceleration"), table):
        if not np.all(np.isfinite(values)):
            k, j = np.argwhere(~np.isfinite(values))[0]
            raise InvalidParameter(f"the reference's {name} of {robot.joint_names[j]} is "
                                   f"{values[k, j]} at t={times[k]:.3f} s: it must be finite")


def tick_count(duration: float, dt: float) -> int:
    """The number of control ticks of a run of ``duration`` [s] at period ``dt`` [s] (at least 1)."""
    return max(1, int(round(duration / dt)))


def check_points(reference: Reference, times: np.ndarray, count: int = 100) -> OperatingPoints:
    """``operating_points(reference.tabulate(times), count)`` without tabulating every time.

    With ``times`` a run's tick times (``sensing.tick_times(tick_count(duration, dt), dt)``)
    these are the points :func:`simulate` checks the controller's period along. A controller
    built on them (``operating_points=``) has made that check already, and simulate's call
    returns at once (:meth:`~fxtrbf.control.Controller.check_period`), where the reference
    computes each sample on its own (every reference of :mod:`fxtrbf.sim.reference`); were
    the numbers to differ in a last bit, simulate would just check again.
    """
    return reference.tabulate(np.ascontiguousarray(times[::_every(len(times), count)]))


#: Longest run whose tick times :func:`period_check_points` draws to find simulate's points
#: (80 MB of times); beyond, it samples the reference evenly.
MAX_CHECK_TICKS = 10_000_000


def period_check_points(reference: Reference, duration: float, dt: float,
                        sensing: SensorModel | None = None) -> OperatingPoints:
    """The points ``simulate(..., duration=duration, sensing=sensing)`` checks the period along.

    Build the run's controller on them (``operating_points=``) and simulate finds the check
    made (:func:`check_points`). Beyond :data:`MAX_CHECK_TICKS` ticks (or for a duration
    simulate refuses) they are 101 evenly spaced samples of the reference instead, and
    simulate checks along its own.
    """
    ticks = tick_count(duration, dt)
    if ticks > MAX_CHECK_TICKS:
        return reference.tabulate(np.linspace(0.0, duration, 101))
    return check_points(reference, (sensing or SensorModel()).tick_times(ticks, dt))


def _every(samples: int, count: int) -> int:
    return max(1, samples // count)


def operating_points(table: tuple[np.ndarray, ...], count: int = 100) -> OperatingPoints:
    """About ``count`` evenly spaced samples of a tabulated reference ``(q_d, qd_d, qdd_d)``.

    :meth:`~fxtrbf.control.Controller.check_period` evaluates the sampled loop there.
    """
    every = _every(len(table[0]), count)
    q_d, qd_d, qdd_d = (np.ascontiguousarray(t[::every]) for t in table)
    return q_d, qd_d, qdd_d


def _frame_path(model: RobotModel, qs: np.ndarray, frame: str,
                bodies: rigid_body.BodyArrays | None = None) -> np.ndarray:
    """The frame's path along ``qs``, compiled where the model allows it.

    ``bodies``: the model's exported arrays, when the caller has them.
    """
    if jit.ENABLED and jit.cached(rigid_body.frame_positions):  # else Pinocchio, no compile
        try:
            return rigid_body.frame_path(model, qs, frame, bodies)
        except rigid_body.UnsupportedModel:
            pass
    return model.frame_path(qs, frame)


def _compiled_loop(plan: closed_loop.Plan, controller: Controller, recorder: Recorder,
                   sensor: Sensor, times: np.ndarray, table, substeps: int, error_bound: float,
                   progress) -> tuple[int, str]:
    """:func:`_closed_loop` as compiled calls of at most :data:`CHUNK` ticks each.

    Between two calls Python runs: Ctrl-C stops the run there, ``progress`` is called (then
    every hundredth of the run), and the next chunk's sensor noise is drawn (the same numbers
    as tick by tick). However the run ends, the controller is left as its ticks leave it.
    """
    dt = controller.period
    ticks = len(times)
    ends = np.append(times[1:], times[-1] + dt)
    q_rows, qd_rows, qdd_rows = (np.ascontiguousarray(t, dtype=float) for t in table)
    records = closed_loop.records_of(recorder)
    chunk = CHUNK if progress is None else min(CHUNK, max(1, ticks // 100))
    done, status, worst = 0, closed_loop.FINISHED, 0.0
    try:
        while done < ticks and status == closed_loop.FINISHED:
            last = min(ticks, done + chunk)
            z_position, z_velocity = sensor.split(sensor.normals(last - done))
            plan = plan._replace(z_position=np.ascontiguousarray(z_position),
                                 z_velocity=np.ascontiguousarray(z_velocity))
            done, status, worst = closed_loop.run_ticks(
                done, last, times, ends, q_rows, qd_rows, qdd_rows, substeps, float(error_bound),
                plan, records)
            if progress is not None:
                progress(done / ticks)
    finally:
        _leave_controller(controller, recorder, times, done)
    reason = ""
    if status == closed_loop.TORQUE_NOT_FINITE:
        t = float(times[done])
        reason = (f"the controller failed at t={t:.4f} s: "
                  f"{controller._non_finite_message(t, recorder.tau_commanded[done])}")
    elif status == closed_loop.ERROR_BOUND:
        reason = (f"the position error reached {worst:.3g} rad > error_bound={error_bound:.3g} "
                  f"at t={ends[done - 1]:.4f} s")
    elif status == closed_loop.STATE_NOT_FINITE:
        reason = f"the state became non-finite at t={ends[done - 1]:.4f} s"
    return done, reason


def _leave_controller(controller: Controller, recorder: Recorder, times: np.ndarray,
                      count: int) -> None:
    """The controller's clock, last output and saturation count after ``count`` compiled ticks."""
    if not count:
        return
    last = count - 1
    out = ControlOutput(recorder.tau[last].copy(), recorder.tau_commanded[last].copy(),
                        recorder.s[last].copy(), bool(recorder.saturated[last]),
                        float(recorder.weight_norm[last]))
    saturated = recorder.saturated[:count]
    clipped = int(saturated.sum())
    first = None
    if clipped:
        k = int(np.argmax(saturated))
        first = (float(times[k]), recorder.tau_commanded[k].copy(), recorder.tau[k].copy())
    controller._after_compiled_run(float(times[last]), out, clipped, first)


def _closed_loop(plant, controller: Controller, integrator: RungeKutta4, recorder: Recorder,
                 times: np.ndarray, table, substeps: int, disturbances, sensor: Sensor,
                 error_bound: float, progress) -> tuple[int, str]:
    """Run the ticks; returns ``(ticks recorded, reason it stopped early or "")``."""
    dt = controller.period
    q_rows, qd_rows, qdd_rows = (list(t) for t in table)  # a list lookup beats slicing
    ticks = len(q_rows)
    q, v = integrator.q, integrator.v  # views of the integrator's state, updated in place
    measure = None if sensor.model.is_exact else sensor.measure
    # the end of each tick: the next tick's time (the nominal period after the last)
    ends = [*times[1:].tolist(), float(times[-1]) + dt]
    time_varying = not isinstance(plant, RobotModel)
    model = plant if not time_varying else plant.at(0.0)
    report_every = max(1, ticks // 100)
    step, advance, record = controller.step, integrator.step, recorder.record
    for k in range(ticks):
        t = float(times[k])
        h = (ends[k] - t) / substeps
        if measure is None:
            q_meas, v_meas = q.copy(), v.copy()
        else:
            q_meas, v_meas = measure(t, q, v)
        try:
            out = step(t, q_meas, v_meas, q_rows[k], qd_rows[k], qdd_rows[k])
        except InvalidState as error:  # a non-finite torque: the record up to the last tick
            return k, f"the controller failed at t={t:.4f} s: {error}"
        record(k, q, v, out)
        for i in range(substeps):
            if time_varying:
                model = plant.at(t + i * h)
            advance(model, out.torque, t + i * h, disturbances, h)
        worst = state_error(q, v, q_rows[k + 1] if k + 1 < ticks else q_rows[k])
        if not worst <= error_bound:
            if math.isfinite(worst):
                return k + 1, (f"the position error reached {worst:.3g} rad > "
                               f"error_bound={error_bound:.3g} at t={ends[k]:.4f} s")
            return k + 1, f"the state became non-finite at t={ends[k]:.4f} s"
        if progress is not None and k % report_every == 0:
            progress(k / ticks)
    if progress is not None:
        progress(1.0)
    return ticks, ""


def _metadata(plant, controller: Controller, nominal: RobotModel, frame: str | None,
              substeps: int, duration: float, wall: float, saturated: int) -> dict[str, Any]:
    """What a result says about its run: robot, controller, timing."""
    return {
        "robot": nominal.source.to_dict(),
        "robot_name": nominal.name,
        "joint_names": nominal.joint_names,
        "ee_frame": frame or nominal.ee_frame,
        "dt": controller.period,
        "substeps": substeps,
        "duration": duration,
        "wall_time": wall,
        "controller": controller.kind,
        "controller_label": controller.label,
        "mode": getattr(controller, "mode", None),
        "adaptation_gain": getattr(controller, "adaptation_gain", None),
        "plant": getattr(plant, "name", "plant"),
        "saturated_ticks": saturated,
    }
