"""The closed-loop simulator: tracking, substeps, divergence, results on disk."""

import json

import numpy as np
import pytest

from fxtrbf import MeasurementNoise, SinusoidalDisturbance, metrics, simulate
from fxtrbf.app.scenario import load_scenario
from fxtrbf.control import (
    FixedTimeGains,
    FixedTimeSMC,
    FixedTimeSMCRBF,
    SlidingModeControl,
)
from fxtrbf.errors import InvalidParameter, OutputExists, ResultFileError, SimulationDiverged
from fxtrbf.robot.perturb import LinearRamp, TimeVaryingMass
from fxtrbf.sim.reference import QuinticMove, TwoLinkCircle
from fxtrbf.sim.result import Result

SHORT_CIRCLE = TwoLinkCircle(hold=0.5, duration=3.0)


def test_exact_model_tracks_with_tiny_error(paper_arm):
    tight = FixedTimeGains(boundary_layer=0.05)  # a stiff loop: what is left is the hold's error
    result = simulate(paper_arm, FixedTimeSMC(paper_arm, tight), SHORT_CIRCLE, duration=4.0)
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


def test_the_end_effector_paths_are_those_of_the_plant_and_of_the_given_nominal(paper_arm):
    """The compiled loop's exported arrays draw the paths: the plant's (a varying mass moves no
    frame) and the nominal's, or those of another nominal model when one is given."""
    from fxtrbf.robot.perturb import scale_link_length

    plant = TimeVaryingMass(scale_link_length(paper_arm, "link1", 1.2), "link2",
                            LinearRamp(1.0, 1.5, 0.0, 1.0))
    reference = TwoLinkCircle(hold=0.2, duration=2.0)
    result = simulate(plant, FixedTimeSMCRBF(paper_arm), reference, duration=1.0)
    assert result.metadata["loop"] == "compiled"
    np.testing.assert_allclose(result.ee, plant.unscaled().frame_path(result.q), atol=1e-12)
    np.testing.assert_allclose(result.ee_reference, paper_arm.frame_path(result.q_d), atol=1e-12)
    longer = scale_link_length(paper_arm, "link2", 1.3)
    other = simulate(plant, FixedTimeSMCRBF(paper_arm), reference, duration=1.0, nominal=longer)
    np.testing.assert_allclose(other.ee_reference, longer.frame_path(other.q_d), atol=1e-12)
    assert np.abs(other.ee_reference - result.ee_reference).max() > 1e-3
