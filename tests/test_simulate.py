"""The closed-loop simulator: tracking, substeps, divergence, results on disk, fast = plain."""

import json
import warnings

import numpy as np
import pytest

from fxtrbf import metrics
from fxtrbf.controllers import (
    FixedTimeGains,
    FixedTimeSMC,
    FixedTimeSMCRBF,
    SlidingModeControl,
    TorqueSaturationWarning,
)
from fxtrbf.errors import InvalidParameter, OutputExists, ResultFileError, SimulationDiverged
from fxtrbf.perturb import LinearRamp, TimeVaryingMass, scale_link_mass
from fxtrbf.rbf import RBFParameters
from fxtrbf.reference import JointSinusoid, QuinticMove, TwoLinkCircle
from fxtrbf.result import Result
from fxtrbf.scenario import load_scenario
from fxtrbf.simulate import MeasurementNoise, SinusoidalDisturbance, simulate

SHORT_CIRCLE = TwoLinkCircle(hold=0.5, duration=3.0)


def test_exact_model_tracks_with_tiny_error(paper_arm):
    result = simulate(paper_arm, FixedTimeSMC(paper_arm), SHORT_CIRCLE, duration=4.0)
    assert metrics.max_error(result).max() < 1e-4  # zero-order hold over 1 ms, 3 s circle
    assert len(result) == 4000 and result.t[1] == pytest.approx(1e-3)


def test_section_5_1_rbf_beats_fxtsmc_and_smc():
    scenario = load_scenario("section5")
    rmse = {name: metrics.rmse(scenario.run(name), scenario.metric_window)
            for name in ("fxtsmc_rbf", "fxtsmc", "smc")}
    assert np.all(rmse["fxtsmc_rbf"] < rmse["fxtsmc"])
    assert np.all(rmse["fxtsmc_rbf"] < rmse["smc"])


def test_results_do_not_depend_on_the_substep_count(paper_arm):
    plant = TimeVaryingMass(paper_arm, "link2", LinearRamp(1.05, 1.1, 0.0, 3.0))
    runs = [simulate(plant, FixedTimeSMCRBF(paper_arm), SHORT_CIRCLE, duration=3.5, substeps=k)
            for k in (1, 4)]
    assert np.abs(runs[0].q - runs[1].q).max() < 1e-6


def test_diverging_run_raises_with_the_partial_record(paper_arm):
    # no boundary layer: no period check, so the controller is built and the loop blows up
    gains = FixedTimeGains(k1=1e4, k2=1e4, k3=1e3, scaling="none", boundary_layer=0.0)
    controller = FixedTimeSMC(paper_arm, gains, saturate=False)
    with pytest.raises(SimulationDiverged, match="diverged") as caught:
        simulate(paper_arm, controller, SHORT_CIRCLE, duration=2.0, q0=[0.5, 1.0], error_bound=1.0)
    partial = caught.value.result
    assert 0 < len(partial) < 2000
    assert np.all(np.isfinite(partial.q))
    assert "diverged" in partial.metadata


def test_disturbance_and_noise_are_applied_and_seeded(paper_arm):
    reference = QuinticMove([0.3, 0.6], [0.3, 0.6], 0.0, 1.0)
    quiet = simulate(paper_arm, FixedTimeSMC(paper_arm), reference, duration=1.0)
    kicked = simulate(paper_arm, FixedTimeSMC(paper_arm), reference, duration=1.0,
                      disturbances=[SinusoidalDisturbance([20.0, 5.0], 2.0)])
    noisy = [simulate(paper_arm, FixedTimeSMC(paper_arm), reference, duration=1.0,
                      noise=MeasurementNoise(1e-4, 1e-3, seed=3)) for _ in range(2)]
    assert metrics.max_error(kicked).max() > 100 * metrics.max_error(quiet).max()
    np.testing.assert_array_equal(noisy[0].q, noisy[1].q)
    assert np.abs(noisy[0].q - quiet.q).max() > 0


def test_mismatched_joint_counts(paper_arm, ur5):
    with pytest.raises(InvalidParameter, match="same number of joints"):
        simulate(ur5, FixedTimeSMC(paper_arm), SHORT_CIRCLE, duration=1.0)


@pytest.mark.parametrize("make", [
    lambda m: FixedTimeSMC(m, fast=False),
    lambda m: FixedTimeSMC(m, FixedTimeGains(scaling="inertia"), fast=False),
    lambda m: FixedTimeSMCRBF(m, mode="paper", fast=False),
    lambda m: FixedTimeSMCRBF(m, fast=False, rbf=RBFParameters(leakage="sigma", sigma=0.5)),
    lambda m: FixedTimeSMCRBF(m, fast=False, rbf=RBFParameters(leakage="e", sigma=0.5)),
])
@pytest.mark.parametrize("robot", ["paper_arm", "panda"])
def test_fast_kernel_equals_the_readable_equations(make, robot, request):
    model = request.getfixturevalue(robot)
    plain = make(model)
    fast = make(model)
    fast.fast = True
    q0 = 0.5 * (model.lower_position_limit + model.upper_position_limit) + 0.1
    reference = JointSinusoid(q0, 0.2, 0.5, fade_in=0.2)
    plant = scale_link_mass(model, model.link_names[-1], 1.2)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TorqueSaturationWarning)
        runs = [simulate(plant, c, reference, duration=1.0, q0=q0 + 0.05) for c in (plain, fast)]
    np.testing.assert_allclose(runs[0].tau, runs[1].tau, atol=1e-9, rtol=0)
    np.testing.assert_allclose(runs[0].q, runs[1].q, atol=1e-9, rtol=0)
    np.testing.assert_allclose(runs[0].s, runs[1].s, atol=1e-9, rtol=0)


@pytest.mark.filterwarnings("ignore::fxtrbf.controllers.TorqueSaturationWarning")
@pytest.mark.parametrize("boundary_layer", [0.0, 0.05])
@pytest.mark.parametrize("mode, scaling", [("paper", "inertia"), ("paper", "none"),
                                           ("residual", "mass_matrix"), ("residual", "inertia")])
def test_fast_kernel_equals_the_equations_tick_by_tick(paper_arm, boundary_layer, mode, scaling):
    """Single ticks at random states, including s = 0 and |e| = mu exactly (no chaos to amplify
    rounding, so the discontinuous law without boundary layer is compared too)."""
    gains = FixedTimeGains(boundary_layer=boundary_layer, scaling=scaling)
    rbf = RBFParameters(leakage="e", sigma=0.3)
    plain = FixedTimeSMCRBF(paper_arm, gains, rbf, mode, fast=False)
    fast = FixedTimeSMCRBF(paper_arm, gains, rbf, mode, fast=True)
    rng = np.random.default_rng(5)
    for k in range(300):
        q_d, qd_d, qdd_d = rng.normal(size=(3, 2))
        q, v = q_d + rng.normal(0, 0.2, 2), qd_d + rng.normal(0, 0.5, 2)
        if k % 3 == 0:
            q, v = q_d.copy(), qd_d.copy()  # s = 0
        if k % 3 == 1:
            q = q_d + np.array([0.1, -0.1])  # |e| = mu
        np.testing.assert_allclose(plain.step(0.0, q, v, q_d, qd_d, qdd_d),
                                   fast.step(0.0, q, v, q_d, qd_d, qdd_d), atol=1e-9, rtol=0)
    np.testing.assert_allclose(plain.weights, fast.weights, atol=1e-9, rtol=0)


@pytest.mark.filterwarnings("ignore::fxtrbf.controllers.TorqueSaturationWarning")
@pytest.mark.parametrize("scaling", ["mass_matrix", "inertia", "none"])
def test_fast_smc_equals_its_equations_tick_by_tick(panda, scaling):
    from fxtrbf.controllers import SMCGains

    gains = SMCGains(scaling=scaling, kd=20.0 if scaling != "none" else 2.0,
                     k=2.0 if scaling != "none" else 0.2)
    plain = SlidingModeControl(panda, gains, fast=False)
    fast = SlidingModeControl(panda, gains)
    rng = np.random.default_rng(9)
    centre = 0.5 * (panda.lower_position_limit + panda.upper_position_limit)
    for _ in range(200):
        q_d, qd_d, qdd_d = centre + rng.normal(0, 0.3, 7), rng.normal(size=7), rng.normal(size=7)
        q, v = q_d + rng.normal(0, 0.05, 7), qd_d + rng.normal(0, 0.1, 7)
        np.testing.assert_allclose(plain.step(0.0, q, v, q_d, qd_d, qdd_d),
                                   fast.step(0.0, q, v, q_d, qd_d, qdd_d), atol=1e-9, rtol=0)
        np.testing.assert_allclose(plain.sliding_variable, fast.sliding_variable, atol=1e-12)


def test_result_round_trip(paper_arm, tmp_path):
    result = simulate(paper_arm, SlidingModeControl(paper_arm), SHORT_CIRCLE, duration=0.5,
                      metadata={"note": "hello"})
    path = result.save(tmp_path / "run")
    loaded = Result.load(path)
    np.testing.assert_array_equal(loaded.q, result.q)
    np.testing.assert_array_equal(loaded.ee, result.ee)
    assert loaded.metadata["note"] == "hello"
    with pytest.raises(OutputExists, match="exists"):
        result.save(tmp_path / "run")


def test_result_files_that_are_missing_truncated_or_of_another_version(paper_arm, tmp_path):
    result = simulate(paper_arm, SlidingModeControl(paper_arm), SHORT_CIRCLE, duration=0.2)
    path = result.save(tmp_path / "run")
    with pytest.raises(ResultFileError, match="not found"):
        Result.load(tmp_path / "other.npz")
    meta = path.with_suffix(".json")
    document = json.loads(meta.read_text())
    document["version"] = 99
    meta.write_text(json.dumps(document))
    with pytest.raises(ResultFileError, match="version 99"):
        Result.load(path)
    document["version"] = 1
    meta.write_text(json.dumps(document))
    path.write_bytes(path.read_bytes()[:100])
    with pytest.raises(ResultFileError, match="truncated"):
        Result.load(path)
    meta.write_text("{not json")
    with pytest.raises(ResultFileError, match="not valid JSON"):
        Result.load(path)
