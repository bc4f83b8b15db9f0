"""RobotModel: one object that owns a Pinocchio model of a serial arm and answers dynamics queries.

The equation of motion of an arm with ``n`` one-degree-of-freedom joints is

.. math::  M(q)\\ddot q + C(q, \\dot q)\\dot q + G(q) + F_v \\dot q = \\tau,

eq. (7) of the paper with the viscous friction ``F_v = diag(f_v)`` written apart (the paper folds
it into C, eq. (11)). Pinocchio gives M (CRBA), C (Christoffel form), G, the bias ``C v + G`` and
the forward/inverse dynamics (ABA/RNEA); Pinocchio ignores URDF ``<dynamics damping>``, so this
class adds ``F_v v`` itself. Nothing else in fxtrbf touches ``pinocchio.Data``.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .errors import InvalidState, LinkNotFound, ModelError, RobotNotFound
from .kernels import all_finite

#: Pinocchio joint kinds the controllers handle: one position and one velocity coordinate.
_SUPPORTED_JOINTS = {
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
    "JointModelPX",
    "JointModelPY",
    "JointModelPZ",
    "JointModelPrismaticUnaligned",
}

#: Robots fxtrbf builds itself, beside those of example-robot-data.
OWN_ROBOTS = ("paper_arm", "paper_arm_paper_convention")

#: Substrings of joint names that mark a gripper, locked when a robot is loaded by name.
GRIPPER_JOINT_MARKERS = ("finger", "gripper")


@dataclass(frozen=True)
class ModelSource:
    """How a model was built, so that a saved result can rebuild its robot.

    Attributes:
        kind: ``"name"`` (a robot name for :meth:`RobotModel.load`), ``"urdf"`` (a file) or
            ``"urdf_string"`` (an in-memory document, not rebuildable from metadata).
        reference: The robot name or the URDF path.
        package_dirs: Folders searched for ``package://`` meshes.
        locked_joints: Joints locked at their neutral position.
        gravity: Gravity vector [m/s^2].
    """

    kind: str
    reference: str
    package_dirs: tuple[str, ...] = ()
    locked_joints: tuple[str, ...] = ()
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dictionary."""
        return {
            "kind": self.kind,
            "reference": self.reference,
            "package_dirs": list(self.package_dirs),
            "locked_joints": list(self.locked_joints),
            "gravity": list(self.gravity),
        }


@dataclass
class _Geometry:
    visual: Any = None
    collision: Any = None
    loader: Callable[[], tuple[Any, Any]] | None = field(default=None, repr=False)


class RobotModel:
    """A serial arm with ``n`` revolute or prismatic joints, backed by Pinocchio.

    Build one with :meth:`load` (a robot name), :meth:`from_urdf` or :meth:`from_urdf_string`.
    All state arguments are arrays of length :attr:`n` in SI units (rad, rad/s, rad/s^2, N m; m
    for prismatic joints). Every public method checks its arguments and returns new arrays.

    Args:
        model: The Pinocchio model; copied, so the caller's model is never touched.
        name: A name for reports.
        ee_frame: The frame whose position is the end effector (default: the last frame).
        friction: Viscous friction per joint [N m s/rad]; default: the URDF's damping.
        source: How the model was built (for saved results).
        geometry_loader: A callable returning ``(visual_model, collision_model)`` on demand.
    """

    def __init__(
        self,
        model: pin.Model,
        *,
        name: str = "robot",
        ee_frame: str | None = None,
        friction: ArrayLike | None = None,
        source: ModelSource | None = None,
        geometry_loader: Callable[[], tuple[Any, Any]] | None = None,
    ) -> None:
        _check_joints(model)
        self._model = pin.Model(model)
        self._data = self._model.createData()
        self.name = name
        self.source = source or ModelSource("urdf_string", name, gravity=_gravity_of(model))
        self._geometry = _Geometry(loader=geometry_loader)
        n = self._model.nv
        if friction is None:
            friction = np.array(self._model.damping, dtype=float)
        self._friction = self._vector("friction", friction, n)
        if np.any(self._friction < 0):
            raise ModelError(f"friction must be >= 0 per joint, got {self._friction}")
        last = self._model.frames[len(self._model.frames) - 1].name
        self.ee_frame = ee_frame if ee_frame is not None else last
        self._ee_frame_id = self.frame_id(self.ee_frame)

    # ------------------------------------------------------------------ construction
    @classmethod
    def load(cls, name: str, *, locked_joints: Iterable[str] | None = None) -> RobotModel:
        """Load a robot by name: ``paper_arm`` or any arm of example-robot-data (``ur5``, ...).

        Gripper and finger joints (names containing ``finger`` or ``gripper``) are locked at
        their neutral position with ``pinocchio.buildReducedModel`` unless ``locked_joints``
        names the joints to lock explicitly.

        Raises:
            RobotNotFound: The name is unknown; the message lists the valid names.
            ModelError: The robot is not a fixed-base serial arm of 1-DoF joints.
        """
        if name in OWN_ROBOTS:
            from .paper_arm import paper_arm

            robot = paper_arm(convention="paper" if name.endswith("paper_convention") else "rigid")
            robot.source = ModelSource("name", name, gravity=robot.source.gravity)
            return robot
        import example_robot_data as erd

        valid = sorted(erd.ROBOTS)
        if name not in erd.ROBOTS:
            raise RobotNotFound(
                f"unknown robot {name!r}; valid names: {', '.join(OWN_ROBOTS + tuple(valid))}"
            )
        wrapper = erd.load(name)
        model = wrapper.model
        _check_fixed_base(model, name)
        to_lock = _joints_to_lock(model, locked_joints)
        visual, collision = wrapper.visual_model, wrapper.collision_model
        if to_lock:
            model, (visual, collision) = _reduce(model, [visual, collision], to_lock)
        ee = _default_ee_frame(model)
        source = ModelSource("name", name, locked_joints=tuple(to_lock), gravity=_gravity_of(model))
        return cls(model, name=name, ee_frame=ee, source=source,
                   geometry_loader=lambda: (visual, collision))

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        *,
        package_dirs: Sequence[str | Path] = (),
        gravity: Sequence[float] = (0.0, 0.0, -9.81),
        locked_joints: Iterable[str] = (),
        ee_frame: str | None = None,
        friction: ArrayLike | None = None,
    ) -> RobotModel:
        """Build a model from a URDF file.

        Args:
            path: The URDF file.
            package_dirs: Folders that hold the ``package://`` meshes (for playback only).
            gravity: Gravity in the base frame [m/s^2]; URDF carries none.
            locked_joints: Joints to lock at their neutral position (grippers, ...).
            ee_frame: End-effector frame; default: the last frame of the model.
            friction: Viscous friction per joint [N m s/rad]; default: ``<dynamics damping>``.

        Raises:
            ModelError: The file is missing, is not valid URDF, or has a floating base,
                continuous or mimic joints.
        """
        path = Path(path)
        if not path.is_file():
            raise ModelError(f"URDF file not found: {path} (give the path to an existing .urdf)")
        text = path.read_text()
        model = _build_from_xml(text, str(path))
        dirs: tuple[str, ...] = tuple(str(p) for p in package_dirs) or (str(path.parent),)
        to_lock = list(locked_joints)

        def geometry() -> tuple[Any, Any]:
            full = _build_from_xml(text, str(path))
            geoms = [
                pin.buildGeomFromUrdf(full, str(path), kind, list(dirs))
                for kind in (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION)
            ]
            if to_lock:
                _, geoms = _reduce(full, geoms, to_lock)
            return geoms[0], geoms[1]

        if to_lock:
            _validate_joint_names(model, to_lock)
            model, _ = _reduce(model, [], to_lock)
        model.gravity.linear = _gravity_vector(gravity)
        source = ModelSource("urdf", str(path.resolve()), dirs, tuple(to_lock), _gravity_of(model))
        return cls(model, name=path.stem, ee_frame=ee_frame, friction=friction, source=source,
                   geometry_loader=geometry)

    @classmethod
    def from_urdf_string(
        cls,
        urdf: str,
        *,
        name: str = "robot",
        gravity: Sequence[float] = (0.0, 0.0, -9.81),
        ee_frame: str | None = None,
        friction: ArrayLike | None = None,
    ) -> RobotModel:
        """Build a model from a URDF document held in a string (meshes are not resolved)."""
        model = _build_from_xml(urdf, name)
        model.gravity.linear = _gravity_vector(gravity)

        def geometry() -> tuple[Any, Any]:
            geoms = []
            for kind in (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION):
                geom = pin.GeometryModel()
                pin.buildGeomFromUrdfString(model, urdf, kind, geom)
                geoms.append(geom)
            return geoms[0], geoms[1]

        source = ModelSource("urdf_string", name, gravity=_gravity_of(model))
        return cls(model, name=name, ee_frame=ee_frame, friction=friction, source=source,
                   geometry_loader=geometry)

    def modified(self, edit: Callable[[pin.Model], None], *, name: str | None = None) -> RobotModel:
        """Return a copy whose Pinocchio model was changed by ``edit``; ``self`` is untouched.

        ``edit`` receives a private copy of the Pinocchio model and changes it in place. The
        perturbations of :mod:`fxtrbf.perturb` are built on this.
        """
        model = pin.Model(self._model)
        edit(model)
        clone = RobotModel(model, name=name or self.name, ee_frame=self.ee_frame,
                           friction=self._friction, source=self.source,
                           geometry_loader=self._geometry.loader)
        return clone

    def with_friction(self, friction: ArrayLike) -> RobotModel:
        """Return a copy with another viscous friction per joint [N m s/rad]."""
        clone = self.modified(lambda model: None)
        clone._friction = clone._vector("friction", friction, self.n)
        return clone

    def copy(self) -> RobotModel:
        """An independent copy (own Pinocchio model and data)."""
        return self.modified(lambda model: None)

    def at(self, t: float) -> RobotModel:
        """The model at time ``t`` [s]: itself, since a RobotModel does not vary in time.

        Time-varying plants (:class:`fxtrbf.perturb.TimeVaryingMass`) answer the same call.
        """
        return self

    # ------------------------------------------------------------------ description
    @property
    def pinocchio_model(self) -> pin.Model:
        """A copy of the Pinocchio model (edit it freely; build a new RobotModel from it)."""
        return pin.Model(self._model)

    @property
    def n(self) -> int:
        """Number of joints (= degrees of freedom)."""
        return int(self._model.nv)

    @property
    def joint_names(self) -> list[str]:
        """Names of the actuated joints, in the order of q."""
        return [str(name) for name in list(self._model.names)[1:]]

    @property
    def link_names(self) -> list[str]:
        """Names of the bodies (links) of the model, as URDF names them."""
        return [f.name for f in self._model.frames if f.type == pin.FrameType.BODY]

    @property
    def frame_names(self) -> list[str]:
        """Names of every frame of the model."""
        return [f.name for f in self._model.frames]

    @property
    def lower_position_limit(self) -> np.ndarray:
        """Lower joint limits [rad or m]."""
        return np.array(self._model.lowerPositionLimit, dtype=float)

    @property
    def upper_position_limit(self) -> np.ndarray:
        """Upper joint limits [rad or m]."""
        return np.array(self._model.upperPositionLimit, dtype=float)

    @property
    def velocity_limit(self) -> np.ndarray:
        """Joint speed limits [rad/s or m/s]."""
        return np.array(self._model.velocityLimit, dtype=float)

    @property
    def effort_limit(self) -> np.ndarray:
        """Joint torque limits [N m or N]; ``inf`` where the URDF gives none (0 in the file)."""
        limit = np.array(self._model.effortLimit, dtype=float)
        limit[limit <= 0] = np.inf
        return limit

    @property
    def gravity_vector(self) -> np.ndarray:
        """Gravity in the base frame [m/s^2]."""
        return np.array(self._model.gravity.linear, dtype=float)

    @property
    def friction(self) -> np.ndarray:
        """Viscous friction coefficient per joint, ``f_v`` [N m s/rad]."""
        return self._friction.copy()

    def neutral(self) -> np.ndarray:
        """The neutral configuration (all zeros, clipped into the joint limits)."""
        q = np.array(pin.neutral(self._model), dtype=float)
        return np.clip(q, self.lower_position_limit, self.upper_position_limit)

    def frame_id(self, frame: str) -> int:
        """Index of a frame, with a clear error listing valid names."""
        if not self._model.existFrame(frame):
            raise LinkNotFound(
                f"{self.name} has no frame {frame!r}; valid frames: {', '.join(self.frame_names)}"
            )
        return int(self._model.getFrameId(frame))

    def joint_id(self, link_or_joint: str) -> int:
        """Pinocchio index of the joint that moves ``link_or_joint`` (a link, frame or joint name).

        Pinocchio merges links joined by fixed joints into the body of the joint before them, so
        "a link" here is the rigid body that this joint moves.
        """
        if self._model.existJointName(link_or_joint):
            return int(self._model.getJointId(link_or_joint))
        if self._model.existFrame(link_or_joint):
            joint = int(self._model.frames[self._model.getFrameId(link_or_joint)].parentJoint)
            if joint > 0:
                return joint
        raise LinkNotFound(
            f"{self.name} has no movable link or joint {link_or_joint!r}; valid links: "
            f"{', '.join(self.link_names[1:])}; valid joints: {', '.join(self.joint_names)}"
        )

    def visual_and_collision_models(self) -> tuple[Any, Any]:
        """Pinocchio ``(visual, collision)`` geometry models, built on first use."""
        geometry = self._geometry
        if geometry.visual is None:
            if geometry.loader is None:
                raise ModelError(f"{self.name} has no geometry to draw")
            geometry.visual, geometry.collision = geometry.loader()
        return geometry.visual, geometry.collision

    def __repr__(self) -> str:
        return f"RobotModel({self.name!r}, n={self.n}, joints={self.joint_names})"

    # ------------------------------------------------------------------ dynamics
    def mass(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia matrix ``M(q)`` (CRBA), symmetric, [kg m^2]."""
        return pin.crba(self._model, self._data, self._q(q)).copy()

    def coriolis(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Coriolis matrix ``C(q, v)`` in Christoffel form, so that ``Mdot - 2C`` is skew."""
        return pin.computeCoriolisMatrix(self._model, self._data, self._q(q), self._v(v)).copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Generalized gravity torque ``G(q)`` [N m]."""
        return pin.computeGeneralizedGravity(self._model, self._data, self._q(q)).copy()

    def bias(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """``C(q, v) v + G(q)`` [N m] (friction excluded)."""
        return pin.nonLinearEffects(self._model, self._data, self._q(q), self._v(v)).copy()

    def friction_torque(self, v: np.ndarray) -> np.ndarray:
        """Viscous friction torque ``F_v v`` [N m]."""
        return self._friction * self._v(v)

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Joint accelerations [rad/s^2] under torque ``tau``: ABA with friction."""
        return self._forward_dynamics(self._q(q), self._v(v), self._vector("tau", tau, self.n))

    def inverse_dynamics(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Torque [N m] that produces accelerations ``a``: RNEA with friction.

        Equals ``M(q) a + C(q, v) v + G(q) + F_v v``.
        """
        return self._inverse_dynamics(self._q(q), self._v(v), self._vector("a", a, self.n))

    def frame_position(self, q: np.ndarray, frame: str | None = None) -> np.ndarray:
        """Position of a frame (default: the end effector) in the base frame [m]."""
        frame_id = self._ee_frame_id if frame is None else self.frame_id(frame)
        return self._frame_position(self._q(q), frame_id)

    def frame_jacobian(self, q: np.ndarray, frame: str | None = None) -> np.ndarray:
        """Linear-velocity Jacobian (3 x n) of a frame's origin, in base-frame axes [m/rad]."""
        frame_id = self._ee_frame_id if frame is None else self.frame_id(frame)
        jacobian = pin.computeFrameJacobian(
            self._model, self._data, self._q(q), frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        return jacobian[:3].copy()

    # --- unchecked fast paths for the controllers and the simulator, which check their inputs
    def _forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return pin.aba(self._model, self._data, q, v, tau - self._friction * v)

    def _aba_call(self):
        """``(pinocchio.aba, model, data)`` for integrators that call ABA in a tight loop."""
        return pin.aba, self._model, self._data

    def _inverse_dynamics(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        return pin.rnea(self._model, self._data, q, v, a) + self._friction * v

    def _rnea(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """Rigid-body inverse dynamics without friction (for kernels that add it themselves)."""
        return pin.rnea(self._model, self._data, q, v, a)

    def _frame_position(self, q: np.ndarray, frame_id: int) -> np.ndarray:
        pin.forwardKinematics(self._model, self._data, q)
        return pin.updateFramePlacement(self._model, self._data, frame_id).translation.copy()

    def _frame_path(self, qs: np.ndarray, frame_id: int) -> np.ndarray:
        """Positions of one frame along a path of configurations, ``(len(qs), 3)`` [m]."""
        model, data = self._model, self._data
        out = np.empty((len(qs), 3))
        for k, q in enumerate(qs):
            pin.forwardKinematics(model, data, q)
            out[k] = pin.updateFramePlacement(model, data, frame_id).translation
        return out

    # ------------------------------------------------------------------ checks
    def _q(self, q: np.ndarray) -> np.ndarray:
        return self._vector("q", q, self.n)

    def _v(self, v: np.ndarray) -> np.ndarray:
        return self._vector("v", v, self.n)

    def _vector(self, name: str, x: Any, n: int) -> np.ndarray:
        return check_vector(name, x, n, owner=self.name)


def check_vector(name: str, x: Any, n: int, *, owner: str = "robot") -> np.ndarray:
    """Return ``x`` as a float array of shape ``(n,)``, or raise :class:`InvalidState`."""
    try:
        array = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as error:
        raise InvalidState(f"{name} must be a vector of {n} numbers, got {x!r}") from error
    if array.shape != (n,):
        raise InvalidState(
            f"{name} must have shape ({n},) for {owner} ({n} joints), got shape {array.shape}"
        )
    if not all_finite(array):
        raise InvalidState(f"{name} has NaN or inf entries: {array}")
    return array


# ---------------------------------------------------------------------- helpers
def _build_from_xml(text: str, where: str) -> pin.Model:
    try:
        root = ET.fromstring(text)
    except ET.ParseError as error:
        raise ModelError(f"{where} is not valid XML: {error}") from error
    if root.tag != "robot":
        raise ModelError(f"{where} is not a URDF document (root element <{root.tag}>, not <robot>)")
    for joint in root.iter("joint"):
        kind, name = joint.get("type"), joint.get("name")
        if kind in ("floating", "planar"):
            raise ModelError(
                f"{where}: joint {name!r} is {kind}; fxtrbf controls fixed-base serial arms "
                "with revolute or prismatic joints only (fix the base to the world)"
            )
        if kind == "continuous":
            raise ModelError(
                f"{where}: joint {name!r} is continuous; fxtrbf needs one coordinate per joint: "
                "make it a revolute joint with limits (e.g. -2*pi..2*pi)"
            )
        if joint.find("mimic") is not None:
            raise ModelError(
                f"{where}: joint {name!r} mimics another joint; the controllers need every joint "
                "independently actuated: lock it (locked_joints=[...]) or remove the <mimic> tag"
            )
    try:
        return pin.buildModelFromXML(text)
    except (RuntimeError, ValueError) as error:
        raise ModelError(f"Pinocchio cannot read {where}: {error}") from error


def _check_joints(model: pin.Model) -> None:
    if model.nq != model.nv:
        raise ModelError(
            f"the model has nq={model.nq} != nv={model.nv}: it has a floating base, continuous or "
            "spherical joints; fxtrbf controls fixed-base arms of revolute/prismatic joints"
        )
    if model.nv == 0:
        raise ModelError("the model has no movable joint")
    for joint_id in range(1, model.njoints):
        kind = model.joints[joint_id].shortname()
        if kind not in _SUPPORTED_JOINTS:
            raise ModelError(
                f"joint {model.names[joint_id]!r} is of kind {kind}; fxtrbf handles revolute and "
                "prismatic joints only"
            )


def _check_fixed_base(model: pin.Model, name: str) -> None:
    if model.njoints > 1 and model.joints[1].shortname() in ("JointModelFreeFlyer", "JointModelPlanar"):
        raise ModelError(
            f"{name} has a floating base ({model.names[1]}); fxtrbf controls fixed-base arms"
        )


def _joints_to_lock(model: pin.Model, locked_joints: Iterable[str] | None) -> list[str]:
    if locked_joints is not None:
        names = list(locked_joints)
        _validate_joint_names(model, names)
        return names
    return [
        str(name)
        for name in list(model.names)[1:]
        if any(marker in str(name).lower() for marker in GRIPPER_JOINT_MARKERS)
    ]


def _validate_joint_names(model: pin.Model, names: Iterable[str]) -> None:
    valid = [str(n) for n in list(model.names)[1:]]
    for name in names:
        if name not in valid:
            raise LinkNotFound(f"no joint {name!r} to lock; valid joints: {', '.join(valid)}")


def _reduce(model: pin.Model, geometries: list[Any], joint_names: list[str]):
    ids = [model.getJointId(name) for name in joint_names]
    q_lock = pin.neutral(model)
    if geometries:
        reduced, reduced_geometries = pin.buildReducedModel(model, geometries, ids, q_lock)
        return reduced, list(reduced_geometries)
    return pin.buildReducedModel(model, ids, q_lock), []


def _default_ee_frame(model: pin.Model) -> str:
    for name in ("tool0", "panda_hand_tcp", "link_eef", "ee_link"):
        if model.existFrame(name):
            return name
    return model.frames[len(model.frames) - 1].name


def _gravity_vector(gravity: Sequence[float]) -> np.ndarray:
    g = np.asarray(gravity, dtype=float)
    if g.shape != (3,) or not np.all(np.isfinite(g)):
        raise ModelError(f"gravity must be 3 finite numbers [m/s^2], got {gravity!r}")
    return g


def _gravity_of(model: pin.Model) -> tuple[float, float, float]:
    g = model.gravity.linear
    return (float(g[0]), float(g[1]), float(g[2]))


__all__ = ["RobotModel", "ModelSource", "check_vector", "OWN_ROBOTS"]
