"""Perturbed and time-varying copies of a robot: the "true" plant beside the nominal model.

Every function returns a new model and leaves the one passed in unchanged. A *link* is named by
a URDF link, a frame or the joint that moves it; Pinocchio merges links joined by fixed joints
into the body of the joint before them, and the perturbation acts on that whole body.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import InvalidParameter, InvalidState
from ..validation import check_vector, finite_real
from .model import RobotModel, frame_index

#: The range of a factor on a link's mass, inertia, centre of mass or length (a plant differs
#: from its model by a factor, not by orders of magnitude beyond these).
FACTOR_RANGE = (1e-6, 1e6)
#: Largest payload mass [kg] and distance of its centre of mass from its link's frame [m].
MAX_PAYLOAD = 1e6
MAX_PAYLOAD_REACH = 100.0


def scale_link_mass(robot: RobotModel, link: str, factor: float) -> RobotModel:
    """Scale a link's mass by ``factor``, with its rotational inertia (same shape, same COM).

    Args:
        robot: The model to copy.
        link: Link, frame or joint name.
        factor: Mass multiplier, > 0 (``1.1`` is +10 %).
    """
    return scale_link_masses(robot, {link: factor})


def scale_link_masses(robot: RobotModel, factors: Mapping[str, float]) -> RobotModel:
    """:func:`scale_link_mass` for several links, in one copy of the model.

    The same model and name as scaling them one after the other, in ``factors``' order.

    Args:
        robot: The model to copy.
        factors: Mass multiplier (> 0) by link, frame or joint name.
    """
    _check_robot(robot)
    if not isinstance(factors, Mapping):
        raise InvalidParameter(f"factors must map link names to mass factors, got {factors!r}")
    joints = []
    for link, factor in factors.items():
        _check_factor("mass factor", factor)
        joints.append((robot.joint_id(link), float(factor)))

    def edit(model: pin.Model) -> None:
        for joint, factor in joints:
            body = model.inertias[joint]
            model.inertias[joint] = pin.Inertia(
                factor * body.mass, body.lever.copy(), factor * np.array(body.inertia)
            )

    name = robot.name + "".join(f"[{link} mass x{factor:g}]" for link, factor in factors.items())
    return robot.modified(edit, name=name)


def scale_link_com(robot: RobotModel, link: str, factor: float) -> RobotModel:
    """Move a link's centre of mass to ``factor`` times its distance from the joint.

    Mass and rotational inertia about the centre of mass stay; the inertia about the joint
    changes with the lever (parallel-axis theorem, which Pinocchio's spatial inertia applies).

    Args:
        robot: The model to copy.
        link: Link, frame or joint name.
        factor: Lever multiplier, > 0 (``1.1`` moves the COM 10 % further out).
    """
    _check_robot(robot)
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
    _check_robot(robot)
    _check_factor("inertia factor", factor)
    joint = robot.joint_id(link)

    def edit(model: pin.Model) -> None:
        body = model.inertias[joint]
        model.inertias[joint] = pin.Inertia(body.mass, body.lever.copy(),
                                            factor * np.array(body.inertia))

    return robot.modified(edit, name=f"{robot.name}[{link} inertia x{factor:g}]")


def add_friction(robot: RobotModel, friction: Sequence[float]) -> RobotModel:
    """The robot with extra viscous friction ``friction`` [N m s/rad] per joint (added, >= 0)."""
    _check_robot(robot)
    try:
        extra = check_vector("friction", friction, robot.n, owner=robot.name)
    except InvalidState as error:
        raise InvalidParameter(f"friction must be {robot.n} finite numbers >= 0 [N m s/rad]: "
                               f"{error}") from None
    if np.any(extra < 0):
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
    _check_robot(robot)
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
    _check_robot(robot)
    if not (finite_real(mass) and 0 < mass <= MAX_PAYLOAD):
        raise InvalidParameter(f"payload mass must be a number in (0, {MAX_PAYLOAD:g}] kg, got "
                               f"{mass!r}")
    try:
        com_array = check_vector("payload com", com, 3, owner="a point [m]")
    except InvalidState as error:
        raise InvalidParameter(f"payload com must be 3 finite numbers [m]: {error}") from None
    if np.linalg.norm(com_array) > MAX_PAYLOAD_REACH:
        raise InvalidParameter(f"payload com {com_array.tolist()} is more than "
                               f"{MAX_PAYLOAD_REACH:g} m from its link's frame: give it in metres")
    rotational = np.zeros((3, 3)) if inertia is None else _inertia_matrix(inertia)
    joint = robot.joint_id(link)
    model = robot.pinocchio_model
    if model.existFrame(link):
        frame = model.frames[frame_index(model, link)]
        in_joint = frame.placement
    else:
        in_joint = pin.SE3.Identity()
    payload = pin.Inertia(float(mass), com_array, rotational)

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
        for name in ("t0", "t1"):
            if not finite_real(getattr(self, name)):
                raise InvalidParameter(f"ramp {name} must be a finite time [s], got "
                                       f"{getattr(self, name)!r}")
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
    :class:`~fxtrbf.robot.model.RobotModel`.

    Args:
        robot: The plant without the time variation (copied).
        link: Link, frame or joint name.
        factor: Mass multiplier as a function of time [s] -> [-], > 0.
    """

    def __init__(self, robot: RobotModel, link: str, factor: Callable[[float], float]) -> None:
        _check_robot(robot)
        if not callable(factor):
            raise InvalidParameter(f"factor must be a function of time t [s] (e.g. a LinearRamp), "
                                   f"got {factor!r}")
        self._unscaled = robot  # as given (only a TimeVaryingMass edits a model, its own copy)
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

    @property
    def body(self) -> int:
        """Index of the body whose mass varies (0 for the body of the first joint)."""
        return self._joint - 1

    def unscaled(self) -> RobotModel:
        """A copy of the plant at mass factor 1 (what ``factor(t)`` multiplies).

        A copy of the model it was made from: its physics checked once, not again for each
        copy as a copy of the private model, edited by :meth:`at`, would be.
        """
        return self._unscaled.copy()

    def mass_factor(self, t: float) -> float:
        """The mass multiplier at time ``t`` [s]."""
        value = self.factor(t)
        _check_factor("mass factor", value)
        return float(value)

    def at(self, t: float) -> RobotModel:
        """The plant at time ``t`` [s] (the same object, updated in place)."""
        value = self.factor(t)
        if value != self._current:
            _check_factor("mass factor", value)
            value = float(value)
            self._body.mass = value * self._mass
            self._body.inertia = value * self._rotational
            self._current = value
            self._robot._physics_checked = False  # its copies check the mass they copy
        return self._robot

    def __getattr__(self, name: str):
        # Everything that does not vary in time (limits, names, frames) comes from the robot.
        return getattr(self._robot, name)


def _check_factor(what: str, factor: float) -> None:
    low, high = FACTOR_RANGE
    if not (finite_real(factor) and low <= factor <= high):
        raise InvalidParameter(f"{what} must be a number in [{low:g}, {high:g}], got {factor!r}")


def _check_robot(robot: RobotModel) -> None:
    if not isinstance(robot, RobotModel):
        raise InvalidParameter(f"robot must be a RobotModel, got {type(robot).__name__}: {robot!r}")


def _inertia_matrix(inertia) -> np.ndarray:
    """A payload's rotational inertia: a finite, symmetric, positive semi-definite 3x3 [kg m^2]."""
    rows = inertia.tolist() if isinstance(inertia, np.ndarray) else inertia
    if not (isinstance(rows, (list, tuple)) and len(rows) == 3 and all(
            isinstance(row, (list, tuple)) and len(row) == 3 and all(finite_real(x) for x in row)
            for row in rows)):
        raise InvalidParameter(f"payload inertia must be a 3x3 table of finite numbers [kg m^2], "
                               f"got {inertia!r}")
    matrix = np.array(rows, dtype=float)
    if np.abs(matrix - matrix.T).max() > 1e-9 * (1 + np.abs(matrix).max()):
        raise InvalidParameter(f"payload inertia must be symmetric, got {matrix.tolist()}")
    if np.linalg.eigvalsh(matrix).min() < -1e-12 * (1 + np.abs(matrix).max()):
        raise InvalidParameter(f"payload inertia must be positive semi-definite (principal moments "
                               f">= 0), got {matrix.tolist()}")
    return matrix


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
    _check_robot(robot)
    if mass is None and not (finite_real(fraction) and fraction > 0):
        raise InvalidParameter(f"payload fraction must be a finite number > 0, got {fraction!r}")
    if mass is not None and not finite_real(mass):
        raise InvalidParameter(f"payload mass must be a finite number [kg], got {mass!r}")
    payload = float(mass) if mass is not None else fraction * last_links_mass(robot)
    plant = add_payload(robot, link or robot.ee_frame, payload, com)
    return plant, payload
