"""End to end on libfranka's protocol: franky-control (the client) against franky-sim (a MuJoCo FR3).

The simulator runs as its own process on 127.0.0.1 (port 1337), started here and stopped by its
PID; nothing is mocked. These tests take the port: they run one after the other.
"""

from __future__ import annotations

import threading
import time
from pathlib import Path

import numpy as np
import pytest

franky = pytest.importorskip("franky", reason="franky-control is not installed (extra 'franka')")
pytest.importorskip("franky_sim", reason="franky-sim is not installed (extra 'test')")

from fxtrbf import FixedTimeSMCRBF, default_sinusoid, metrics  # noqa: E402
from fxtrbf.app.cli import main  # noqa: E402
from fxtrbf.app.output import check_complete  # noqa: E402
from fxtrbf.errors import RobotUnreachable  # noqa: E402
from fxtrbf.hardware.drive import drive  # noqa: E402
from fxtrbf.hardware.franka import FR3_DRIVE_TRAIN, FrankaRobot, fr3_model  # noqa: E402
from fxtrbf.hardware.franky_sim import FrankySim, port_open  # noqa: E402

HOST = "127.0.0.1"


@pytest.fixture
def sim(tmp_path):
    server = FrankySim(HOST, log=tmp_path / "franky-sim.log").start()
    try:
        yield server
    finally:
        server.stop()
        assert not port_open(HOST)


def test_drive_tracks_through_the_protocol_and_respects_the_limits(sim):
    robot = FrankaRobot(HOST)
    try:
        model = robot.model
        assert robot.adds_gravity and robot.joint_names == tuple(f"joint{i}" for i in range(1, 8))
        np.testing.assert_allclose(model.pinocchio_model.armature, FR3_DRIVE_TRAIN["armature"])
        reference = default_sinusoid(model)
        result = drive(robot, FixedTimeSMCRBF(model), reference, duration=3.0)
    finally:
        robot.close()
    meta = result.metadata
    assert [e["kind"] for e in meta["safety"]["events"]] == ["finished"]
    assert meta["approach"] > 0  # the sim starts in Franka's ready pose, not on the reference
    assert metrics.rmse(result, window=(1.0, 3.0)).max() < 5e-3
    # the commands (the record's torque less the nominal gravity) kept to 1000 N m/s
    sent = result.tau - np.array([model.gravity(q) for q in result.q])
    assert np.abs(np.diff(sent, axis=0)).max() <= 1.0 + 1e-6
    assert meta["timing"]["ticks"] == len(result.t) and meta["timing"]["p50_us"] < 1000


def test_a_robot_that_is_not_there_is_a_clear_error_within_seconds():
    started = time.monotonic()
    with pytest.raises(RobotUnreachable, match="127.0.0.2"):
        FrankaRobot("127.0.0.2", connect_timeout=5.0)
    assert time.monotonic() - started < 5.0


def test_a_connection_dropped_mid_motion_is_recorded_not_raised(sim):
    robot = FrankaRobot(HOST)
    model = robot.model
    killer = threading.Timer(2.0, sim.kill)
    killer.start()
    try:
        result = drive(robot, FixedTimeSMCRBF(model), default_sinusoid(model), duration=20.0)
    finally:
        killer.cancel()
        robot.close()
    events = result.metadata["safety"]["events"]
    assert [e["kind"] for e in events] == ["connection_lost"]
    assert "connection_lost" in result.metadata["stopped"]
    assert 500 < len(result.t) < 20_000 and np.all(np.isfinite(result.q))


def test_the_drive_command_owns_its_folder(sim, tmp_path, capsys):
    out = tmp_path / "drive"
    status = main(["drive", "franka", HOST, "--duration", "2", "--out", str(out)])
    printed = capsys.readouterr()
    assert status == 0, printed.err
    manifest = check_complete(out)
    assert manifest["command"] == "drive" and manifest["stopped"] == []
    names = {entry["name"] for entry in manifest["files"]}
    assert names == {"fr3_fxtsmc_rbf.npz", "fr3_fxtsmc_rbf.json", "metrics.csv", "metrics.json",
                     "safety.json", "robot.urdf"}
    # the record names the robot's URDF saved beside it: plot and play rebuild the robot
    from fxtrbf.analysis.playback import robot_of
    from fxtrbf.sim.result import Result

    record = Result.load(out / "fr3_fxtsmc_rbf.npz")
    assert robot_of(record).n == 7
    assert main(["play", str(out / "fr3_fxtsmc_rbf.npz"), "--html", str(out / "replay.html")]) == 0
    assert "tick computation p50" in printed.out
    # the same folder again is refused before connecting
    assert main(["drive", "franka", HOST, "--duration", "2", "--out", str(out)]) == 2


def test_the_fr3_model_locks_the_fingers_of_a_full_urdf():
    import franky_sim

    full = (Path(franky_sim.__file__).parent / "assets" / "fr3.urdf").read_text()
    model = fr3_model(full)
    assert model.n == 7 and all("finger" not in name for name in model.joint_names)


def test_a_finished_client_lets_the_next_one_connect(sim):
    """A motion must not keep its robot alive (through franky's callback): the next client waits."""
    for _ in range(2):
        robot = FrankaRobot(HOST, connect_timeout=5.0)
        result = drive(robot, FixedTimeSMCRBF(robot.model), default_sinusoid(robot.model),
                       duration=0.3)
        robot.close()
        del robot
        assert result.metadata["safety"]["events"][0]["kind"] == "finished"
