"""Tuning files (``load_study``) key by key, with the load overrides and the packaged studies.

Each case writes a small study beside the campaign corpus's campaign and scenario and loads it
(loading builds the campaign, its scenario and the search space: no trial runs).
"""

from __future__ import annotations

from pathlib import Path

from fxtrbf.errors import InvalidScenario

from .campaign import BASE as CAMPAIGN
from .campaign import SCENARIO_TWO
from .case import Case, bad, valid
from .common import DELETE, changed, toml, write

ENTRY = "tune"

#: The study every case changes: tune CTC, compare with SMC.
BASE = {
    "name": "probe_tune",
    "campaign": "campaign.toml",
    "controller": "ctc",
    "compare": ["smc"],
    "trials": 4,
    "training_samples": 2,
    "validation_samples": 2,
    "sampler": "random",
    "seed": 0,
    "mode": "single",
    "quantile": 0.9,
    "max_saturation": 0.05,
    "cost": {"rmse": 1.0, "tv_rate": 0.1},
}


def _load(document: dict | str | bytes, campaign: dict = CAMPAIGN, **options):
    def call(folder: Path):
        from fxtrbf.app.tune import load_study

        write(folder, "scenario.toml", toml(SCENARIO_TWO))
        write(folder, "campaign.toml", toml(campaign))
        text = toml(document) if isinstance(document, dict) else document
        return load_study(write(folder, "study.toml", text), **options)

    return call


def _case(label: str, match: str | None = None, /, **changes) -> Case:
    return bad(ENTRY, label, _load(changed(BASE, **changes)), InvalidScenario, match)


def _cases() -> list[Case]:
    S = InvalidScenario
    cases = [
        bad(ENTRY, "file_missing",
            lambda d: __import__("fxtrbf.app.tune", fromlist=["x"]).load_study(d / "none.toml"), S,
            "not found"),
        bad(ENTRY, "not_toml", _load("trials = ="), S, "not valid TOML"),
        bad(ENTRY, "not_utf8", _load(toml(BASE).replace("probe_tune", "r\xe9glage").encode("latin-1")),
            S, "not UTF-8"),
        bad(ENTRY, "deeply_nested", _load("x = " + "[" * 50_000 + "]" * 50_000), S, "too deeply"),
        _case("unknown_key", "budget: unknown key", budget=10),
        _case("name_with_slash", "name", name="a/b"),
        _case("campaign_missing", "campaign: missing", campaign=DELETE),
        _case("campaign_not_found", "campaign: .*not found", campaign="none.toml"),
        bad(ENTRY, "campaign_invalid", _load(BASE, changed(CAMPAIGN, samples=0)), S,
            "campaign: .*samples"),
        _case("controller_missing", "controller: missing", controller=DELETE),
        _case("controller_unknown", "controller: 'pid' is not a controller", controller="pid"),
        _case("compare_unknown", "compare: 'pid' must be another controller", compare=["pid"]),
        _case("compare_itself", "compare: 'ctc' must be another controller", compare=["ctc"]),
        _case("compare_string", "compare: must be a list of strings", compare="smc"),
        _case("trials_zero", "trials", trials=0),
        _case("trials_huge", "trials", trials=10**7),
        _case("trials_float", "trials", trials=2.5),
        _case("training_samples_zero", "training_samples", training_samples=0),
        _case("validation_samples_huge", "validation_samples", validation_samples=10**7),
        _case("training_seed_negative", "training_seed", training_seed=-1),
        _case("seeds_equal", "validation_seed: must differ", training_seed=3, validation_seed=3),
        _case("sampler_unknown", "sampler: must be one of", sampler="grid"),
        _case("seed_negative", "seed", seed=-1),
        _case("mode_unknown", "mode: must be one of", mode="multi"),
        _case("quantile_zero", "quantile: must be > 0", quantile=0.0),
        _case("quantile_above_one", "quantile: must be <= 1", quantile=1.5),
        _case("quantile_string", "quantile: must be a number", quantile="0.9"),
        _case("max_saturation_above_one", "max_saturation", max_saturation=2.0),
        _case("cost_unknown_metric", "cost.iae: unknown key", cost={"iae": 1.0}),
        _case("cost_negative", "cost.rmse: must be >= 0", cost={"rmse": -1.0}),
        _case("cost_all_zero", "at least one cost weight", cost={"rmse": 0.0, "tv_rate": 0.0}),
        _case("cost_not_a_table", "must be a table", cost=5),
        _case("space_unknown_gain", "no tunable gain 'k9'", space={"k9": {"low": 1.0, "high": 2.0}}),
        _case("space_low_above_high", "low < high", space={"kp": {"low": 2.0, "high": 1.0}}),
        _case("space_log_low_zero", "log scale", space={"kp": {"low": 0.0, "high": 1.0}}),
        _case("space_unknown_key", "space.kp.step: unknown key", space={"kp": {"step": 0.1}}),
        _case("space_log_string", "space.kp.log: must be true or false", space={"kp": {"log": "yes"}}),
        _case("space_low_nan", "space.kp.low: must be finite", space={"kp": {"low": float("nan")}}),
        _case("space_not_a_table", "must be a table", space={"kp": 1.0}),
        _case("space_every_gain_fixed", "nothing to tune",
              space={"kp": {"fixed": 1.0}, "kd": {"fixed": 1.0}}),
    ]
    for name, value in (("zero", 0), ("negative", -1), ("bool", True), ("string", "4"),
                        ("huge", 10**7)):
        cases.append(bad(ENTRY, f"load_trials_{name}", _load(BASE, trials=value), S, "trials"))
    for name, value in (("zero", 0.0), ("nan", float("nan")), ("string", "1")):
        cases.append(bad(ENTRY, f"load_duration_{name}", _load(BASE, duration=value), S,
                         "duration"))
        cases.append(bad(ENTRY, f"load_dt_{name}", _load(BASE, dt=value), S, "dt"))
    return cases


def _valid_cases() -> list[Case]:
    from fxtrbf.app.tune import packaged_studies

    def packaged(name):
        def call(folder: Path):
            from fxtrbf.app.tune import load_study

            return load_study(name, trials=1, duration=0.05)

        return call

    return [valid(ENTRY, f"valid_packaged_{name}", packaged(name)) for name in packaged_studies()] + [
        valid(ENTRY, "valid_base", _load(BASE)),
        valid(ENTRY, "valid_minimal", _load({"campaign": "campaign.toml", "controller": "ctc"})),
        valid(ENTRY, "valid_space_changes", _load(changed(BASE, space={
            "kp": {"low": 0.5, "high": 2.0, "log": False}, "kd": {"fixed": 1.0}}))),
        valid(ENTRY, "valid_pareto", _load(changed(BASE, mode="pareto", sampler="tpe"))),
        valid(ENTRY, "valid_overrides", _load(BASE, trials=2, duration=0.02, dt=0.002)),
    ]


CASES: list[Case] = _cases() + _valid_cases()
