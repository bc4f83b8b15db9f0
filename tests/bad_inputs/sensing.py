"""Sensing: ``SensorModel`` field by field, ``MeasurementNoise``, and the velocity estimators."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fxtrbf.errors import InvalidParameter, InvalidState
from fxtrbf.sim.sensing import MeasurementNoise, SensorModel
from fxtrbf.sim.velocity import FiniteDifference, LevantDifferentiator, LowPassDifference

from .case import Case, bad, valid

ENTRY = "sensing"

NAN, INF = float("nan"), float("inf")

NON_NEGATIVE = (("negative", -0.1), ("nan", NAN), ("inf", INF), ("string", "0.1"), ("bool", True),
                ("none", None), ("complex", 1j), ("list", [0.1]), ("huge_int", 10**400))
POSITIVE = NON_NEGATIVE + (("zero", 0.0),)
INTEGERS = (("negative", -1), ("float", 2.0), ("bool", True), ("string", "4096"), ("none", None),
            ("huge_int", 10**400))


def _sensor(**fields):
    return lambda folder: SensorModel(**fields)


def _model_cases() -> list[Case]:
    cases = []
    table = {"position_noise": NON_NEGATIVE, "velocity_noise": NON_NEGATIVE, "jitter": NON_NEGATIVE,
             "cutoff": POSITIVE, "lipschitz": POSITIVE, "counts_per_revolution": INTEGERS,
             "delay": INTEGERS + (("above_10000", 10_001),), "seed": INTEGERS + (("2_to_64", 2**64),)}
    for field, values in table.items():
        for name, value in values:
            cases.append(bad(ENTRY, f"SensorModel_{field}_{name}", _sensor(**{field: value}),
                             InvalidParameter, field))
    for name, value in (("unknown", "kalman"), ("none", None), ("int", 1)):
        cases.append(bad(ENTRY, f"SensorModel_velocity_{name}", _sensor(velocity=value),
                         InvalidParameter, "velocity"))
    cases += [
        bad(ENTRY, "SensorModel_velocity_noise_with_estimator",
            _sensor(velocity="difference", velocity_noise=0.01), InvalidParameter, "velocity_noise"),
        bad(ENTRY, "SensorModel_counts_above_2_40", _sensor(counts_per_revolution=2**41),
            InvalidParameter, "counts_per_revolution"),
        bad(ENTRY, "SensorModel_jitter_half_period",
            lambda d: SensorModel(jitter=5e-4).check_period(1e-3), InvalidParameter, "jitter"),
        bad(ENTRY, "SensorModel_tick_times_jitter_too_large",
            lambda d: SensorModel(jitter=0.01).tick_times(10, 1e-3), InvalidParameter, "jitter"),
        bad(ENTRY, "SensorModel_sensor_zero_joints", lambda d: SensorModel(velocity="levant").sensor(0),
            InvalidParameter, "n"),
        valid(ENTRY, "SensorModel_valid_defaults", _sensor()),
        valid(ENTRY, "SensorModel_valid_realistic",
              _sensor(position_noise=1e-5, counts_per_revolution=2**18, velocity="low_pass",
                      cutoff=50.0, delay=1, jitter=1e-5, seed=7)),
        valid(ENTRY, "SensorModel_valid_levant", _sensor(velocity="levant", lipschitz=20)),
        valid(ENTRY, "SensorModel_valid_measured_noise", _sensor(velocity_noise=0.01)),
        valid(ENTRY, "SensorModel_valid_measure",
              lambda d: SensorModel(position_noise=1e-3).sensor(2).measure(0.0, np.zeros(2),
                                                                           np.zeros(2))),
    ]
    for field in ("position_std", "velocity_std"):
        for name, value in NON_NEGATIVE:
            cases.append(bad(ENTRY, f"MeasurementNoise_{field}_{name}",
                             lambda d, f=field, v=value: MeasurementNoise(**{f: v}),
                             InvalidParameter, "noise"))
    cases += [
        bad(ENTRY, "MeasurementNoise_seed_negative", lambda d: MeasurementNoise(seed=-1),
            InvalidParameter, "seed"),
        bad(ENTRY, "MeasurementNoise_seed_float", lambda d: MeasurementNoise(seed=1.5),
            InvalidParameter, "seed"),
        valid(ENTRY, "MeasurementNoise_valid", lambda d: MeasurementNoise(1e-4, 1e-3, seed=2)),
    ]
    return cases


def _estimator_cases() -> list[Case]:
    def run(make, samples):
        def call(folder: Path):
            estimator = make()
            return [estimator.update(t, q) for t, q in samples]

        return call

    good = [(0.0, [0.0, 0.0]), (1e-3, [1e-3, 0.0])]
    cases = []
    for label, make in (("FiniteDifference", lambda: FiniteDifference(2)),
                        ("LowPassDifference", lambda: LowPassDifference(2, 50.0)),
                        ("LevantDifferentiator", lambda: LevantDifferentiator(2, 20.0))):
        cases += [
            bad(ENTRY, f"{label}_time_backward", run(make, [(1.0, [0, 0]), (0.5, [0, 0])]),
                InvalidState, "backward"),
            bad(ENTRY, f"{label}_time_nan", run(make, [(0.0, [0, 0]), (NAN, [0, 0])]), InvalidState,
                "t"),
            bad(ENTRY, f"{label}_time_string", run(make, [("0", [0, 0])]), InvalidState, "t"),
            bad(ENTRY, f"{label}_q_short", run(make, [(0.0, [0.0])]), InvalidState, "shape"),
            bad(ENTRY, f"{label}_q_nan", run(make, [(0.0, [0, 0]), (1e-3, [NAN, 0])]), InvalidState,
                "NaN"),
            bad(ENTRY, f"{label}_q_strings", run(make, [(0.0, ["0", "0"])]), InvalidState,
                "real numbers"),
            valid(ENTRY, f"{label}_valid", run(make, good)),
            valid(ENTRY, f"{label}_valid_repeated_time", run(make, good + [good[-1]])),
        ]
    for name, value in (("zero", 0), ("negative", -2), ("float", 2.0), ("bool", True),
                        ("string", "2")):
        cases.append(bad(ENTRY, f"FiniteDifference_n_{name}", lambda d, v=value: FiniteDifference(v),
                         InvalidParameter, "n"))
    for name, value in POSITIVE:
        cases.append(bad(ENTRY, f"LowPassDifference_cutoff_{name}",
                         lambda d, v=value: LowPassDifference(2, v), InvalidParameter, "cutoff"))
    for name, value in [(k, v) for k, v in POSITIVE if k != "list"] + [("wrong_length", [1, 2, 3])]:
        cases.append(bad(ENTRY, f"LevantDifferentiator_lipschitz_{name}",
                         lambda d, v=value: LevantDifferentiator(2, v), InvalidParameter,
                         "lipschitz"))
    cases.append(valid(ENTRY, "LevantDifferentiator_valid_per_joint",
                       lambda d: LevantDifferentiator(2, [10.0, 20.0])))
    cases.append(valid(ENTRY, "LevantDifferentiator_valid_list_of_one",
                       lambda d: LevantDifferentiator(2, [10.0])))
    return cases


CASES: list[Case] = _model_cases() + _estimator_cases()
