"""Any serial arm: FxTSMC-RBF (residual) on 6/7-DoF arms with an unknown payload, and bad input."""

import warnings

import numpy as np
import pytest

from fxtrbf import metrics
from fxtrbf.app.track import compare, metrics_table
from fxtrbf.control import build_controller
from fxtrbf.errors import InvalidParameter, LinkNotFound
from fxtrbf.robot.model import RobotModel
from fxtrbf.robot.perturb import payload_plant
from fxtrbf.sim.reference import ReferenceAdjusted, default_sinusoid
from fxtrbf.sim.simulator import simulate


@pytest.mark.parametrize("name", ["ur5", "panda", "z1"])
def test_rbf_beats_fxtsmc_under_an_unknown_payload(name):
    robot = RobotModel.load(name)
    plant, mass = payload_plant(robot, fraction=0.25)
    assert mass > 0
    results = compare(robot, plant, default_sinusoid(robot), controllers=("fxtsmc_rbf", "fxtsmc"),
                      duration=4.0)
    window = (1.0, 4.0)
    rbf, fxt = (metrics.rmse(results[k], window) for k in ("fxtsmc_rbf", "fxtsmc"))
    assert all("diverged" not in r.metadata for r in results.values())
    assert np.sqrt(np.mean(rbf**2)) < np.sqrt(np.mean(fxt**2))
    worst = {k: metrics.max_error(results[k], window).max() for k in results}
    assert worst["fxtsmc_rbf"] < 0.1 * worst["fxtsmc"]  # the network removes > 90 % of the error
    assert "fxtsmc_rbf (residual)" in metrics_table(results)


def test_default_sinusoid_respects_the_limits_and_says_when_it_shrinks(panda):
    times = np.linspace(0, 20, 2001)
    default_sinusoid(panda).check_limits(panda, times)
    with pytest.warns(ReferenceAdjusted, match="panda_joint"):
        big = default_sinusoid(panda, amplitude=3.0, frequency=2.0)
    big.check_limits(panda, times)


def test_reference_outside_the_limits_is_refused_by_simulate(ur5):
    from fxtrbf.sim.reference import JointSinusoid

    reference = JointSinusoid(ur5.neutral(), 7.0, 0.1)
    with pytest.raises(InvalidParameter, match="position limit"):
        simulate(ur5, build_controller("fxtsmc", ur5), reference, duration=5.0)


def test_a_plant_too_stiff_for_the_step_gets_its_substeps_or_is_refused_with_them():
    robot = RobotModel.load("xarm7")
    controller = build_controller("fxtsmc", robot)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        reference = default_sinusoid(robot)
    with pytest.raises(InvalidParameter, match=r"substeps >= 6"):
        simulate(robot, controller, reference, duration=0.1, substeps=1)
    picked = simulate(robot, controller, reference, duration=0.1)  # substeps unset: picked
    assert picked.metadata["substeps"] == 6 and "viscous friction" in picked.metadata["substeps_reason"]
    assert np.all(np.isfinite(picked.q))
    softer = robot.with_friction(np.full(robot.n, 0.01))
    result = simulate(softer, build_controller("fxtsmc", softer), reference, duration=0.5)
    assert np.abs(result.e).max() < 1e-3


def test_payload_on_a_missing_link(ur5):
    with pytest.raises(LinkNotFound, match="tool0"):
        payload_plant(ur5, mass=1.0, link="gripper")
