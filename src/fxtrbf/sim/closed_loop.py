"""The compiled closed loop: sensing, the controller's tick, RK4 and the plant in one numba call.

:func:`fxtrbf.simulate` runs a whole simulation here when every part of it has a compiled form
(:func:`plan`), and in its Python loop otherwise, saying which and why in the result's metadata
(``loop``, ``loop_fallback``). Both loops run the same equations: the controller's own kernel
(:mod:`fxtrbf.control.compiled`) on its own arrays, the same sensor kernel
(:func:`fxtrbf.sim.sensing.sense`) on the same normal draws, the same RK4 stage kernels
(:mod:`fxtrbf.sim.integrator`); what differs is the plant's dynamics, evaluated by
:mod:`fxtrbf.robot.rigid_body` from the numbers of the Pinocchio model instead of by Pinocchio (the
tests hold the two to 1e-10 per call and 1e-8 rad over whole runs).

Compiled are: a :class:`~fxtrbf.robot.model.RobotModel` plant or a
:class:`~fxtrbf.robot.perturb.TimeVaryingMass` with a :class:`~fxtrbf.robot.perturb.LinearRamp` (the
paper's link-2 ramp); :class:`~fxtrbf.sim.disturbances.SinusoidalDisturbance` and
:class:`~fxtrbf.sim.disturbances.StepDisturbance`; every :class:`~fxtrbf.sim.sensing.SensorModel`; the
controllers whose ``compiled_law()`` gives a kernel (CTC, and every
:class:`~fxtrbf.control.SlidingMode` composition, the presets FxTSMC, FxTSMC-RBF and SMC
included). Anything else
(a disturbance or mass schedule of your own, a controller subclass with its own law) runs in
the Python loop.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..control.base import Controller
from ..control.compiled import SLIDING_MODE, CompiledLaw
from ..control.ctc import ctc_tick
from ..control.saturation import clip_in_place
from ..control.sliding_mode import sliding_mode_tick
from ..jit import ENABLED, jit
from ..robot.model import RobotModel
from ..robot.perturb import LinearRamp, TimeVaryingMass
from ..robot.rigid_body import (
    BodyArrays,
    UnsupportedModel,
    Workspace,
    body_arrays,
    forward_dynamics_of,
    inverse_dynamics_of,
    workspace,
)
from .disturbances import SinusoidalDisturbance, StepDisturbance
from .integrator import (
    FRICTION,
    Q2,
    ROWS,
    TAU,
    Q,
    V,
    rk4_finish,
    rk4_point,
    state_error,
)
from .sensing import Sensor, SensorState, sense

#: The methods of a controller's tick the compiled loop stands in for; a subclass that brings its
#: own runs in the Python loop.
TICK_METHODS = ("step", "_elapsed", "_saturate", "_warn_saturation", "_after_compiled_run")
#: Kinds of rows of :attr:`Disturbances.kind`.
SINUSOID, STEP = 0, 1
#: Why the loop stopped (:func:`run_ticks`' status).
FINISHED, TORQUE_NOT_FINITE, ERROR_BOUND, STATE_NOT_FINITE = range(4)


class PlantArrays(NamedTuple):
    """The plant as the compiled loop integrates it.

    Attributes:
        bodies: Its :class:`~fxtrbf.robot.rigid_body.BodyArrays`.
        mass_scale: Each body's mass factor now (changed in place by the ramp).
        ramp: ``[body, start, end, t0, t1]`` of a :class:`~fxtrbf.robot.perturb.LinearRamp` on one
            body's mass (``body = -1``: none).
        work: RK4's work array (:mod:`fxtrbf.sim.integrator`), the state in rows ``Q``, ``V``.
        accelerations: The four stage slopes, ``(4, n)``.
        dynamics: The :class:`~fxtrbf.robot.rigid_body.Workspace` of the plant's dynamics.
    """

    bodies: BodyArrays
    mass_scale: np.ndarray
    ramp: np.ndarray
    work: np.ndarray
    accelerations: np.ndarray
    dynamics: Workspace


class Disturbances(NamedTuple):
    """Compiled disturbances, one row each, ``amplitude`` ``(m, n)`` [N m].

    Row ``j`` is ``amplitude_j sin(2 pi parameter_j t)`` (``SINUSOID``) or ``amplitude_j`` from
    ``t >= parameter_j`` on (``STEP``).
    """

    kind: np.ndarray
    amplitude: np.ndarray
    parameter: np.ndarray


class Records(NamedTuple):
    """The arrays of :class:`fxtrbf.sim.simulator.Recorder`, filled tick by tick."""

    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    commanded: np.ndarray
    s: np.ndarray
    weight_norm: np.ndarray
    saturated: np.ndarray


class Nominal(NamedTuple):
    """The controller's side: its law, its model's arrays, its torque limits, scratch."""

    law: CompiledLaw
    bodies: BodyArrays
    ones: np.ndarray
    limit: np.ndarray
    dynamics: Workspace
    measured: np.ndarray  # (2, n): q, v as measured
    torque: np.ndarray  # (3, n): the stage torques (start, middle, end of a substep)


class Plan(NamedTuple):
    """Everything :func:`run_ticks` needs beyond the reference and the records."""

    plant: PlantArrays
    nominal: Nominal
    sensor: SensorState
    z_position: np.ndarray  # the standard normal draws of the chunk's ticks, (ticks or 1, n)
    z_velocity: np.ndarray
    disturbances: Disturbances


@jit(inline=True)
def law_tick(law, q, v, q_d, qd_d, qdd_d, elapsed):  # pragma: no cover - compiled
    """The controller kernel of ``law.code`` on its arrays; returns the weights' norm."""
    if law.code == SLIDING_MODE:
        return sliding_mode_tick(q, v, q_d, qd_d, qdd_d, elapsed, law.scalars, law.gains,
                                 law.network_map, law.centres, law.inverse_two_b2, law.weights,
                                 law.phi, law.out)
    ctc_tick(q, v, q_d, qd_d, qdd_d, law.gains, law.out)
    return 0.0


@jit
def disturbance_sum(disturbances, t, tau, out):  # pragma: no cover - compiled
    """``tau + sum_j d_j(t)`` into ``out`` (the disturbances summed first, in order)."""
    for i in range(tau.shape[0]):
        total = 0.0
        for j in range(disturbances.kind.shape[0]):
            if disturbances.kind[j] == SINUSOID:
                total += disturbances.amplitude[j, i] * math.sin(
                    2 * math.pi * disturbances.parameter[j] * t)
            else:
                total += disturbances.amplitude[j, i] * (
                    1.0 if t >= disturbances.parameter[j] else 0.0)
        out[i] = tau[i] + total


@jit
def ramp_factor(ramp, t):  # pragma: no cover - compiled
    """:class:`~fxtrbf.robot.perturb.LinearRamp` at ``t`` [s] (``ramp = [body, start, end, t0, t1]``)."""
    start, end, t0, t1 = ramp[1], ramp[2], ramp[3], ramp[4]
    if t <= t0:
        return start
    if t >= t1:
        return end
    return start + (end - start) * (t - t0) / (t1 - t0)


@jit
def rk4_substep(table, links, gravity, mass_scale, state, matrix, zeros, work, slopes, tau_start,
                tau_middle, tau_end, h):  # pragma: no cover - compiled
    """One RK4 step of ``h`` [s] of the plant (the kernels of :mod:`fxtrbf.sim.integrator`).

    ``table``, ``links``, ``gravity`` are the plant's :class:`~fxtrbf.robot.rigid_body.BodyArrays`,
    ``state``, ``matrix``, ``zeros`` its :class:`~fxtrbf.robot.rigid_body.Workspace`; ``work`` is
    RK4's work array (state in rows ``Q``, ``V``), ``slopes`` the four stage accelerations
    ``(4, n)``. The arguments are plain arrays, not the tuples that hold them (each element of a
    tuple is passed on at every call). The four stages are one loop around one forward
    dynamics (:func:`~fxtrbf.robot.rigid_body.forward_dynamics_of`, inlined with a planar arm's
    algorithms; a spatial arm's are a call).
    """
    half = 0.5 * h
    for stage in range(4):
        if stage == 0:
            rk4_point(work, 0, work[V], 0.0, tau_start)
        else:
            rk4_point(work, stage, slopes[stage - 1], h if stage == 3 else half,
                      tau_end if stage == 3 else tau_middle)
        row = Q if stage == 0 else Q2 + 2 * (stage - 1)
        forward_dynamics_of(table, links, gravity, mass_scale, work[row], work[row + 1],
                            work[TAU], state, matrix, zeros, slopes[stage])
    rk4_finish(work, slopes[0], slopes[1], slopes[2], slopes[3], h)


@jit
def run_ticks(first, last, times, ends, q_rows, qd_rows, qdd_rows, substeps, error_bound, plan,
              records):  # pragma: no cover - compiled
    """Ticks ``first`` to ``last - 1`` of the closed loop, as :func:`fxtrbf.sim.simulator` runs them.

    Each tick: measure (:func:`~fxtrbf.sim.sensing.sense`), the controller's kernel and its nominal
    ``rnea`` term, saturation, record the true state and the output, ``substeps`` RK4 steps
    under the held torque plus the disturbances (the mass ramp sampled at each substep's start),
    then the error check. Returns ``(ticks done, status, worst error)``: ``status`` is
    ``FINISHED``, ``TORQUE_NOT_FINITE`` (the tick's torque; it is not recorded),
    ``ERROR_BOUND`` or ``STATE_NOT_FINITE`` (after the tick's integration).

    Most kernels of a tick are inlined into this function (``@jit(inline=True)``), because a
    call hands over every array it takes, field by field: the sensor, the sliding-mode tick (with
    its network, its reaching law's value and its torque terms), saturation, the error check
    and a planar arm's nominal RNEA. Calls remain where inlining would copy much code: the RK4
    step (two call sites), a spatial arm's dynamics, the CTC tick, the surface and reaching-law
    parts, the mass ramp and the disturbances (docs/performance.md has the measurements).
    """
    # every field taken out once: numba then passes plain arrays to the kernels
    plant, nominal, sensor, disturbances = plan.plant, plan.nominal, plan.sensor, plan.disturbances
    law = nominal.law
    mass_scale, ramp, work, slopes = plant.mass_scale, plant.ramp, plant.work, plant.accelerations
    table, links, gravity = plant.bodies.table, plant.bodies.links, plant.bodies.gravity
    state, matrix, zeros = plant.dynamics.state, plant.dynamics.mass_matrix, plant.dynamics.zeros
    nominal_table, nominal_links = nominal.bodies.table, nominal.bodies.links
    nominal_gravity, nominal_state = nominal.bodies.gravity, nominal.dynamics.state
    ones, limit = nominal.ones, nominal.limit
    z_position, z_velocity = plan.z_position, plan.z_velocity
    n = q_rows.shape[1]
    q, v = work[Q], work[V]
    q_meas, v_meas = nominal.measured[0], nominal.measured[1]
    out = law.out
    tau_start, tau_middle, tau_end = nominal.torque[0], nominal.torque[1], nominal.torque[2]
    ticks = q_rows.shape[0]
    ramp_body = int(ramp[0])
    has_disturbances = disturbances.kind.shape[0] > 0
    # the draws of ticks first.. (a noise that is off has one row, never read)
    last_position, last_velocity = z_position.shape[0] - 1, z_velocity.shape[0] - 1
    for k in range(first, last):
        t = times[k]
        sense(t, q, v, z_position[min(k - first, last_position)],
              z_velocity[min(k - first, last_velocity)], sensor, q_meas, v_meas)
        elapsed = 0.0 if k == 0 else t - times[k - 1]
        weight_norm = law_tick(law, q_meas, v_meas, q_rows[k], qd_rows[k], qdd_rows[k], elapsed)
        commanded = records.commanded[k]
        if law.uses_model:
            inverse_dynamics_of(nominal_table, nominal_links, nominal_gravity, ones, q_meas,
                                v_meas, out[1], nominal_state, commanded)
            for i in range(n):
                commanded[i] += out[2, i]
        else:
            for i in range(n):
                commanded[i] = out[2, i]
        applied = records.tau[k]
        for i in range(n):
            applied[i] = commanded[i]
        code = clip_in_place(applied, limit)
        if code < 0:
            return k, TORQUE_NOT_FINITE, 0.0
        records.saturated[k] = code == 1
        records.weight_norm[k] = weight_norm
        for i in range(n):
            records.q[k, i] = q[i]
            records.v[k, i] = v[i]
            records.s[k, i] = out[0, i]
        h = (ends[k] - t) / substeps
        for step in range(substeps):
            start = t + step * h
            if ramp_body >= 0:
                mass_scale[ramp_body] = ramp_factor(ramp, start)
            if has_disturbances:
                disturbance_sum(disturbances, start, applied, tau_start)
                disturbance_sum(disturbances, start + 0.5 * h, applied, tau_middle)
                disturbance_sum(disturbances, start + h, applied, tau_end)
                rk4_substep(table, links, gravity, mass_scale, state, matrix, zeros, work, slopes,
                            tau_start, tau_middle, tau_end, h)
            else:
                rk4_substep(table, links, gravity, mass_scale, state, matrix, zeros, work, slopes,
                            applied, applied, applied, h)
        worst = state_error(q, v, q_rows[k + 1] if k + 1 < ticks else q_rows[k])
        if not worst <= error_bound:
            if math.isfinite(worst):
                return k + 1, ERROR_BOUND, worst
            return k + 1, STATE_NOT_FINITE, worst
    return last, FINISHED, 0.0


class Unsupported(Exception):
    """Part of a simulation has no compiled form; the message says which."""


def plan(plant, controller: Controller, sensor: Sensor, disturbances, q0: np.ndarray,
         v0: np.ndarray) -> Plan:
    """The compiled form of a simulation's parts, with its state at ``q0``, ``v0``.

    The sensor noise is not drawn here: the caller draws each chunk's into the plan
    (``Plan._replace(z_position=..., z_velocity=...)``, rows of :meth:`Sensor.split`).

    Raises:
        Unsupported: A part without one (the message names it); the simulator then runs its
            Python loop.
    """
    if not ENABLED:
        raise Unsupported("the compiler is off (FXTRBF_DISABLE_JIT)")
    own = [name for name in TICK_METHODS
           if getattr(type(controller), name) is not getattr(Controller, name)]
    if own:
        raise Unsupported(f"the controller {type(controller).__name__} has its own "
                          f"{', '.join(own)} (the compiled loop runs Controller's)")
    law = controller.compiled_law()
    if law is None:
        raise Unsupported(f"the controller {type(controller).__name__} has no compiled law")
    n = controller.n
    ramp = np.array([-1.0, 1.0, 1.0, 0.0, 1.0])
    if isinstance(plant, RobotModel):
        model = plant
    elif type(plant) is TimeVaryingMass and type(plant.factor) is LinearRamp:
        model = plant.unscaled()
        r = plant.factor
        ramp = np.array([float(plant.body), r.start, r.end, r.t0, r.t1])
    else:
        raise Unsupported(f"the plant {type(plant).__name__} (compiled: a RobotModel, or a "
                          "TimeVaryingMass with a LinearRamp)")
    try:
        plant_bodies, nominal_bodies = body_arrays(model), body_arrays(controller.model)
    except UnsupportedModel as error:
        raise Unsupported(str(error)) from None
    compiled_disturbances = _disturbances(disturbances, n)
    work = np.zeros((ROWS, n))
    work[Q], work[V], work[FRICTION] = q0, v0, model.friction
    plant_arrays = PlantArrays(plant_bodies, np.ones(n), ramp, work, np.zeros((4, n)),
                               workspace(n))
    nominal = Nominal(law, nominal_bodies, np.ones(n), controller._limit, workspace(n),
                      np.zeros((2, n)), np.zeros((3, n)))
    no_draws = np.zeros((1, n))
    return Plan(plant_arrays, nominal, sensor.state, no_draws, no_draws, compiled_disturbances)


def _disturbances(disturbances, n: int) -> Disturbances:
    kinds, amplitudes, parameters = [], [], []
    for d in disturbances:
        if type(d) is SinusoidalDisturbance:
            kinds.append(SINUSOID)
            amplitudes.append(np.broadcast_to(np.asarray(d.amplitude, dtype=float), (n,)))
            parameters.append(float(d.frequency))
        elif type(d) is StepDisturbance:
            kinds.append(STEP)
            amplitudes.append(np.broadcast_to(np.asarray(d.torque, dtype=float), (n,)))
            parameters.append(float(d.t0))
        else:
            raise Unsupported(f"the disturbance {type(d).__name__} (compiled: "
                              "SinusoidalDisturbance, StepDisturbance)")
    return Disturbances(np.array(kinds, dtype=np.int64),
                        np.array(amplitudes, dtype=float).reshape(len(kinds), n),
                        np.array(parameters, dtype=float))


def records_of(recorder) -> Records:
    """The :class:`Records` view of a :class:`fxtrbf.sim.simulator.Recorder`'s arrays."""
    return Records(recorder.q, recorder.v, recorder.tau, recorder.tau_commanded, recorder.s,
                   recorder.weight_norm, recorder.saturated)
