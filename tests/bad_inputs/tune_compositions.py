"""Tuning files whose controller is a ``sliding_mode`` composition: the ``[space]`` names of its
parts (``surface.lam``, ``reaching.k1``, ``compensator.adaptation_gain``), nested or quoted,
and the ranges the parts' own checks refuse.

Each case writes the tuning corpus's campaign beside a scenario with three compositions and
loads a study of one of them (loading builds the search space and checks its bounds: no trial
runs).
"""

from __future__ import annotations

from pathlib import Path

from fxtrbf.errors import InvalidScenario

from .campaign import BASE as CAMPAIGN
from .campaign import SCENARIO_TWO
from .case import Case, bad, valid
from .common import changed, toml, write
from .tune import BASE as STUDY

ENTRY = "tune_compositions"

#: Three compositions beside the corpus scenario's CTC and SMC.
COMPOSITIONS = {
    "twisting": {"type": "sliding_mode",
                 "surface": {"type": "integral", "lam": 5.0},
                 "reaching": {"type": "super_twisting", "k1": 6.0, "k2": 20.0},
                 "compensator": {"type": "nominal"}},
    "learning": {"type": "sliding_mode",
                 "surface": {"type": "terminal"},
                 "reaching": {"type": "exponential", "k": 2.0, "kd": 0.0},
                 "compensator": {"type": "rbf", "nodes": 3, "widths": [1.0, 1.0, 1.0]}},
    "observing": {"type": "sliding_mode",
                  "surface": {"type": "nonsingular_terminal"},
                  "reaching": {"type": "power_rate"},
                  "compensator": {"type": "observer", "gain": 20.0}},
}
SCENARIO = changed(SCENARIO_TWO, controllers={**SCENARIO_TWO["controllers"], **COMPOSITIONS})
BASE = changed(STUDY, controller="twisting", compare=["smc"])


def _load(document: dict):
    def call(folder: Path):
        from fxtrbf.app.tune import load_study

        write(folder, "scenario.toml", toml(SCENARIO))
        write(folder, "campaign.toml", toml(changed(CAMPAIGN, controllers=["ctc", "smc",
                                                                          *COMPOSITIONS])))
        return load_study(write(folder, "study.toml", toml(document)))

    return call


def _case(label: str, match: str, controller: str = "twisting", /, **space) -> Case:
    return bad(ENTRY, label, _load(changed(BASE, controller=controller, space=space)),
               InvalidScenario, match)


def _cases() -> list[Case]:
    lam = {"low": 0.5, "high": 2.0}
    return [
        _case("unknown_part_gain", r"no tunable gain 'reaching.k3'; valid: surface.lam, "
              r"reaching.k1", **{"reaching.k3": lam}),
        _case("unknown_part", "PART.GAIN with PART one of surface, reaching, compensator",
              **{"law.k1": lam}),
        _case("bare_name", "did you mean 'surface.lam'", lam=lam),
        _case("flat_gains_name", "did you mean 'reaching.k1'", k1=lam),
        _case("compensator_without_gains", "no tunable gain 'compensator.gain'",
              **{"compensator.gain": lam}),
        _case("observer_gain_zero_factor", "observer gain must be a positive number", "observing",
              **{"compensator.gain": {"low": 0.0, "high": 1.0, "log": False}}),
        _case("zero_magnitude", "reaching.kd is 0 in the scenario's controller", "learning",
              **{"reaching.kd": lam}),
        _case("sigma_without_leakage", "compensator.sigma is tuned only with a leakage",
              "learning", **{"compensator.sigma": lam}),
        _case("width_with_explicit_widths", "compensator.width is not tuned with explicit widths",
              "learning", **{"compensator.width": lam}),
        _case("gamma_above_one", r"gamma must lie in \(0, 1\)", "learning",
              **{"surface.gamma": {"low": 0.5, "high": 1.2, "log": False}}),
        _case("guard_zero", "guard must be a positive number", "learning",
              **{"surface.guard": {"low": 0.0, "high": 0.1, "log": False}}),
        _case("rho_fixed_at_two", r"rho must lie in \(1, 2\)", "observing",
              **{"surface.rho": {"fixed": 2.0}}),
        _case("power_from_zero", r"power must lie in \(0, 1\)", "observing",
              **{"reaching.power": {"low": 0.0}}),
        _case("lam_log_from_zero", "log scale", **{"surface.lam": {"low": 0.0}}),
        _case("layer_negative", "boundary_layer must be >= 0",
              **{"reaching.boundary_layer": {"low": -1.0, "high": 1.0, "log": False}}),
        _case("nested_unknown_key", r"space.surface.lam.step: unknown key",
              surface={"lam": {"step": 1.0}}),
        _case("nested_and_quoted_twice", "given twice", **{"surface.lam": {"fixed": 1.0}},
              surface={"lam": {"fixed": 2.0}}),
        _case("every_part_gain_fixed", "nothing to tune", **{
            "surface.lam": {"fixed": 1.0}, "reaching.k1": {"fixed": 1.0},
            "reaching.k2": {"fixed": 1.0}, "reaching.boundary_layer": {"fixed": 0.05}}),
    ]


def _valid_cases() -> list[Case]:
    return [
        valid(ENTRY, "valid_each_composition", lambda folder: [
            _load(changed(BASE, controller=name))(folder) for name in COMPOSITIONS]),
        valid(ENTRY, "valid_nested_space", _load(changed(BASE, space={
            "surface": {"lam": {"low": 0.5, "high": 2.0}},
            "reaching": {"boundary_layer": {"fixed": 0.05}}}))),
        valid(ENTRY, "valid_quoted_space", _load(changed(BASE, space={
            "surface.lam": {"low": 0.5, "high": 2.0, "log": False},
            "reaching.k2": {"fixed": 1.5}}))),
    ]


CASES: list[Case] = _cases() + _valid_cases()
