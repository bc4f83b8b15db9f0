"""A fresh install: the first run takes the Python loop while the compiled loop compiles aside.

Each check runs in a new interpreter with an empty numba cache folder (NUMBA_CACHE_DIR), the
state of a machine that just installed fxtrbf.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from fxtrbf import FixedTimeSMCRBF, RobotModel, default_sinusoid, simulate
from fxtrbf.errors import InvalidParameter
from fxtrbf.jit import ENABLED, cached
from fxtrbf.sim import closed_loop

pytestmark = pytest.mark.skipif(not ENABLED, reason="the compiler is off (FXTRBF_DISABLE_JIT)")

FIRST_RUN = """
import json, time
from fxtrbf import RobotModel, FixedTimeSMCRBF, simulate, default_sinusoid
from fxtrbf import jit
from fxtrbf.sim import closed_loop
robot = RobotModel.load("ur5")
result = simulate(robot, FixedTimeSMCRBF(robot), default_sinusoid(robot), duration=0.3)
background = jit._background.pid if jit._background is not None else None
print(json.dumps({"loop": result.metadata["loop"], "why": result.metadata["loop_fallback"],
                  "cached": jit.cached(closed_loop.run_ticks), "background": background,
                  "q": result.q[-1].tolist()}))
"""


def first_run(tmp_path, background: bool) -> dict:
    environment = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "numba"),
                   "FXTRBF_BACKGROUND_COMPILE": "1" if background else "0"}
    done = subprocess.run([sys.executable, "-c", FIRST_RUN], capture_output=True, text=True,
                          env=environment, timeout=300, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_a_first_run_takes_the_python_loop_with_the_same_numbers(tmp_path):
    report = first_run(tmp_path, background=False)
    assert report["loop"] == "python" and not report["cached"]
    assert "not compiled yet" in report["why"] and "waits for it" in report["why"]
    robot = RobotModel.load("ur5")  # this process: its cache is warm (conftest compiled it)
    assert cached(closed_loop.run_ticks)
    here = simulate(robot, FixedTimeSMCRBF(robot), default_sinusoid(robot), duration=0.3)
    assert here.metadata["loop"] == "compiled"
    np.testing.assert_allclose(report["q"], here.q[-1], atol=1e-8)


def test_a_first_run_compiles_the_loop_in_the_background(tmp_path):
    report = first_run(tmp_path, background=True)
    pid = report["background"]
    try:
        assert report["loop"] == "python" and "in the background" in report["why"]
        assert pid is not None
        time.sleep(0.5)
        assert os.getpgid(pid) == pid  # a session of its own: it outlives the first command
    finally:
        if pid is not None:
            try:
                os.killpg(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass


def test_substeps_are_picked_for_a_stiff_plant_unless_given():
    robot = RobotModel.load("paper_arm")
    stiff = robot.with_friction([3000.0, 3000.0])  # viscous friction far beyond RK4 at 1 ms
    reference = default_sinusoid(robot)
    result = simulate(stiff, FixedTimeSMCRBF(robot), reference, duration=0.2)
    assert result.metadata["substeps"] > 1
    assert "viscous friction" in result.metadata["substeps_reason"]
    assert np.all(np.isfinite(result.q))
    assert simulate(robot, FixedTimeSMCRBF(robot), reference,
                    duration=0.1).metadata["substeps_reason"] is None
    with pytest.raises(InvalidParameter, match="substeps >="):
        simulate(stiff, FixedTimeSMCRBF(robot), reference, duration=0.2, substeps=1)
