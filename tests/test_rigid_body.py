"""The compiled rigid-body algorithms against Pinocchio, on every arm fxtrbf supports."""

import os
import subprocess
import sys

import numpy as np
import pinocchio as pin
import pytest

from fxtrbf.robot import rigid_body
from fxtrbf.robot.model import RobotModel
from fxtrbf.robot.perturb import scale_link_mass

from .conftest import random_states

#: The arms of docs/arms.md: the paper's (both conventions), UR3/5/10, Panda, Z1, Kinova, xArm7.
ARMS = ["paper_arm", "paper_arm_paper_convention", "ur3", "ur5", "ur10", "panda", "z1",
        "kinova", "xarm7"]

#: A 3-joint arm with a prismatic joint and a revolute joint on a tilted axis (no arm of
#: example-robot-data has them), and offsets and rotations in every placement.
MIXED_URDF = """<robot name="mixed">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.1 0.02 0.3" rpy="0.1 0.2 0.3"/><mass value="2.0"/>
    <inertia ixx="0.05" ixy="0.001" ixz="0.002" iyy="0.04" iyz="0.003" izz="0.03"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.0 0.1 0.05"/><mass value="1.2"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.015"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.05 0 0.1" rpy="0.3 0 0"/><mass value="0.7"/>
    <inertia ixx="0.004" ixy="0.0002" ixz="0" iyy="0.005" iyz="0" izz="0.003"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.2" rpy="0 0 0.4"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="3"/></joint>
  <joint name="j2" type="prismatic"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.2 0 0.4" rpy="0.5 0 0"/><axis xyz="0 0.6 0.8"/>
    <limit lower="-0.5" upper="0.5" effort="100" velocity="1"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0 0.3 0" rpy="0 0.7 0"/><axis xyz="0.48 0.6 0.64"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="l3"/><child link="tip"/>
    <origin xyz="0.1 0.2 0.3" rpy="0.1 0.2 0.3"/></joint>
</robot>"""


def load(name):
    if name == "mixed":
        return RobotModel.from_urdf_string(MIXED_URDF, name="mixed", ee_frame="tip")
    return RobotModel.load(name)


def with_armature(robot, armature):
    def edit(model):
        model.armature = np.asarray(armature, dtype=float)

    return robot.modified(edit, name=f"{robot.name}+armature")


def relative(x, reference):
    return np.max(np.abs(x - reference)) / max(1.0, np.max(np.abs(reference)))


@pytest.fixture(scope="module", params=ARMS + ["mixed"])
def arm(request):
    return load(request.param)


def test_rnea_mass_matrix_and_forward_dynamics_match_pinocchio(arm):
    bodies, work, ones = rigid_body.body_arrays(arm), rigid_body.workspace(arm.n), np.ones(arm.n)
    model = arm.pinocchio_model
    data = model.createData()
    for q, v, a in random_states(arm, 10, seed=1):
        tau = np.empty(arm.n)
        rigid_body.rnea(bodies, ones, q, v, a, work, tau)
        assert relative(tau, pin.rnea(model, data, q, v, a)) < 1e-10
        mass = np.empty((arm.n, arm.n))
        rigid_body.mass_matrix(bodies, ones, q, work, mass)
        expected = pin.crba(model, data, q)
        expected = np.triu(expected) + np.triu(expected, 1).T
        assert relative(mass, expected) < 1e-10
        acceleration = np.empty(arm.n)
        assert rigid_body.forward_dynamics(bodies, ones, q, v, tau + 1.0, work, acceleration)
        assert relative(acceleration, pin.aba(model, data, q, v, tau + 1.0)) < 1e-10


def test_frame_path_matches_pinocchio(arm):
    qs = np.array([q for q, _, _ in random_states(arm, 20, seed=2)])
    for frame in {arm.ee_frame, arm.pinocchio_model.frames[1].name}:
        assert relative(rigid_body.frame_path(arm, qs, frame), arm.frame_path(qs, frame)) < 1e-10


@pytest.mark.parametrize("name", ["ur5", "mixed"])
def test_armature_enters_like_pinocchio(name):
    robot = with_armature(load(name), np.linspace(0.1, 0.5, load(name).n))
    bodies, work, ones = rigid_body.body_arrays(robot), rigid_body.workspace(robot.n), np.ones(robot.n)
    model, data = robot.pinocchio_model, robot.pinocchio_model.createData()
    for q, v, a in random_states(robot, 5, seed=3):
        tau, acceleration = np.empty(robot.n), np.empty(robot.n)
        rigid_body.rnea(bodies, ones, q, v, a, work, tau)
        assert relative(tau, pin.rnea(model, data, q, v, a)) < 1e-10
        rigid_body.forward_dynamics(bodies, ones, q, v, tau, work, acceleration)
        assert relative(acceleration, a) < 1e-9


@pytest.mark.parametrize("name", ["paper_arm", "panda"])
def test_mass_scale_is_scale_link_mass(name):
    robot = load(name)
    link = robot.link_names[-1] if name == "paper_arm" else "panda_link5"
    body = robot.joint_id(link) - 1
    scaled = scale_link_mass(robot, link, 1.37)
    bodies, work = rigid_body.body_arrays(robot), rigid_body.workspace(robot.n)
    scale = np.ones(robot.n)
    scale[body] = 1.37
    model, data = scaled.pinocchio_model, scaled.pinocchio_model.createData()
    for q, v, a in random_states(robot, 5, seed=4):
        tau = np.empty(robot.n)
        rigid_body.rnea(bodies, scale, q, v, a, work, tau)
        assert relative(tau, pin.rnea(model, data, q, v, a)) < 1e-10
        # and it changes the answer: the test would catch a scale that is ignored
        rigid_body.rnea(bodies, np.ones(robot.n), q, v, a, work, tau)
        assert relative(tau, pin.rnea(model, data, q, v, a)) > 1e-6


def test_a_singular_mass_matrix_gives_nan_not_garbage():
    matrix, rhs = np.array([[1.0, 2.0], [2.0, 4.0]]), np.ones(2)
    assert not rigid_body.cholesky_solve(matrix, rhs)
    assert np.all(np.isnan(rhs))


def test_models_without_a_compiled_form_are_named():
    model = pin.buildSampleModelHumanoidRandom()  # a free-flyer base and spherical joints
    robot = type("Fake", (), {"pinocchio_model": model, "name": "humanoid"})()
    with pytest.raises(rigid_body.UnsupportedModel, match="humanoid"):
        rigid_body.body_arrays(robot)


#: The other arms of the survey (examples/survey_arms.py): grippers, limited variants, 2- and
#: 3-joint arms, and the arms of humanoids and mobile manipulators as base/tip chains.
SURVEY_ARMS = [("ur3_gripper", None, None), ("ur5_limited", None, None), ("ur10_limited", None, None),
               ("bravo7_no_ee", None, None), ("bravo7_gripper", None, None),
               ("finger_edu", None, None), ("asr_twodof", None, None),
               ("double_pendulum", None, None), ("double_pendulum_continuous", None, None),
               ("so101", "base_link", "gripper_link"), ("talos", "torso_2_link", "arm_left_7_link"),
               ("tiago", "torso_lift_link", "arm_7_link"), ("baxter", "torso", "left_wrist"),
               ("b1_z1", "base", "link06"), ("anymal_kinova", "base", "j2s6s200_link_6")]


@pytest.mark.parametrize(("name", "base", "tip"), SURVEY_ARMS)
def test_every_arm_of_the_survey_matches_pinocchio(name, base, tip):
    robot = RobotModel.load(name, base=base, tip=tip)
    bodies, work, ones = rigid_body.body_arrays(robot), rigid_body.workspace(robot.n), np.ones(robot.n)
    model, data = robot.pinocchio_model, robot.pinocchio_model.createData()
    for q, v, a in random_states(robot, 3, seed=5):
        tau, mass, acceleration = np.empty(robot.n), np.empty((robot.n, robot.n)), np.empty(robot.n)
        rigid_body.rnea(bodies, ones, q, v, a, work, tau)
        assert relative(tau, pin.rnea(model, data, q, v, a)) < 1e-10
        rigid_body.mass_matrix(bodies, ones, q, work, mass)
        expected = pin.crba(model, data, q)
        assert relative(mass, np.triu(expected) + np.triu(expected, 1).T) < 1e-10
        rigid_body.forward_dynamics(bodies, ones, q, v, tau, work, acceleration)
        assert relative(acceleration, pin.aba(model, data, q, v, tau)) < 1e-10


#: Prints a digest of rnea, mass_matrix and forward_dynamics on UR5 and the mixed arm at seeded
#: states, and whether the kernels came from numba's cache.
_DIGEST = """
import hashlib, sys, numpy as np
sys.path.insert(0, ".")
from tests.test_rigid_body import load
from fxtrbf.robot import rigid_body as rb
digest = hashlib.sha256()
for name in ("ur5", "mixed"):
    arm = load(name)
    bodies, work, ones = rb.body_arrays(arm), rb.workspace(arm.n), np.ones(arm.n)
    rng = np.random.default_rng(3)
    for _ in range(50):
        q, v, a = (rng.uniform(-1, 1, arm.n) for _ in range(3))
        out, mass = np.empty(arm.n), np.empty((arm.n, arm.n))
        rb.rnea(bodies, ones, q, v, a, work, out)
        digest.update(out.tobytes())
        rb.mass_matrix(bodies, ones, q, work, mass)
        digest.update(mass.tobytes())
        rb.forward_dynamics(bodies, ones, q, v, a, work, out)
        digest.update(out.tobytes())
hits = sum(sum(k.stats.cache_hits.values()) for k in (rb.rnea, rb.mass_matrix, rb.forward_dynamics))
print(digest.hexdigest(), hits > 0)
"""


def test_a_fresh_compile_and_the_cache_give_the_same_numbers(tmp_path):
    # numba compiles in the first process and loads that code in the next: with fastmath the two
    # differed in the last bit, so a campaign's numbers depended on which worker had compiled
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "FXTRBF_DISABLE_JIT": "0"}

    def digest():
        run = subprocess.run([sys.executable, "-c", _DIGEST], cwd=os.path.dirname(os.path.dirname(
            __file__)), env=env, capture_output=True, text=True, timeout=600)
        assert run.returncode == 0, run.stderr[-3000:]
        value, from_cache = run.stdout.split()
        return value, from_cache == "True"

    fresh, fresh_from_cache = digest()
    cached, cached_from_cache = digest()
    assert not fresh_from_cache and cached_from_cache
    assert fresh == cached
