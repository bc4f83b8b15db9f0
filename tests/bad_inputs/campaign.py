"""Campaign files (``load_campaign``) key by key, and ``run_campaign``'s options and databases.

Each case writes a small campaign beside a small scenario (the scenario corpus's ``BASE``) and
loads it; the ``run_campaign`` cases run at most two samples for ``SHORT`` seconds.
"""

from __future__ import annotations

import sqlite3
from pathlib import Path

from fxtrbf.errors import (
    CampaignDatabaseError,
    InvalidParameter,
    InvalidScenario,
    OutputExists,
    RobotNotFound,
)

from .case import Case, bad, valid
from .common import DELETE, changed, toml, write
from .scenario import BASE as SCENARIO

ENTRY = "campaign"

#: The scenario of every campaign: two controllers, so that "controllers" can be checked.
SCENARIO_TWO = changed(SCENARIO, controllers={
    "ctc": {"type": "ctc", "gains": {"kp": 100.0, "kd": 20.0}},
    "smc": {"type": "smc", "gains": {"lam": 5.0, "kd": 20.0, "k": 2.0}}})

#: The campaign every case changes.
BASE = {
    "name": "probe_campaign",
    "description": "two controllers on masses drawn around the model's",
    "scenario": "scenario.toml",
    "controllers": ["ctc", "smc"],
    "samples": 2,
    "seed": 1,
    "sampler": "random",
    "chunk": 2,
    "worst": 0,
    "success": {"rmse": 0.01, "settling_band": 0.01},
    "uncertainty": [{"parameter": "mass_scale", "link": "*", "distribution": "uniform",
                     "low": 0.9, "high": 1.1}],
}


def _write(folder: Path, document: dict | str, scenario: dict | str = SCENARIO_TWO) -> Path:
    write(folder, "scenario.toml", toml(scenario) if isinstance(scenario, dict) else scenario)
    return write(folder, "campaign.toml", toml(document) if isinstance(document, dict) else document)


def _load(document, scenario=SCENARIO_TWO, **options):
    def call(folder: Path):
        from fxtrbf.app.campaign import load_campaign

        return load_campaign(_write(folder, document, scenario), **options)

    return call


def _case(label: str, match: str | None = None, /, **changes) -> Case:
    return bad(ENTRY, label, _load(changed(BASE, **changes)), InvalidScenario, match)


def _uncertainty(label: str, match: str, **fields) -> Case:
    item = {"parameter": "mass_scale", "link": "*", "distribution": "uniform", "low": 0.9,
            "high": 1.1, **fields}
    return bad(ENTRY, label, _load(changed(BASE, uncertainty=[item])), InvalidScenario, match)


def _file_cases() -> list[Case]:
    S = InvalidScenario
    return [
        bad(ENTRY, "file_missing", lambda d: __import__("fxtrbf.app.campaign", fromlist=["x"])
            .load_campaign(d / "none.toml"), S, "not found"),
        bad(ENTRY, "not_toml", _load("samples = [1,"), S, "not valid TOML"),
        bad(ENTRY, "not_utf8", _latin1, S, "not UTF-8"),
        bad(ENTRY, "deeply_nested", _load("x = " + "[" * 50_000 + "]" * 50_000), S, "too deeply"),
        _case("unknown_key", "workers: unknown key", workers=2),
        _case("name_with_slash", "name", name="../x"),
        _case("scenario_missing", "scenario: missing", scenario=DELETE),
        _case("scenario_not_found", "scenario: .*not found", scenario="nowhere.toml"),
        bad(ENTRY, "scenario_invalid", _load(BASE, changed(SCENARIO_TWO, run__dt=0.0)), S,
            "scenario: .*run.dt"),
        bad(ENTRY, "scenario_robot_unknown", _load(BASE, changed(SCENARIO_TWO, robot={"name": "x"})),
            RobotNotFound, "unknown robot 'x'"),
        _case("controllers_unknown", "controllers: 'pid' is not a controller", controllers=["pid"]),
        _case("controllers_empty", "controllers: needs distinct", controllers=[]),
        _case("controllers_repeated", "controllers: needs distinct", controllers=["ctc", "ctc"]),
        _case("controllers_string", "controllers: must be a list of strings", controllers="ctc"),
        _case("samples_zero", "samples: must be an integer >= 1", samples=0),
        _case("samples_float", "samples", samples=2.5),
        _case("samples_above_max", "samples", samples=11, max_samples=10),
        _case("samples_huge", "samples", samples=10**12),
        _case("max_samples_zero", "max_samples", max_samples=0),
        _case("seed_negative", "seed", seed=-1),
        _case("seed_huge", "seed", seed=2**40),
        _case("sampler_unknown", "sampler: must be one of", sampler="grid"),
        _case("base_plant_unknown", "base_plant: must be one of", base_plant="true"),
        _case("chunk_zero", "chunk", chunk=0),
        _case("worst_negative", "worst", worst=-1),
        _case("dt_zero", "dt", dt=0.0),
        _case("dt_above_0.1", "dt: must be <= 0.1", dt=0.5),
        _case("dt_string", "dt: must be a number", dt="0.001"),
        _case("sensing_negative_noise", "sensing.*position_noise", sensing={"position_noise": -1.0}),
        _case("sensing_unknown_key", "sensing.*unknown key", sensing={"noise": 1.0}),
        _case("payload_com_short", "payload.com: must have 3", payload={"com": [0.0, 0.0]}),
        _case("payload_link_unknown", "payload.link", payload={"link": "nope"},
              uncertainty=[{"parameter": "payload_mass", "distribution": "uniform", "low": 0.0,
                            "high": 1.0}]),
        _case("payload_unknown_key", "payload.mass: unknown key", payload={"mass": 1.0}),
        _case("disturbance_frequency_negative", "disturbance.frequency: must be >= 0",
              disturbance={"frequency": -1.0}),
        _case("success_rmse_zero", "success.rmse: must be > 0", success={"rmse": 0.0}),
        _case("success_band_negative", "success.settling_band", success={"settling_band": -0.1}),
        _case("success_unknown_key", "success.iae: unknown key", success={"iae": 1.0}),
        _case("uncertainty_missing", "at least one", uncertainty=DELETE),
        _case("uncertainty_not_tables", "uncertainty: must be an array of tables", uncertainty=5),
        _uncertainty("uncertainty_parameter_unknown", r"uncertainty\[0\].parameter: must be one of",
                     parameter="colour"),
        _uncertainty("uncertainty_parameter_missing", r"uncertainty\[0\].parameter: missing",
                     parameter=DELETE),
        _uncertainty("uncertainty_distribution_unknown", "distribution: must be one of",
                     distribution="beta"),
        _uncertainty("uncertainty_uniform_without_high", "needs both low and high", high=DELETE),
        _uncertainty("uncertainty_low_above_high", "low < high", low=1.2, high=1.1),
        _uncertainty("uncertainty_low_below_minimum", "must be > 0", low=-0.5),
        _uncertainty("uncertainty_normal_std_zero", "std: must be > 0", distribution="normal",
                     mean=1.0, std=0.0),
        _uncertainty("uncertainty_normal_mean_missing", "mean: missing", distribution="normal",
                     std=0.1),
        _uncertainty("uncertainty_lognormal_median_zero", "median: must be > 0",
                     distribution="lognormal", median=0.0, sigma=0.1, low=DELETE, high=DELETE),
        _uncertainty("uncertainty_link_unknown", r"uncertainty\[0\].link", link="nope"),
        _uncertainty("uncertainty_link_missing", r"uncertainty\[0\].link: missing", link=DELETE),
        _uncertainty("uncertainty_link_on_payload_mass", "one number for the whole arm",
                     parameter="payload_mass", low=0.0, high=1.0),
        _uncertainty("uncertainty_joint_unknown", r"uncertainty\[0\].joint", parameter="friction",
                     link=DELETE, joint="nope", low=0.0, high=0.1),
        _uncertainty("uncertainty_unknown_key", r"uncertainty\[0\].scale: unknown key", scale=2.0),
        _uncertainty("uncertainty_low_string", r"uncertainty\[0\].low: must be a number", low="0.9"),
        _case("uncertainty_repeated", "sampled twice", uncertainty=[
            BASE["uncertainty"][0], BASE["uncertainty"][0]]),
        _case("uncertainty_payload_com_alone", "without payload_mass", uncertainty=[
            {"parameter": "payload_com_x", "distribution": "uniform", "low": 0.0, "high": 0.1}]),
    ]


def _latin1(folder: Path):
    from fxtrbf.app.campaign import load_campaign

    write(folder, "scenario.toml", toml(SCENARIO_TWO))
    return load_campaign(write(folder, "campaign.toml",
                               toml(BASE).replace("around", "aut\xe9ur").encode("latin-1")))


def _option_cases() -> list[Case]:
    cases = []
    for name, value in (("zero", 0), ("negative", -1), ("float", 2.0), ("bool", True),
                        ("string", "2"), ("huge", 10**12)):
        cases.append(bad(ENTRY, f"load_samples_{name}", _load(BASE, samples=value), InvalidScenario,
                         "samples"))
    for name, value in (("zero", 0.0), ("negative", -1.0), ("nan", float("nan")),
                        ("inf", float("inf")), ("string", "1"), ("bool", True)):
        cases.append(bad(ENTRY, f"load_duration_{name}", _load(BASE, duration=value),
                         InvalidScenario, "duration"))
    for name, value in (("zero", 0.0), ("above_0.1", 0.5), ("nan", float("nan")), ("string", "0.001"),
                        ("bool", True)):
        cases.append(bad(ENTRY, f"load_dt_{name}", _load(BASE, dt=value), InvalidScenario, "dt"))
    return cases


def _run(out: str = "out", prepare=None, **options):
    """``run_campaign`` on the base campaign into ``folder/out`` (after ``prepare(folder)``)."""

    def call(folder: Path):
        from fxtrbf.app.campaign import run_campaign

        path = _write(folder, BASE)
        if prepare is not None:
            prepare(folder)
        args = {"duration": 0.05, "report": False, **options}
        return run_campaign(path, folder / out, **args)

    return call


def _finished(folder: Path) -> None:
    _run()(folder)


def _corrupt_database(folder: Path) -> None:
    _finished(folder)
    (folder / "out" / "campaign.sqlite").write_bytes(b"this is not a database" * 100)


def _foreign_database(folder: Path) -> None:
    _finished(folder)
    with sqlite3.connect(folder / "out" / "campaign.sqlite") as db:
        db.execute("DROP TABLE IF EXISTS meta")
        db.execute("CREATE TABLE IF NOT EXISTS other (x INTEGER)")


def _run_cases() -> list[Case]:
    P = InvalidParameter
    cases = []
    for name, value in (("zero", 0), ("negative", -1), ("float", 1.5), ("bool", True),
                        ("string", "2"), ("huge", 10**6)):
        cases.append(bad(ENTRY, f"run_workers_{name}", _run(workers=value), P, "workers"))
    cases += [
        bad(ENTRY, "run_resume_and_force", _run(resume=True, force=True), P, "not both"),
        bad(ENTRY, "run_scheduler_not_an_address", _run(scheduler="nowhere"), P, "scheduler"),
        bad(ENTRY, "run_scheduler_and_executor",
            lambda d: _run(scheduler="tcp://127.0.0.1:1", executor=object())(d), P, "not both"),
        bad(ENTRY, "run_spec_with_samples", lambda d: __import__(
            "fxtrbf.app.campaign", fromlist=["x"]).run_campaign(
                _load(BASE)(d), d / "out", samples=3), P, "samples="),
        bad(ENTRY, "run_out_is_a_file", _run(prepare=lambda d: write(d, "out", "a file")),
            OutputExists, "out"),
        bad(ENTRY, "run_out_holds_foreign_files",
            _run(prepare=lambda d: write(d, "out/notes.txt", "mine")), OutputExists, "notes.txt|not"),
        bad(ENTRY, "run_again_without_force", _run(prepare=_finished), OutputExists, "force|resume"),
        bad(ENTRY, "run_resume_corrupt_database", _run(resume=True, prepare=_corrupt_database),
            CampaignDatabaseError, "campaign.sqlite"),
        bad(ENTRY, "run_resume_foreign_database", _run(resume=True, prepare=_foreign_database),
            CampaignDatabaseError, "campaign.sqlite"),
        bad(ENTRY, "run_resume_other_campaign",
            lambda d: (_finished(d), _run(resume=True, samples=1)(d)), CampaignDatabaseError,
            "another campaign|differ|samples"),
        bad(ENTRY, "run_samples_a_billion",
            lambda d: _run(prepare=lambda f: _write(f, changed(BASE, samples=10**9,
                                                               max_samples=10**9)))(d),
            InvalidScenario, "GiB for the samples alone"),
        valid(ENTRY, "run_valid", _run()),
        valid(ENTRY, "run_valid_resume_finished", _run(resume=True, prepare=_finished)),
        valid(ENTRY, "run_valid_resume_before_any_run", _run(resume=True)),
        valid(ENTRY, "run_valid_force", _run(force=True, prepare=_finished)),
    ]
    return cases


def _valid_cases() -> list[Case]:
    from fxtrbf.app.campaign import packaged_campaigns

    def packaged(name):
        def call(folder: Path):
            from fxtrbf.app.campaign import load_campaign

            return load_campaign(name, samples=1, duration=0.05)

        return call

    return [valid(ENTRY, f"valid_packaged_{name}", packaged(name)) for name in packaged_campaigns()] + [
        valid(ENTRY, "valid_base", _load(BASE)),
        valid(ENTRY, "valid_without_optional_keys",
              _load({"scenario": "scenario.toml", "uncertainty": BASE["uncertainty"]})),
        valid(ENTRY, "valid_every_parameter", _load(changed(BASE, uncertainty=[
            {"parameter": p, **({"link": "*"} if p.endswith("_scale") else {}),
             **({"joint": "*"} if p in ("friction", "disturbance_amplitude") else {}),
             "distribution": "uniform", "low": lo, "high": hi}
            for p, lo, hi in (("mass_scale", 0.9, 1.1), ("com_scale", 0.9, 1.1),
                              ("inertia_scale", 0.9, 1.1), ("length_scale", 0.95, 1.05),
                              ("payload_mass", 0.0, 0.5), ("payload_com_x", -0.01, 0.01),
                              ("payload_com_y", -0.01, 0.01), ("payload_com_z", 0.0, 0.02),
                              ("friction", 0.0, 0.1), ("position_noise", 0.0, 1e-4),
                              ("velocity_noise", 0.0, 1e-3), ("delay", 0.0, 2.0),
                              ("jitter", 0.0, 1e-5), ("disturbance_amplitude", 0.0, 0.5),
                              ("disturbance_frequency", 0.1, 2.0))]))),
        valid(ENTRY, "valid_normal_and_lognormal", _load(changed(BASE, uncertainty=[
            {"parameter": "mass_scale", "link": "link1", "distribution": "normal", "mean": 1.0,
             "std": 0.1, "low": 0.7, "high": 1.3},
            {"parameter": "mass_scale", "link": "link2", "distribution": "lognormal",
             "median": 1.0, "sigma": 0.1}]))),
        valid(ENTRY, "valid_overrides", _load(BASE, samples=1, duration=0.02, dt=0.002)),
        valid(ENTRY, "valid_sensing_and_dt", _load(changed(BASE, dt=0.002, sensing={
            "position_noise": 1e-5, "velocity": "difference"}))),
    ]


CASES: list[Case] = _file_cases() + _option_cases() + _run_cases() + _valid_cases()
