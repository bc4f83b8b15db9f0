"""Loading: continuous joints as revolute twins, arms as chains of bigger robots, names, checks."""

import warnings

import numpy as np
import pinocchio as pin
import pytest

from fxtrbf import FixedTimeSMCRBF, RobotModel, simulate
from fxtrbf.errors import LinkNotFound, ModelError
from fxtrbf.robot.loading import continuous_joints, revolute_twin
from fxtrbf.robot.paper_arm import paper_arm_urdf
from fxtrbf.sim.reference import QuinticMove


def _configuration(model, angles):
    """Pinocchio's q of a model with continuous joints, from one angle per joint."""
    q = np.zeros(model.nq)
    for j in range(1, model.njoints):
        joint = model.joints[j]
        angle = angles[joint.idx_v]
        q[joint.idx_q:joint.idx_q + joint.nq] = (np.cos(angle), np.sin(angle)) if joint.nq == 2 else angle
    return q


def test_the_revolute_twin_has_the_dynamics_of_pinocchios_own_model():
    import example_robot_data as erd

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        original = erd.load("kinova").model
    assert len(continuous_joints(original)) == 3 and original.nq == 9
    twin = revolute_twin(original)
    assert twin.nq == twin.nv == 6 and not continuous_joints(twin)
    data, twin_data = original.createData(), twin.createData()
    rng = np.random.default_rng(4)
    for _ in range(30):
        angles, v, a, tau = rng.uniform(-7, 7, 6), rng.normal(size=6), rng.normal(size=6), rng.normal(size=6)
        q = _configuration(original, angles)
        np.testing.assert_allclose(pin.rnea(twin, twin_data, angles, v, a),
                                   pin.rnea(original, data, q, v, a), rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(pin.aba(twin, twin_data, angles, v, tau),
                                   pin.aba(original, data, q, v, tau), rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(pin.crba(twin, twin_data, angles), pin.crba(original, data, q),
                                   rtol=1e-10, atol=1e-12)
        pin.framesForwardKinematics(twin, twin_data, angles)
        pin.framesForwardKinematics(original, data, q)
        for f in range(len(original.frames)):
            np.testing.assert_allclose(twin_data.oMf[f].translation, data.oMf[f].translation,
                                       atol=1e-12)


def test_a_continuous_joint_tracks_past_pi_with_unwrapped_angles(tmp_path):
    path = tmp_path / "continuous.urdf"
    path.write_text(paper_arm_urdf().replace('name="joint2" type="revolute"',
                                             'name="joint2" type="continuous"'))
    robot = RobotModel.from_urdf(path, gravity=(0.0, -9.81, 0.0), ee_frame="ee_link")
    assert robot.n == 2 and robot.upper_position_limit[1] == np.inf
    reference = QuinticMove([0.3, 2.9], [0.3, 4.0], 0.2, 1.5)  # joint 2 passes pi
    result = simulate(robot, FixedTimeSMCRBF(robot), reference, duration=2.0)
    assert result.q[-1, 1] > np.pi and np.abs(result.e).max() < 1e-3


def test_an_arm_of_a_humanoid_is_a_chain():
    with pytest.raises(ModelError, match="floating base.*candidate tips: .*arm_left_7_link"):
        RobotModel.load("talos")
    arm = RobotModel.load("talos", base="torso_2_link", tip="arm_left_7_link")
    assert arm.joint_names == [f"arm_left_{i}_joint" for i in range(1, 8)]
    assert arm.ee_frame == "arm_left_7_link"
    q = arm.neutral()
    assert np.all(np.isfinite(arm.gravity(q))) and np.linalg.eigvalsh(arm.mass(q)).min() > 0
    again = RobotModel.load("talos", locked_joints=arm.source.locked_joints)  # from a result file
    np.testing.assert_allclose(again.mass(q), arm.mass(q))


def test_a_tree_is_refused_until_a_chain_is_named():
    with pytest.raises(ModelError, match="tree.*candidate tips: head, left_wrist, right_wrist"):
        RobotModel.load("baxter")
    left = RobotModel.load("baxter", base="torso", tip="left_wrist")
    assert left.n == 7 and left.joint_names[0] == "left_s0"


@pytest.mark.parametrize("kwargs, error, match", [
    ({"base": "torso_2_link"}, ModelError, "give both base and tip"),
    ({"base": "torso_2_link", "tip": "no_such_link"}, LinkNotFound, "no link 'no_such_link'"),
    ({"base": "arm_left_7_link", "tip": "torso_2_link"}, ModelError, "is not below"),
])
def test_bad_chains_are_refused(kwargs, error, match):
    with pytest.raises(error, match=match):
        RobotModel.load("talos", **kwargs)


def test_ur3_is_a_ur3():
    ur3, ur5 = RobotModel.load("ur3"), RobotModel.load("ur5")
    assert ur3.pinocchio_model.inertias[1].mass == pytest.approx(2.0)
    assert ur5.pinocchio_model.inertias[1].mass == pytest.approx(3.7)


def test_a_robot_that_is_a_finger_keeps_its_joints():
    finger = RobotModel.load("finger_edu")
    assert finger.n == 3


def _write(tmp_path, text, name="arm.urdf"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_locked_mimic_joint_is_accepted(tmp_path):
    text = paper_arm_urdf().replace('<child link="link2"/>',
                                    '<child link="link2"/>\n    <mimic joint="joint1"/>')
    with pytest.raises(ModelError, match="mimics another joint"):
        RobotModel.from_urdf(_write(tmp_path, text))
    robot = RobotModel.from_urdf(_write(tmp_path, text), locked_joints=["joint2"])
    assert robot.joint_names == ["joint1"]


def test_a_joint_and_a_link_of_one_name_are_named(tmp_path):
    text = paper_arm_urdf().replace('name="joint2"', 'name="link2"')
    with pytest.raises(ModelError, match="'link2' names both a joint and a link"):
        RobotModel.from_urdf(_write(tmp_path, text))


def test_locking_every_joint_is_refused(tmp_path):
    with pytest.raises(ModelError, match="leaves no movable joint"):
        RobotModel.from_urdf(_write(tmp_path, paper_arm_urdf()), locked_joints=["joint1", "joint2"])


def test_a_file_that_is_not_utf8_is_refused(tmp_path):
    path = tmp_path / "latin1.urdf"
    path.write_bytes(paper_arm_urdf().replace("link1", "link\xe91").encode("latin-1"))
    with pytest.raises(ModelError, match="not UTF-8"):
        RobotModel.from_urdf(path)


def test_the_geometry_of_a_continuous_arm_draws_with_its_twin():
    """Playback poses the original meshes with the twin's kinematics (same joint indices)."""
    robot = RobotModel.load("kinova")
    visual, _ = robot.visual_and_collision_models()
    model = robot.pinocchio_model
    data, visual_data = model.createData(), pin.GeometryData(visual)
    q = robot.neutral() + 0.3
    pin.updateGeometryPlacements(model, data, visual, visual_data, q)
    assert len(visual.geometryObjects) > 0
    assert all(g.parentJoint < model.njoints for g in visual.geometryObjects)
    tip = visual_data.oMg[len(visual.geometryObjects) - 1].translation
    assert np.all(np.isfinite(tip)) and np.linalg.norm(tip) > 0.3  # posed out at the arm's reach
