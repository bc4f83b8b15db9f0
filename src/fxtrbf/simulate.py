"""The closed-loop simulator: any controller, any plant, a fixed control period, RK4.

At each control tick ``t_k = k dt`` the controller reads the (optionally noisy) state and the
reference sample and returns a torque, held constant until the next tick (zero-order hold). The
plant (a :class:`~fxtrbf.model.RobotModel` or a time-varying one) is integrated over the tick
with ``substeps`` classical Runge-Kutta steps of its forward dynamics with friction, plus any
disturbance torques (evaluated at each Runge-Kutta stage). A time-varying plant is sampled as
``plant.at(t)`` at the start of each substep: its parameters change over seconds, a tick lasts a
millisecond. The simulator knows nothing of which controller it runs.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike

from .controllers.base import Controller
from .errors import InvalidParameter, SimulationDiverged
from .kernels import (
    RK4_FRICTION,
    RK4_Q,
    RK4_Q2,
    RK4_Q3,
    RK4_Q4,
    RK4_ROWS,
    RK4_TAU,
    RK4_V,
    RK4_V2,
    RK4_V3,
    RK4_V4,
    rk4_finish,
    rk4_point,
    state_error,
)
from .model import RobotModel, check_vector
from .reference import Reference
from .result import Result

Disturbance = Callable[[float], np.ndarray]


class Plant(Protocol):
    """What the simulator needs of a plant: ``n`` and the model at a time."""

    n: int

    def at(self, t: float) -> RobotModel:
        """The model valid at time ``t`` [s]."""
        ...


@dataclass(frozen=True)
class MeasurementNoise:
    """Gaussian noise on the measured state (seeded).

    Attributes:
        position_std: Standard deviation on q [rad], >= 0.
        velocity_std: Standard deviation on v [rad/s], >= 0.
        seed: Seed of the generator.
    """

    position_std: float = 0.0
    velocity_std: float = 0.0
    seed: int = 0

    def __post_init__(self) -> None:
        if not (self.position_std >= 0 and self.velocity_std >= 0):
            raise InvalidParameter("measurement noise standard deviations must be >= 0")


@dataclass(frozen=True)
class SinusoidalDisturbance:
    """An additive torque ``amplitude * sin(2 pi frequency t)`` per joint [N m]."""

    amplitude: Sequence[float] | float
    frequency: float = 1.0

    def __call__(self, t: float) -> np.ndarray:
        """The disturbance torque at ``t`` [s]."""
        return np.asarray(self.amplitude, dtype=float) * math.sin(2 * math.pi * self.frequency * t)


@dataclass(frozen=True)
class StepDisturbance:
    """An additive torque [N m] that switches on at ``t0`` [s]."""

    torque: Sequence[float] | float
    t0: float = 0.0

    def __call__(self, t: float) -> np.ndarray:
        """The disturbance torque at ``t`` [s]."""
        return np.asarray(self.torque, dtype=float) * (1.0 if t >= self.t0 else 0.0)


def simulate(
    plant: RobotModel | Plant,
    controller: Controller,
    reference: Reference,
    *,
    duration: float,
    q0: ArrayLike | None = None,
    v0: ArrayLike | None = None,
    substeps: int = 1,
    disturbances: Sequence[Disturbance] = (),
    noise: MeasurementNoise | None = None,
    error_bound: float = math.pi,
    frame: str | None = None,
    nominal: RobotModel | None = None,
    progress: Callable[[float], None] | None = None,
    metadata: dict[str, Any] | None = None,
    check_limits: bool = True,
    record_end_effector: bool = True,
) -> Result:
    """Run ``controller`` on ``plant`` along ``reference`` for ``duration`` seconds.

    Args:
        plant: The "true" robot (a perturbed or time-varying copy of the nominal model).
        controller: Any controller; its period is the control period ``dt``.
        reference: The joint reference.
        duration: Simulated time [s]; ``round(duration / dt)`` ticks.
        q0: Initial positions [rad]; default: the reference at t = 0.
        v0: Initial velocities [rad/s]; default: the reference at t = 0.
        substeps: RK4 steps per control period, >= 1.
        disturbances: Additive torques ``d(t)`` [N m] on the plant.
        noise: Measurement noise seen by the controller (the record keeps the true state).
        error_bound: A run whose position error passes this bound [rad] is diverged.
        frame: End-effector frame to record (default: the plant's).
        nominal: Model for the reference end-effector path (default: the controller's).
        progress: Called with the fraction done, about a hundred times.
        metadata: Extra metadata stored in the result.
        check_limits: Refuse a reference that leaves the controller model's joint position or
            speed limits (:class:`~fxtrbf.errors.InvalidParameter`), rather than track it.
        record_end_effector: Compute the end-effector paths (NaN when false, to save time).

    Returns:
        The :class:`~fxtrbf.result.Result`.

    Raises:
        SimulationDiverged: The state became non-finite or the error passed ``error_bound``;
            ``error.result`` holds the record up to the last good tick.
    """
    dt = controller.period
    n = controller.n
    if plant.n != n or reference.n != n:
        raise InvalidParameter(
            f"plant ({plant.n}), controller ({n}) and reference ({reference.n}) need the same "
            "number of joints"
        )
    if not (isinstance(substeps, int) and substeps >= 1):
        raise InvalidParameter(f"substeps must be an integer >= 1, got {substeps!r}")
    if not (duration > 0 and math.isfinite(duration)):
        raise InvalidParameter(f"duration must be > 0 s, got {duration!r}")
    ticks = max(1, int(round(duration / dt)))
    times = np.arange(ticks) * dt
    q_ref, qd_ref, qdd_ref = reference.tabulate(times)
    if check_limits:
        reference.check_limits(controller.model, times, table=(q_ref, qd_ref, qdd_ref))
    # rows as lists of views: a list lookup per tick is cheaper than slicing an array
    q_rows, qd_rows, qdd_rows = list(q_ref), list(qd_ref), list(qdd_ref)
    q = q_ref[0].copy() if q0 is None else check_vector("q0", q0, n).copy()
    v = qd_ref[0].copy() if v0 is None else check_vector("v0", v0, n).copy()
    rng = np.random.default_rng(noise.seed) if noise else None
    time_varying = not isinstance(plant, RobotModel)
    model = plant if isinstance(plant, RobotModel) else plant.at(0.0)
    _check_stiffness(model, q, dt / substeps, substeps)

    record_q = np.empty((ticks, n))
    record_v = np.empty((ticks, n))
    record_tau = np.empty((ticks, n))
    record_cmd = np.empty((ticks, n))
    record_s = np.empty((ticks, n))
    record_w = np.zeros(ticks)
    record_sat = np.zeros(ticks, dtype=bool)
    integrator = _RK4(n, dt / substeps, q, v)
    q, v = integrator.q, integrator.v  # views of the integrator's state, updated in place
    report_every = max(1, ticks // 100)
    step = controller.step
    advance = integrator.step
    h = integrator.h
    started = time.perf_counter()

    controller.reset()
    k = 0
    reason = ""
    for k in range(ticks):
        t = k * dt
        record_q[k] = q
        record_v[k] = v
        if rng is not None and noise is not None:
            q_meas = q + rng.normal(0.0, noise.position_std, n)
            v_meas = v + rng.normal(0.0, noise.velocity_std, n)
        else:
            q_meas, v_meas = q.copy(), v.copy()
        tau = step(t, q_meas, v_meas, q_rows[k], qd_rows[k], qdd_rows[k])
        record_tau[k] = tau
        record_cmd[k] = controller.commanded_torque
        record_s[k] = controller.sliding_variable
        record_sat[k] = controller.saturated
        record_w[k] = controller.weight_norm

        for i in range(substeps):
            if time_varying:
                model = plant.at(t + i * h)
            advance(model, tau, t + i * h, disturbances)
        worst = state_error(q, v, q_rows[k + 1] if k + 1 < ticks else q_rows[k])
        if not worst <= error_bound:
            if math.isfinite(worst):
                reason = (
                    f"the position error reached {worst:.3g} rad > error_bound={error_bound:.3g} "
                    f"at t={t + dt:.4f} s"
                )
            else:
                reason = f"the state became non-finite at t={t + dt:.4f} s"
            break
        if progress is not None and k % report_every == 0:
            progress(k / ticks)
    wall = time.perf_counter() - started
    if progress is not None:
        progress(1.0)

    count = ticks if not reason else k + 1
    nominal = nominal or controller.model
    info = {
        "robot": nominal.source.to_dict(),
        "robot_name": nominal.name,
        "joint_names": nominal.joint_names,
        "ee_frame": frame or nominal.ee_frame,
        "dt": dt,
        "substeps": substeps,
        "duration": count * dt,
        "wall_time": wall,
        "controller": controller.kind,
        "plant": getattr(plant, "name", "plant"),
        "saturated_ticks": int(record_sat[:count].sum()),
    }
    info.update(metadata or {})
    if record_end_effector:
        ee, ee_ref = _end_effector_paths(model, nominal, frame, record_q[:count], q_ref[:count])
    else:
        ee = ee_ref = np.full((count, 3), np.nan)
    result = Result(
        t=times[:count],
        q=record_q[:count],
        v=record_v[:count],
        q_d=q_ref[:count],
        qd_d=qd_ref[:count],
        qdd_d=qdd_ref[:count],
        tau=record_tau[:count],
        tau_commanded=record_cmd[:count],
        s=record_s[:count],
        weight_norm=record_w[:count],
        ee=ee,
        ee_reference=ee_ref,
        saturated=record_sat[:count],
        metadata=info,
    )
    if reason:
        result.metadata["diverged"] = reason
        raise SimulationDiverged(
            f"{controller.kind} on {info['plant']} diverged: {reason}. The record up to then is in "
            "error.result; try a shorter control period, smaller gains, or check the scenario",
            result,
        )
    return result


class _RK4:
    """Classical Runge-Kutta over one step ``h`` of ``(q, v)`` under a constant torque.

    With ``f(q, v) = ABA(q, v, tau + d(t) - F_v v)``:
    ``k1 = (v, f(q, v))``, ``k2`` at ``(q, v) + h/2 k1``, ``k3`` at ``(q, v) + h/2 k2``,
    ``k4`` at ``(q, v) + h k3``, and ``(q, v) += h/6 (k1 + 2 k2 + 2 k3 + k4)``. The integrator
    owns the state: :attr:`q` and :attr:`v` are rows of one work array, updated in place by small
    compiled kernels (:func:`rk4_point`, :func:`rk4_finish`) around Pinocchio's ABA calls.
    """

    def __init__(self, n: int, h: float, q0: np.ndarray, v0: np.ndarray) -> None:
        self.h = h
        self.work = np.zeros((RK4_ROWS, n))
        rows = list(self.work)  # row views, made once
        self.q, self.v = rows[RK4_Q], rows[RK4_V]
        self.q[:], self.v[:] = q0, v0
        self._points = [(rows[RK4_Q2], rows[RK4_V2]), (rows[RK4_Q3], rows[RK4_V3]),
                        (rows[RK4_Q4], rows[RK4_V4])]
        self._tau = rows[RK4_TAU]
        self._friction_of: int | None = None

    def step(self, model: RobotModel, tau, t, disturbances) -> None:
        h, half = self.h, 0.5 * self.h
        work, tau_s, q, v = self.work, self._tau, self.q, self.v
        if self._friction_of != id(model):
            work[RK4_FRICTION] = model._friction
            self._friction_of = id(model)
        aba, pin_model, pin_data = model._aba_call()
        (q2, v2), (q3, v3), (q4, v4) = self._points
        if disturbances:
            start, middle, end = (tau + sum(d(ts) for d in disturbances)
                                  for ts in (t, t + half, t + h))
        else:
            start = middle = end = tau
        rk4_point(work, 0, v, 0.0, start)
        a1 = aba(pin_model, pin_data, q, v, tau_s)
        rk4_point(work, 1, a1, half, middle)
        a2 = aba(pin_model, pin_data, q2, v2, tau_s)
        rk4_point(work, 2, a2, half, middle)
        a3 = aba(pin_model, pin_data, q3, v3, tau_s)
        rk4_point(work, 3, a3, h, end)
        a4 = aba(pin_model, pin_data, q4, v4, tau_s)
        rk4_finish(work, a1, a2, a3, a4, h)


def _check_stiffness(model: RobotModel, q: np.ndarray, h: float, substeps: int) -> None:
    """Refuse a plant whose viscous friction is too stiff for explicit RK4 at step ``h``.

    Friction alone gives ``M a = -F_v v``, decaying at the eigenvalues of ``M^-1 F_v``; RK4 is
    stable for ``h * rate < 2.78``. A URDF with a large ``damping`` on a light wrist (xArm7:
    10 N m s/rad on 1e-4 kg m^2) needs a much smaller step than the control period.
    """
    friction = model.friction
    if not np.any(friction > 0):
        return
    m = model.mass(q)
    rate = float(np.max(np.abs(np.linalg.eigvals(np.linalg.solve(m, np.diag(friction))))))
    if h * rate > 2.5:
        needed = int(math.ceil(substeps * h * rate / 2.5))
        raise InvalidParameter(
            f"the plant {model.name} is too stiff for RK4 at a step of {h * 1e3:g} ms: its viscous "
            f"friction decays at {rate:.3g} 1/s (URDF damping over a small inertia); use "
            f"substeps >= {needed}, or a plant with less friction (RobotModel.with_friction)"
        )


def _end_effector_paths(plant_model, nominal, frame, q, q_d):
    frame_name = frame or plant_model.ee_frame
    plant_id = plant_model.frame_id(frame_name)
    nominal_id = nominal.frame_id(frame_name)
    return plant_model._frame_path(q, plant_id), nominal._frame_path(q_d, nominal_id)
