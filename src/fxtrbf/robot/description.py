"""What a robot loader hands to :class:`~fxtrbf.robot.model.RobotModel`, and the checks of a model.

A loader (:mod:`fxtrbf.robot.loading` for URDF, :mod:`fxtrbf.robot.catalogue` for names,
:mod:`fxtrbf.robot.paper_arm` for the paper's arm) builds a Pinocchio model and returns a
:class:`Description`; :meth:`RobotModel.from_description` checks it and wraps it. The loaders
therefore never import the model class, and the model's constructors (``RobotModel.load``,
``from_urdf``, ...) call the loaders: one direction.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..errors import ModelError

#: Pinocchio joint kinds the controllers handle: one position and one velocity coordinate.
SUPPORTED_JOINTS = frozenset({
    "JointModelRX",
    "JointModelRY",
    "JointModelRZ",
    "JointModelRevoluteUnaligned",
    "JointModelPX",
    "JointModelPY",
    "JointModelPZ",
    "JointModelPrismaticUnaligned",
})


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


@dataclass(frozen=True)
class Description:
    """A Pinocchio model and what a :class:`~fxtrbf.robot.model.RobotModel` needs beside it.

    Attributes:
        model: The Pinocchio model (1-DoF joints; checked by the RobotModel).
        name: A name for reports.
        ee_frame: The end-effector frame (None: the last frame).
        friction: Viscous friction per joint [N m s/rad] (None: the URDF's damping).
        source: How the model was built (for saved results).
        geometry_loader: A callable returning ``(visual_model, collision_model)`` on demand.
    """

    model: pin.Model
    name: str
    ee_frame: str | None = None
    friction: ArrayLike | None = None
    source: ModelSource | None = None
    geometry_loader: Callable[[], tuple[Any, Any]] | None = None


@dataclass(frozen=True)
class BuiltGeometry:
    """A geometry loader that returns geometry already built (picklable)."""

    visual: Any
    collision: Any

    def __call__(self) -> tuple[Any, Any]:
        """``(visual_model, collision_model)``."""
        return self.visual, self.collision


def frame_index(model: pin.Model, name: str) -> int:
    """The index of frame ``name``; where a joint frame and a body frame share it, the body's."""
    matches = [i for i, f in enumerate(model.frames) if f.name == name]
    bodies = [i for i in matches if model.frames[i].type == pin.FrameType.BODY]
    return (bodies or matches)[0]


def check_joints(model: pin.Model) -> None:
    """Raise :class:`ModelError` unless every joint of ``model`` is 1-DoF revolute or prismatic."""
    if model.nq != model.nv:
        raise ModelError(
            f"the model has nq={model.nq} != nv={model.nv}: it has a floating base, continuous or "
            "spherical joints; fxtrbf controls fixed-base arms of revolute/prismatic joints: use "
            "fxtrbf.robot.loading.revolute_twin(model) for continuous joints, a chain (base/tip) for "
            "the rest"
        )
    if model.nv == 0:
        raise ModelError("the model has no movable joint")
    for joint_id in range(1, model.njoints):
        kind = model.joints[joint_id].shortname()
        if kind not in SUPPORTED_JOINTS:
            raise ModelError(
                f"joint {model.names[joint_id]!r} is of kind {kind}; fxtrbf handles revolute and "
                "prismatic joints only"
            )


#: The heaviest link and the largest inertia a model accepts [kg], [kg m^2]: beyond them a value
#: is a unit error (grams given as kg), and beside an inertia of a physical size the mass matrix
#: is numerically singular.
MAX_LINK_MASS = 1e6
MAX_LINK_INERTIA = 1e6


def check_physics(model: pin.Model, *, triangle: bool = False) -> None:
    """Raise :class:`ModelError` for inertial parameters or limits no physical arm has.

    Every body: a finite mass >= 0 and a rotational inertia that is finite, symmetric and
    positive semi-definite; with ``triangle`` (what a URDF describes: real bodies) also the
    triangle inequality of its principal moments (models built on purpose otherwise, like the
    paper's convention that moves link 2's inertia to a rotor, skip it). Every joint:
    lower <= upper (equal means "no limit given"), no NaN limit; masses and inertias at most
    :data:`MAX_LINK_MASS`, :data:`MAX_LINK_INERTIA`. Then M at the neutral configuration must be
    finite and positive definite (a moving joint carries some inertia); if not, the message
    names the joint of the weakest mode.
    """
    def body(joint: int) -> str:
        names = [f.name for f in model.frames if f.parentJoint == joint and f.type == pin.FrameType.BODY]
        return names[0] if names else str(model.names[joint])

    for j in range(1, model.njoints):
        inertia = model.inertias[j]
        mass, rotational = float(inertia.mass), np.array(inertia.inertia, dtype=float)
        if not (math.isfinite(mass) and mass >= 0):
            raise ModelError(f"link {body(j)!r} has mass {mass!r} kg: give a finite mass >= 0")
        if mass > MAX_LINK_MASS or np.abs(rotational).max(initial=0.0) > MAX_LINK_INERTIA:
            raise ModelError(
                f"link {body(j)!r} has mass {mass:g} kg and inertia up to "
                f"{np.abs(rotational).max():g} kg m^2, beyond any arm (at most "
                f"{MAX_LINK_MASS:g} kg, {MAX_LINK_INERTIA:g} kg m^2; the mass matrix would be "
                "numerically singular): check the units of its <mass> and <inertia>")
        if not np.all(np.isfinite(rotational)) or np.abs(rotational - rotational.T).max() > 1e-9 * (
                1 + np.abs(rotational).max()):
            raise ModelError(f"link {body(j)!r} has an inertia tensor that is not finite and "
                             f"symmetric: {rotational.tolist()}")
        moments = np.linalg.eigvalsh(rotational)
        scale = 1e-9 * max(1.0, float(np.abs(moments).max()))
        if moments.min() < -scale or (triangle and 2 * moments.max() > moments.sum() + scale):
            raise ModelError(
                f"link {body(j)!r} has principal moments of inertia {moments.tolist()} kg m^2: "
                "they must be >= 0 and each at most the sum of the other two (the triangle "
                "inequality of a real body); check ixx..izz and their signs in the URDF")
        iq, nq = model.joints[j].idx_q, model.joints[j].nq
        low, high = model.lowerPositionLimit[iq:iq + nq], model.upperPositionLimit[iq:iq + nq]
        if np.any(np.isnan(low)) or np.any(np.isnan(high)) or np.any(low > high):
            raise ModelError(f"joint {model.names[j]!r} has position limits [{low}, {high}]: the "
                             "lower limit must not exceed the upper one")
    data = model.createData()
    mass_matrix = pin.crba(model, data, pin.neutral(model))
    mass_matrix = np.triu(mass_matrix) + np.triu(mass_matrix, 1).T
    if not np.all(np.isfinite(mass_matrix)):
        weakest = int(np.argmin(np.isfinite(mass_matrix).all(axis=0)))
    else:
        moments, modes = np.linalg.eigh(mass_matrix)
        weakest = int(np.argmax(np.abs(modes[:, 0]))) if moments[0] <= 0 else -1
    if weakest >= 0:
        joint = next(j for j in range(1, model.njoints) if model.joints[j].idx_v == weakest)
        raise ModelError(f"the mass matrix at the neutral pose is not positive definite: a moving "
                         f"joint carries no mass or inertia, here joint {model.names[joint]!r} "
                         f"(give link {body(joint)!r} or the links it moves a mass and inertia, "
                         "and the joint a non-zero axis)")


def gravity_of(model: pin.Model) -> tuple[float, float, float]:
    """The gravity vector of a Pinocchio model as a tuple [m/s^2]."""
    g = model.gravity.linear
    return (float(g[0]), float(g[1]), float(g[2]))


__all__ = ["BuiltGeometry", "Description", "ModelSource", "SUPPORTED_JOINTS", "check_joints",
           "check_physics", "frame_index", "gravity_of"]
