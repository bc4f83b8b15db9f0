"""RobotModel: the paper's closed form, dynamics properties, and errors on bad input."""

from pathlib import Path

import numpy as np
import pytest
import yourdfpy

from fxtrbf.errors import InvalidState, LinkNotFound, ModelError, RobotNotFound
from fxtrbf.robot import closed_form
from fxtrbf.robot.model import RobotModel
from fxtrbf.robot.paper_arm import TwoLinkParameters, paper_arm_urdf, write_paper_arm_urdf

from .conftest import random_states

ROOT = Path(__file__).resolve().parents[1]
TABLE1 = TwoLinkParameters()


def test_committed_urdf_is_what_the_code_writes(tmp_path):
    written = write_paper_arm_urdf(tmp_path / "arm.urdf")
    assert (ROOT / "urdf" / "paper_arm.urdf").read_text() == written.read_text() == paper_arm_urdf()
    heavier = paper_arm_urdf(TwoLinkParameters(m2=10.0))
    assert '<mass value="10.0"/>' in heavier and heavier != paper_arm_urdf()


def test_committed_urdf_validates_with_yourdfpy():
    urdf = yourdfpy.URDF.load(str(ROOT / "urdf" / "paper_arm.urdf"))
    assert urdf.validate()
    assert urdf.actuated_joint_names == ["joint1", "joint2"]


def test_urdf_file_loads_like_the_named_robot():
    from_file = RobotModel.from_urdf(ROOT / "urdf" / "paper_arm.urdf", gravity=(0, -9.81, 0))
    by_name = RobotModel.load("paper_arm")
    q, v = np.array([0.3, -1.1]), np.array([0.5, 2.0])
    np.testing.assert_allclose(from_file.mass(q), by_name.mass(q), atol=1e-14)
    np.testing.assert_allclose(from_file.bias(q, v), by_name.bias(q, v), atol=1e-12)
    np.testing.assert_allclose(from_file.friction, [1 / 7, 1 / 7])


@pytest.mark.parametrize("convention", ["rigid", "paper"])
def test_pinocchio_equals_closed_form_at_1000_random_states(convention):
    robot = RobotModel.paper_arm(convention=convention)
    worst = np.zeros(3)
    for q, v, _ in random_states(robot, 1000, seed=1):
        m_error = np.abs(robot.mass(q) - closed_form.mass_matrix(TABLE1, q, convention)).max()
        g_error = np.abs(robot.gravity(q) - closed_form.gravity(TABLE1, q)).max()
        cv = robot.bias(q, v) - robot.gravity(q)
        c_error = np.abs(cv - closed_form.coriolis_force(TABLE1, q, v)).max()
        worst = np.maximum(worst, [m_error, g_error, c_error])
    assert np.all(worst < 1e-9), worst


def test_paper_equation_11_gives_the_right_c_qdot_including_friction():
    robot = RobotModel.paper_arm(convention="paper")
    for q, v, _ in random_states(robot, 200, seed=2):
        c11_v = closed_form.coriolis_matrix_paper(TABLE1, q, v) @ v
        pinocchio_cv = robot.bias(q, v) - robot.gravity(q) + robot.friction_torque(v)
        np.testing.assert_allclose(c11_v, pinocchio_cv, atol=1e-9)


def test_the_paper_disagrees_with_itself_where_docs_say():
    robot_paper = RobotModel.paper_arm(convention="paper")
    robot_rigid = RobotModel.paper_arm(convention="rigid")
    q, v, a = np.array([0.4, 0.9]), np.array([1.3, -0.7]), np.zeros(2)
    # (10) vs rigid body: +I2 in M11 and M12, nothing in M22.
    delta = robot_rigid.mass(q) - robot_paper.mass(q)
    np.testing.assert_allclose(delta, [[TABLE1.i2, TABLE1.i2], [TABLE1.i2, 0]], atol=1e-12)
    # (5) vs (11): (5) misses a2 qd1 qd2 sin q2 in tau1.
    a2 = TABLE1.m2 * TABLE1.l1 * TABLE1.r2
    eq5 = closed_form.torque_eq5_6(TABLE1, q, v, a)
    right = robot_paper.inverse_dynamics(q, v, a)
    np.testing.assert_allclose(right - eq5, [-a2 * v[0] * v[1] * np.sin(q[1]), 0], atol=1e-12)
    # (11) entries are not Pinocchio's Christoffel C (C is not unique), though C v agrees.
    c11 = closed_form.coriolis_matrix_paper(TABLE1, q, v) - np.diag(robot_paper.friction)
    assert np.abs(c11 - robot_paper.coriolis(q, v)).max() > 0.1


@pytest.mark.parametrize("name", ["paper_arm", "ur5", "panda"])
def test_dynamics_properties(name, request):
    robot = RobotModel.load(name)
    for q, v, a in random_states(robot, 20, seed=3):
        m = robot.mass(q)
        np.testing.assert_allclose(m, m.T, atol=1e-12)
        assert np.linalg.eigvalsh(m).min() > 0
        h = 1e-6
        m_dot = (robot.mass(q + h * v) - robot.mass(q - h * v)) / (2 * h)
        skew = m_dot - 2 * robot.coriolis(q, v)
        np.testing.assert_allclose(skew, -skew.T, atol=1e-6)
        tau = robot.inverse_dynamics(q, v, a)
        expected = m @ a + robot.bias(q, v) + robot.friction_torque(v)
        np.testing.assert_allclose(tau, expected, atol=1e-9)
        np.testing.assert_allclose(robot.forward_dynamics(q, v, tau), a, atol=1e-8)


def test_panda_fingers_are_locked(panda):
    assert panda.n == 7
    assert all("finger" not in name for name in panda.joint_names)


def test_limits_and_friction_come_from_the_urdf(panda, paper_arm):
    np.testing.assert_allclose(panda.effort_limit, [87, 87, 87, 87, 12, 12, 12])
    np.testing.assert_allclose(panda.friction, 0.003)
    np.testing.assert_allclose(paper_arm.effort_limit, TABLE1.effort_limit)
    np.testing.assert_allclose(paper_arm.gravity_vector, [0, -9.81, 0])


def test_friction_is_overridable_and_the_original_is_kept(paper_arm):
    other = paper_arm.with_friction([0.5, 0.25])
    np.testing.assert_allclose(other.friction_torque([2.0, 2.0]), [1.0, 0.5])
    np.testing.assert_allclose(paper_arm.friction, 1 / 7)


def test_end_effector_of_the_paper_arm(paper_arm):
    np.testing.assert_allclose(paper_arm.frame_position([0, 0]), [1.0, 0, 0], atol=1e-12)
    np.testing.assert_allclose(paper_arm.frame_position([np.pi / 2, 0]), [0, 1.0, 0], atol=1e-12)


# ------------------------------------------------------------------ bad input
def test_unknown_robot_lists_valid_names():
    with pytest.raises(RobotNotFound, match="ur5.*panda|panda.*ur5"):
        RobotModel.load("no_such_arm")


def test_missing_urdf(tmp_path):
    with pytest.raises(ModelError, match="not found"):
        RobotModel.from_urdf(tmp_path / "missing.urdf")


def test_malformed_urdf(tmp_path):
    path = tmp_path / "bad.urdf"
    path.write_text("<robot name='x'><link name='a'></robot>")
    with pytest.raises(ModelError, match="not valid XML"):
        RobotModel.from_urdf(path)


def _urdf_with_joint(tmp_path, kind):
    text = paper_arm_urdf().replace('name="joint2" type="revolute"', f'name="joint2" type="{kind}"')
    path = tmp_path / f"{kind}.urdf"
    path.write_text(text)
    return path


@pytest.mark.parametrize("kind", ["floating", "planar"])
def test_unsupported_joint_kinds(tmp_path, kind):
    with pytest.raises(ModelError, match=kind):
        RobotModel.from_urdf(_urdf_with_joint(tmp_path, kind))


def test_mimic_joint(tmp_path):
    text = paper_arm_urdf().replace(
        '<child link="link2"/>', '<child link="link2"/>\n    <mimic joint="joint1"/>'
    )
    assert "<mimic" in text
    path = tmp_path / "mimic.urdf"
    path.write_text(text)
    with pytest.raises(ModelError, match="mimic"):
        RobotModel.from_urdf(path)


def test_floating_base_robot_by_name():
    with pytest.raises(ModelError, match="floating base"):
        RobotModel.load("so100")


@pytest.mark.parametrize(
    "q, match",
    [([0.0], r"shape \(2,\)"), ([0.0, np.nan], "NaN"), ([0.0, np.inf], "NaN or inf"), ("ab", "numbers")],
)
def test_bad_state_vectors(paper_arm, q, match):
    with pytest.raises(InvalidState, match=match):
        paper_arm.mass(q)


def test_masses_are_the_mass_matrix_at_each_row():
    robot = RobotModel.load("ur5")
    qs = np.array([q for q, _, _ in random_states(robot, 5, seed=7)])
    masses = robot.masses(qs)
    assert masses.shape == (5, 6, 6)
    for q, mass in zip(qs, masses):
        assert np.array_equal(mass, robot.mass(q))


@pytest.mark.parametrize(
    "qs, match",
    [([[0.0]], r"shape \(2,\)"), ([[0.0, np.nan]], "NaN"), (np.zeros((3, 3)), r"\(N, 2\)"),
     ("ab", "vectors"), (np.array([["a", "b"]]), "real numbers")],
)
def test_bad_configurations_of_masses(paper_arm, qs, match):
    with pytest.raises(InvalidState, match=match):
        paper_arm.masses(qs)


def test_unknown_link_lists_valid_names(paper_arm):
    with pytest.raises(LinkNotFound, match="link1"):
        paper_arm.joint_id("link7")


def test_each_paper_arm_description_has_a_model_of_its_own():
    """The URDF is parsed once per process (``paper_arm._parsed``); no caller shares its model."""
    from fxtrbf.robot.paper_arm import paper_arm_description

    heavy = TwoLinkParameters(m2=12.0)
    first = paper_arm_description(heavy)
    first.model.inertias[2].mass = 99.0  # a caller changes its own copy
    second = paper_arm_description(heavy)
    assert second.model is not first.model
    assert second.model.inertias[2].mass == pytest.approx(12.0)
    assert paper_arm_description().model.inertias[2].mass == pytest.approx(9.0)  # Table 1
    paper = paper_arm_description(heavy, "paper")
    assert paper.name == "paper_arm[paper]"
    assert paper.model.armature[1] == pytest.approx(heavy.i2)
    assert paper_arm_description(heavy).model.armature[1] == 0.0


def test_paper_arm_parameters_from_numpy_build_the_same_arm():
    """numpy numbers are stored as floats (their repr in the URDF was not a number)."""
    params = TwoLinkParameters(m2=np.float64(13.0), effort_limit=(np.float64(300.0), 200))
    assert type(params.m2) is float and params.effort_limit == (300.0, 200.0)
    assert RobotModel.paper_arm(params).pinocchio_model.inertias[2].mass == pytest.approx(13.0)
    assert RobotModel.paper_arm(params).effort_limit[0] == 300.0


def test_paper_arm_refuses_parameters_of_another_type():
    from fxtrbf.errors import InvalidParameter
    from fxtrbf.robot.paper_arm import paper_arm_description

    with pytest.raises(InvalidParameter, match="params must be a TwoLinkParameters"):
        paper_arm_description({"m2": 3.0})


def test_a_copy_is_the_same_arm_and_an_edit_is_checked_again(paper_arm):
    copy, qs = paper_arm.copy(), np.array([[0.3, -0.5], [1.0, 0.2]])
    np.testing.assert_array_equal(copy.masses(qs), paper_arm.masses(qs))
    assert copy.pinocchio_model is not paper_arm.pinocchio_model

    def negative_mass(model):
        model.inertias[2].mass = -1.0

    with pytest.raises(ModelError, match="mass -1.0 kg"):  # the copy skips no check of an edit
        paper_arm.modified(negative_mass)

