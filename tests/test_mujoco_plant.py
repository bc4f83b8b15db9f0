"""MuJoCo as a plant fxtrbf does not own: a URDF it compiles, franky-sim's FR3 MJCF, and bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco", reason="mujoco is not installed (extra 'mujoco')")

from fxtrbf import (  # noqa: E402
    FixedTimeSMC,
    FixedTimeSMCRBF,
    RobotModel,
    default_sinusoid,
    metrics,
    simulate,
)
from fxtrbf.app.cli import main  # noqa: E402
from fxtrbf.app.track import mujoco_plant  # noqa: E402
from fxtrbf.errors import InvalidParameter, ModelError  # noqa: E402
from fxtrbf.hardware.drive import drive  # noqa: E402
from fxtrbf.hardware.simulated import SimulatedRobot  # noqa: E402
from fxtrbf.sim.mujoco_plant import MujocoPlant  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def arm() -> RobotModel:
    return RobotModel.from_urdf(ROOT / "urdf" / "paper_arm.urdf", gravity=(0.0, -9.81, 0.0))


@pytest.fixture(scope="module")
def fr3():
    franky_sim = pytest.importorskip("franky_sim", reason="the FR3 MJCF comes with franky-sim")
    assets = Path(franky_sim.__file__).parent / "assets"
    nominal = RobotModel.from_urdf(assets / "fr3_clean.urdf", ee_frame="link8")
    return nominal, assets / "fr3.xml"


def test_a_rigid_urdf_in_mujoco_is_fxtrbfs_own_plant(arm):
    plant = MujocoPlant.from_urdf(arm)
    reference = default_sinusoid(arm)
    own = simulate(arm, FixedTimeSMC(arm), reference, duration=2.0, loop="python")
    theirs = simulate(plant, FixedTimeSMC(arm), reference, duration=2.0)
    assert theirs.metadata["loop"] == "python" and "MujocoPlant" in theirs.metadata["loop_fallback"]
    np.testing.assert_allclose(theirs.q, own.q, atol=1e-12)
    np.testing.assert_allclose(plant.gravity(arm.neutral()), arm.gravity(arm.neutral()), atol=1e-12)
    # the URDF's damping became MuJoCo's; no armature, no Coulomb friction
    train = plant.drive_train()
    np.testing.assert_allclose(train["damping"], arm.friction)
    assert not np.any(train["armature"]) and not np.any(train["frictionloss"])


def test_overrides_change_the_plant(arm):
    heavy = MujocoPlant.from_urdf(arm, armature=0.5, frictionloss=[1.0, 2.0])
    train = heavy.drive_train()
    np.testing.assert_allclose(train["armature"], [0.5, 0.5])
    np.testing.assert_allclose(train["frictionloss"], [1.0, 2.0])
    reference = default_sinusoid(arm)
    rigid = simulate(MujocoPlant.from_urdf(arm), FixedTimeSMC(arm), reference, duration=1.0)
    slowed = simulate(heavy, FixedTimeSMC(arm), reference, duration=1.0)
    assert np.abs(slowed.q - rigid.q).max() > 1e-4


def test_the_fr3_mjcf_with_its_hand_and_drive_train(fr3):
    nominal, mjcf = fr3
    plant = MujocoPlant.from_mjcf(mjcf, nominal)
    assert plant.joints == tuple(f"fr3_joint{i}" for i in range(1, 8))  # the fingers are welded
    train = plant.drive_train()
    np.testing.assert_allclose(train["armature"], [0.195] * 4 + [0.074] * 3)
    np.testing.assert_allclose(train["frictionloss"], [1.137] * 4 + [0.763, 0.44, 0.248])
    reference = default_sinusoid(nominal)
    knows, _ = mujoco_plant(f"mujoco:{mjcf}", nominal)
    informed = nominal.with_drive_train(armature=train["armature"], friction=train["damping"])
    with_train = simulate(knows, FixedTimeSMCRBF(informed), reference, duration=3.0)
    without = simulate(plant, FixedTimeSMCRBF(nominal), reference, duration=3.0)
    error_with = metrics.rmse(with_train, window=(1.0, 3.0)).max()
    error_without = metrics.rmse(without, window=(1.0, 3.0)).max()
    assert error_with < 5e-3
    assert error_without > 5 * error_with  # the armature the URDF leaves out is most of the error


def test_a_simulated_robot_on_mujoco_adds_gravity_like_a_franka(fr3):
    nominal, mjcf = fr3
    plant, informed = mujoco_plant(f"mujoco:{mjcf}", nominal)
    reference = default_sinusoid(nominal)
    robot = SimulatedRobot(plant, q0=reference.sample(0.0)[0], adds_gravity=True)
    result = drive(robot, FixedTimeSMCRBF(informed), reference, duration=2.0)
    assert [e["kind"] for e in result.metadata["safety"]["events"]] == ["finished"]
    assert metrics.rmse(result, window=(1.0, 2.0)).max() < 5e-3


def test_bad_plants_are_refused_with_the_reason(arm, fr3, tmp_path):
    nominal, mjcf = fr3
    with pytest.raises(ModelError, match="not found"):
        MujocoPlant.from_mjcf(tmp_path / "missing.xml", nominal)
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><body>")
    with pytest.raises(ModelError, match="broken.xml"):
        MujocoPlant.from_mjcf(broken, nominal)
    with pytest.raises(ModelError, match="controlled joints"):
        MujocoPlant.from_mjcf(mjcf, arm)  # 7 arm joints for a model of 2
    with pytest.raises(ModelError, match="no hinge or slide joint"):
        MujocoPlant.from_mjcf(mjcf, nominal, joints=[f"j{i}" for i in range(7)])
    with pytest.raises(InvalidParameter, match="armature"):
        MujocoPlant.from_urdf(arm, armature=-1.0)
    with pytest.raises(InvalidParameter, match="RobotModel"):
        MujocoPlant.from_mjcf(mjcf, "fr3")
    with pytest.raises(InvalidParameter, match="integrator"):
        MujocoPlant.from_urdf(arm, integrator="euler")
    with pytest.raises(InvalidParameter, match="--plant"):
        mujoco_plant("bullet", arm)
    with pytest.raises(InvalidParameter, match="URDF"):
        MujocoPlant.from_urdf(RobotModel.paper_arm())  # built in memory: no file to compile


def test_track_with_a_mujoco_plant(arm, capsys):
    status = main(["track", str(ROOT / "urdf" / "paper_arm.urdf"), "--gravity", "0", "-9.81", "0",
                   "--plant", "mujoco", "--duration", "1", "--controller", "fxtsmc_rbf", "ctc"])
    printed = capsys.readouterr().out
    assert status == 0 and "MuJoCo" in printed and "fxtsmc_rbf" in printed
    assert main(["track", "ur5", "--plant", "mujoco", "--payload", "1", "--duration", "1"]) == 2
