"""Gain tuning: a tiny study that resumes, prunes for its reasons, and writes gains that run."""

import math
import sqlite3
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("optuna")

from fxtrbf.app.campaign import load_campaign, run_campaign  # noqa: E402
from fxtrbf.app.output import check_complete  # noqa: E402
from fxtrbf.app.scenario import load_scenario  # noqa: E402
from fxtrbf.app.tune import SearchSpace, load_study, run_tuning  # noqa: E402
from fxtrbf.errors import CampaignDatabaseError, InvalidParameter, InvalidScenario  # noqa: E402

CAMPAIGN = """
name = "tiny"
scenario = "section5"
controllers = ["fxtsmc_rbf_residual", "fxtsmc"]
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
name = "tiny_tune"
campaign = "campaign.toml"
controller = "fxtsmc_rbf_residual"
compare = ["fxtsmc"]
trials = {trials}
training_samples = 2
validation_samples = 2
sampler = "random"
seed = 4
{extra}
[cost]
rmse = 1.0
tv_rate = 0.1
"""


def write_study(folder: Path, trials=4, extra="") -> Path:
    (folder / "campaign.toml").write_text(CAMPAIGN)
    path = folder / "study.toml"
    path.write_text(STUDY.format(trials=trials, extra=extra))
    return path


def test_a_tiny_study_tunes_writes_gains_that_load_and_run_and_validates(tmp_path):
    path = write_study(tmp_path)
    out = tmp_path / "out"
    study, tuned, validation = run_tuning(path, out, duration=1.0)
    assert len(study.trials) == 4
    assert study.trials[0].params == load_study(path).space.defaults()  # trial 0: the defaults
    complete = [t for t in study.trials if t.state.name == "COMPLETE"]
    assert study.best_trial.value == min(t.value for t in complete)
    check_complete(out)
    # the written scenario holds the tuned controller, and `run` / `campaign` accept it unchanged
    scenario = load_scenario(out / "tuned_scenario.toml")
    written = scenario.controller("fxtsmc_rbf_residual_tuned")
    assert written.gains == tuned.gains and written.rbf == tuned.rbf
    result = scenario.run("fxtsmc_rbf_residual_tuned", duration=0.5)
    assert np.all(np.isfinite(result.tau))
    campaign = load_campaign(out / "tuned_campaign.toml", duration=0.5)
    assert campaign.controllers == ("fxtsmc_rbf_residual_tuned", "fxtsmc_rbf_residual", "fxtsmc")
    assert campaign.seed != load_study(path).training.seed
    assert validation.controllers == list(campaign.controllers)
    assert set(validation.status["fxtsmc_rbf_residual_tuned"]) == {"finished"}
    report = (out / "report.md").read_text()
    assert "## Best gains" in report and "Held-out validation" in report


def test_pruned_trials_say_why(tmp_path):
    # adaptation gains far above what a 1 ms loop allows: refused by the controller's own check
    extra = "[space.'rbf.adaptation_gain']\nlow = 50.0\nhigh = 100.0\n"
    path = write_study(tmp_path, trials=3, extra=extra)
    study, tuned, _ = run_tuning(path, tmp_path / "out", duration=0.5, validate=False)
    assert study.trials[0].state.name == "COMPLETE"  # the scenario's gains, outside the range
    for trial in study.trials[1:]:
        assert trial.state.name == "PRUNED"
        assert "too large for a 1 ms period" in trial.user_attrs["prune_reason"]
    assert tuned.rbf == load_scenario("section5").controller("fxtsmc_rbf_residual").rbf
    # on plants with a huge disturbance every trial diverges: pruned, naming the sample
    path = write_study(tmp_path, trials=2)
    (tmp_path / "campaign.toml").write_text(
        CAMPAIGN + '\n[[uncertainty]]\nparameter = "disturbance_amplitude"\njoint = "joint1"\n'
                   'distribution = "uniform"\nlow = 4000.0\nhigh = 5000.0\n')
    with pytest.raises(InvalidParameter, match="did not finish.*diverged on training sample [01]"):
        run_tuning(path, tmp_path / "out2", duration=0.5, validate=False)


def test_a_study_resumes_and_refuses_another_study(tmp_path):
    path = write_study(tmp_path, trials=2)
    out = tmp_path / "out"
    run_tuning(path, out, duration=0.5, validate=False)
    # a driver killed mid-trial leaves a RUNNING trial: the resumed study runs its gains again
    import optuna

    study = optuna.load_study(study_name="tiny_tune", storage=f"sqlite:///{out / 'study.sqlite'}")
    left = study.ask()
    params = {r.name: left.suggest_float(r.name, r.low, r.high, log=r.log)
              for r in load_study(path).space.searched}
    (out / "manifest.json").unlink()
    path.write_text(STUDY.format(trials=2, extra=""))  # same file
    with pytest.raises(CampaignDatabaseError, match="another tuning file"):
        run_tuning(path, out, duration=0.4, resume=True, validate=False)
    study, _, _ = run_tuning(path, out, trials=3, duration=0.5, resume=True, validate=False)
    states = [t.state.name for t in study.trials]
    assert states.count("FAIL") == 1 and "RUNNING" not in states
    assert study.trials[-1].params == pytest.approx(params)
    with sqlite3.connect(out / "study.sqlite") as db:
        assert db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
    check_complete(out)


@pytest.mark.parametrize("space, match", [
    ("[space.k1]\nlow = 2.0\nhigh = 1.0\n", "low < high"),
    ("[space.k1]\nlow = -1.0\nhigh = 1.0\n", "log scale"),
    ("[space.gamma]\nlow = 1.0\nhigh = 2.0\n", "no tunable gain 'gamma'"),
    ("[space.v2]\nlow = 0.5\nhigh = 1.5\nlog = false\n", "v2"),
    ("[space.k1]\nstep = 1.0\n", "step: unknown key; valid keys here: fixed, high, log, low"),
    ("[space.'rbf.sigma']\nlow = 0.1\nhigh = 1.0\n", "leakage"),
])
def test_bad_spaces_are_refused_naming_the_gain(tmp_path, space, match):
    path = write_study(tmp_path, extra=space)
    with pytest.raises(InvalidScenario, match=match):
        load_study(path)


@pytest.mark.parametrize("line, match", [
    ('controller = "ctc"', "not a controller"),
    ('compare = ["fxtsmc_rbf_residual"]', "another controller"),
    ("quantile = 1.5", "quantile"),
    ('sampler = "grid"', "sampler"),
    ("validation_seed = 5\ntraining_seed = 5", "must differ"),
])
def test_bad_study_files_name_the_key(tmp_path, line, match):
    path = write_study(tmp_path)
    text = path.read_text()
    key = line.split(" = ")[0]
    text = "\n".join(ln for ln in text.splitlines() if not ln.startswith(key + " "))
    path.write_text(line + "\n" + text)
    with pytest.raises(InvalidScenario, match=match):
        load_study(path)


def test_every_gain_fixed_is_refused(tmp_path):
    spec = load_scenario("section5").controller("fxtsmc")
    changes = {name: {"fixed": 1.0} for name in ("c1", "c2", "k1", "k2", "k3", "v1", "v2",
                                                 "delta", "mu", "boundary_layer")}
    changes.update(v1={"fixed": 1.5}, v2={"fixed": 0.5}, delta={"fixed": 1.5}, mu={"fixed": 0.1})
    assert SearchSpace.default(spec, changes).searched == ()


def test_the_defaults_reproduce_the_scenarios_gains():
    spec = load_scenario("section5").controller("fxtsmc_rbf_residual")
    space = SearchSpace.default(spec)
    again = space.controller(space.defaults())
    assert again.gains == spec.gains and again.rbf == spec.rbf


def test_a_campaign_spec_validation_runs_the_tuned_gains(tmp_path):
    # run_campaign accepts the written campaign file as it is
    path = write_study(tmp_path, trials=1)
    out = tmp_path / "out"
    run_tuning(path, out, duration=0.5, validate=False)
    results = run_campaign(out / "tuned_campaign.toml", tmp_path / "camp", duration=0.5,
                           samples=1, report=False)
    assert results.status["fxtsmc_rbf_residual_tuned"][0] == "finished"


def test_the_packaged_studies_load():
    from fxtrbf.app.tune import packaged_studies

    assert set(packaged_studies()) >= {"section5_tune", "ur5_sensing_tune", "panda_sensing_tune"}
    for name in packaged_studies():
        spec = load_study(name, trials=3, dt=0.004)
        assert spec.trials == 3 and spec.training.scenario.dt == 0.004
        assert spec.training.seed != spec.validation.seed
        assert spec.space.searched


def test_pareto_mode_returns_a_front_and_writes_its_figure(tmp_path):
    path = write_study(tmp_path, trials=4, extra='mode = "pareto"\n')
    study, tuned, _ = run_tuning(path, tmp_path / "out", duration=0.5, validate=False)
    assert len(study.directions) == 2
    front = study.best_trials
    assert front and all(len(t.values) == 2 for t in front)
    most_accurate = min(front, key=lambda t: t.values[0])
    assert tuned.gains == load_study(path).space.controller(most_accurate.params).gains
    assert (tmp_path / "out" / "figures" / "pareto.png").is_file()


@pytest.mark.parametrize("sampler, workers", [("cmaes", 1), ("tpe", 2)])
def test_other_samplers_and_parallel_trials(tmp_path, sampler, workers):
    pytest.importorskip("cmaes")
    path = write_study(tmp_path, trials=4)
    path.write_text(path.read_text().replace('sampler = "random"', f'sampler = "{sampler}"'))
    study, _, _ = run_tuning(path, tmp_path / "out", duration=0.5, workers=workers, validate=False)
    assert len([t for t in study.trials if t.state.is_finished()]) == 4
    assert study.trials[0].user_attrs.get("defaults") is True


def test_the_figures_imports_start_once_the_workers_run(tmp_path, monkeypatch):
    """matplotlib is imported beside the running trials, after the fork (not amid it), once."""
    import multiprocessing
    import threading

    from fxtrbf.app.tune import run

    calls = []
    monkeypatch.setattr(run, "_import_matplotlib", lambda: calls.append(
        (threading.current_thread().name, len(multiprocessing.active_children()))))
    path = write_study(tmp_path, trials=3)
    run_tuning(path, tmp_path / "out", duration=0.5, workers=2, validate=False)
    assert calls == [("fxtrbf-figure-imports", 2)]  # in its thread, with both workers forked
    assert (tmp_path / "out" / "figures" / "history.png").stat().st_size > 0


def test_track_runs_the_written_gains_beside_the_defaults(tmp_path, capsys):
    from fxtrbf.app.cli import main

    path = write_study(tmp_path, trials=1)
    run_tuning(path, tmp_path / "out", duration=0.3, validate=False)
    code = main(["track", "paper_arm", "--gains", str(tmp_path / "out" / "best_gains.toml"),
                 "--duration", "0.5", "--controller", "fxtsmc", "--out", str(tmp_path / "runs")])
    assert code == 0
    assert "FxTSMC-RBF (residual) (tuned)" in capsys.readouterr().out
    assert (tmp_path / "runs" / "paper_arm_fxtsmc_rbf_residual_tuned.npz").is_file()


def test_a_trial_chattering_more_than_the_defaults_is_pruned(tmp_path):
    path = write_study(tmp_path, trials=3, extra="max_chattering = 1e-6\n")
    study, tuned, _ = run_tuning(path, tmp_path / "out", duration=0.5, validate=False)
    assert study.trials[0].state.name == "COMPLETE"  # the defaults set the limit
    later = [t for t in study.trials[1:] if t.state.name != "PRUNED"
             or not t.user_attrs.get("prune_reason", "").startswith("refused")]
    assert later and all(t.user_attrs["prune_reason"].startswith("chatters") for t in later)
    assert tuned.gains == load_study(path).space.controller(study.trials[0].params).gains


def test_the_defaults_run_alone_first_and_must_finish(tmp_path):
    # trial 0 is the scenario's controller exactly (its automatic adaptation gain resolved)
    spec = load_study(write_study(tmp_path))
    scenario = spec.training.scenario
    base = scenario.controller("fxtsmc_rbf_residual")
    assert spec.space.controller(spec.space.defaults()).gains == base.gains
    # a scenario whose own gains diverge on the training plants: a clear error, not a study
    path = write_study(tmp_path, trials=3)
    (tmp_path / "campaign.toml").write_text(
        CAMPAIGN + '\n[[uncertainty]]\nparameter = "disturbance_amplitude"\njoint = "joint1"\n'
                   'distribution = "uniform"\nlow = 4000.0\nhigh = 5000.0\n')
    with pytest.raises(InvalidParameter, match="own gains .trial 0. did not finish"):
        run_tuning(path, tmp_path / "out", duration=0.5, workers=2, validate=False)


def test_more_trials_on_resume_validate_the_new_best_gains(tmp_path):
    path = write_study(tmp_path, trials=1)
    out = tmp_path / "out"
    run_tuning(path, out, duration=0.3)
    study, tuned, validation = run_tuning(path, out, trials=3, duration=0.3, resume=True)
    assert len(study.trials) == 3
    check_complete(out)
    assert set(validation.status[tuned.name]) == {"finished"}


def test_resume_with_another_study_file_is_refused(tmp_path):
    path = write_study(tmp_path, trials=1)
    out = tmp_path / "out"
    run_tuning(path, out, duration=0.3, validate=False)
    other = tmp_path / "other.toml"
    other.write_text(path.read_text().replace('name = "tiny_tune"', 'name = "other_tune"'))
    with pytest.raises(CampaignDatabaseError, match="not only 'other_tune'"):
        run_tuning(other, out, duration=0.3, resume=True, validate=False)
    seeded = tmp_path / "seeded.toml"
    seeded.write_text(path.read_text().replace("seed = 4", "seed = 5"))
    with pytest.raises(CampaignDatabaseError, match="another tuning file"):
        run_tuning(seeded, out, duration=0.3, resume=True, validate=False)


def test_a_study_keeps_its_name_and_its_reports_name_the_packaged_file():
    from fxtrbf.app.scenario.reader import as_given
    from fxtrbf.app.tune.spec import load_study

    spec = load_study("section5_tune")
    assert spec.name == "section5_tune"  # not the last gain of its [space] table
    assert as_given(spec.path, "studies") == "section5_tune"
    assert as_given("my/own_study.toml", "studies") == "my/own_study.toml"


def _trial_fields(trial) -> tuple:
    """What a trial holds, but for its clock times (only said to be there)."""
    return (trial.number, trial.state.name, trial.params, trial.distributions, trial.values,
            trial.intermediate_values, trial.user_attrs, trial.datetime_start is not None,
            (trial.datetime_complete is not None) == trial.state.is_finished())


@pytest.mark.parametrize("direct", [True, False], ids=["optuna's rows", "optuna's storage API"])
def test_the_study_file_holds_the_trials_of_the_study_in_memory(tmp_path, monkeypatch, direct):
    # refused before any run (too large an adaptation gain), pruned by the chattering limit,
    # reported steps and complete trials: the file optuna reads back holds each trial alike
    import optuna

    from fxtrbf.app.tune import record

    if not direct:  # optuna models record.py does not know: every write through its API
        monkeypatch.setattr(record._TrialRows, "of", classmethod(lambda cls, *args: None))
    extra = "max_chattering = 1.2\n[space.'rbf.adaptation_gain']\nlow = 0.5\nhigh = 60.0\n"
    path = write_study(tmp_path, trials=8, extra=extra)
    study, _, _ = run_tuning(path, tmp_path / "out", duration=0.5, validate=False)
    states = {t.state.name for t in study.trials}
    assert states == {"COMPLETE", "PRUNED"} and any(t.intermediate_values for t in study.trials)
    stored = optuna.load_study(study_name="tiny_tune",
                               storage=f"sqlite:///{tmp_path / 'out' / 'study.sqlite'}")
    assert [_trial_fields(t) for t in stored.trials] == [_trial_fields(t) for t in study.trials]


def test_infinite_values_and_nan_reports_are_stored_as_optuna_stores_them(tmp_path):
    # and the times as optuna stores them (UTC in optuna 5): a clock that is not UTC's reads
    # back the times the study in memory has
    import os
    import time

    import optuna

    clock = os.environ.get("TZ")
    os.environ["TZ"] = "Asia/Tokyo"
    time.tzset()
    try:
        _infinite_values_and_nan_reports(tmp_path, optuna)
    finally:
        if clock is None:
            del os.environ["TZ"]
        else:
            os.environ["TZ"] = clock
        time.tzset()


def _infinite_values_and_nan_reports(tmp_path, optuna):

    from fxtrbf.app.tune.record import StudyRecord
    from fxtrbf.app.tune.study import sqlite_storage

    cases = {"single": ([math.inf], [-math.inf], [1.5]), "pareto": ([math.inf, -2.0], [0.0, 1.0])}
    for name, told in cases.items():
        directions = ["minimize"] * len(told[0])
        storage = sqlite_storage(tmp_path / f"{name}.sqlite")
        optuna.create_study(storage=storage, study_name=name, directions=directions)
        record = StudyRecord.open(storage, name, optuna.samplers.RandomSampler(seed=1),
                                  optuna.pruners.NopPruner(), directions)
        assert record._rows is not None  # this optuna's models are those record.py knows
        for number, values in enumerate(told):
            trial = record.study.ask()
            trial.suggest_float("x", 1e-3, 1.0, log=True)
            trial.set_user_attr("tag", {"nested": [1, 2]})
            record.started(trial)
            if name == "single" and number == 0:
                for step, value in ((1, math.nan), (2, math.inf), (3, -math.inf), (4, 0.25)):
                    trial.report(value, step)
            trial.set_user_attr("tag", "changed at the end")
            record.ended(record.study.tell(trial, values if len(values) > 1 else values[0]))
        stored = optuna.load_study(study_name=name, storage=storage)
        # NaN != NaN: compare the reports' text
        assert [repr(_trial_fields(t)) for t in stored.trials] == \
            [repr(_trial_fields(t)) for t in record.study.trials]
        for ours, theirs in zip(record.study.trials, stored.trials):
            for field in ("datetime_start", "datetime_complete"):
                difference = getattr(ours, field) - getattr(theirs, field)
                assert abs(difference.total_seconds()) < 1.0, (field, difference)

