"""Perturbations (``fxtrbf.robot.perturb``): scaled links, payloads, friction, mass ramps."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fxtrbf.errors import InvalidParameter, LinkNotFound
from fxtrbf.robot import perturb

from .case import Case, bad, valid
from .common import arm, hold

ENTRY = "perturb"

NAN, INF = float("nan"), float("inf")

BAD_FACTORS = (("zero", 0.0), ("negative", -1.1), ("nan", NAN), ("inf", INF), ("string", "1.1"),
               ("bool", True), ("none", None), ("complex", 1j), ("list", [1.1]),
               ("huge_int", 10**400), ("1e300", 1e300), ("1e-300", 1e-300))
BAD_LINKS = (("unknown", "nope", LinkNotFound), ("int", 2, LinkNotFound),
             ("none", None, LinkNotFound), ("base", "base_link", LinkNotFound))


def _scale_cases() -> list[Case]:
    cases = []
    for function in ("scale_link_mass", "scale_link_com", "scale_link_inertia", "scale_link_length"):
        call = getattr(perturb, function)
        for name, value in BAD_FACTORS:
            cases.append(bad(ENTRY, f"{function}_factor_{name}",
                             lambda d, c=call, v=value: c(arm(), "link2", v), InvalidParameter,
                             "factor"))
        for name, value, error in BAD_LINKS:
            cases.append(bad(ENTRY, f"{function}_link_{name}",
                             lambda d, c=call, v=value: c(arm(), v, 1.1), error, "valid links"))
        cases += [
            bad(ENTRY, f"{function}_robot_a_name", lambda d, c=call: c("paper_arm", "link2", 1.1),
                InvalidParameter, "robot"),
            valid(ENTRY, f"{function}_valid", lambda d, c=call: c(arm(), "link2", 1.1)),
            valid(ENTRY, f"{function}_valid_by_joint", lambda d, c=call: c(arm(), "joint1", 0.9)),
            valid(ENTRY, f"{function}_valid_numpy_factor",
                  lambda d, c=call: c(arm(), "link1", np.float64(1.05))),
        ]
    return cases


def _payload_cases() -> list[Case]:
    def payload(**options):
        args = {"link": "ee_link", "mass": 1.0, **options}
        return lambda folder: perturb.add_payload(arm(), **args)

    cases = []
    for name, value in BAD_FACTORS[:-1] + (("million_kg", 1e7),):
        cases.append(bad(ENTRY, f"add_payload_mass_{name}", payload(mass=value), InvalidParameter,
                         "mass"))
    for name, value in (("short", (0.0, 0.0)), ("nan", (NAN, 0.0, 0.0)), ("strings", ("0", "0", "0")),
                        ("bools", (True, False, False)), ("complex", (1j, 0, 0)),
                        ("huge_int", (10**400, 0, 0)), ("none", None), ("far", (1e6, 0.0, 0.0))):
        cases.append(bad(ENTRY, f"add_payload_com_{name}", payload(com=value), InvalidParameter,
                         "com"))
    for name, value, error, match in (
            ("wrong_shape", np.eye(2), InvalidParameter, "inertia"),
            ("nan", np.full((3, 3), NAN), InvalidParameter, "inertia"),
            ("strings", [["1", "0", "0"]] * 3, InvalidParameter, "inertia"),
            ("negative", -np.eye(3), InvalidParameter, "principal moments"),
            ("asymmetric", [[1, 2, 0], [0, 1, 0], [0, 0, 1]], InvalidParameter, "inertia"),
            ("ragged", [[1, 0], [0, 1, 0], [0, 0, 1]], InvalidParameter, "inertia")):
        cases.append(bad(ENTRY, f"add_payload_inertia_{name}", payload(inertia=value), error, match))
    for name, value, error in BAD_LINKS:
        cases.append(bad(ENTRY, f"add_payload_link_{name}", payload(link=value), error,
                         "valid links"))
    cases += [
        valid(ENTRY, "add_payload_valid_point_mass", payload()),
        valid(ENTRY, "add_payload_valid_int_mass", payload(mass=2)),
        valid(ENTRY, "add_payload_valid_inertia", payload(com=[0, 0, 0.05], inertia=0.01 * np.eye(3))),
        valid(ENTRY, "add_payload_valid_on_a_joint", payload(link="joint2")),
    ]
    for name, value in (("nan", NAN), ("zero", 0.0), ("string", "0.25"), ("bool", True), ("inf", INF)):
        cases.append(bad(ENTRY, f"payload_plant_fraction_{name}",
                         lambda d, v=value: perturb.payload_plant(arm(), fraction=v),
                         InvalidParameter, "fraction|mass"))
    cases += [
        bad(ENTRY, "payload_plant_mass_negative", lambda d: perturb.payload_plant(arm(), mass=-1.0),
            InvalidParameter, "mass"),
        bad(ENTRY, "payload_plant_link_unknown", lambda d: perturb.payload_plant(arm(), link="nope"),
            LinkNotFound, "nope.*valid links"),
        bad(ENTRY, "payload_plant_com_nan",
            lambda d: perturb.payload_plant(arm(), com=(NAN, 0, 0)), InvalidParameter, "com"),
        valid(ENTRY, "payload_plant_valid", lambda d: perturb.payload_plant(arm())),
        valid(ENTRY, "payload_plant_valid_mass", lambda d: perturb.payload_plant(arm(), mass=0.5)),
    ]
    return cases


def _friction_cases() -> list[Case]:
    def friction(value):
        return lambda folder: perturb.add_friction(arm(), value)

    cases = [bad(ENTRY, f"add_friction_{name}", friction(value), InvalidParameter, "friction")
             for name, value in (("short", [0.1]), ("negative", [-0.1, 0.0]), ("nan", [NAN, 0.0]),
                                 ("strings", ["0.1", "0.1"]), ("bools", [True, True]),
                                 ("complex", [1j, 0]), ("huge_int", [10**400, 0]), ("none", None),
                                 ("scalar", 0.1))]
    cases.append(valid(ENTRY, "add_friction_valid", friction([0.1, 0.0])))
    return cases


def _ramp_cases() -> list[Case]:
    def ramp(**fields):
        args = {"start": 1.0, "end": 1.1, "t0": 0.0, "t1": 1.0, **fields}
        return lambda folder: perturb.LinearRamp(**args)

    cases = []
    for field in ("start", "end"):
        for name, value in BAD_FACTORS[:8]:
            cases.append(bad(ENTRY, f"LinearRamp_{field}_{name}", ramp(**{field: value}),
                             InvalidParameter, "ramp"))
    for field in ("t0", "t1"):
        for name, value in (("nan", NAN), ("inf", INF), ("string", "1"), ("bool", True),
                            ("none", None)):
            cases.append(bad(ENTRY, f"LinearRamp_{field}_{name}", ramp(**{field: value}),
                             InvalidParameter, field))
    cases += [
        bad(ENTRY, "LinearRamp_t1_before_t0", ramp(t0=2.0, t1=1.0), InvalidParameter, "t1 > t0"),
        bad(ENTRY, "LinearRamp_t1_equals_t0", ramp(t0=1.0, t1=1.0), InvalidParameter, "t1 > t0"),
        valid(ENTRY, "LinearRamp_valid", ramp()),
    ]

    def varying(link="link2", factor=None):
        def call(folder: Path):
            plant = perturb.TimeVaryingMass(arm(), link, factor or perturb.LinearRamp(1, 1.1, 0, 1))
            return plant.at(0.5)

        return call

    cases += [
        bad(ENTRY, "TimeVaryingMass_link_unknown", varying(link="nope"), LinkNotFound,
            "nope.*valid links"),
        bad(ENTRY, "TimeVaryingMass_factor_not_callable", varying(factor=1.1), InvalidParameter,
            "factor"),
        bad(ENTRY, "TimeVaryingMass_factor_nan", varying(factor=lambda t: NAN), InvalidParameter,
            "mass factor"),
        bad(ENTRY, "TimeVaryingMass_factor_negative", varying(factor=lambda t: -1.0),
            InvalidParameter, "mass factor"),
        bad(ENTRY, "TimeVaryingMass_factor_string", varying(factor=lambda t: "1.1"),
            InvalidParameter, "mass factor"),
        bad(ENTRY, "TimeVaryingMass_robot_a_name",
            lambda d: perturb.TimeVaryingMass("paper_arm", "link2", lambda t: 1.0),
            InvalidParameter, "robot"),
        bad(ENTRY, "TimeVaryingMass_nan_in_simulation",
            lambda d: _simulate(perturb.TimeVaryingMass(arm(), "link2",
                                                        lambda t: NAN if t > 0.02 else 1.0)),
            InvalidParameter, "mass factor"),
        valid(ENTRY, "TimeVaryingMass_valid", varying()),
        valid(ENTRY, "TimeVaryingMass_valid_lambda", varying(factor=lambda t: 1.0 + 0.1 * t)),
    ]
    return cases


def _simulate(plant):
    from fxtrbf import simulate
    from fxtrbf.control import ComputedTorque

    return simulate(plant, ComputedTorque(arm()), hold(), duration=0.05)


CASES: list[Case] = _scale_cases() + _payload_cases() + _friction_cases() + _ramp_cases()
