"""Perturbed and time-varying plants do what they say and never touch the original."""

import numpy as np
import pytest

from fxtrbf import RobotModel
from fxtrbf.errors import InvalidParameter, LinkNotFound
from fxtrbf.robot import closed_form
from fxtrbf.robot.paper_arm import TwoLinkParameters
from fxtrbf.robot.perturb import (
    LinearRamp,
    TimeVaryingMass,
    add_payload,
    scale_link_length,
    scale_link_mass,
    scale_link_masses,
)

Q = np.array([0.3, 0.8])
V = np.array([0.7, -1.2])


def test_mass_scale_scales_gravity_like_the_closed_form(paper_arm):
    before = paper_arm.gravity(Q).copy()
    heavier = scale_link_mass(paper_arm, "link2", 1.1)
    expected = closed_form.gravity(TwoLinkParameters(m2=9.0 * 1.1), Q)
    np.testing.assert_allclose(heavier.gravity(Q), expected, atol=1e-12)
    np.testing.assert_allclose(paper_arm.gravity(Q), before, atol=0)


def test_mass_scale_of_both_links_scales_gravity_exactly(paper_arm):
    plant = scale_link_mass(scale_link_mass(paper_arm, "link1", 0.9), "link2", 0.9)
    np.testing.assert_allclose(plant.gravity(Q), 0.9 * paper_arm.gravity(Q), atol=1e-12)


def test_scaling_several_masses_at_once_is_scaling_them_in_turn():
    robot = RobotModel.load("ur5")
    factors = {"shoulder_link": 1.2, "forearm_link": 0.85, "wrist_3_link": 1.1}
    chained = robot
    for link, factor in factors.items():
        chained = scale_link_mass(chained, link, factor)
    together = scale_link_masses(robot, factors)
    assert together.name == chained.name
    q = np.linspace(-1.0, 1.0, robot.n)
    assert np.array_equal(together.mass(q), chained.mass(q))
    assert np.array_equal(together.gravity(q), chained.gravity(q))
    assert not np.array_equal(together.mass(q), robot.mass(q))  # it did scale


@pytest.mark.parametrize("factors, error, match", [
    ([("shoulder_link", 1.2)], InvalidParameter, "map link names"),
    ({"shoulder_link": 0.0}, InvalidParameter, "mass factor"),
    ({"shoulder_link": float("nan")}, InvalidParameter, "mass factor"),
    ({"no_such_link": 1.2}, LinkNotFound, "shoulder_link"),
])
def test_bad_mass_factors_are_named(factors, error, match):
    with pytest.raises(error, match=match):
        scale_link_masses(RobotModel.load("ur5"), factors)


def test_length_scale_equals_the_closed_form_with_scaled_geometry(paper_arm):
    plant = scale_link_length(paper_arm, "link1", 1.1)
    p = TwoLinkParameters(l1=0.55, r1=0.275, i1=0.313 * 1.21)
    rigid = closed_form.mass_matrix(p, Q, "rigid")
    np.testing.assert_allclose(plant.mass(Q), rigid, atol=1e-12)
    np.testing.assert_allclose(plant.gravity(Q), closed_form.gravity(p, Q), atol=1e-12)
    cv = plant.bias(Q, V) - plant.gravity(Q)
    np.testing.assert_allclose(cv, closed_form.coriolis_force(p, Q, V), atol=1e-12)
    # the tool frame of link 2 is untouched, link 1 is longer
    np.testing.assert_allclose(plant.frame_position([0, 0]), [1.05, 0, 0], atol=1e-12)
    np.testing.assert_allclose(paper_arm.frame_position([0, 0]), [1.0, 0, 0], atol=1e-12)


def test_length_scale_of_the_last_link_moves_the_tool_frame(paper_arm):
    plant = scale_link_length(paper_arm, "link2", 0.9)
    np.testing.assert_allclose(plant.frame_position([0, 0]), [0.95, 0, 0], atol=1e-12)


def test_payload_changes_gravity_by_m_g_lever_arm(paper_arm):
    mass, com = 2.0, np.array([0.5, 0.0, 0.0])  # at the tool point of link 2
    plant = add_payload(paper_arm, "link2", mass, com)
    delta = plant.gravity(Q) - paper_arm.gravity(Q)
    tip_x = np.array([0.5 * np.cos(Q[0]) + 0.5 * np.cos(Q.sum()), 0.5 * np.cos(Q.sum())])
    np.testing.assert_allclose(delta, mass * 9.81 * tip_x, atol=1e-12)


def test_payload_on_a_frame_uses_that_frame(paper_arm):
    on_frame = add_payload(paper_arm, "ee_link", 2.0)
    on_link = add_payload(paper_arm, "link2", 2.0, (0.5, 0, 0))
    np.testing.assert_allclose(on_frame.mass(Q), on_link.mass(Q), atol=1e-12)


def test_payload_on_ur5_tool(ur5):
    plant = add_payload(ur5, "tool0", 2.0, (0, 0, 0.05))
    assert np.abs(plant.gravity(ur5.neutral()) - ur5.gravity(ur5.neutral())).max() > 1.0


def test_time_varying_mass_follows_the_ramp(paper_arm):
    ramp = LinearRamp(1.055, 1.11, 0.0, 25.0)
    plant = TimeVaryingMass(paper_arm, "link2", ramp)
    for t, factor in [(0.0, 1.055), (12.5, 1.0825), (25.0, 1.11), (30.0, 1.11)]:
        expected = closed_form.gravity(TwoLinkParameters(m2=9.0 * factor), Q)
        np.testing.assert_allclose(plant.at(t).gravity(Q), expected, atol=1e-12)
    np.testing.assert_allclose(
        paper_arm.gravity(Q), closed_form.gravity(TwoLinkParameters(), Q), atol=1e-12
    )
    assert plant.n == 2 and plant.joint_names == ["joint1", "joint2"]


def test_paper_convention_is_kept_by_perturbations():
    robot = RobotModel.paper_arm(convention="paper")
    plant = scale_link_mass(robot, "link1", 1.0)
    np.testing.assert_allclose(plant.mass(Q), robot.mass(Q), atol=1e-14)


@pytest.mark.parametrize("factor", [-0.1, 0.0, float("nan")])
def test_bad_mass_scale(paper_arm, factor):
    with pytest.raises(InvalidParameter, match="mass factor"):
        scale_link_mass(paper_arm, "link2", factor)


def test_bad_payload(paper_arm):
    with pytest.raises(InvalidParameter, match="payload mass"):
        add_payload(paper_arm, "link2", -1.0)
    with pytest.raises(LinkNotFound, match="valid links"):
        add_payload(paper_arm, "gripper", 1.0)


def test_a_copy_of_a_plant_edited_in_place_is_checked(paper_arm):
    """TimeVaryingMass edits its model in place: a copy of it is checked like a new model."""
    from fxtrbf.errors import ModelError

    plant = TimeVaryingMass(paper_arm, "link2", lambda t: 5e5)
    with pytest.raises(ModelError, match="beyond any arm"):
        plant.at(1.0).copy()
    assert TimeVaryingMass(paper_arm, "link2", lambda t: 1.5).at(1.0).copy().n == 2


def test_the_unscaled_plant_is_the_model_at_factor_one_whatever_time_it_was_set_to(monkeypatch):
    from fxtrbf.robot import model
    from fxtrbf.robot.perturb import LinearRamp, TimeVaryingMass

    robot = RobotModel.paper_arm()
    plant = TimeVaryingMass(robot, "link2", LinearRamp(2.0, 3.0, 0.0, 1.0))
    q, v = np.array([0.4, -0.9]), np.array([0.3, 0.1])
    plant.at(0.7)  # the private model now carries 2.7 x the link's mass
    checks = []
    monkeypatch.setattr(model, "check_physics",
                        lambda *a, **k: checks.append(a))  # a copy of a checked model: none
    unscaled = plant.unscaled()
    assert np.array_equal(unscaled.mass(q), robot.mass(q))
    assert np.array_equal(unscaled.bias(q, v), robot.bias(q, v)) and unscaled is not robot
    assert not np.allclose(plant.at(0.7).mass(q), robot.mass(q))
    assert not checks
