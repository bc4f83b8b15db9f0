"""RobotModel: one object that owns a Pinocchio model of a serial arm and answers dynamics queries.

The equation of motion of an arm with ``n`` one-degree-of-freedom joints is

.. math::  M(q)\\ddot q + C(q, \\dot q)\\dot q + G(q) + F_v \\dot q = \\tau,

eq. (7) of the paper with the viscous friction ``F_v = diag(f_v)`` written apart (the paper folds
it into C, eq. (11)). Pinocchio gives M (CRBA), C (Christoffel form), G, the bias ``C v + G`` and
the forward/inverse dynamics (ABA/RNEA); Pinocchio ignores URDF ``<dynamics damping>``, so this
class adds ``F_v v`` itself. Nothing else in fxtrbf touches ``pinocchio.Data``.

Building a model from a file or a name is :mod:`fxtrbf.robot.loading` and :mod:`fxtrbf.robot.catalogue`
(:meth:`RobotModel.load` and :meth:`RobotModel.from_urdf` call them); this module is only the
dynamics and the frames. Every public method checks its arguments; :attr:`RobotModel.unchecked`
is the documented fast path for callers that check their own (controllers, the simulator).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..errors import FxtrbfError, LinkNotFound, ModelError
from ..validation import check_finite_result as _finite
from ..validation import check_matrix, check_vector
from . import catalogue, loading
from .description import (
    BuiltGeometry,
    Description,
    ModelSource,
    check_joints,
    check_physics,
    frame_index,
    gravity_of,
)
from .paper_arm import Convention, TwoLinkParameters, paper_arm_description


@dataclass
class _Geometry:
    visual: Any = None
    collision: Any = None
    loader: Callable[[], tuple[Any, Any]] | None = field(default=None, repr=False)


class UncheckedDynamics:
    """The dynamics of a :class:`RobotModel` without input checks: the fast path.

    For callers that already hold finite float arrays of length ``n`` (a controller after its
    own checks, the simulator on its own state). Wrong input here is undefined behaviour
    (Pinocchio may raise, or return garbage): use the checked methods of :class:`RobotModel`
    for anything a user typed. Get it as ``robot.unchecked``.
    """

    __slots__ = ("_model", "_data", "_friction")

    def __init__(self, model: pin.Model, data: pin.Data, friction: np.ndarray) -> None:
        self._model, self._data, self._friction = model, data, friction

    @property
    def friction(self) -> np.ndarray:
        """Viscous friction coefficients [N m s/rad] (the model's own array: do not modify)."""
        return self._friction

    def inverse_dynamics(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``M a + C v + G + F_v v`` [N m] (RNEA plus friction)."""
        return pin.rnea(self._model, self._data, q, v, a) + self._friction * v

    def rigid_inverse_dynamics(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
        """``M a + C v + G`` [N m]: RNEA without friction (for laws that add it themselves)."""
        return pin.rnea(self._model, self._data, q, v, a)

    def forward_dynamics(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Accelerations [rad/s^2] under ``tau``: ABA at ``tau - F_v v``."""
        return pin.aba(self._model, self._data, q, v, tau - self._friction * v)

    def aba_arguments(self) -> tuple[Callable, pin.Model, pin.Data]:
        """``(pinocchio.aba, model, data)``, for an integrator that calls ABA in a tight loop.

        ABA there is frictionless: the caller subtracts ``friction * v`` from the torque.
        """
        return pin.aba, self._model, self._data

    def frame_positions(self, qs: np.ndarray, frame_id: int) -> np.ndarray:
        """Positions [m] of frame ``frame_id`` along configurations ``qs``, ``(len(qs), 3)``."""
        model, data = self._model, self._data
        out = np.empty((len(qs), 3))
        for k, q in enumerate(qs):
            pin.forwardKinematics(model, data, q)
            out[k] = pin.updateFramePlacement(model, data, frame_id).translation
        return out


def _UNCHANGED(model: pin.Model) -> None:
    """The edit of :meth:`RobotModel.modified` that changes nothing (a copy: no physics to check)."""


class RobotModel:
    """A serial arm with ``n`` revolute or prismatic joints, backed by Pinocchio.

    Build one with :meth:`load` (a robot name), :meth:`from_urdf`, :meth:`from_urdf_string`, or
    from a Pinocchio model of 1-DoF joints (e.g. an arm cut out of a bigger robot with
    ``pinocchio.buildReducedModel``). All state arguments are arrays of length :attr:`n` in SI
    units (rad, rad/s, rad/s^2, N m; m for prismatic joints). Every public method checks its
    arguments and returns new arrays.

    Args:
        model: The Pinocchio model; copied, so the caller's model is never touched.
        name: A name for reports.
        ee_frame: The frame whose position is the end effector (default: the last frame).
        friction: Viscous friction per joint [N m s/rad]; default: the URDF's damping.
        source: How the model was built (for saved results).
        geometry_loader: A callable returning ``(visual_model, collision_model)`` on demand.

    Raises:
        ModelError: The model has a joint that is not 1-DoF revolute/prismatic, no joint, or
            negative friction.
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
        _checked: bool = False,
    ) -> None:
        if not isinstance(model, pin.Model):
            raise ModelError(f"model must be a pinocchio.Model, got {type(model).__name__}")
        check_joints(model)
        if not _checked:  # (a copy of a model checked already: the same inertias and limits)
            check_physics(model)
        #: Whether the model's physics are as checked; cleared by whatever edits it in place
        #: (:class:`~fxtrbf.robot.perturb.TimeVaryingMass`), so that its copies are checked.
        self._physics_checked = True
        self._model = pin.Model(model)
        self._data = self._model.createData()
        self.name = name
        self.source = source or ModelSource("urdf_string", name, gravity=gravity_of(model))
        self._geometry = _Geometry(loader=geometry_loader)
        n = self._model.nv
        if friction is None:
            friction = np.array(self._model.damping, dtype=float)
        self._friction = self._vector("friction", friction, n).copy()
        if np.any(self._friction < 0):
            raise ModelError(f"friction must be >= 0 per joint, got {self._friction}")
        self._friction.setflags(write=False)
        last = self._model.frames[len(self._model.frames) - 1].name
        self.ee_frame = ee_frame if ee_frame is not None else last
        self._ee_frame_id = self.frame_id(self.ee_frame)
        #: The dynamics without input checks (:class:`UncheckedDynamics`).
        self.unchecked = UncheckedDynamics(self._model, self._data, self._friction)

    # ------------------------------------------------------------------ construction
    @classmethod
    def load(cls, name: str, *, locked_joints: Iterable[str] | None = None,
             base: str | None = None, tip: str | None = None) -> RobotModel:
        """A robot by name, or the arm ``base`` to ``tip`` of it (:func:`fxtrbf.robot.catalogue.load`)."""
        return cls.from_description(catalogue.load(name, locked_joints=locked_joints, base=base,
                                                   tip=tip))

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        *,
        package_dirs: Sequence[str | Path] = (),
        gravity: Sequence[float] = (0.0, 0.0, -9.81),
        locked_joints: Iterable[str] | None = None,
        ee_frame: str | None = None,
        friction: ArrayLike | None = None,
        base: str | None = None,
        tip: str | None = None,
    ) -> RobotModel:
        """A model from a URDF file (see :func:`fxtrbf.robot.loading.from_urdf` for the arguments)."""
        return cls.from_description(loading.from_urdf(
            path, package_dirs=package_dirs, gravity=gravity, locked_joints=locked_joints,
            ee_frame=ee_frame, friction=friction, base=base, tip=tip))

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
        """A model from a URDF document in a string (see :func:`fxtrbf.robot.loading.from_urdf_string`)."""
        return cls.from_description(loading.from_urdf_string(
            urdf, name=name, gravity=gravity, ee_frame=ee_frame, friction=friction))

    @classmethod
    def paper_arm(cls, params: TwoLinkParameters | None = None,
                  convention: Convention = "rigid") -> RobotModel:
        """The paper's 2-DoF arm of Table 1, gravity along -y (:mod:`fxtrbf.robot.paper_arm`).

        Args:
            params: Physical parameters; Table 1 when omitted.
            convention: ``"rigid"`` (the URDF as it is) or ``"paper"`` (link-2 ``izz = 0`` plus
                armature ``I2`` on joint 2, so that M is eq. (10) as printed).
        """
        return cls.from_description(paper_arm_description(params, convention))

    @classmethod
    def from_description(cls, description: Description) -> RobotModel:
        """The model a loader described (:class:`~fxtrbf.robot.description.Description`)."""
        d = description
        return cls(d.model, name=d.name, ee_frame=d.ee_frame, friction=d.friction,
                   source=d.source, geometry_loader=d.geometry_loader)

    def modified(self, edit: Callable[[pin.Model], None], *, name: str | None = None,
                 friction: ArrayLike | None = None) -> RobotModel:
        """Return a copy whose Pinocchio model was changed by ``edit``; ``self`` is untouched.

        ``edit`` receives a private copy of the Pinocchio model and changes it in place. The
        perturbations of :mod:`fxtrbf.robot.perturb` are built on this.
        """
        model = pin.Model(self._model)
        edit(model)
        return RobotModel(model, name=name or self.name, ee_frame=self.ee_frame,
                          friction=self._friction if friction is None else friction,
                          source=self.source, geometry_loader=self._geometry.loader,
                          _checked=edit is _UNCHANGED and self._physics_checked)

    def with_drive_train(self, *, armature: ArrayLike | None = None,
                         friction: ArrayLike | None = None) -> RobotModel:
        """A copy with the drive train a URDF leaves out: rotor inertia and viscous friction.

        Args:
            armature: Reflected rotor inertia per joint [kg m^2] (added to M's diagonal, as
                MuJoCo's ``armature`` and Pinocchio's ``model.armature``); None keeps the
                model's.
            friction: Viscous friction per joint [N m s/rad]; None keeps the model's.
        """
        if armature is None:
            return self.modified(_UNCHANGED, friction=friction)
        values = self._vector("armature", armature, self.n)
        if np.any(values < 0):
            raise ModelError(f"armature must be >= 0 per joint [kg m^2], got {values}")

        def edit(model: pin.Model) -> None:
            model.armature = values.copy()

        return self.modified(edit, friction=friction)

    def with_friction(self, friction: ArrayLike) -> RobotModel:
        """Return a copy with another viscous friction per joint [N m s/rad]."""
        return self.modified(_UNCHANGED, friction=friction)

    def copy(self) -> RobotModel:
        """An independent copy (own Pinocchio model and data)."""
        return self.modified(_UNCHANGED)

    def at(self, t: float) -> RobotModel:
        """The model at time ``t`` [s]: itself, since a RobotModel does not vary in time.

        Time-varying plants (:class:`fxtrbf.robot.perturb.TimeVaryingMass`) answer the same call.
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
        """Lower joint limits [rad or m]; ``-inf`` where none is known.

        None is known for continuous joints and for a range of zero width (a common placeholder
        of URDF files).
        """
        return self._position_limits()[0]

    @property
    def upper_position_limit(self) -> np.ndarray:
        """Upper joint limits [rad or m]; ``inf`` where none is known (see the lower limit)."""
        return self._position_limits()[1]

    def _position_limits(self) -> tuple[np.ndarray, np.ndarray]:
        lower = np.array(self._model.lowerPositionLimit, dtype=float)
        upper = np.array(self._model.upperPositionLimit, dtype=float)
        placeholder = upper == lower
        lower[placeholder], upper[placeholder] = -np.inf, np.inf
        return lower, upper

    @property
    def velocity_limit(self) -> np.ndarray:
        """Joint speed limits [rad/s or m/s]; ``inf`` where the URDF gives none.

        None is given by 0 (a common placeholder) or a negative value.
        """
        limit = np.array(self._model.velocityLimit, dtype=float)
        limit[~(limit > 0)] = np.inf
        return limit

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
        if not isinstance(frame, str) or not self._model.existFrame(frame):
            raise LinkNotFound(
                f"{self.name} has no frame {frame!r}; valid frames: {', '.join(self.frame_names)}"
            )
        return frame_index(self._model, frame)

    def joint_id(self, link_or_joint: str) -> int:
        """Pinocchio index of the joint that moves ``link_or_joint`` (a link, frame or joint name).

        Pinocchio merges links joined by fixed joints into the body of the joint before them, so
        "a link" here is the rigid body that this joint moves.
        """
        if isinstance(link_or_joint, str):
            if self._model.existJointName(link_or_joint):
                return int(self._model.getJointId(link_or_joint))
            if self._model.existFrame(link_or_joint):
                joint = int(self._model.frames[frame_index(self._model, link_or_joint)].parentJoint)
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
            try:
                geometry.visual, geometry.collision = geometry.loader()
            except (RuntimeError, ValueError, OSError) as error:
                if isinstance(error, FxtrbfError):
                    raise
                raise ModelError(f"{self.name}: its geometry cannot be loaded for drawing "
                                 f"({type(error).__name__}: {error}); check its mesh files and "
                                 "package folders") from error
        return geometry.visual, geometry.collision

    def __repr__(self) -> str:
        return f"RobotModel({self.name!r}, n={self.n}, joints={self.joint_names})"

    def __getstate__(self) -> dict[str, Any]:
        """What a pickle keeps: the Pinocchio model, the description, and the geometry.

        Geometry already built is kept; otherwise it is rebuilt from :attr:`source` on demand
        (a robot name or a URDF file; an in-memory URDF document cannot be rebuilt).
        """
        geometry = self._geometry
        loader: Callable[[], tuple[Any, Any]] | None
        if geometry.visual is not None:
            loader = BuiltGeometry(geometry.visual, geometry.collision)
        else:
            loader = _FromSource(self.source) if self.source.kind in ("name", "urdf") else None
        return {"model": self._model, "name": self.name, "ee_frame": self.ee_frame,
                "friction": self._friction, "source": self.source, "geometry_loader": loader}

    def __setstate__(self, state: dict[str, Any]) -> None:
        model = state.pop("model")
        self.__init__(model, **state)  # type: ignore[misc]

    # ------------------------------------------------------------------ dynamics
    def mass(self, q: ArrayLike) -> np.ndarray:
        """Joint-space inertia matrix ``M(q)`` (CRBA), symmetric, [kg m^2]."""
        return _finite("M(q)", pin.crba(self._model, self._data, self._q(q)).copy())

    def masses(self, qs: ArrayLike) -> np.ndarray:
        """``M(q)`` at each row of ``qs`` ``(N, n)``: ``(N, n, n)`` [kg m^2], checked once for all.

        Raises:
            InvalidState: ``qs`` is not a finite ``(N, n)`` array of real numbers, or an
                ``M(q)`` is not finite.
        """
        qs = check_matrix("qs", qs, self.n, owner=self.name)
        model, data = self._model, self._data
        out = np.empty((len(qs), self.n, self.n))
        for k, q in enumerate(qs):
            out[k] = pin.crba(model, data, q)
        return _finite("M(q)", out)

    def coriolis(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        """Coriolis matrix ``C(q, v)`` in Christoffel form, so that ``Mdot - 2C`` is skew."""
        return _finite("C(q, v)", pin.computeCoriolisMatrix(self._model, self._data, self._q(q),
                                                            self._v(v)).copy())

    def gravity(self, q: ArrayLike) -> np.ndarray:
        """Generalized gravity torque ``G(q)`` [N m]."""
        return _finite("G(q)", pin.computeGeneralizedGravity(self._model, self._data,
                                                             self._q(q)).copy())

    def bias(self, q: ArrayLike, v: ArrayLike) -> np.ndarray:
        """``C(q, v) v + G(q)`` [N m] (friction excluded)."""
        return _finite("the bias C(q, v) v + G(q)",
                       pin.nonLinearEffects(self._model, self._data, self._q(q), self._v(v)).copy())

    def friction_torque(self, v: ArrayLike) -> np.ndarray:
        """Viscous friction torque ``F_v v`` [N m]."""
        return _finite("the friction torque", self._friction * self._v(v))

    def forward_dynamics(self, q: ArrayLike, v: ArrayLike, tau: ArrayLike) -> np.ndarray:
        """Joint accelerations [rad/s^2] under torque ``tau``: ABA with friction."""
        return _finite("the acceleration (ABA)", self.unchecked.forward_dynamics(
            self._q(q), self._v(v), self._vector("tau", tau, self.n)))

    def inverse_dynamics(self, q: ArrayLike, v: ArrayLike, a: ArrayLike) -> np.ndarray:
        """Torque [N m] that produces accelerations ``a``: RNEA with friction.

        Equals ``M(q) a + C(q, v) v + G(q) + F_v v``.
        """
        return _finite("the torque (RNEA)", self.unchecked.inverse_dynamics(
            self._q(q), self._v(v), self._vector("a", a, self.n)))

    def frame_position(self, q: ArrayLike, frame: str | None = None) -> np.ndarray:
        """Position of a frame (default: the end effector) in the base frame [m]."""
        frame_id = self._ee_frame_id if frame is None else self.frame_id(frame)
        return _finite("the frame position",
                       self.unchecked.frame_positions(self._q(q)[None, :], frame_id)[0])

    def frame_path(self, qs: ArrayLike, frame: str | None = None) -> np.ndarray:
        """Positions [m] of a frame (default: the end effector) along configurations ``qs``.

        Args:
            qs: Configurations, shape ``(N, n)``.
            frame: Frame name.

        Returns:
            Array of shape ``(N, 3)``.

        Raises:
            InvalidState: ``qs`` is not a finite real array of shape ``(N, n)``.
        """
        frame_id = self._ee_frame_id if frame is None else self.frame_id(frame)
        array = check_matrix("qs", qs, self.n, owner=self.name)
        return _finite("the frame path", self.unchecked.frame_positions(array, frame_id))

    def frame_jacobian(self, q: ArrayLike, frame: str | None = None) -> np.ndarray:
        """Linear-velocity Jacobian (3 x n) of a frame's origin, in base-frame axes [m/rad]."""
        frame_id = self._ee_frame_id if frame is None else self.frame_id(frame)
        jacobian = pin.computeFrameJacobian(
            self._model, self._data, self._q(q), frame_id, pin.LOCAL_WORLD_ALIGNED
        )
        return _finite("the frame Jacobian", jacobian[:3].copy())

    # ------------------------------------------------------------------ checks
    def _q(self, q: Any) -> np.ndarray:
        return self._vector("q", q, self.n)

    def _v(self, v: Any) -> np.ndarray:
        return self._vector("v", v, self.n)

    def _vector(self, name: str, x: Any, n: int) -> np.ndarray:
        return check_vector(name, x, n, owner=self.name)


@dataclass(frozen=True)
class _FromSource:
    """A geometry loader that rebuilds the robot from its source (picklable)."""

    source: ModelSource

    def __call__(self) -> tuple[Any, Any]:
        s = self.source
        if s.kind == "name":
            robot = RobotModel.load(s.reference, locked_joints=s.locked_joints or None)
        else:
            robot = RobotModel.from_urdf(s.reference, package_dirs=s.package_dirs,
                                         gravity=s.gravity, locked_joints=s.locked_joints)
        return robot.visual_and_collision_models()


__all__ = ["RobotModel", "UncheckedDynamics"]
