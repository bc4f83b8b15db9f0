"""Tuning a ``sliding_mode`` composition: its parts' search space, a study end to end, the
written files (best gains, tuned scenario, tuned campaign) loading and running, and a campaign
that names a composition.
"""

import dataclasses
import itertools
from importlib import resources
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("optuna")

from fxtrbf import RBFParameters, RobotModel, SlidingMode  # noqa: E402
from fxtrbf.app.campaign import load_campaign, run_campaign  # noqa: E402
from fxtrbf.app.output import check_complete  # noqa: E402
from fxtrbf.app.scenario import ControllerSpec, load_controllers, load_scenario  # noqa: E402
from fxtrbf.app.tune import PART_RANGES, SearchSpace, load_study, run_tuning  # noqa: E402
from fxtrbf.control.sliding import (  # noqa: E402
    COMPENSATORS,
    REACHING_LAWS,
    SURFACES,
    Composition,
    compensators,
)
from fxtrbf.errors import InvalidParameter, InvalidScenario  # noqa: E402

#: A non-default composition beside the scenario's FxTSMC: integral + super-twisting + nominal.
COMPOSED = """
[controllers.twisting]
type = "sliding_mode"
label = "integral + super-twisting"
surface = { type = "integral", lam = 5.0 }
reaching = { type = "super_twisting", k1 = [6.0, 4.0], k2 = 20.0, boundary_layer = 0.05 }
compensator = { type = "nominal" }

[controllers.learning]
type = "sliding_mode"
surface = { type = "fast_terminal" }
reaching = { type = "exponential", k = 2.0, kd = 0.0 }
compensator = { type = "rbf", mode = "residual", nodes = 5 }
"""

CAMPAIGN = """
name = "tiny_composed"
scenario = "scenario.toml"
controllers = ["twisting", "fxtsmc"]
samples = 2
seed = 3
worst = 0

[[uncertainty]]
parameter = "mass_scale"
link = "link2"
distribution = "uniform"
low = 0.8
high = 1.2
"""

STUDY = """
name = "tiny_composed_tune"
campaign = "campaign.toml"
controller = "{controller}"
compare = ["fxtsmc"]
trials = {trials}
training_samples = 2
validation_samples = 2
sampler = "random"
seed = 4
{extra}
"""


def write_study(folder: Path, trials=3, extra="", controller="twisting") -> Path:
    text = (resources.files("fxtrbf") / "app" / "scenarios" / "section5.toml").read_text()
    (folder / "scenario.toml").write_text(text.replace("[tables]", COMPOSED + "\n[tables]", 1))
    (folder / "campaign.toml").write_text(CAMPAIGN)
    path = folder / "study.toml"
    path.write_text(STUDY.format(trials=trials, extra=extra, controller=controller))
    return path


# ------------------------------------------------------------------ a study end to end
@pytest.mark.filterwarnings("ignore::fxtrbf.control.TorqueSaturationWarning")
def test_a_composition_study_writes_files_that_load_and_run(tmp_path, capsys):
    path = write_study(tmp_path)
    out = tmp_path / "out"
    study, tuned, validation = run_tuning(path, out, duration=0.5)
    check_complete(out)
    assert len(study.trials) == 3
    names = {"surface.lam", "reaching.k1", "reaching.k2", "reaching.boundary_layer"}
    assert set(study.trials[0].params) == names
    assert study.trials[0].user_attrs["defaults"]
    assert isinstance(tuned.gains, Composition) and tuned.name == "twisting_tuned"
    assert tuned.gains.surface.name == "integral" and tuned.gains.reaching.name == "super_twisting"

    # best_gains.toml: nested part tables the scenario reader accepts, equal to the tuned parts
    (written,) = load_controllers(out / "best_gains.toml")
    assert written.kind == "sliding_mode" and written.gains == tuned.gains
    text = (out / "best_gains.toml").read_text()
    assert 'surface = { type = "integral", lam = ' in text and "[controllers.twisting_tuned]" in text

    # tuned_scenario.toml runs the tuned composition unchanged
    scenario = load_scenario(out / "tuned_scenario.toml")
    assert scenario.controller("twisting_tuned").gains == tuned.gains
    result = scenario.run("twisting_tuned", duration=0.3)
    assert np.all(np.isfinite(result.tau)) and result.metadata["gains"]["surface"]["type"] == "integral"

    # tuned_campaign.toml: tuned, defaults and compare, on the held-out seed; campaign runs it
    campaign = load_campaign(out / "tuned_campaign.toml", duration=0.3, samples=1)
    assert campaign.controllers == ("twisting_tuned", "twisting", "fxtsmc")
    assert campaign.seed == load_study(path).validation.seed
    results = run_campaign(campaign, tmp_path / "again", report=False)
    assert results.status["twisting_tuned"][0] == "finished"
    assert set(validation.status["twisting_tuned"]) == {"finished"}
    assert "```toml\n[controllers.twisting_tuned]" in (out / "report.md").read_text()

    # fxtrbf track --gains runs it beside a built-in controller
    from fxtrbf.app.cli import main

    code = main(["track", "paper_arm", "--gains", str(out / "best_gains.toml"), "--duration",
                 "0.3", "--controller", "fxtsmc", "--out", str(tmp_path / "runs")])
    assert code == 0
    assert "integral + super-twisting (tuned)" in capsys.readouterr().out
    assert (tmp_path / "runs" / "paper_arm_twisting_tuned.npz").is_file()


@pytest.mark.filterwarnings("ignore::fxtrbf.control.TorqueSaturationWarning")
def test_a_campaign_file_names_a_sliding_mode_controller(tmp_path):
    write_study(tmp_path)
    campaign = load_campaign(tmp_path / "campaign.toml", duration=0.3)
    results = run_campaign(campaign, tmp_path / "camp", report=False)
    assert list(results.status["twisting"]) == ["finished", "finished"]
    assert np.all(np.isfinite(results.metrics["twisting"]["rmse"]))
    # the composition runs as itself, not as the scenario's FxTSMC
    assert not np.allclose(results.metrics["twisting"]["rmse"], results.metrics["fxtsmc"]["rmse"])


# ------------------------------------------------------------------ the space
def test_trial_zero_is_the_scenarios_composition_with_its_adaptation_gain_resolved(tmp_path):
    spec = load_study(write_study(tmp_path, controller="learning"))
    scenario = spec.training.scenario
    base = scenario.controller("learning")
    assert base.gains.compensator.params.adaptation_gain is None  # automatic in the file
    nominal = scenario.build_nominal()
    table = scenario.build_reference(nominal).tabulate(np.linspace(0.0, scenario.duration, 101))
    resolved = base.build(nominal, scenario.dt, operating_points=table).adaptation_gain
    again = spec.space.controller(spec.space.defaults())
    assert again.gains.compensator.params.adaptation_gain == resolved
    assert again.gains.surface == base.gains.surface and again.gains.reaching == base.gains.reaching
    names = [r.name for r in spec.space.searched]
    # kd = 0 is not searched (a factor on 0), sigma not without a leakage
    assert "reaching.kd" not in names and "compensator.sigma" not in names
    assert {"surface.alpha", "surface.gamma", "compensator.width",
            "compensator.adaptation_gain"} <= set(names)


def test_the_part_ranges_cover_every_part_and_every_numeric_gain():
    not_searched = {"smoothing", "linear_fractional"}  # choices, not magnitudes or shapes
    for role, table in (("surface", SURFACES), ("reaching", REACHING_LAWS),
                        ("compensator", COMPENSATORS)):
        assert set(PART_RANGES[role]) == set(table), role
        for name, cls in table.items():
            if cls is compensators.RBF:
                continue
            numeric = {f.name for f in dataclasses.fields(cls)} - not_searched
            assert {r[0] for r in PART_RANGES[role][name]} == numeric, (role, name)


COMBINATIONS = [(s, r, c) for s, r, c in itertools.product(SURFACES, REACHING_LAWS,
                                                         ("nominal", "rbf", "observer", "none"))
                if not (s == "nonsingular_terminal" and r == "super_twisting")]


def test_sampled_points_pass_every_parts_own_checks_and_build():
    robot = RobotModel.load("paper_arm")
    rng = np.random.default_rng(0)
    built = refused = 0
    for surface, law, compensator in COMBINATIONS:
        part = (compensators.RBF("residual", RBFParameters(leakage="sigma", sigma=0.01))
                if compensator == "rbf" else compensator)
        composition = Composition(surface, law, part,
                                  scaling="inertia" if compensator == "none" else None)
        space = SearchSpace.default(ControllerSpec("c", "sliding_mode", "c", gains=composition),
                                    automatic_adaptation_gain=100.0)
        assert {r.name.partition(".")[0] for r in space.searched} >= {"surface", "reaching"}
        for _ in range(8):
            values = {r.name: float(np.exp(rng.uniform(np.log(r.low), np.log(r.high))) if r.log
                                    else rng.uniform(r.low, r.high)) for r in space.searched}
            trial = space.controller(values).gains  # the parts' own checks: must never refuse
            for r in space.searched:
                role, _, key = r.name.partition(".")
                obj = getattr(trial, role)
                got = getattr(obj.params if isinstance(obj, compensators.RBF) else obj, key)
                base = getattr(getattr(composition, role), key, None)
                if r.factor and base is not None:
                    want = np.asarray(base, dtype=float) * values[r.name]
                else:
                    want = values[r.name] if not r.factor else values[r.name] * 100.0
                np.testing.assert_allclose(got, want, rtol=1e-12, err_msg=r.name)
            try:
                SlidingMode.from_composition(robot, trial, 1e-3)
                built += 1
            except InvalidParameter as error:  # only the controller's period checks may refuse
                assert "period" in str(error), str(error)
                refused += 1
    assert built > 10 * refused


@pytest.mark.parametrize("space, match", [
    ("[space.'reaching.k3']\nlow = 0.5\nhigh = 2.0\n",
     r"twisting \(sliding_mode: integral \+ super_twisting \+ nominal\) has no tunable gain "
     r"'reaching.k3'; valid: surface.lam, reaching.k1, reaching.k2, reaching.boundary_layer"),
    ("[space.lam]\nfixed = 1.0\n", r"did you mean 'surface.lam'"),
    ("[space.k1]\nfixed = 1.0\n", r"did you mean 'reaching.k1'"),
    ("[space.'compensator.gain']\nlow = 0.5\nhigh = 2.0\n", r"no tunable gain 'compensator.gain'"),
    ("[space.'surface.lam']\nlow = -1.0\nhigh = 2.0\n", "log scale"),
    ("[space.'reaching.boundary_layer']\nlow = -0.1\nhigh = 0.1\nlog = false\n",
     "boundary_layer must be >= 0"),
    ("[space.surface.lam]\nstep = 1.0\n", r"space.surface.lam.step: unknown key"),
    ("[space.'surface.lam']\nfixed = 1.0\n[space.surface.lam]\nfixed = 2.0\n", "given twice"),
])
def test_bad_composition_spaces_are_refused_naming_the_gain(tmp_path, space, match):
    path = write_study(tmp_path, extra=space)
    with pytest.raises(InvalidScenario, match=match):
        load_study(path)


@pytest.mark.parametrize("space, match", [
    ("[space.'reaching.kd']\nlow = 0.5\nhigh = 2.0\n", "reaching.kd is 0 .* value > 0"),
    ("[space.'compensator.sigma']\nlow = 0.01\nhigh = 1.0\n", "only with a leakage"),
    ("[space.'surface.gamma']\nlow = 0.5\nhigh = 1.5\nlog = false\n", r"gamma must lie in \(0, 1\)"),
])
def test_parts_own_ranges_and_settings_refuse_a_change(tmp_path, space, match):
    path = write_study(tmp_path, extra=space, controller="learning")
    with pytest.raises(InvalidScenario, match=match):
        load_study(path)


def test_nested_and_quoted_space_tables_are_the_same_and_fix_a_gain(tmp_path):
    nested = load_study(write_study(tmp_path, extra="[space.surface.lam]\nfixed = 2.0\n"
                                                    "[space.reaching.k2]\nlow = 0.5\nhigh = 2.0\n"))
    quoted = load_study(write_study(tmp_path, extra="[space.'surface.lam']\nfixed = 2.0\n"
                                                    "[space.'reaching.k2']\nlow = 0.5\nhigh = 2.0\n"))
    assert nested.space == quoted.space
    assert "surface.lam" not in [r.name for r in nested.space.searched]
    spec = nested.space.controller(nested.space.defaults())
    assert spec.gains.surface.lam == 10.0  # fixed factor 2 on the scenario's 5.0
    k2 = next(r for r in nested.space.ranges if r.name == "reaching.k2")
    assert (k2.low, k2.high, k2.factor) == (0.5, 2.0, True)


# ------------------------------------------------------------------ the docs section
def _section_blocks():
    import re

    page = (Path(__file__).parent.parent / "docs" / "tuning.md").read_text()
    section = page.split("### Tuning a composition", 1)[1].split("\n### ", 1)[0]
    return re.findall(r"```toml\n(.*?)```", section, re.S)


@pytest.mark.filterwarnings("ignore::fxtrbf.control.TorqueSaturationWarning")
def test_the_tuning_page_composition_example_loads_and_its_output_runs(tmp_path):
    scenario_table, study_file, output = _section_blocks()
    text = (resources.files("fxtrbf") / "app" / "scenarios" / "section5.toml").read_text()
    (tmp_path / "my_scenario.toml").write_text(
        text.replace("[tables]", scenario_table + "\n" + output + "\n[tables]", 1))
    (tmp_path / "my_campaign.toml").write_text(
        CAMPAIGN.replace('"scenario.toml"', '"my_scenario.toml"'))
    (tmp_path / "twisting_tune.toml").write_text(study_file)
    spec = load_study(tmp_path / "twisting_tune.toml", trials=2)
    assert [r.name for r in spec.space.searched] == ["surface.lam", "reaching.k1", "reaching.k2"]
    lam = spec.space.ranges[0]
    assert (lam.low, lam.high, lam.factor) == (0.5, 5.0, True)
    fixed = spec.space.controller(spec.space.defaults())
    assert fixed.gains.reaching.boundary_layer == 0.05
    # the page's tuned table is what the study writes, and it runs
    scenario = load_scenario(tmp_path / "my_scenario.toml")
    tuned = scenario.controller("twisting_tuned")
    assert spec.space.base.gains.surface.lam * lam.low <= tuned.gains.surface.lam \
        <= spec.space.base.gains.surface.lam * lam.high
    assert np.all(np.isfinite(scenario.run("twisting_tuned", duration=0.3).tau))
