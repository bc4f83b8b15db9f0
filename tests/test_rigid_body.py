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


#: A 3-joint planar arm on a tilted plane: the first placement is any rotation, the others turn
#: about the common axis and shift along it too; the bodies' centres of mass lie off the plane
#: and their inertias have products with the axis (none of which moves the joints).
PLANAR_URDF = """<robot name="tilted_planar">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0.2 0.03 0.07" rpy="0.2 0.1 0.4"/><mass value="1.5"/>
    <inertia ixx="0.03" ixy="0.002" ixz="0.004" iyy="0.05" iyz="0.003" izz="0.04"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.15 -0.02 -0.05"/><mass value="0.9"/>
    <inertia ixx="0.01" ixy="0.001" ixz="0.002" iyy="0.02" iyz="0.001" izz="0.015"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.1 0.01 0.02"/><mass value="0.4"/>
    <inertia ixx="0.002" ixy="0" ixz="0.0005" iyy="0.003" iyz="0" izz="0.0025"/></inertial></link>
  <link name="tip"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0.1 0 0.3" rpy="0.6 -0.4 0.9"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="3"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.4 0.05 0.1" rpy="0 0 0.7"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="100" velocity="3"/></joint>
  <joint name="j3" type="revolute"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.3 -0.1 -0.08" rpy="0 0 -1.2"/><axis xyz="0 0 1"/>
    <limit lower="-3" upper="3" effort="50" velocity="3"/></joint>
  <joint name="tip_joint" type="fixed"><parent link="l3"/><child link="tip"/>
    <origin xyz="0.2 0 0"/></joint>
</robot>"""


def load(name):
    if name == "mixed":
        return RobotModel.from_urdf_string(MIXED_URDF, name="mixed", ee_frame="tip")
    if name == "tilted_planar":
        return RobotModel.from_urdf_string(PLANAR_URDF, name="tilted_planar", ee_frame="tip")
    return RobotModel.load(name)


def with_armature(robot, armature):
    def edit(model):
        model.armature = np.asarray(armature, dtype=float)

    return robot.modified(edit, name=f"{robot.name}+armature")


def relative(x, reference):
    return np.max(np.abs(x - reference)) / max(1.0, np.max(np.abs(reference)))


@pytest.fixture(scope="module", params=ARMS + ["mixed", "tilted_planar"])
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


def test_a_frame_path_on_arrays_exported_already_is_the_same(arm):
    """The simulator hands frame_path the arrays its loop exported: of the same kinematics."""
    qs = np.array([q for q, _, _ in random_states(arm, 20, seed=4)])
    heavier = scale_link_mass(arm, arm.link_names[-1], 1.5)  # a mass change moves no frame
    np.testing.assert_array_equal(
        rigid_body.frame_path(arm, qs, bodies=rigid_body.body_arrays(heavier)),
        rigid_body.frame_path(arm, qs))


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


@pytest.mark.parametrize("name, planar", [("paper_arm", True), ("paper_arm_paper_convention", True),
                                          ("tilted_planar", True), ("ur5", False),
                                          ("panda", False), ("mixed", False)])
def test_arms_with_parallel_revolute_axes_take_the_planar_algorithms(name, planar):
    links = rigid_body.body_arrays(load(name)).links
    assert np.all(links[:, rigid_body.CHAIN] == (rigid_body.PLANAR if planar else rigid_body.SPATIAL))


@pytest.mark.parametrize("name", ["paper_arm", "tilted_planar"])
def test_the_planar_algorithms_equal_the_spatial_ones(name):
    """The same numbers as the spatial algorithms on the same arm, mass factors included."""
    robot = with_armature(load(name), np.linspace(0.01, 0.03, load(name).n))
    planar = rigid_body.body_arrays(robot)
    links = planar.links.copy()
    links[:, rigid_body.CHAIN] = rigid_body.SPATIAL
    spatial = planar._replace(links=links)
    work = rigid_body.workspace(robot.n)
    scale = np.linspace(0.7, 1.4, robot.n)
    for q, v, a in random_states(robot, 10, seed=5):
        answers = []
        for bodies in (planar, spatial):
            tau, mass, acceleration = np.empty(robot.n), np.empty((robot.n, robot.n)), np.empty(robot.n)
            rigid_body.rnea(bodies, scale, q, v, a, work, tau)
            rigid_body.mass_matrix(bodies, scale, q, work, mass)
            rigid_body.forward_dynamics(bodies, scale, q, v, tau + 1.0, work, acceleration)
            answers.append((tau, mass, acceleration))
        for mine, theirs in zip(*answers):
            assert relative(mine, theirs) < 1e-12


def _tree(parents, first_turn):
    """A Pinocchio model of revolute-z joints with the given parents (-1: on the base)."""
    rng = np.random.default_rng(7)
    model = pin.Model()
    ids = [0]
    for k, parent in enumerate(parents):
        turn = first_turn if k == 0 else pin.rpy.rpyToMatrix(0.0, 0.0, 0.4 * k - 0.5)
        placement = pin.SE3(turn, rng.normal(size=3) * 0.3)
        joint = model.addJoint(ids[parent + 1], pin.JointModelRZ(), placement, f"j{k}")
        spread = rng.normal(size=(3, 3)) * 0.05
        model.appendBodyToJoint(joint, pin.Inertia(1.0 + k, rng.normal(size=3) * 0.1,
                                                   spread @ spread.T + 0.01 * np.eye(3)),
                                pin.SE3.Identity())
        model.addFrame(pin.Frame(f"b{k}", joint, 0, pin.SE3.Identity(), pin.FrameType.BODY))
        ids.append(joint)
    model.gravity.linear = np.array([0.0, -9.81, 0.0])
    return RobotModel(model, name="tree")


@pytest.mark.parametrize("parents, planar", [([-1, 0, 0], True), ([-1, 0, 1, 0], True),
                                             ([-1, -1], False), ([-1, 0, -1], False)])
@pytest.mark.parametrize("first_turn", [np.eye(3), pin.rpy.rpyToMatrix(0.6, -0.4, 0.9)])
def test_trees_and_arms_of_several_roots_match_pinocchio(parents, planar, first_turn):
    # a second joint on the base is placed relative to the base, not to the first joint: such an
    # arm takes the spatial algorithms; and on a tree the pairs of M on different branches are
    # zero however the workspace was left (it holds the last Cholesky factor)
    robot = _tree(parents, first_turn)
    bodies, work, n = rigid_body.body_arrays(robot), rigid_body.workspace(len(parents)), len(parents)
    assert np.all(bodies.links[:, rigid_body.CHAIN]
                  == (rigid_body.PLANAR if planar else rigid_body.SPATIAL))
    model, data = robot.pinocchio_model, robot.pinocchio_model.createData()
    for q, v, a in random_states(robot, 5, seed=6):  # one workspace for every call
        tau, acceleration = np.empty(n), np.empty(n)
        rigid_body.rnea(bodies, np.ones(n), q, v, a, work, tau)
        assert relative(tau, pin.rnea(model, data, q, v, a)) < 1e-10
        assert rigid_body.forward_dynamics(bodies, np.ones(n), q, v, tau, work, acceleration)
        assert relative(acceleration, a) < 1e-9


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


#: The mass matrix of the paper's arm at one state, from the fxtrbf on ``sys.path[0]``.
_MASS = """
import sys
sys.path.insert(0, sys.argv[1])
import numpy as np
from fxtrbf.robot import rigid_body
from fxtrbf.robot.model import RobotModel
robot = RobotModel.paper_arm()
mass = np.empty((2, 2))
rigid_body.mass_matrix(rigid_body.body_arrays(robot), np.ones(2), np.array([0.3, 0.7]),
                       rigid_body.workspace(2), mass)
print(repr(float(mass[0, 0])), rigid_body.mass_matrix.stats.cache_hits.total() > 0)
"""


def test_a_cached_kernel_sees_a_change_in_the_kernels_it_inlines(tmp_path):
    # numba keys a kernel's cache on its own file: a change in planar.py (inlined into
    # rigid_body.mass_matrix) or body_columns.py (constants compiled in) left the stale machine
    # code in use until jit added the digest of every module a kernel can reach to the key
    import shutil

    import fxtrbf

    source = tmp_path / "src"
    shutil.copytree(os.path.dirname(fxtrbf.__file__), source / "fxtrbf",
                    ignore=shutil.ignore_patterns("__pycache__"))
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "FXTRBF_DISABLE_JIT": "0"}

    def mass():
        run = subprocess.run([sys.executable, "-c", _MASS, str(source)], env=env,
                             capture_output=True, text=True, timeout=600)
        assert run.returncode == 0, run.stderr[-3000:]
        value, from_cache = run.stdout.split()
        return float(value), from_cache == "True"

    first, _ = mass()
    again, from_cache = mass()
    assert from_cache and again == first
    # a module without kernels whose constants the kernels compile in is in the key too
    columns = source / "fxtrbf" / "robot" / "body_columns.py"
    columns.write_text(columns.read_text() + "# changed\n")
    again, from_cache = mass()
    assert not from_cache and again == first
    planar = source / "fxtrbf" / "robot" / "planar.py"
    text = planar.read_text()
    assert "+ 2.0 * (px * rx + py * ry)" in text
    planar.write_text(text.replace("+ 2.0 * (px * rx + py * ry)", "+ 3.0 * (px * rx + py * ry)"))
    changed, from_cache = mass()
    assert not from_cache
    assert changed != first
