"""Robots by name: fxtrbf's own (the paper's arm) and the arms of example-robot-data."""

from __future__ import annotations

from collections.abc import Iterable

import pinocchio as pin

from .errors import ModelError, RobotNotFound
from .loading import check_joint_names, lock_joints
from .model import ModelSource, RobotModel, gravity_of
from .paper_arm import paper_arm

#: Robots fxtrbf builds itself, beside those of example-robot-data.
OWN_ROBOTS = ("paper_arm", "paper_arm_paper_convention")

#: Substrings of joint names that mark a gripper, locked when a robot is loaded by name.
GRIPPER_JOINT_MARKERS = ("finger", "gripper")

#: End-effector frames tried in order when a robot is loaded by name.
END_EFFECTOR_FRAMES = ("tool0", "panda_hand_tcp", "link_eef", "ee_link")


def load(name: str, *, locked_joints: Iterable[str] | None = None) -> RobotModel:
    """Load a robot by name: ``paper_arm`` or any arm of example-robot-data (``ur5``, ...).

    Gripper and finger joints (names containing ``finger`` or ``gripper``) are locked at
    their neutral position with ``pinocchio.buildReducedModel`` unless ``locked_joints``
    names the joints to lock explicitly.

    Raises:
        RobotNotFound: The name is unknown; the message lists the valid names.
        ModelError: The robot is not a fixed-base serial arm of 1-DoF joints.
    """
    if name in OWN_ROBOTS:
        robot = paper_arm(convention="paper" if name.endswith("paper_convention") else "rigid")
        robot.source = ModelSource("name", name, gravity=robot.source.gravity)
        return robot
    import example_robot_data as erd

    if not isinstance(name, str) or name not in erd.ROBOTS:
        raise RobotNotFound(
            f"unknown robot {name!r}; valid names: {', '.join(OWN_ROBOTS + tuple(sorted(erd.ROBOTS)))}"
        )
    wrapper = erd.load(name)
    model = wrapper.model
    _check_fixed_base(model, name)
    to_lock = _joints_to_lock(model, locked_joints)
    visual, collision = wrapper.visual_model, wrapper.collision_model
    if to_lock:
        model, (visual, collision) = lock_joints(model, [visual, collision], to_lock)
    source = ModelSource("name", name, locked_joints=tuple(to_lock), gravity=gravity_of(model))
    return RobotModel(model, name=name, ee_frame=_default_ee_frame(model), source=source,
                      geometry_loader=lambda: (visual, collision))


def _check_fixed_base(model: pin.Model, name: str) -> None:
    if model.njoints > 1 and model.joints[1].shortname() in ("JointModelFreeFlyer", "JointModelPlanar"):
        raise ModelError(
            f"{name} has a floating base ({model.names[1]}); fxtrbf controls fixed-base arms"
        )


def _joints_to_lock(model: pin.Model, locked_joints: Iterable[str] | None) -> list[str]:
    if locked_joints is not None:
        names = list(locked_joints)
        check_joint_names(model, names)
        return names
    return [
        str(name)
        for name in list(model.names)[1:]
        if any(marker in str(name).lower() for marker in GRIPPER_JOINT_MARKERS)
    ]


def _default_ee_frame(model: pin.Model) -> str:
    for name in END_EFFECTOR_FRAMES:
        if model.existFrame(name):
            return name
    return model.frames[len(model.frames) - 1].name
