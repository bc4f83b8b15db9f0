"""Building a :class:`~fxtrbf.model.RobotModel` from URDF: vetting, parsing, locking joints.

A URDF is checked before Pinocchio reads it (floating, planar, continuous and mimic joints are
refused with a message that names the joint and the fix), then parsed by Pinocchio; joints named
in ``locked_joints`` are locked at their neutral position with ``pinocchio.buildReducedModel``.
Gravity is set on the model (URDF carries none). Robots by name are :mod:`fxtrbf.robots`.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from .errors import LinkNotFound, ModelError
from .model import ModelSource, RobotModel, gravity_of


def from_urdf(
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
    gravity_vector = check_gravity(gravity)
    model = build_from_xml(text, str(path))
    dirs: tuple[str, ...] = tuple(str(p) for p in package_dirs) or (str(path.parent),)
    to_lock = list(locked_joints)

    def geometry() -> tuple[Any, Any]:
        full = build_from_xml(text, str(path))
        geoms = [
            pin.buildGeomFromUrdf(full, str(path), kind, list(dirs))
            for kind in (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION)
        ]
        if to_lock:
            _, geoms = lock_joints(full, geoms, to_lock)
        return geoms[0], geoms[1]

    if to_lock:
        check_joint_names(model, to_lock)
        model, _ = lock_joints(model, [], to_lock)
    model.gravity.linear = gravity_vector
    source = ModelSource("urdf", str(path.resolve()), dirs, tuple(to_lock), gravity_of(model))
    return RobotModel(model, name=path.stem, ee_frame=ee_frame, friction=friction, source=source,
                      geometry_loader=geometry)


def from_urdf_string(
    urdf: str,
    *,
    name: str = "robot",
    gravity: Sequence[float] = (0.0, 0.0, -9.81),
    ee_frame: str | None = None,
    friction: ArrayLike | None = None,
) -> RobotModel:
    """Build a model from a URDF document held in a string (meshes are not resolved)."""
    if not isinstance(urdf, str):
        raise ModelError(f"urdf must be the URDF document as a string, got {type(urdf).__name__}")
    gravity_vector = check_gravity(gravity)
    model = build_from_xml(urdf, name)
    model.gravity.linear = gravity_vector

    def geometry() -> tuple[Any, Any]:
        geoms = []
        for kind in (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION):
            geom = pin.GeometryModel()
            pin.buildGeomFromUrdfString(model, urdf, kind, geom)
            geoms.append(geom)
        return geoms[0], geoms[1]

    source = ModelSource("urdf_string", name, gravity=gravity_of(model))
    return RobotModel(model, name=name, ee_frame=ee_frame, friction=friction, source=source,
                      geometry_loader=geometry)


def build_from_xml(text: str, where: str) -> pin.Model:
    """Vet a URDF document and parse it with Pinocchio; ``where`` names it in messages."""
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


def check_joint_names(model: pin.Model, names: Iterable[str]) -> None:
    """Raise :class:`LinkNotFound` for a name that is not a joint of ``model``."""
    valid = [str(n) for n in list(model.names)[1:]]
    for name in names:
        if name not in valid:
            raise LinkNotFound(f"no joint {name!r} to lock; valid joints: {', '.join(valid)}")


def lock_joints(model: pin.Model, geometries: list[Any], joint_names: list[str]):
    """Lock ``joint_names`` at the neutral position: ``(reduced model, reduced geometries)``."""
    ids = [model.getJointId(name) for name in joint_names]
    q_lock = pin.neutral(model)
    if geometries:
        reduced, reduced_geometries = pin.buildReducedModel(model, geometries, ids, q_lock)
        return reduced, list(reduced_geometries)
    return pin.buildReducedModel(model, ids, q_lock), []


def check_gravity(gravity: Sequence[float]) -> np.ndarray:
    """Gravity as 3 finite numbers [m/s^2], or :class:`ModelError`."""
    try:
        g = np.asarray(gravity, dtype=float)
    except (TypeError, ValueError) as error:
        raise ModelError(f"gravity must be 3 finite numbers [m/s^2], got {gravity!r}") from error
    if g.shape != (3,) or not np.all(np.isfinite(g)):
        raise ModelError(f"gravity must be 3 finite numbers [m/s^2], got {gravity!r}")
    return g
