"""The robot interface: what fxtrbf needs of a torque-controlled arm, real or simulated.

A robot is driven by its own clock: a vendor's real-time interface calls us once per control
period (libfranka's torque callback, ros2_control's ``update``) with the measured state, and
applies the torque we return until the next call. :class:`RobotInterface` is that contract::

    robot.run(tick)          # calls tick(state) every period until it returns finished=True

with ``tick: RobotState -> Command``. Everything else a loop needs is a property: the joint
names, the period, whether the robot adds gravity to the command itself (a Franka does), and
its :class:`RobotLimits`. :func:`fxtrbf.hardware.drive.drive` runs a controller over any such
interface; :mod:`fxtrbf.hardware.franka` is a Franka FR3 through libfranka's protocol,
:mod:`fxtrbf.hardware.simulated` a plant of :mod:`fxtrbf.sim` behind the same contract.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidParameter
from ..robot.model import RobotModel
from ..validation import real_array


class RobotState(NamedTuple):
    """What the robot measured at one tick.

    Attributes:
        time: The robot's clock [s] (any origin; the drive loop uses differences).
        q: Joint positions [rad], length n.
        v: Joint velocities [rad/s], length n.
    """

    time: float
    q: np.ndarray
    v: np.ndarray


class Command(NamedTuple):
    """What one tick gives back to the robot.

    Attributes:
        torque: Joint torque to apply until the next tick [N m], without gravity when the robot
            adds it itself (:attr:`RobotInterface.adds_gravity`).
        finished: True on the last tick: the robot ends the motion and holds (hands back).
    """

    torque: np.ndarray
    finished: bool = False


@dataclass(frozen=True)
class RobotLimits:
    """Per-joint limits of a robot, in SI units.

    Attributes:
        effort: Largest torque magnitude [N m].
        torque_rate: Largest change of the commanded torque per second [N m/s] (``inf``: none;
            a Franka refuses more than 1000 N m/s).
        lower: Lowest joint position [rad].
        upper: Highest joint position [rad].
        velocity: Largest speed magnitude [rad/s].
    """

    effort: np.ndarray
    torque_rate: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    velocity: np.ndarray

    def __post_init__(self) -> None:
        fields = ("effort", "torque_rate", "lower", "upper", "velocity")
        for name in fields:
            value = real_array(f"limits.{name}", getattr(self, name), ndim=1, allow_inf=True,
                               fix="give one number per joint (inf: no limit)")
            value.setflags(write=False)
            object.__setattr__(self, name, value)
        sizes = {name: len(getattr(self, name)) for name in fields}
        if len(set(sizes.values())) != 1:
            raise InvalidParameter(f"limits need one number per joint in every field, got the "
                                   f"sizes {sizes}")
        for name in ("effort", "torque_rate", "velocity"):
            if np.any(getattr(self, name) <= 0):
                raise InvalidParameter(f"limits.{name} must be > 0 on every joint, got "
                                       f"{getattr(self, name)}")
        if np.any(self.lower >= self.upper):
            raise InvalidParameter(f"limits.lower must be below limits.upper on every joint, got "
                                   f"{self.lower} and {self.upper}")

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.effort)

    @classmethod
    def of_model(cls, model: RobotModel, *, torque_rate: ArrayLike = math.inf) -> RobotLimits:
        """The limits a model's URDF gives (effort, position, velocity), and ``torque_rate``.

        A joint without a limit in the URDF (zero or infinite) gets none here (``inf``).
        """
        def or_inf(values: np.ndarray) -> np.ndarray:
            values = np.array(values, dtype=float)
            values[~(values > 0)] = math.inf
            return values

        lower, upper = model.lower_position_limit, model.upper_position_limit
        return cls(effort=or_inf(model.effort_limit), torque_rate=np.broadcast_to(
            np.asarray(torque_rate, dtype=float), (model.n,)), lower=lower, upper=upper,
            velocity=or_inf(model.velocity_limit))


class Tick(Protocol):
    """The function a robot calls once per period (:func:`fxtrbf.hardware.drive.drive` makes it)."""

    def __call__(self, state: RobotState) -> Command:
        """The command for this period; never raises."""
        ...

    def request_stop(self) -> None:
        """Start the controlled stop at the next tick (what an interface does on Ctrl-C)."""
        ...


class RobotInterface(ABC):
    """A torque-controlled arm that calls a tick function once per control period.

    Subclasses set :attr:`joint_names`, :attr:`period`, :attr:`adds_gravity` and
    :attr:`limits`, and implement :meth:`current_state` and :meth:`run`.
    """

    #: Names of the controlled joints, in the order of every vector.
    joint_names: tuple[str, ...]
    #: Control period [s].
    period: float
    #: Whether the robot adds gravity to the commanded torque itself.
    adds_gravity: bool
    #: The robot's limits.
    limits: RobotLimits
    #: The robot's nominal model (its own URDF, with what the interface knows of it).
    model: RobotModel
    #: A name for reports.
    name: str = "robot"

    @property
    def n(self) -> int:
        """Number of controlled joints."""
        return len(self.joint_names)

    @abstractmethod
    def current_state(self) -> RobotState:
        """The measured state now, outside a motion (the drive loop's start)."""

    @abstractmethod
    def run(self, tick: Tick) -> None:
        """Call ``tick`` every period with the measured state; apply its torque; stop when finished.

        ``tick`` never raises (the drive loop guarantees it). Returns when ``tick`` returned
        ``finished=True`` and the robot took the last command. A Ctrl-C (``KeyboardInterrupt``)
        while the robot moves is not an end: call ``tick.request_stop()`` and go on until the
        tick finishes its controlled stop.

        Raises:
            RobotConnectionLost: The connection broke during the motion.
        """

    def close(self) -> None:  # noqa: B027 - optional for subclasses
        """Release the connection (idempotent)."""


__all__ = ["Command", "RobotInterface", "RobotLimits", "RobotState", "Tick"]
