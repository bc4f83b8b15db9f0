"""Controllers: every constructor of ``fxtrbf.control``, the gain dataclasses, ``RBFParameters``,
``build_controller``, and the per-tick calls ``update`` / ``preview`` / ``step``.

Gains are tried field by field with values of every bad kind; ``update`` with each vector
argument bad in turn. ``step`` is the documented unchecked fast path: only what it does check
(time order, a non-finite torque) is in the corpus; wrong shapes there are undefined behaviour.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from fxtrbf.control import (
    ComputedTorque,
    CTCGains,
    FixedTimeGains,
    FixedTimeSMC,
    FixedTimeSMCRBF,
    SlidingModeControl,
    SMCGains,
    build_controller,
)
from fxtrbf.control.sliding.rbf import RBFParameters
from fxtrbf.errors import InvalidParameter, InvalidState

from .case import Case, bad, valid
from .common import arm, write
from .model import BAD_VECTORS

ENTRY = "controllers"

NAN, INF = float("nan"), float("inf")

#: Values no gain takes: (name, value).
BAD_GAINS = (
    ("zero", 0.0), ("negative", -1.0), ("nan", NAN), ("inf", INF), ("string", "5"),
    ("bool", True), ("complex", 1j), ("huge_int", 10**400), ("none", None), ("empty_list", []),
    ("nested_list", [[1.0, 2.0]]), ("dict", {"a": 1.0}), ("nan_in_list", [1.0, NAN]),
    ("string_in_list", [1.0, "2"]),
)


def _gain_cases() -> list[Case]:
    cases = []
    per_field = {
        FixedTimeGains: {
            "c1": BAD_GAINS, "c2": BAD_GAINS, "k1": BAD_GAINS, "k2": BAD_GAINS, "k3": BAD_GAINS,
            "mu": (("zero", 0.0), ("above_1_over_e", 0.5), ("nan", NAN), ("string", "0.1"),
                   ("bool", True), ("list", [0.1])),
            "delta": (("one", 1.0), ("below_one", 0.5), ("nan", NAN), ("inf", INF), ("string", "2")),
            "v1": (("one", 1.0), ("nan", NAN), ("inf", INF), ("bool", True), ("list", [1.5])),
            "v2": (("zero", 0.0), ("one", 1.0), ("nan", NAN), ("string", "0.5")),
            "boundary_layer": (("negative", -0.1), ("nan", NAN), ("inf", INF), ("string", "0.1"),
                               ("bool", False)),
            "smoothing": (("unknown", "min"), ("int", 0), ("none", None)),
            "linear_fractional": (("string", "yes"), ("int", 1), ("none", None)),
            "scaling": (("unknown", "joint"), ("int", 1), ("none", None)),
        },
        SMCGains: {
            "lam": BAD_GAINS, "k": BAD_GAINS,
            "kd": (("negative", -1.0), ("nan", NAN), ("inf", INF), ("string", "1"), ("bool", True),
                   ("huge_int", 10**400)),
            "boundary_layer": (("zero", 0.0), ("negative", -1.0), ("nan", NAN), ("string", "0.1"),
                               ("bool", True)),
            "scaling": (("unknown", "joint"), ("none", None)),
        },
        CTCGains: {"kp": BAD_GAINS, "kd": BAD_GAINS},
        RBFParameters: {
            "nodes": (("zero", 0), ("negative", -3), ("float", 7.0), ("bool", True), ("string", "7"),
                      ("million", 10**6)),
            "width": (("zero", 0.0), ("nan", NAN), ("inf", INF), ("string", "1")),
            "adaptation_gain": (("zero", 0.0), ("negative", -1.0), ("inf", INF), ("string", "1"),
                                ("bool", True)),
            "leakage": (("unknown", "tau"), ("none", None)),
            "sigma": (("negative", -1.0), ("nan", NAN), ("inf", INF), ("string", "0.1"),
                      ("bool", True), ("none", None)),
            "error_scale": (("zero", 0.0), ("nan", NAN)),
            "error_rate_scale": (("negative", -1.0), ("string", "1")),
            "velocity_scale": (("zero", 0.0), ("inf", INF)),
            "acceleration_scale": (("negative", -5.0), ("bool", True)),
            "widths": (("zero", (0.0,) * 7), ("nan", (NAN,) * 7), ("string", "1"),
                       ("ragged", ((1.0,), 2.0))),
            "centres": (("nan", ((NAN,) * 10,) * 7), ("string", "centre"),
                        ("ragged", ((0.0,) * 10, (0.0,)))),
            "sign": (("unknown", "minus"), ("none", None)),
            "normalise_inputs": (("string", "yes"), ("int", 1)),
        },
    }
    for cls, fields in per_field.items():
        for field, values in fields.items():
            for name, value in values:
                cases.append(bad(ENTRY, f"{cls.__name__}_{field}_{name}",
                                 _gains(cls, field, value), InvalidParameter, field))
        cases.append(valid(ENTRY, f"{cls.__name__}_valid_defaults", _gains(cls)))
    cases += [
        valid(ENTRY, "FixedTimeGains_valid_per_joint", _gains(FixedTimeGains, "k1", (5.0, 2.0))),
        valid(ENTRY, "FixedTimeGains_valid_ints", _gains(FixedTimeGains, "c1", 5)),
        valid(ENTRY, "FixedTimeGains_valid_numpy_float", _gains(FixedTimeGains, "k3", np.float64(2))),
        # numpy gains: the first thing a numpy user writes (arrays come back as tuples of floats)
        *[valid(ENTRY, f"{cls.__name__}_valid_numpy_{name}", _gains(cls, field, value))
          for cls, field in ((FixedTimeGains, "k1"), (SMCGains, "lam"), (CTCGains, "kp"))
          for name, value in (("int_array", np.array([3, 4])), ("float32", np.float32(2.5)),
                              ("float64_array", np.array([2.0, 3.0])),
                              ("longdouble", np.longdouble(2.0)), ("read_only", _read_only()),
                              ("strided", np.arange(1.0, 5.0)[::2]), ("length_one", np.array([2.0])),
                              ("zero_dimensional", np.array(2.0)))],
        valid(ENTRY, "FixedTimeGains_valid_no_boundary_layer",
              _gains(FixedTimeGains, "boundary_layer", 0.0)),
        valid(ENTRY, "SMCGains_valid_kd_zero", _gains(SMCGains, "kd", 0.0)),
        valid(ENTRY, "RBFParameters_valid_explicit_layout",
              _gains(RBFParameters, "centres", ((0.0,) * 10,) * 3, widths=(1.0, 1.0, 1.0))),
    ]
    return cases


def _read_only() -> np.ndarray:
    array = np.array([2.0, 3.0])
    array.setflags(write=False)
    return array


def _gains(cls, field: str | None = None, value=None, **more):
    def call(folder: Path):
        options = dict(more)
        if field is not None:
            options[field] = value
        gains = cls(**options)
        # a per-joint gain of the wrong length is caught when a controller is built on it
        if cls is FixedTimeGains:
            FixedTimeSMC(arm(), gains)
        elif cls is SMCGains:
            SlidingModeControl(arm(), gains)
        elif cls is CTCGains:
            ComputedTorque(arm(), gains)
        else:
            FixedTimeSMCRBF(arm(), rbf=gains)
        return gains

    return call


CONSTRUCTORS = {
    "FixedTimeSMC": lambda **o: FixedTimeSMC(arm(), **o),
    "FixedTimeSMCRBF": lambda **o: FixedTimeSMCRBF(arm(), **o),
    "SlidingModeControl": lambda **o: SlidingModeControl(arm(), **o),
    "ComputedTorque": lambda **o: ComputedTorque(arm(), **o),
}


def _build(name: str, **options):
    return lambda folder: CONSTRUCTORS[name](**options)


def _constructor_cases() -> list[Case]:
    cases = []
    wrong_gains = {"FixedTimeSMC": SMCGains(), "FixedTimeSMCRBF": CTCGains(),
                   "SlidingModeControl": FixedTimeGains(), "ComputedTorque": SMCGains()}
    points = (np.zeros((3, 2)), np.zeros((3, 2)), np.zeros((3, 2)))
    for name, make in CONSTRUCTORS.items():
        cls = type(make()).__mro__[0]
        cases += [
            bad(ENTRY, f"{name}_model_a_name", lambda d, c=cls: c("paper_arm"), InvalidParameter,
                "RobotModel"),
            bad(ENTRY, f"{name}_model_none", lambda d, c=cls: c(None), InvalidParameter, "RobotModel"),
            bad(ENTRY, f"{name}_gains_wrong_type", _build(name, gains=wrong_gains[name]),
                InvalidParameter, "gains"),
            bad(ENTRY, f"{name}_gains_a_dict", _build(name, gains={"k1": 5.0}), InvalidParameter,
                "gains"),
            bad(ENTRY, f"{name}_gains_a_number", _build(name, gains=5.0), InvalidParameter, "gains"),
            bad(ENTRY, f"{name}_gain_wrong_length",
                _build(name, gains=dataclasses.replace(_default_gains(name), **_three(name))),
                InvalidParameter, "one per joint|2 numbers"),
            bad(ENTRY, f"{name}_saturate_string", _build(name, saturate="no"), InvalidParameter,
                "saturate"),
            bad(ENTRY, f"{name}_operating_points_a_number", _build(name, operating_points=5),
                InvalidParameter, "operating_points"),
            bad(ENTRY, f"{name}_operating_points_two", _build(name, operating_points=points[:2]),
                InvalidParameter, "operating_points"),
            bad(ENTRY, f"{name}_operating_points_nan",
                _build(name, operating_points=(np.full((3, 2), NAN),) + points[1:]),
                InvalidParameter, "operating_points"),
            bad(ENTRY, f"{name}_operating_points_wide",
                _build(name, operating_points=(np.zeros((3, 3)),) * 3), InvalidParameter,
                "operating_points"),
            bad(ENTRY, f"{name}_operating_points_empty",
                _build(name, operating_points=(np.zeros((0, 2)),) * 3), InvalidParameter,
                "operating_points"),
            bad(ENTRY, f"{name}_operating_points_strings",
                _build(name, operating_points=([["0", "0"]],) * 3), InvalidParameter,
                "operating_points"),
            bad(ENTRY, f"{name}_operating_points_complex",
                _build(name, operating_points=(np.zeros((3, 2)) + 1j,) * 3), InvalidParameter,
                "operating_points"),
            valid(ENTRY, f"{name}_valid_defaults", _build(name)),
            valid(ENTRY, f"{name}_valid_operating_points", _build(name, operating_points=points)),
            valid(ENTRY, f"{name}_valid_no_saturation", _build(name, saturate=False)),
        ]
        for label, period in (("zero", 0.0), ("negative", -1e-3), ("nan", NAN), ("inf", INF),
                              ("string", "0.001"), ("bool", True), ("none", None),
                              ("huge", 1e300), ("complex", 1e-3j)):
            cases.append(bad(ENTRY, f"{name}_period_{label}", _build(name, period=period),
                             InvalidParameter, "period"))
    cases += [
        bad(ENTRY, "FixedTimeSMCRBF_rbf_wrong_type", _build("FixedTimeSMCRBF", rbf=FixedTimeGains()),
            InvalidParameter, "rbf"),
        bad(ENTRY, "FixedTimeSMCRBF_rbf_a_dict", _build("FixedTimeSMCRBF", rbf={"nodes": 7}),
            InvalidParameter, "rbf"),
        bad(ENTRY, "FixedTimeSMCRBF_mode_unknown", _build("FixedTimeSMCRBF", mode="hybrid"),
            InvalidParameter, "mode"),
        bad(ENTRY, "FixedTimeSMCRBF_mode_none", _build("FixedTimeSMCRBF", mode=None),
            InvalidParameter, "mode"),
        bad(ENTRY, "FixedTimeSMCRBF_paper_mode_mass_matrix",
            _build("FixedTimeSMCRBF", mode="paper", gains=FixedTimeGains(scaling="mass_matrix")),
            InvalidParameter, "mass_matrix"),
        bad(ENTRY, "FixedTimeSMCRBF_centres_wrong_width",
            _build("FixedTimeSMCRBF", rbf=RBFParameters(centres=((0.0,) * 4,) * 3)),
            InvalidParameter, "centres"),
        bad(ENTRY, "FixedTimeSMCRBF_widths_wrong_count",
            _build("FixedTimeSMCRBF", rbf=RBFParameters(widths=(1.0, 1.0))), InvalidParameter,
            "widths"),
        bad(ENTRY, "FixedTimeSMCRBF_adaptation_gain_too_large",
            _build("FixedTimeSMCRBF", rbf=RBFParameters(adaptation_gain=1e12)), InvalidParameter,
            "adaptation_gain"),
        bad(ENTRY, "FixedTimeSMCRBF_adaptation_gain_overflows",  # was numpy's LinAlgError
            _build("FixedTimeSMCRBF", rbf=RBFParameters(adaptation_gain=1e250)), InvalidParameter,
            "adaptation_gain"),
        bad(ENTRY, "FixedTimeSMC_period_too_long_for_gains",
            _build("FixedTimeSMC", period=0.05, gains=FixedTimeGains(k3=100.0)), InvalidParameter,
            "too long"),
        bad(ENTRY, "FixedTimeGains_k1_1e300", _gains(FixedTimeGains, "k1", 1e300), InvalidParameter,
            "k1.*at most"),
        bad(ENTRY, "SMCGains_lam_1e300", _gains(SMCGains, "lam", 1e300), InvalidParameter,
            "lam.*at most"),
        bad(ENTRY, "CTCGains_kp_1e300", _gains(CTCGains, "kp", (1.0, 1e300)), InvalidParameter,
            "kp.*at most"),
        bad(ENTRY, "ComputedTorque_period_too_long",
            _build("ComputedTorque", period=0.5), InvalidParameter, "too long"),
        valid(ENTRY, "FixedTimeSMCRBF_valid_paper_mode", _build("FixedTimeSMCRBF", mode="paper")),
        valid(ENTRY, "FixedTimeSMCRBF_valid_torque_gains",
              _build("FixedTimeSMCRBF", gains=FixedTimeGains(scaling="none", k1=120.0, k2=120.0,
                                                             k3=12.0))),
    ]
    return cases


def _default_gains(name: str):
    return {"FixedTimeSMC": FixedTimeGains, "FixedTimeSMCRBF": FixedTimeGains,
            "SlidingModeControl": SMCGains, "ComputedTorque": CTCGains}[name]()


def _three(name: str) -> dict:
    key = {"SlidingModeControl": "lam", "ComputedTorque": "kp"}.get(name, "c1")
    return {key: (1.0, 2.0, 3.0)}


def _registry_cases() -> list[Case]:
    def build(kind, **options):
        return lambda d: build_controller(kind, arm(), **options)

    return [
        bad(ENTRY, "build_unknown_kind", build("pid"), InvalidParameter, "unknown controller 'pid'"),
        bad(ENTRY, "build_kind_none", build(None), InvalidParameter, "unknown controller"),
        bad(ENTRY, "build_kind_list", build(["smc"]), InvalidParameter, "unknown controller"),
        bad(ENTRY, "build_wrong_gains", build("smc", gains=CTCGains()), InvalidParameter,
            "SMCGains"),
        bad(ENTRY, "build_rbf_on_smc", build("smc", rbf=RBFParameters()), InvalidParameter, "rbf"),
        bad(ENTRY, "build_mode_unknown", build("fxtsmc_rbf", mode="hybrid"), InvalidParameter,
            "mode"),
        bad(ENTRY, "build_period_zero", build("ctc", period=0.0), InvalidParameter, "period"),
        bad(ENTRY, "build_model_a_name", lambda d: build_controller("ctc", "paper_arm"),
            InvalidParameter, "RobotModel"),
        valid(ENTRY, "build_valid_every_kind",
              lambda d: [build_controller(kind, arm()) for kind in ("fxtsmc_rbf", "fxtsmc", "smc",
                                                                    "ctc")]),
    ]


GOOD = [0.3, 0.6]


def _tick(kind: str, method: str, position: int, value, t=0.0, first=None):
    """Call ``method`` of a fresh controller with argument ``position`` (0: t) set to ``value``."""

    def call(folder: Path):
        controller = build_controller(kind, arm())
        if first is not None:
            controller.update(first, GOOD, [0, 0], GOOD, [0, 0], [0, 0])
        args: list = [t, GOOD, [0.0, 0.0], GOOD, [0.0, 0.0], [0.0, 0.0]]
        args[position] = value
        if method == "step":
            args = [args[0]] + [np.asarray(a, dtype=float) for a in args[1:]]
        return getattr(controller, method)(*args)

    return call


def _tick_cases() -> list[Case]:
    cases = []
    names = ("t", "q", "v", "q_d", "qd_d", "qdd_d")
    for kind in ("fxtsmc_rbf", "ctc"):
        for method in ("update", "preview", "__call__"):
            for position in range(1, 6):
                for name, value, match in BAD_VECTORS:
                    if method != "update" and name not in ("nan", "strings", "short", "huge_int"):
                        continue  # the same checks: a sample is enough
                    cases.append(bad(ENTRY, f"{kind}_{method}_{names[position]}_{name}",
                                     _tick(kind, method, position, value), InvalidState, match))
            for name, value in (("nan", NAN), ("inf", INF), ("string", "0"), ("bool", True),
                                ("none", None), ("complex", 1j), ("array", np.zeros(1)),
                                ("huge_int", 10**400)):
                cases.append(bad(ENTRY, f"{kind}_{method}_t_{name}",
                                 _tick(kind, method, 0, value), InvalidState, "finite time"))
            cases.append(bad(ENTRY, f"{kind}_{method}_time_backward",
                             _tick(kind, method, 0, 0.5, first=1.0), InvalidState, "backward"))
            cases.append(valid(ENTRY, f"{kind}_{method}_valid", _tick(kind, method, 0, 0.0)))
            cases.append(valid(ENTRY, f"{kind}_{method}_valid_repeated_time",
                               _tick(kind, method, 0, 1.0, first=1.0)))
        cases += [
            bad(ENTRY, f"{kind}_step_nan_q", _tick(kind, "step", 1, [NAN, 0.0]), InvalidState,
                "non-finite torque"),
            bad(ENTRY, f"{kind}_step_inf_v", _tick(kind, "step", 2, [0.0, INF]), InvalidState,
                "non-finite torque"),
            bad(ENTRY, f"{kind}_step_time_backward", _tick(kind, "step", 0, 0.5, first=1.0),
                InvalidState, "backward"),
            valid(ENTRY, f"{kind}_step_valid", _tick(kind, "step", 0, 0.0)),
            valid(ENTRY, f"{kind}_update_valid_numpy_time", _tick(kind, "update", 0, np.float32(1))),
        ]
    return cases


def _state_cases() -> list[Case]:
    def rbf():
        return FixedTimeSMCRBF(arm())

    def saved(folder: Path) -> Path:
        return rbf().save_state(folder / "state.npz")

    def load(make_file):
        return lambda d: rbf().load_state(make_file(d))

    def pickled(folder: Path) -> Path:
        path = folder / "state.npz"
        np.savez(path, weights=np.array([object()], dtype=object))
        return path

    return [
        bad(ENTRY, "set_state_wrong_shape", lambda d: rbf().set_state({"weights": np.zeros((3, 2))}),
            InvalidParameter, "shape"),
        bad(ENTRY, "set_state_nan", lambda d: rbf().set_state({"weights": np.full((7, 2), NAN)}),
            InvalidParameter, "finite"),
        bad(ENTRY, "set_state_strings", lambda d: rbf().set_state({"weights": [["a", "b"]] * 7}),
            InvalidParameter, "weights"),
        bad(ENTRY, "set_state_missing_weights", lambda d: rbf().set_state({}), InvalidParameter,
            "weights"),
        bad(ENTRY, "set_state_not_a_dict", lambda d: rbf().set_state([1, 2]), InvalidParameter,
            "state"),
        bad(ENTRY, "set_state_foreign_fingerprint",
            lambda d: rbf().set_state({"weights": np.zeros((7, 2)),
                                       "fingerprint": np.array('{"kind": "other"}')}),
            InvalidParameter, "another controller"),
        bad(ENTRY, "set_state_fingerprint_not_json",
            lambda d: rbf().set_state({"weights": np.zeros((7, 2)), "fingerprint": np.array("{")}),
            InvalidParameter, "fingerprint"),
        bad(ENTRY, "set_state_on_ctc", lambda d: build_controller("ctc", arm()).set_state(
            {"weights": np.zeros(2)}), InvalidParameter, "no adaptive state"),
        bad(ENTRY, "load_state_missing", load(lambda d: d / "none.npz"), InvalidParameter,
            "none.npz"),
        bad(ENTRY, "load_state_not_npz", load(lambda d: write(d, "state.npz", "weights")),
            InvalidParameter, "state.npz"),
        bad(ENTRY, "load_state_truncated",
            load(lambda d: write(d, "t.npz", saved(d).read_bytes()[:40])), InvalidParameter,
            "t.npz"),
        bad(ENTRY, "load_state_pickled", load(pickled), InvalidParameter, "state.npz"),
        valid(ENTRY, "load_state_valid_round_trip", load(saved)),
    ]


CASES: list[Case] = (_gain_cases() + _constructor_cases() + _registry_cases() + _tick_cases()
                     + _state_cases())


def _magnitude_cases() -> list[Case]:
    """Tick inputs and periods beyond anything physical: refused, not saturated without a word."""
    from fxtrbf.control import FixedTimeSMC

    def tick(position: int, value: float):
        def call(folder: Path):
            vectors = [[0.0, 0.0] for _ in range(5)]
            vectors[position] = [value, 0.0]
            return FixedTimeSMC(arm()).update(0.0, *vectors)
        return call

    names = ("q", "v", "q_d", "qd_d", "qdd_d")
    cases = [bad(ENTRY, f"update_{names[i]}_{label}", tick(i, value), InvalidState, names[i])
             for i in range(5) for label, value in (("1e155", 1e155), ("1e300", -1e300))]
    cases += [bad(ENTRY, f"period_{label}", lambda d, p=value: FixedTimeSMC(arm(), period=p),
                  InvalidParameter, "period")
              for label, value in (("femtosecond", 1e-15), ("nanosecond", 1e-9), ("an_hour", 3600.0))]
    cases.append(valid(ENTRY, "update_valid_large_acceleration",
                       tick(4, 1e5)))
    return cases


CASES += _magnitude_cases()
