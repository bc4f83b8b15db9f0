"""The process-wide switch FXTRBF_DISABLE_JIT=1 runs the very same equations as plain Python.

Plain Python floats raise ZeroDivisionError (and OverflowError) where compiled code would quietly
give inf or NaN, so these runs also check that no intermediate of a tick divides by zero, at
s = 0 and |e| = mu included.
"""

import os
import subprocess
import sys
from pathlib import Path

TESTS = Path(__file__).parent


def _run(*args: str) -> subprocess.CompletedProcess:
    env = {**os.environ, "FXTRBF_DISABLE_JIT": "1"}
    return subprocess.run([sys.executable, *args], cwd=TESTS.parent, env=env,
                          capture_output=True, text=True, timeout=600)


def test_the_switch_turns_the_compiler_off():
    probe = _run("-c", "import fxtrbf.jit as j, fxtrbf.control.sliding.surface as s, sys; "
                       "print(j.ENABLED, type(s.surface_joint).__name__, 'numba' in sys.modules)")
    assert probe.returncode == 0, probe.stderr
    assert probe.stdout.split() == ["False", "function", "False"]


def test_uncompiled_ticks_equal_the_numpy_laws():
    run = _run("-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
               str(TESTS / "test_laws_parity.py"), "-k", "tick")
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert " passed" in run.stdout


def test_uncompiled_rigid_body_algorithms_equal_pinocchio():
    run = _run("-m", "pytest", "-q", "-x", "-p", "no:cacheprovider",
               str(TESTS / "test_rigid_body.py"), "-k", "paper_arm or mixed or singular")
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert " passed" in run.stdout


def test_without_the_compiler_simulate_runs_the_python_loop_and_says_so():
    probe = _run("-c", "import fxtrbf as f; r = f.RobotModel.load('paper_arm'); "
                       "from fxtrbf.sim.reference import default_sinusoid; "
                       "m = f.simulate(r, f.FixedTimeSMC(r), default_sinusoid(r), duration=0.05)"
                       ".metadata; print(m['loop'], '|', m['loop_fallback'])")
    assert probe.returncode == 0, probe.stderr
    assert probe.stdout.strip() == "python | the compiler is off (FXTRBF_DISABLE_JIT)"
