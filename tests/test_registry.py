"""The one registry of controllers, and the layout: light import, no cycle, mode in the label."""

import subprocess
import sys

import numpy as np
import pytest

from fxtrbf.control import CONTROLLERS, build_controller, controller_kind
from fxtrbf.control.sliding.rbf import RBFParameters
from fxtrbf.errors import InvalidParameter


@pytest.mark.parametrize("kind", list(CONTROLLERS))
@pytest.mark.parametrize("robot", ["paper_arm", "ur5"])
def test_every_registered_kind_builds_with_defaults_and_tracks_one_tick(kind, robot, request):
    model = request.getfixturevalue(robot)
    controller = build_controller(kind, model)
    entry = CONTROLLERS[kind]
    assert isinstance(controller, entry.cls) and controller.kind == kind
    assert isinstance(controller.gains, entry.gains)
    q = model.neutral()
    zero = np.zeros(model.n)
    np.testing.assert_allclose(controller(0.0, q, zero, q, zero, zero), model.gravity(q), atol=1e-8)
    assert ("rbf" in entry.scenario_keys) == entry.adaptive


def test_the_label_says_which_mode_ran(paper_arm):
    assert build_controller("fxtsmc_rbf", paper_arm, mode="paper").label == "fxtsmc_rbf (paper)"
    assert build_controller("fxtsmc_rbf", paper_arm).label == "fxtsmc_rbf (residual)"
    assert build_controller("smc", paper_arm).label == "smc"


@pytest.mark.parametrize("call, match", [
    (lambda m: controller_kind("pid"), "unknown controller 'pid'; choose one of fxtsmc_rbf"),
    (lambda m: build_controller("smc", m, rbf=RBFParameters()), "smc has no RBF network"),
    (lambda m: build_controller("fxtsmc_rbf", m, mode="both"), "mode must be one of"),
    (lambda m: build_controller("ctc", m, gains=CONTROLLERS["smc"].gains()),
     "ctc takes gains of type CTCGains"),
])
def test_registry_refuses_what_does_not_fit(paper_arm, call, match):
    with pytest.raises(InvalidParameter, match=match):
        call(paper_arm)


def _fresh(code: str) -> str:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True).stdout.strip()


def test_import_fxtrbf_loads_nothing_heavy():
    loaded = _fresh("import sys, fxtrbf; print(sorted(m for m in ('numba', 'pinocchio', "
                    "'matplotlib', 'meshcat') if m in sys.modules))")
    assert loaded == "[]"


def test_the_model_imports_only_the_robot_layer_and_the_library_imports_no_application():
    loaded = _fresh("import sys, fxtrbf.robot.model; print(sorted(m for m in sys.modules "
                    "if m.startswith('fxtrbf.')))")
    assert loaded == ("['fxtrbf.errors', 'fxtrbf.robot', 'fxtrbf.robot.catalogue', "
                      "'fxtrbf.robot.description', 'fxtrbf.robot.loading', 'fxtrbf.robot.model', "
                      "'fxtrbf.robot.paper_arm', 'fxtrbf.validation', 'fxtrbf.version']")
    library = _fresh("import sys, fxtrbf.sim.simulator, fxtrbf.analysis.plots, "
                     "fxtrbf.analysis.playback, fxtrbf.analysis.metrics; "
                     "print(any(m.startswith('fxtrbf.app') for m in sys.modules))")
    assert library == "False"
