"""Perturbed and time-varying copies of a robot: the "true" plant beside the nominal model.

Every function returns a new model and leaves the one passed in unchanged. A *link* is named by
a URDF link, a frame or the joint that moves it; Pinocchio merges links joined by fixed joints
into the body of the joint before them, and the perturbation acts on that whole body.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from .errors import InvalidParameter
from .model import RobotModel, frame_index


def scale_link_mass(robot: RobotModel, link: str, factor: float) -> RobotModel:
    """Scale a link's mass by ``factor``, with its rotational inertia (same shape, same COM).

    Args:
        robot: The model to copy.
        link: Link, frame or joint name.
        factor: Mass multiplier, > 0 (``1.1`` is +10 %).
    """
    _check_factor("mass factor", factor)
    joint = robot.joint_id(link)

    def edit(model: pin.Model) -> None:
        body = model.inertias[joint]
        model.inertias[joint] = pin.Inertia(
            factor * body.mass, body.lever.copy(), factor * np.array(body.inertia)
        )

    return robot.modified(edit, name=f"{robot.name}[{link} mass x{factor:g}]")


def scale_link_com(robot: RobotModel, link: str, factor: float) -> RobotModel:
    """Move a link's centre of mass to ``factor`` times its distance from the joint.

    Mass and rotational inertia about the centre of mass stay; the inertia about the joint
    changes with the lever (parallel-axis theorem, which Pinocchio's spatial inertia applies).

    Args:
        robot: The model to copy.
        link: Link, frame or joint name.
        factor: Lever multiplier, > 0 (``1.1`` moves the COM 10 % further out).
    """
    _check_factor("COM factor", factor)
    joint = robot.joint_id(link)

    def edit(model: pin.Model) -> None:
        body = model.inertias[joint]
        model.inertias[joint] = pin.Inertia(body.mass, factor * body.lever, np.array(body.inertia))

    return robot.modified(edit, name=f"{robot.name}[{link} COM x{factor:g}]")


def scale_link_inertia(robot: RobotModel, link: str, factor: float) -> RobotModel:
    """Scale a link's rotational inertia about its centre of mass by ``factor`` [-], > 0.

    Mass and centre of mass stay, so the triangle inequality of the principal moments holds for
    every factor.
    """
    _check_factor("inertia factor", factor)
    joint = robot.joint_id(link)

    def edit(model: pin.Model) -> None:
        body = model.inertias[joint]
        model.inertias[joint] = pin.Inertia(body.mass, body.lever.copy(),
                                            factor * np.array(body.inertia))

    return robot.modified(edit, name=f"{robot.name}[{link} inertia x{factor:g}]")


def add_friction(robot: RobotModel, friction: Sequence[float]) -> RobotModel:
    """The robot with extra viscous friction ``friction`` [N m s/rad] per joint (added, >= 0)."""
    extra = np.asarray(friction, dtype=float)
    if extra.shape != (robot.n,) or not np.all(np.isfinite(extra)) or np.any(extra < 0):
        raise InvalidParameter(f"friction must be {robot.n} finite numbers >= 0 [N m s/rad], "
                               f"got {friction!r}")
    return robot.with_friction(robot.friction + extra)


def scale_link_length(robot: RobotModel, link: str, factor: float) -> RobotModel:
    """Scale a link's length by ``factor``, at constant mass.

    The link is stretched as a whole: the placements of the joints and frames it carries (the
    next joint's offset, the tool frame), and its centre of mass, are multiplied by ``factor``;
    its rotational inertia about the centre of mass is multiplied by ``factor**2`` (a body scaled
    in size at constant mass). On the paper's arm, scaling ``link1`` moves joint 2 to
    ``factor * L1`` and the centre of mass to ``factor * r1`` and makes ``I1 -> factor**2 I1``.
    """
    _check_factor("length factor", factor)
    joint = robot.joint_id(link)

    def edit(model: pin.Model) -> None:
        body = model.inertias[joint]
        model.inertias[joint] = pin.Inertia(
            body.mass, factor * body.lever, factor**2 * np.array(body.inertia)
        )
        for child in range(joint + 1, model.njoints):
            if model.parents[child] == joint:
                placement = model.jointPlacements[child]
                model.jointPlacements[child] = pin.SE3(
                    placement.rotation.copy(), factor * placement.translation
                )
        for frame in model.frames:
            if frame.parentJoint == joint and frame.type != pin.FrameType.JOINT:
                frame.placement = pin.SE3(
                    frame.placement.rotation.copy(), factor * frame.placement.translation
                )

    return robot.modified(edit, name=f"{robot.name}[{link} length x{factor:g}]")


def add_payload(
    robot: RobotModel,
    link: str,
    mass: float,
    com: Sequence[float] = (0.0, 0.0, 0.0),
    inertia: Sequence[Sequence[float]] | None = None,
) -> RobotModel:
    """Attach a rigid payload to a link.

    Args:
        robot: The model to copy.
        link: Link or frame that carries the payload (e.g. the tool frame).
        mass: Payload mass [kg], > 0.
        com: Payload centre of mass in the frame of ``link`` [m].
        inertia: Rotational inertia about its centre of mass [kg m^2] (3x3); a point mass when
            omitted.
    """
    if not (math.isfinite(mass) and mass > 0):
        raise InvalidParameter(f"payload mass must be > 0 kg, got {mass!r}")
    com_array = np.asarray(com, dtype=float)
    if com_array.shape != (3,) or not np.all(np.isfinite(com_array)):
        raise InvalidParameter(f"payload com must be 3 finite numbers [m], got {com!r}")
    rotational = np.zeros((3, 3)) if inertia is None else np.asarray(inertia, dtype=float)
    if rotational.shape != (3, 3):
        raise InvalidParameter(f"payload inertia must be 3x3 [kg m^2], got shape {rotational.shape}")
    joint = robot.joint_id(link)
    model = robot.pinocchio_model
    if model.existFrame(link):
        frame = model.frames[frame_index(model, link)]
        in_joint = frame.placement
    else:
        in_joint = pin.SE3.Identity()
    payload = pin.Inertia(mass, com_array, rotational)

    def edit(model: pin.Model) -> None:
        model.inertias[joint] = model.inertias[joint] + in_joint.act(payload)

    return robot.modified(edit, name=f"{robot.name}[+{mass:g} kg on {link}]")


@dataclass(frozen=True)
class LinearRamp:
    """A mass factor that ramps linearly: ``start`` until ``t0``, ``end`` from ``t1`` on.

    The paper's Fig. 4 raises the mass of link 2 from +5.5 % to +11 %: ``LinearRamp(1.055,
    1.11, t0, t1)``. The paper gives no timing; our scenario files state theirs.
    """

    start: float
    end: float
    t0: float
    t1: float

    def __post_init__(self) -> None:
        _check_factor("ramp start", self.start)
        _check_factor("ramp end", self.end)
        if not self.t1 > self.t0:
            raise InvalidParameter(f"ramp needs t1 > t0, got t0={self.t0}, t1={self.t1}")

    def __call__(self, t: float) -> float:
        """The factor at time ``t`` [s]."""
        if t <= self.t0:
            return self.start
        if t >= self.t1:
            return self.end
        return self.start + (self.end - self.start) * (t - self.t0) / (self.t1 - self.t0)


class TimeVaryingMass:
    """A plant whose link mass follows ``factor(t)``, e.g. the paper's link-2 ramp (Fig. 4).

    It keeps a private copy of ``robot`` and answers :meth:`at` with that copy set to time ``t``;
    the simulator calls ``plant.at(t)`` before each dynamics evaluation, as it does for a plain
    :class:`~fxtrbf.model.RobotModel`.

    Args:
        robot: The plant without the time variation (copied).
        link: Link, frame or joint name.
        factor: Mass multiplier as a function of time [s] -> [-], > 0.
    """

    def __init__(self, robot: RobotModel, link: str, factor: Callable[[float], float]) -> None:
        self._robot = robot.copy()
        self._joint = robot.joint_id(link)
        # A reference into the private model's inertia of that body, edited in place by at().
        self._body = self._robot._model.inertias[self._joint]
        self._mass = float(self._body.mass)
        self._rotational = np.array(self._body.inertia)
        self.link = link
        self.factor = factor
        self._current = 1.0

    @property
    def n(self) -> int:
        """Number of joints."""
        return self._robot.n

    @property
    def name(self) -> str:
        """Name for reports."""
        return f"{self._robot.name}[{self.link} mass varying]"

    def mass_factor(self, t: float) -> float:
        """The mass multiplier at time ``t`` [s]."""
        value = float(self.factor(t))
        _check_factor("mass factor", value)
        return value

    def at(self, t: float) -> RobotModel:
        """The plant at time ``t`` [s] (the same object, updated in place)."""
        value = float(self.factor(t))
        if value != self._current:
            _check_factor("mass factor", value)
            self._body.mass = value * self._mass
            self._body.inertia = value * self._rotational
            self._current = value
        return self._robot

    def __getattr__(self, name: str):
        # Everything that does not vary in time (limits, names, frames) comes from the robot.
        return getattr(self._robot, name)


def _check_factor(what: str, factor: float) -> None:
    if not (isinstance(factor, (int, float)) and math.isfinite(factor) and factor > 0):
        raise InvalidParameter(f"{what} must be a positive finite number, got {factor!r}")


def last_links_mass(robot: RobotModel, links: int = 3) -> float:
    """Total mass of the bodies of the last ``links`` joints [kg]."""
    model = robot.pinocchio_model
    return float(sum(model.inertias[j].mass for j in range(max(1, model.njoints - links),
                                                              model.njoints)))


def payload_plant(
    robot: RobotModel,
    *,
    mass: float | None = None,
    fraction: float = 0.25,
    link: str | None = None,
    com: Sequence[float] = (0.0, 0.0, 0.05),
) -> tuple[RobotModel, float]:
    """The robot with an unknown payload on its tool frame; returns ``(plant, payload_mass)``.

    Args:
        robot: The nominal model (not changed).
        mass: Payload mass [kg]; default ``fraction`` of the mass of the last three links.
        fraction: See ``mass``.
        link: Link or frame that carries it; default: the end-effector frame.
        com: Payload centre of mass in that frame [m].
    """
    payload = float(mass) if mass is not None else fraction * last_links_mass(robot)
    plant = add_payload(robot, link or robot.ee_frame, payload, com)
    return plant, payload
