"""The catalogue builds example-robot-data's models without their meshes, and loads the meshes
only when a replay asks (robot/catalogue.py)."""

import numpy as np
import pinocchio as pin
import pytest

from fxtrbf import RobotModel
from fxtrbf.robot.catalogue import ExampleRobotGeometry, _kinematic_model, _loader_class

ARMS = ["ur5", "ur3", "panda", "kinova", "xarm7", "z1", "talos_arm", "talos", "solo12"]


@pytest.mark.parametrize("name", ARMS)
def test_the_model_without_meshes_is_the_loaders_model(name):
    loader = _loader_class(name)
    ours, theirs = _kinematic_model(loader), loader().robot.model
    assert ours.names.tolist() == theirs.names.tolist()
    assert [f.name for f in ours.frames] == [f.name for f in theirs.frames]
    for a, b in zip(ours.inertias, theirs.inertias):
        np.testing.assert_array_equal(a.toDynamicParameters(), b.toDynamicParameters())
    for a, b in zip(ours.jointPlacements, theirs.jointPlacements):
        np.testing.assert_array_equal(a.homogeneous, b.homogeneous)
    for field in ("lowerPositionLimit", "upperPositionLimit", "velocityLimit", "effortLimit",
                  "damping", "armature", "rotorInertia", "rotorGearRatio"):
        np.testing.assert_array_equal(getattr(ours, field), getattr(theirs, field), err_msg=field)
    q = pin.randomConfiguration(theirs)
    v = np.random.default_rng(0).normal(size=theirs.nv)
    np.testing.assert_array_equal(pin.rnea(ours, ours.createData(), q, v, v),
                                  pin.rnea(theirs, theirs.createData(), q, v, v))


def test_a_loaded_arm_loads_its_meshes_when_a_replay_asks():
    robot = RobotModel.load("panda")  # its fingers are locked: the geometry is reduced alike
    assert robot._geometry.visual is None  # nothing drawn yet, nothing loaded
    visual, collision = robot.visual_and_collision_models()
    assert visual.ngeoms > 0 and collision.ngeoms > 0
    assert {g.parentJoint for g in visual.geometryObjects} <= set(range(robot.n + 1))
    direct = ExampleRobotGeometry("panda", robot.source.locked_joints)()[0]
    assert [g.name for g in direct.geometryObjects] == [g.name for g in visual.geometryObjects]
