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

from .controllers.base import Controller
from .errors import InvalidParameter, SimulationDiverged
from .kernels import max_abs_difference, rk4_finish, rk4_stage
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
    q0: Sequence[float] | None = None,
    v0: Sequence[float] | None = None,
    substeps: int = 1,
    disturbances: Sequence[Disturbance] = (),
    noise: MeasurementNoise | None = None,
    error_bound: float = math.pi,
    frame: str | None = None,
    nominal: RobotModel | None = None,
    progress: Callable[[float], None] | None = None,
    metadata: dict[str, Any] | None = None,
    check_limits: bool = True,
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
        reference.check_limits(controller.model, times)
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
    network = getattr(controller, "network", None)
    integrator = _RK4(n, dt / substeps)
    report_every = max(1, ticks // 100)
    started = time.perf_counter()

    controller.reset()
    k = 0
    reason = ""
    for k in range(ticks):
        t = k * dt
        record_q[k] = q
        record_v[k] = v
        if rng is not None:
            q_meas = q + rng.normal(0.0, noise.position_std, n)
            v_meas = v + rng.normal(0.0, noise.velocity_std, n)
        else:
            q_meas, v_meas = q.copy(), v.copy()
        tau = controller.step(t, q_meas, v_meas, q_rows[k], qd_rows[k], qdd_rows[k])
        record_tau[k] = tau
        record_cmd[k] = controller.commanded_torque
        record_s[k] = controller.sliding_variable
        record_sat[k] = controller.saturated
        if network is not None:
            weights = network.weights
            record_w[k] = math.sqrt(float(np.vdot(weights, weights)))

        for i in range(substeps):
            ts = t + i * integrator.h
            if time_varying:
                model = plant.at(ts)
            integrator.step(model, q, v, tau, ts, disturbances)
        target = q_rows[k + 1] if k + 1 < ticks else q_rows[k]
        worst = max_abs_difference(q, target)
        if not worst <= error_bound:
            if math.isfinite(worst) and math.isfinite(float(v.sum())):
                reason = (
                    f"the position error reached {worst:.3g} rad > error_bound={error_bound:.3g} "
                    f"at t={t + dt:.4f} s"
                )
            else:
                reason = f"the state became non-finite at t={t + dt:.4f} s"
            break
        if not math.isfinite(float(v.sum())):
            reason = f"the velocity became non-finite at t={t + dt:.4f} s"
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
    ee, ee_ref = _end_effector_paths(model, nominal, frame, record_q[:count], q_ref[:count])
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
    ``k4`` at ``(q, v) + h k3``, and ``(q, v) += h/6 (k1 + 2 k2 + 2 k3 + k4)``. The stage
    arithmetic runs in small compiled kernels; the ABA calls are Pinocchio's. The state is
    updated in place.
    """

    def __init__(self, n: int, h: float) -> None:
        self.h = h
        self._q = [np.zeros(n) for _ in range(3)]
        self._v = [np.zeros(n) for _ in range(3)]
        self._tau = np.zeros(n)

    def step(self, model: RobotModel, q, v, tau, t, disturbances) -> None:
        h, half = self.h, 0.5 * self.h
        friction = model._friction
        fd = model._aba
        (q2, q3, q4), (v2, v3, v4), tau_s = self._q, self._v, self._tau
        taus = [tau, tau, tau]
        if disturbances:
            taus = [tau + sum(d(ts) for d in disturbances) for ts in (t, t + half, t + h)]
        a1 = fd(q, v, taus[0] - friction * v)
        rk4_stage(q, v, v, a1, half, taus[1], friction, q2, v2, tau_s)
        a2 = fd(q2, v2, tau_s)
        rk4_stage(q, v, v2, a2, half, taus[1], friction, q3, v3, tau_s)
        a3 = fd(q3, v3, tau_s)
        rk4_stage(q, v, v3, a3, h, taus[2], friction, q4, v4, tau_s)
        a4 = fd(q4, v4, tau_s)
        rk4_finish(q, v, v2, v3, v4, a1, a2, a3, a4, h)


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
    ee = np.array([plant_model._frame_position(x, plant_id) for x in q]).reshape(len(q), 3)
    ee_ref = np.array([nominal._frame_position(x, nominal_id) for x in q_d]).reshape(len(q), 3)
    return ee, ee_ref
