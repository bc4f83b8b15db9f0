"""Robots by name: fxtrbf's own (the paper's arm) and the arms of example-robot-data."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable
from dataclasses import dataclass
from os.path import join
from typing import Any

import pinocchio as pin

from ..errors import ModelError, RobotNotFound
from .description import Description, ModelSource, gravity_of
from .loading import (
    GRIPPER_JOINT_MARKERS,
    chain_joints,
    check_names,
    finish,
    lock_joints,
    select_joints,
)
from .paper_arm import paper_arm_description

#: Robots fxtrbf builds itself, beside those of example-robot-data.
OWN_ROBOTS = ("paper_arm", "paper_arm_paper_convention")

#: End-effector frames tried in order when a robot is loaded by name.
END_EFFECTOR_FRAMES = ("tool0", "panda_hand_tcp", "link_eef", "ee_link")


def load(name: str, *, locked_joints: Iterable[str] | None = None, base: str | None = None,
         tip: str | None = None) -> Description:
    """Describe a robot by name: ``paper_arm`` or a robot of example-robot-data (``ur5``, ...).

    Gripper and finger joints (names containing ``finger`` or ``gripper``) are locked at
    their neutral position with ``pinocchio.buildReducedModel`` unless ``locked_joints``
    names the joints to lock explicitly. A robot that is not a fixed-base serial arm (a
    humanoid, a mobile manipulator, a two-armed robot) is controlled as a chain: ``base`` and
    ``tip`` name its first and last link, every other joint (the floating base included) is
    locked at its neutral position, and the end effector is ``tip``. Continuous joints become
    revolute joints with unwrapped angles (:func:`fxtrbf.robot.loading.revolute_twin`).

    Raises:
        RobotNotFound: The name is unknown; the message lists the valid names.
        ModelError: The robot is not a serial arm and no chain is named (the message lists
            candidate tips); example-robot-data loads another robot than the name says and the
            right one cannot be found.
    """
    if (base is None) != (tip is None):
        raise ModelError(f"{name}: give both base and tip (the two ends of the chain), or neither")
    if locked_joints is not None:
        locked_joints = check_names("locked_joints", locked_joints)
    if isinstance(name, str) and name in OWN_ROBOTS:
        if base is not None or tip is not None or locked_joints:
            raise ModelError(f"{name} is already a 2-joint arm: base, tip and locked_joints do "
                             "not apply")
        described = paper_arm_description(
            convention="paper" if name.endswith("paper_convention") else "rigid")
        return dataclasses.replace(described, source=ModelSource("name", name,
                                                                 gravity=gravity_of(described.model)))
    import example_robot_data as erd

    if not isinstance(name, str) or name not in erd.ROBOTS:
        raise RobotNotFound(
            f"unknown robot {name!r}; valid names: {', '.join(OWN_ROBOTS + tuple(sorted(erd.ROBOTS)))}"
        )
    loader = _loader_class(name)
    model = _kinematic_model(loader)
    where = f"{name} (example-robot-data)"
    if locked_joints is None:
        requested = [str(n) for n in list(model.names)[1:]
                     if any(marker in str(n).lower() for marker in GRIPPER_JOINT_MARKERS)]
        if len(requested) == model.njoints - 1:  # the robot is a gripper or a finger itself
            requested = []
        if tip is not None:  # a chain that ends in the gripper keeps its joints
            chain = {str(model.names[j]) for j in chain_joints(model, base or "", tip)} \
                if base is not None else set()
            requested = [n for n in requested if n not in chain]
    else:
        requested = list(locked_joints)
    to_lock = select_joints(model, where, base=base, tip=tip, locked_joints=requested)
    model, _ = finish(model, to_lock, where)
    source = ModelSource("name", name, locked_joints=tuple(to_lock), gravity=gravity_of(model))
    return Description(model, name=name, ee_frame=tip or _default_ee_frame(model), source=source,
                       geometry_loader=ExampleRobotGeometry(name, tuple(to_lock)))


def _loader_class(name: str) -> Any:
    """example-robot-data's loader class for ``name``, or the right one where its registry is wrong.

    Its registry maps ``ur3`` to the UR5 loader (a UR5 under the UR3's name). A loader whose
    class and URDF file both fail to mention the name is replaced by the loader class named
    after it, if there is one; otherwise the name is refused.
    """
    from example_robot_data import robots_loader

    cls = robots_loader.ROBOTS[name]
    key = name.replace("_", "").lower()
    if key in cls.__name__.lower() or name in cls.urdf_filename:
        return cls
    for candidate in vars(robots_loader).values():
        if (isinstance(candidate, type) and issubclass(candidate, robots_loader.RobotLoader)
                and candidate.__name__.lower() == f"{key}loader"):
            return candidate
    raise ModelError(f"example-robot-data's loader for {name!r} loads {cls.urdf_filename} "
                     f"({cls.__name__}), another robot; load the URDF you mean with from_urdf")


def _kinematic_model(loader: Any) -> pin.Model:
    """The Pinocchio model example-robot-data's ``loader`` builds, without its geometry.

    Instantiating a loader also loads every mesh (0.7 s for the UR5, 1 ms without), which only
    drawing needs; :class:`ExampleRobotGeometry` loads them when a replay asks. The model is
    the loader's: the same URDF, and the SRDF's rotor parameters where the loader reads them
    (Talos's arm). A floating-base robot, one described in SDF, and a loader that changes the
    model after building it are built by the loader itself (meshes included).
    """
    from example_robot_data.robots_loader import RobotLoader
    from example_robot_data.utils import getModelPath, readParamsFromSrdf

    if not loader.urdf_filename or loader.free_flyer or loader.__init__ is not RobotLoader.__init__:
        return loader().robot.model
    path = join(loader.path, loader.urdf_subpath, loader.urdf_filename)
    folder = loader.model_path or getModelPath(path)
    model = pin.buildModelFromUrdf(join(folder, path))
    if loader.srdf_filename and loader.has_rotor_parameters:
        readParamsFromSrdf(model, join(folder, loader.path, loader.srdf_subpath,
                                       loader.srdf_filename), False, True, loader.ref_posture)
    return model


@dataclass(frozen=True)
class ExampleRobotGeometry:
    """The visual and collision geometry of an example-robot-data arm, loaded when asked.

    Attributes:
        name: The robot's name in example-robot-data.
        locked_joints: The joints the model locked (the geometry is reduced alike).
    """

    name: str
    locked_joints: tuple[str, ...]

    def __call__(self) -> tuple[Any, Any]:
        """``(visual_model, collision_model)`` of the reduced model."""
        wrapper = _loader_class(self.name)().robot
        geometries = [wrapper.visual_model, wrapper.collision_model]
        if self.locked_joints:
            _, geometries = lock_joints(wrapper.model, geometries, list(self.locked_joints))
        return geometries[0], geometries[1]


#: Endings of frame names that mark an end effector, tried after :data:`END_EFFECTOR_FRAMES`.
END_EFFECTOR_SUFFIXES = ("end_effector", "_tcp", "_ee", "ee_link", "tool0")


def _default_ee_frame(model: pin.Model) -> str:
    for name in END_EFFECTOR_FRAMES:
        if model.existFrame(name):
            return name
    for suffix in END_EFFECTOR_SUFFIXES:
        for frame in model.frames:
            if frame.name.endswith(suffix) and frame.type == pin.FrameType.BODY:
                return frame.name
    return model.frames[len(model.frames) - 1].name
