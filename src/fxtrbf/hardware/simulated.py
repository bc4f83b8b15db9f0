"""A simulated robot behind the robot interface: a plant of :mod:`fxtrbf.sim` on a virtual clock.

:class:`SimulatedRobot` runs the tick exactly as a vendor's real-time interface would (one call
per period, the torque held until the next), but steps a plant instead of waiting for a
real clock: fxtrbf's own rigid-body plant (RK4) or a :class:`~fxtrbf.sim.mujoco_plant.MujocoPlant`.
With ``adds_gravity=True`` it adds the plant's gravity to every command, as a Franka does.

It is the robot of ``fxtrbf drive sim ROBOT``, of the safety layer's fault-injection tests
(subclass it and override :meth:`state` or :meth:`apply`), and a dry run of a drive before the
real arm.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidParameter
from ..robot.model import RobotModel
from ..sim.integrator import RungeKutta4
from ..sim.reference import joint_centre
from ..validation import check_vector, finite_real
from .interface import Command, RobotInterface, RobotLimits, RobotState, Tick

#: The longest motion a simulated robot runs before it gives up on a tick that never finishes [s].
MAX_MOTION = 4 * 3600.0


class SimulatedRobot(RobotInterface):
    """A plant stepped once per period under the command of a tick.

    Args:
        plant: A :class:`~fxtrbf.robot.model.RobotModel` or a time-varying plant (integrated
            with RK4), or a :class:`~fxtrbf.sim.mujoco_plant.MujocoPlant` (MuJoCo integrates it).
        q0: Initial positions [rad] (default: the middle of the joint ranges).
        period: Control period [s].
        substeps: Integration steps per period.
        adds_gravity: Add the plant's gravity to every command (like a Franka).
        limits: The robot's limits (default: the model's URDF limits, no torque-rate limit).
        name: A name for reports.
    """

    def __init__(self, plant, *, q0: ArrayLike | None = None, period: float = 1e-3,
                 substeps: int = 1, adds_gravity: bool = False, limits: RobotLimits | None = None,
                 name: str | None = None) -> None:
        model = plant if isinstance(plant, RobotModel) else getattr(plant, "model", None)
        if not isinstance(model, RobotModel):
            raise InvalidParameter(f"plant must be a RobotModel or a MujocoPlant, got "
                                   f"{type(plant).__name__}")
        if not (finite_real(period) and 1e-5 <= period <= 0.1):
            raise InvalidParameter(f"period must be a number of seconds in [1e-5, 0.1], got {period!r}")
        if isinstance(substeps, bool) or not (isinstance(substeps, int) and 1 <= substeps <= 1000):
            raise InvalidParameter(f"substeps must be an integer in [1, 1000], got {substeps!r}")
        if not isinstance(adds_gravity, bool):
            raise InvalidParameter(f"adds_gravity must be True or False, got {adds_gravity!r}")
        if limits is not None and not (isinstance(limits, RobotLimits) and limits.n == model.n):
            raise InvalidParameter(f"limits must be RobotLimits of {model.n} joints, got {limits!r}")
        self.plant, self.model = plant, model
        self.joint_names = tuple(model.joint_names)
        self.period, self.substeps, self.adds_gravity = float(period), substeps, adds_gravity
        self.limits = limits or self.limits_of(plant, model)
        self.name = name or f"simulated {getattr(plant, 'name', model.name)}"
        q = joint_centre(model) if q0 is None else check_vector("q0", q0, model.n, owner=self.name)
        self._stepper = self._make_stepper(q, np.zeros(model.n))
        self.time = 0.0
        self.ticks = 0

    @staticmethod
    def limits_of(plant, model: RobotModel, torque_rate: ArrayLike = math.inf) -> RobotLimits:
        """The model's URDF limits, narrowed to the plant's own joint ranges where it has them.

        A MuJoCo plant stops a joint at its file's range, which may be tighter than the URDF's
        (franky-sim's FR3: joint 1 at +-2.7437 rad, its URDF +-2.9007): the guards must know.
        """
        limits = RobotLimits.of_model(model, torque_rate=torque_rate)
        lower, upper = getattr(plant, "lower", None), getattr(plant, "upper", None)
        if lower is None or upper is None:
            return limits
        return RobotLimits(effort=limits.effort, torque_rate=limits.torque_rate,
                           lower=np.maximum(limits.lower, lower),
                           upper=np.minimum(limits.upper, upper), velocity=limits.velocity)

    def _make_stepper(self, q: np.ndarray, v: np.ndarray):
        h = self.period / self.substeps
        own = getattr(self.plant, "integrator", None)
        return own(self.model.n, h, q, v) if callable(own) else RungeKutta4(self.model.n, h, q, v)

    # ------------------------------------------------------------------ the robot's side
    def current_state(self) -> RobotState:
        """The state now (before or between motions)."""
        return RobotState(self.time, self._stepper.q.copy(), self._stepper.v.copy())

    def state(self) -> RobotState:
        """What the robot measures at this tick (override to inject sensor faults)."""
        return self.current_state()

    def apply(self, command: Command) -> None:
        """Hold ``command.torque`` for one period (override to inject actuation faults)."""
        torque = np.asarray(command.torque, dtype=float)
        if self.adds_gravity:
            torque = torque + self._gravity()
        h = self.period / self.substeps
        for i in range(self.substeps):
            self._stepper.step(self.plant.at(self.time + i * h), torque, self.time + i * h, ())
        self.time += self.period

    def _gravity(self) -> np.ndarray:
        own = getattr(self._stepper, "gravity", None)
        if callable(own):
            return own()
        return self.model.gravity(self._stepper.q)

    def run(self, tick: Tick) -> None:
        """Call ``tick`` every period and step the plant, until a tick says finished."""
        last = int(math.ceil(MAX_MOTION / self.period))
        for _ in range(last):
            try:
                command = tick(self.state())
                self.apply(command)
            except KeyboardInterrupt:  # Ctrl-C between two ticks: the tick stops the arm
                tick.request_stop()
                continue
            self.ticks += 1
            if command.finished:
                return
        raise InvalidParameter(f"the motion did not finish within {MAX_MOTION:g} s of robot time")


__all__ = ["SimulatedRobot"]
