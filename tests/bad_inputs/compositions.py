"""Compositions: ``SlidingMode``, ``Composition``, every part of ``fxtrbf.control.sliding``, and the
``type = "sliding_mode"`` tables of scenario files.

Classes of bad input: an unknown part name or a part of the wrong type; each part's gains out of
range (every field with values of every bad kind); combinations the rules refuse (super-twisting
with the nonsingular terminal surface, a model-free compensator through M(q), the observer
without it); what needs the model or the period (a per-joint gain of the wrong length, an
observer gain too large for the period, a period too long for the gains); saved states of another
composition; and scenario tables with unknown keys, a missing part type, a part's gains out of
range, a mode on a compensator that has none, or a refused combination.
"""

from __future__ import annotations

import numpy as np

from fxtrbf.errors import InvalidParameter, InvalidScenario

from .case import Case, bad, valid
from .common import DELETE, SHORT, arm, changed, toml, write

ENTRY = "compositions"
NAN, INF = float("nan"), float("inf")

#: Values no positive gain takes.
BAD_GAINS = (("zero", 0.0), ("negative", -1.0), ("nan", NAN), ("inf", INF), ("string", "5"),
             ("bool", True), ("none", None), ("huge", 1e300), ("empty_list", []),
             ("nan_in_list", [1.0, NAN]))
BAD_LAYERS = (("negative", -0.1), ("nan", NAN), ("inf", INF), ("string", "0.1"), ("bool", True))


def _exponent(low: float, high: float) -> tuple:
    return (("low", low), ("high", high), ("below", low - 0.5), ("nan", NAN), ("string", "0.5"),
            ("bool", True), ("none", None))


def _parts():
    from fxtrbf.control.sliding import compensators, reaching_laws, surfaces

    return {
        surfaces.Linear: {"lam": BAD_GAINS},
        surfaces.Integral: {"lam": BAD_GAINS},
        surfaces.Terminal: {"beta": BAD_GAINS, "gamma": _exponent(0.0, 1.0),
                            "guard": (("zero", 0.0), ("negative", -0.01), ("nan", NAN),
                                      ("string", "0.01"))},
        surfaces.NonsingularTerminal: {"beta": BAD_GAINS, "rho": _exponent(1.0, 2.0)},
        surfaces.FastTerminal: {"alpha": BAD_GAINS, "beta": BAD_GAINS,
                                "gamma": _exponent(0.0, 1.0)},
        surfaces.FixedTime: {"c1": BAD_GAINS, "c2": BAD_GAINS,
                             "mu": (("zero", 0.0), ("above_1_over_e", 0.5), ("nan", NAN)),
                             "delta": (("one", 1.0), ("nan", NAN), ("string", "2"))},
        reaching_laws.ConstantRate: {"k": BAD_GAINS, "boundary_layer": BAD_LAYERS},
        reaching_laws.Exponential: {"k": BAD_GAINS, "boundary_layer": BAD_LAYERS,
                                    "kd": (("negative", -1.0), ("nan", NAN), ("string", "1"))},
        reaching_laws.PowerRate: {"k": BAD_GAINS, "power": _exponent(0.0, 1.0),
                                  "boundary_layer": BAD_LAYERS},
        reaching_laws.FixedTime: {"k1": BAD_GAINS, "k3": BAD_GAINS,
                                  "v1": (("one", 1.0), ("nan", NAN)),
                                  "v2": _exponent(0.0, 1.0), "boundary_layer": BAD_LAYERS,
                                  "smoothing": (("unknown", "min"), ("none", None)),
                                  "linear_fractional": (("string", "yes"), ("int", 1))},
        reaching_laws.SuperTwisting: {"k1": BAD_GAINS, "k2": BAD_GAINS,
                                      "boundary_layer": BAD_LAYERS},
        compensators.DisturbanceObserver: {"gain": (("zero", 0.0), ("negative", -5.0),
                                                    ("nan", NAN), ("inf", INF), ("string", "5"),
                                                    ("bool", True))},
        compensators.RBF: {"mode": (("unknown", "hybrid"), ("none", None)),
                           "params": (("dict", {"nodes": 7}), ("number", 7))},
    }


def _part_call(cls, field: str | None = None, value=None):
    def call(folder):
        from fxtrbf.control import SlidingMode
        from fxtrbf.control.sliding import reaching_laws, surfaces

        part = cls(**({} if field is None else {field: value}))
        if issubclass(cls, surfaces.Surface):
            return SlidingMode(arm(), surface=part)
        if issubclass(cls, reaching_laws.ReachingLaw):
            return SlidingMode(arm(), reaching=part)
        return SlidingMode(arm(), "linear", "exponential", part)

    return call


def _part_cases() -> list[Case]:
    cases = []
    for cls, fields in _parts().items():
        for field, values in fields.items():
            for label, value in values:
                cases.append(bad(ENTRY, f"{cls.__module__.rsplit('.', 1)[1]}.{cls.__name__}_"
                                        f"{field}_{label}", _part_call(cls, field, value),
                                 InvalidParameter, field if field != "params" else "params"))
        cases.append(valid(ENTRY, f"{cls.__module__.rsplit('.', 1)[1]}.{cls.__name__}_defaults",
                           _part_call(cls)))
    return cases


def _controller(*args, **options):
    def call(folder):
        from fxtrbf.control import SlidingMode

        return SlidingMode(arm(), *args, **options)

    return call


def _parts_of(surface=None, reaching=None, compensator=None, **options):
    """A call building parts inside the worker (the corpus imports fxtrbf.control.sliding lazily)."""
    def call(folder):
        from fxtrbf.control import SlidingMode
        from fxtrbf.control.sliding import compensators, reaching_laws, surfaces

        made = [f(surfaces, reaching_laws, compensators) if callable(f) else f
                for f in (surface, reaching, compensator)]
        defaults = ("fixed_time", "fixed_time", "nominal")
        return SlidingMode(arm(), *[m if m is not None else d for m, d in zip(made, defaults)],
                           **options)

    return call


def _state_case():
    def call(folder):
        from fxtrbf.control import SlidingMode

        source = SlidingMode(arm(), "integral", "exponential")
        source.step(0.0, *[np.zeros(2)] * 5)
        SlidingMode(arm(), "integral", "super_twisting").set_state(source.get_state())

    return call


def _controller_cases() -> list[Case]:
    m = InvalidParameter
    return [
        bad(ENTRY, "surface_unknown_name", _controller("sliding"), m, "unknown surface"),
        bad(ENTRY, "surface_a_number", _controller(5.0), m, "surface must be one of"),
        bad(ENTRY, "surface_a_law", _parts_of(lambda s, r, c: r.Exponential()), m,
            "surface must be one of"),
        bad(ENTRY, "reaching_unknown_name", _controller("linear", "twisting"), m,
            "unknown reaching law"),
        bad(ENTRY, "reaching_none", _controller("linear", None), m, "reaching law must be one of"),
        bad(ENTRY, "compensator_unknown_name", _controller("linear", "exponential", "model"), m,
            "unknown compensator"),
        bad(ENTRY, "compensator_a_dict", _controller("linear", "exponential", {"type": "rbf"}), m,
            "compensator must be one of"),
        bad(ENTRY, "super_twisting_with_nonsingular_terminal",
            _controller("nonsingular_terminal", "super_twisting"), m, "relative degree one"),
        bad(ENTRY, "model_free_through_mass_matrix",
            _controller("linear", "exponential", "none", scaling="mass_matrix"), m, "model-free"),
        bad(ENTRY, "rbf_paper_through_mass_matrix",
            _parts_of("linear", "exponential", lambda s, r, c: c.RBF("paper"), scaling="mass_matrix"),
            m, "model-free"),
        bad(ENTRY, "observer_with_torque_gains",
            _controller("linear", "exponential", "observer", scaling="none"), m, "mass_matrix"),
        bad(ENTRY, "scaling_unknown", _controller(scaling="joint"), m, "scaling must be one of"),
        bad(ENTRY, "scaling_a_number", _controller(scaling=1), m, "scaling must be one of"),
        bad(ENTRY, "gain_wrong_length", _parts_of(lambda s, r, c: s.Linear(lam=(1.0, 2.0, 3.0))),
            m, "2 numbers|one per joint"),
        bad(ENTRY, "observer_gain_too_large_for_the_period",
            _parts_of("linear", "exponential", lambda s, r, c: c.DisturbanceObserver(5000.0)), m,
            "observer gain"),
        bad(ENTRY, "period_too_long_for_the_gains",
            _parts_of("linear", lambda s, r, c: r.Exponential(k=80.0, boundary_layer=0.01)), m,
            "control period"),
        bad(ENTRY, "period_zero", _controller(period=0.0), m, "period"),
        # integers too large for a float (fuzz_found): refused naming the setting, not a raw
        # OverflowError nor accepted
        bad(ENTRY, "layer_huge_int", _parts_of(
            "linear", lambda s, r, c: r.ConstantRate(boundary_layer=10**400)), m, "boundary_layer"),
        bad(ENTRY, "fixed_time_delta_huge_int", _parts_of(
            lambda s, r, c: s.FixedTime(delta=10**400), "fixed_time"), m, "delta"),
        bad(ENTRY, "power_rate_power_array", _parts_of(
            "linear", lambda s, r, c: r.PowerRate(power=__import__("numpy").array([0.5]))), m,
            "power"),
        bad(ENTRY, "observer_gain_huge_int", _parts_of(
            "linear", "exponential", lambda s, r, c: c.DisturbanceObserver(10**400)), m,
            "observer gain"),
        bad(ENTRY, "smoothing_unhashable", _parts_of(
            "fixed_time", lambda s, r, c: r.FixedTime(smoothing={"max": 1})), m, "smoothing"),
        bad(ENTRY, "model_a_name", lambda folder: __import__(
            "fxtrbf").SlidingMode("paper_arm"), m, "RobotModel"),
        bad(ENTRY, "state_of_another_composition", _state_case(), m, "another controller"),
        bad(ENTRY, "composition_wrong_type_for_the_registry", lambda folder: __import__(
            "fxtrbf").build_controller("sliding_mode", arm(), gains={"surface": "linear"}), m,
            "Composition"),
        valid(ENTRY, "valid_by_names", _controller("fast_terminal", "super_twisting", "observer")),
        valid(ENTRY, "valid_model_free_inertia", _controller("linear", "exponential", "none")),
        valid(ENTRY, "valid_per_joint_gains",
              _parts_of(lambda s, r, c: s.Terminal(beta=(4.0, 2.0)),
                        lambda s, r, c: r.SuperTwisting(k1=(6.0, 3.0), k2=(20.0, 10.0)))),
    ]


# ---------------------------------------------------------------------------------- files
BASE = {
    "name": "probe",
    "description": "the paper's arm holding a pose",
    "run": {"duration": SHORT, "dt": 0.001, "substeps": 1, "error_bound": 1.0},
    "robot": {"name": "paper_arm"},
    "reference": {"kind": "quintic", "start": [0.3, 0.6], "goal": [0.35, 0.65], "t0": 0.0,
                  "duration": 1.0},
    "controllers": {"composed": {
        "type": "sliding_mode", "label": "composed",
        "surface": {"type": "linear", "lam": 5.0},
        "reaching": {"type": "super_twisting", "k1": 6.0, "k2": 20.0},
        "compensator": {"type": "nominal"},
    }},
}


def _file(document):
    def call(folder):
        from fxtrbf.app.scenario import load_scenario

        scenario = load_scenario(write(folder, "scenario.toml", toml(document)))
        return scenario.run(scenario.controllers[0].name, duration=SHORT)

    return call


def _file_case(label: str, match: str, **changes) -> Case:
    return bad(ENTRY, f"file_{label}", _file(changed(BASE, **changes)), InvalidScenario, match)


def _file_cases() -> list[Case]:
    at = "controllers__composed__"
    return [
        _file_case("surface_type_unknown", "surface.type: must be one of",
                   **{at + "surface__type": "sliding"}),
        _file_case("surface_type_missing", "surface.type: missing",
                   **{at + "surface": {"lam": 5.0}}),
        _file_case("surface_type_a_number", "surface.type: must be a string",
                   **{at + "surface__type": 3}),
        _file_case("surface_a_string", "must be a table", **{at + "surface": "linear"}),
        _file_case("surface_gain_unknown", "surface.beta: unknown key",
                   **{at + "surface__beta": 1.0}),
        _file_case("surface_gain_negative", "lam must be > 0", **{at + "surface__lam": -5.0}),
        _file_case("surface_gain_a_string", "lam must be", **{at + "surface__lam": "5"}),
        _file_case("surface_gain_a_table", "must be a number", **{at + "surface__lam": {"a": 1}}),
        _file_case("reaching_type_unknown", "reaching.type: must be one of",
                   **{at + "reaching__type": "twisting"}),
        _file_case("reaching_gain_nan_like", "k2 must be > 0", **{at + "reaching__k2": 0.0}),
        _file_case("reaching_layer_negative", "boundary_layer must be >= 0",
                   **{at + "reaching__boundary_layer": -1.0}),
        _file_case("compensator_type_unknown", "compensator.type: must be one of",
                   **{at + "compensator__type": "kalman"}),
        _file_case("compensator_mode_without_rbf", "mode: applies only",
                   **{at + "compensator__mode": "paper"}),
        _file_case("compensator_rbf_mode_unknown", "mode: must be one of",
                   **{at + "compensator": {"type": "rbf", "mode": "hybrid"}}),
        _file_case("compensator_rbf_nodes_zero", "nodes must be an integer",
                   **{at + "compensator": {"type": "rbf", "nodes": 0}}),
        _file_case("compensator_rbf_unknown_key", "unknown key",
                   **{at + "compensator": {"type": "rbf", "k1": 3.0}}),
        _file_case("compensator_observer_gain_zero", "observer gain",
                   **{at + "compensator": {"type": "observer", "gain": 0.0}}),
        _file_case("super_twisting_with_nonsingular_terminal", "relative degree one",
                   **{at + "surface": {"type": "nonsingular_terminal"}}),
        _file_case("model_free_through_mass_matrix", "model-free",
                   **{at + "compensator__type": "none", at + "scaling": "mass_matrix"}),
        _file_case("scaling_unknown", "scaling: must be one of", **{at + "scaling": "joint"}),
        _file_case("gains_table", "gains: unknown key|unknown key", **{at + "gains": {"lam": 5.0}}),
        _file_case("mode_at_controller_level", "unknown key", **{at + "mode": "paper"}),
        _file_case("rbf_at_controller_level", "unknown key", **{at + "rbf": {"nodes": 7}}),
        _file_case("gain_wrong_length", "one per joint|2 numbers",
                   **{at + "surface__lam": [5.0, 5.0, 5.0]}),
        valid(ENTRY, "file_valid", _file(BASE)),
        valid(ENTRY, "file_valid_defaults_for_absent_parts",
              _file(changed(BASE, **{at + "surface": DELETE, at + "reaching": DELETE}))),
        valid(ENTRY, "file_valid_rbf_compensator",
              _file(changed(BASE, **{at + "compensator": {"type": "rbf", "mode": "residual",
                                                          "nodes": 5, "width": 2.0}}))),
    ]


CASES: list[Case] = [*_part_cases(), *_controller_cases(), *_file_cases()]
