"""References: ``JointSinusoid``, ``QuinticMove``, ``TwoLinkCircle``, ``Tabulated``,
``CartesianCircle``, ``default_sinusoid``, and ``sample`` / ``check_limits`` on them."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fxtrbf.errors import InvalidParameter, InvalidState
from fxtrbf.sim.reference import (
    CartesianCircle,
    JointSinusoid,
    QuinticMove,
    Tabulated,
    TwoLinkCircle,
    default_sinusoid,
)

from .case import Case, bad, valid
from .common import arm, robot

ENTRY = "references"

NAN, INF = float("nan"), float("inf")

#: Bad values of a vector argument of 2 entries: (name, value).
BAD_VECTORS = (("nan", [NAN, 0.1]), ("inf", [0.1, INF]), ("strings", ["0.1", "0.2"]),
               ("bools", [True, False]), ("complex", [1j, 0.1]), ("huge_int", [10**400, 0]),
               ("none", None), ("text", "centre"), ("matrix", [[0.1, 0.2]]), ("empty", []))
#: Bad values of a scalar argument: (name, value).
BAD_SCALARS = (("nan", NAN), ("inf", INF), ("string", "1"), ("bool", True), ("complex", 1j),
               ("none", None), ("huge_int", 10**400), ("list", [1.0]))


def _make(cls, *args, **kwargs):
    return lambda folder: cls(*args, **kwargs)


def _sinusoid_cases() -> list[Case]:
    base = {"centre": [0.3, 0.6], "amplitude": 0.2, "frequency": 0.5, "phase": 0.0, "fade_in": 1.0}
    cases = []
    for key in ("centre", "amplitude", "frequency", "phase"):
        for name, value in BAD_VECTORS:
            if key == "centre" and name == "empty":
                continue  # a reference of zero joints: below
            cases.append(bad(ENTRY, f"JointSinusoid_{key}_{name}",
                             _make(JointSinusoid, **{**base, key: value}), InvalidParameter, key))
    for name, value in BAD_SCALARS:
        cases.append(bad(ENTRY, f"JointSinusoid_fade_in_{name}",
                         _make(JointSinusoid, **{**base, "fade_in": value}), InvalidParameter,
                         "fade_in"))
    cases += [
        bad(ENTRY, "JointSinusoid_centre_empty", _make(JointSinusoid, **{**base, "centre": []}),
            InvalidParameter, "centre"),
        bad(ENTRY, "JointSinusoid_centre_scalar", _make(JointSinusoid, **{**base, "centre": 0.3}),
            InvalidParameter, "centre"),
        bad(ENTRY, "JointSinusoid_amplitude_three", _make(JointSinusoid, **{**base,
                                                                           "amplitude": [1, 2, 3]}),
            InvalidParameter, "amplitude"),
        bad(ENTRY, "JointSinusoid_frequency_negative",
            _make(JointSinusoid, **{**base, "frequency": -1.0}), InvalidParameter, "frequency"),
        bad(ENTRY, "JointSinusoid_fade_in_negative", _make(JointSinusoid, **{**base, "fade_in": -1}),
            InvalidParameter, "fade_in"),
        valid(ENTRY, "JointSinusoid_valid", _make(JointSinusoid, **base)),
        valid(ENTRY, "JointSinusoid_valid_no_phase", _make(JointSinusoid, [0.3, 0.6], 0.2, 0.5)),
        valid(ENTRY, "JointSinusoid_valid_per_joint", _make(JointSinusoid, [0.3, 0.6], [0.2, 0.1],
                                                           [0.5, 0.25], [0, 1], fade_in=0.0)),
        valid(ENTRY, "JointSinusoid_valid_numpy", _make(JointSinusoid, np.array([0.3, 0.6]),
                                                       np.float32(0.2), np.int64(1))),
        valid(ENTRY, "JointSinusoid_valid_zero_frequency", _make(JointSinusoid, [0.3, 0.6], 0.2, 0)),
    ]
    return cases


def _quintic_cases() -> list[Case]:
    cases = []
    for key in ("start", "goal"):
        for name, value in BAD_VECTORS:
            args = {"start": [0.3, 0.6], "goal": [0.4, 0.7], "t0": 0.0, "duration": 1.0, key: value}
            cases.append(bad(ENTRY, f"QuinticMove_{key}_{name}", _make(QuinticMove, **args),
                             InvalidParameter, key))
    for key in ("t0", "duration"):
        for name, value in BAD_SCALARS:
            args = {"start": [0.3, 0.6], "goal": [0.4, 0.7], "t0": 0.0, "duration": 1.0, key: value}
            cases.append(bad(ENTRY, f"QuinticMove_{key}_{name}", _make(QuinticMove, **args),
                             InvalidParameter, key))
    cases += [
        bad(ENTRY, "QuinticMove_lengths_differ", _make(QuinticMove, [0.3, 0.6], [0.4], 0.0, 1.0),
            InvalidParameter, "one length"),
        bad(ENTRY, "QuinticMove_duration_zero", _make(QuinticMove, [0.3], [0.4], 0.0, 0.0),
            InvalidParameter, "duration"),
        bad(ENTRY, "QuinticMove_duration_negative", _make(QuinticMove, [0.3], [0.4], 0.0, -1.0),
            InvalidParameter, "duration"),
        bad(ENTRY, "QuinticMove_duration_1e-300", _make(QuinticMove, [0.3], [0.3], 0.0, 1e-300),
            InvalidParameter, "duration"),
        valid(ENTRY, "QuinticMove_valid", _make(QuinticMove, [0.3, 0.6], [0.4, 0.7], 0.5, 2.0)),
        valid(ENTRY, "QuinticMove_valid_negative_t0", _make(QuinticMove, [0.3], [0.4], -1.0, 2.0)),
        valid(ENTRY, "QuinticMove_valid_ints", _make(QuinticMove, [0, 1], [1, 0], 0, 2)),
    ]
    return cases


def _circle_cases() -> list[Case]:
    cases = []
    for key in ("l1", "l2", "radius", "hold", "duration", "start_angle"):
        for name, value in BAD_SCALARS:
            cases.append(bad(ENTRY, f"TwoLinkCircle_{key}_{name}", _make(TwoLinkCircle, **{key: value}),
                             InvalidParameter, key))
    for name, value in BAD_VECTORS + (("three", [0.5, 0.5, 0.0]),):
        cases.append(bad(ENTRY, f"TwoLinkCircle_centre_{name}", _make(TwoLinkCircle, centre=value),
                         InvalidParameter, "centre"))
    for name, value in (("zero", 0), ("two", 2), ("float", 1.5), ("bool", True), ("string", "1"),
                        ("none", None)):
        cases.append(bad(ENTRY, f"TwoLinkCircle_elbow_{name}", _make(TwoLinkCircle, elbow=value),
                         InvalidParameter, "elbow"))
    cases += [
        bad(ENTRY, "TwoLinkCircle_radius_zero", _make(TwoLinkCircle, radius=0.0), InvalidParameter,
            "radius"),
        bad(ENTRY, "TwoLinkCircle_hold_negative", _make(TwoLinkCircle, hold=-1.0), InvalidParameter,
            "hold"),
        bad(ENTRY, "TwoLinkCircle_outside_workspace", _make(TwoLinkCircle, centre=(2.0, 0.0)),
            InvalidParameter, "workspace"),
        bad(ENTRY, "TwoLinkCircle_link_negative", _make(TwoLinkCircle, l1=-0.5), InvalidParameter,
            "l1"),
        valid(ENTRY, "TwoLinkCircle_valid_defaults", _make(TwoLinkCircle)),
        valid(ENTRY, "TwoLinkCircle_valid_elbow_down", _make(TwoLinkCircle, elbow=-1, hold=0.0)),
        valid(ENTRY, "TwoLinkCircle_valid_numpy_centre", _make(TwoLinkCircle, centre=np.array([0.5,
                                                                                              0.4]))),
    ]
    return cases


def _tabulated_cases() -> list[Case]:
    good = np.zeros((5, 2))
    return [
        bad(ENTRY, "Tabulated_step_zero", _make(Tabulated, 0.0, good), InvalidParameter, "step"),
        bad(ENTRY, "Tabulated_step_nan", _make(Tabulated, NAN, good), InvalidParameter, "step"),
        bad(ENTRY, "Tabulated_step_inf", _make(Tabulated, INF, good), InvalidParameter, "step"),
        bad(ENTRY, "Tabulated_step_string", _make(Tabulated, "0.01", good), InvalidParameter, "step"),
        bad(ENTRY, "Tabulated_two_samples", _make(Tabulated, 0.01, np.zeros((2, 2))),
            InvalidParameter, "3 samples"),
        bad(ENTRY, "Tabulated_1d", _make(Tabulated, 0.01, np.zeros(5)), InvalidParameter, "samples"),
        bad(ENTRY, "Tabulated_nan", _make(Tabulated, 0.01, np.full((5, 2), NAN)), InvalidParameter,
            "finite"),
        bad(ENTRY, "Tabulated_strings", _make(Tabulated, 0.01, [["a", "b"]] * 5), InvalidParameter,
            "q"),
        bad(ENTRY, "Tabulated_ragged", _make(Tabulated, 0.01, [[0.0, 0.0], [0.0]] * 3),
            InvalidParameter, "q"),
        valid(ENTRY, "Tabulated_valid", _make(Tabulated, 0.01, good)),
    ]


def _cartesian_cases() -> list[Case]:
    def circle(**options):
        def call(folder: Path):
            args = {"radius": 0.05, "hold": 0.0, "duration": 0.05, "step": 0.01, **options}
            return CartesianCircle(arm(), [0.3, 1.5], **args)

        return call

    return [
        bad(ENTRY, "CartesianCircle_q_start_short", lambda d: CartesianCircle(arm(), [0.3]),
            InvalidState, "q"),
        bad(ENTRY, "CartesianCircle_q_start_nan", lambda d: CartesianCircle(arm(), [NAN, 0.3]),
            InvalidState, "NaN"),
        bad(ENTRY, "CartesianCircle_robot_a_name", lambda d: CartesianCircle("ur5", [0.3, 0.6]),
            InvalidParameter, "robot"),
        bad(ENTRY, "CartesianCircle_radius_nan", circle(radius=NAN), InvalidParameter, "radius"),
        bad(ENTRY, "CartesianCircle_radius_zero", circle(radius=0.0), InvalidParameter, "radius"),
        bad(ENTRY, "CartesianCircle_radius_string", circle(radius="0.1"), InvalidParameter, "radius"),
        bad(ENTRY, "CartesianCircle_normal_zero", circle(normal=(0, 0, 0)), InvalidParameter,
            "normal"),
        bad(ENTRY, "CartesianCircle_normal_short", circle(normal=(0, 1)), InvalidParameter, "normal"),
        bad(ENTRY, "CartesianCircle_normal_nan", circle(normal=(NAN, 0, 1)), InvalidParameter,
            "normal"),
        bad(ENTRY, "CartesianCircle_hold_negative", circle(hold=-1.0), InvalidParameter, "hold"),
        bad(ENTRY, "CartesianCircle_duration_inf", circle(duration=INF), InvalidParameter,
            "duration"),
        bad(ENTRY, "CartesianCircle_duration_zero", circle(duration=0.0), InvalidParameter,
            "duration"),
        bad(ENTRY, "CartesianCircle_step_zero", circle(step=0.0), InvalidParameter, "step"),
        bad(ENTRY, "CartesianCircle_too_many_points", circle(duration=1e6, step=1e-3),
            InvalidParameter, "points|samples"),
        bad(ENTRY, "CartesianCircle_unreachable", circle(radius=0.5, normal=(0, 0, 1)),
            InvalidParameter, "reachable"),
        valid(ENTRY, "CartesianCircle_valid", circle(normal=(0, 0, 1))),
    ]


def _default_cases() -> list[Case]:
    def default(**options):
        return lambda folder: default_sinusoid(arm(), **options)

    cases = []
    for key in ("amplitude", "frequency", "fade_in", "speed_fraction"):
        for name, value in BAD_SCALARS:
            cases.append(bad(ENTRY, f"default_sinusoid_{key}_{name}", default(**{key: value}),
                             InvalidParameter, key))
    cases += [
        bad(ENTRY, "default_sinusoid_amplitude_negative", default(amplitude=-0.3), InvalidParameter,
            "amplitude"),
        bad(ENTRY, "default_sinusoid_speed_fraction_zero", default(speed_fraction=0.0),
            InvalidParameter, "speed_fraction"),
        bad(ENTRY, "default_sinusoid_robot_a_name", lambda d: default_sinusoid("ur5"),
            InvalidParameter, "robot"),
        valid(ENTRY, "default_sinusoid_valid_paper_arm", default()),
        valid(ENTRY, "default_sinusoid_valid_ur5", lambda d: default_sinusoid(robot("ur5"))),
        valid(ENTRY, "default_sinusoid_valid_no_fade_in", default(fade_in=0.0)),
    ]
    return cases


def _sample_cases() -> list[Case]:
    def sample(t, reference=None):
        return lambda folder: (reference or QuinticMove([0.3, 0.6], [0.4, 0.7], 0.0, 1.0)).sample(t)

    def limits(reference, times=None, **options):
        def call(folder: Path):
            grid = np.linspace(0.0, 2.0, 201) if times is None else times
            return reference().check_limits(arm(), grid, **options)

        return call

    cases = [bad(ENTRY, f"sample_t_{name}", sample(value), InvalidParameter, "t")
             for name, value in BAD_SCALARS]
    cases += [
        valid(ENTRY, "sample_valid", sample(0.5)),
        valid(ENTRY, "sample_valid_numpy_time", sample(np.float64(0.5))),
        valid(ENTRY, "sample_valid_int_time", sample(1)),
        bad(ENTRY, "check_limits_position", limits(lambda: QuinticMove([0.0, 0.0], [4.0, 0.0], 0, 1)),
            InvalidParameter, "position limit of joint1"),
        bad(ENTRY, "check_limits_speed", limits(lambda: QuinticMove([0.0, 0.0], [3.0, 0.0], 0, 0.1)),
            InvalidParameter, "speed limit of joint1"),
        bad(ENTRY, "check_limits_torque",
            limits(lambda: JointSinusoid([0.0, 0.0], 0.1, 9.0, fade_in=0.0)), InvalidParameter,
            "effort limit"),
        bad(ENTRY, "check_limits_frequency_1e300",
            limits(lambda: JointSinusoid([0.3, 0.6], 0.1, 1e300)), InvalidParameter, "finite|speed"),
        bad(ENTRY, "check_limits_nan_times", limits(lambda: QuinticMove([0.3, 0.6], [0.3, 0.6], 0, 1),
                                                    times=np.array([0.0, NAN])),
            InvalidParameter, "times"),
        bad(ENTRY, "check_limits_times_strings",
            limits(lambda: QuinticMove([0.3, 0.6], [0.3, 0.6], 0, 1), times=["0", "1"]),
            InvalidParameter, "times"),
        bad(ENTRY, "check_limits_robot_a_name",
            lambda d: QuinticMove([0.3, 0.6], [0.3, 0.6], 0, 1).check_limits("paper_arm", [0.0]),
            InvalidParameter, "robot"),
        bad(ENTRY, "check_limits_wrong_joint_count",
            lambda d: QuinticMove([0.3], [0.3], 0, 1).check_limits(arm(), np.zeros(3)),
            InvalidParameter, "joints"),
        bad(ENTRY, "check_limits_margin_nan",
            limits(lambda: QuinticMove([0.3, 0.6], [0.3, 0.6], 0, 1), margin=NAN), InvalidParameter,
            "margin"),
        bad(ENTRY, "check_limits_margin_string",
            limits(lambda: QuinticMove([0.3, 0.6], [0.3, 0.6], 0, 1), margin="0.1"), InvalidParameter,
            "margin"),
        bad(ENTRY, "check_limits_margin_negative",
            limits(lambda: QuinticMove([0.3, 0.6], [0.3, 0.6], 0, 1), margin=-1.0), InvalidParameter,
            "margin"),
        bad(ENTRY, "check_limits_headroom_one",
            limits(lambda: QuinticMove([0.3, 0.6], [0.3, 0.6], 0, 1), torque_headroom=1.0),
            InvalidParameter, "torque_headroom"),
        bad(ENTRY, "check_limits_headroom_string",
            limits(lambda: QuinticMove([0.3, 0.6], [0.3, 0.6], 0, 1), torque_headroom="0.1"),
            InvalidParameter, "torque_headroom"),
        bad(ENTRY, "check_limits_headroom_nan",
            limits(lambda: QuinticMove([0.3, 0.6], [0.3, 0.6], 0, 1), torque_headroom=NAN),
            InvalidParameter, "torque_headroom"),
        valid(ENTRY, "check_limits_valid", limits(lambda: QuinticMove([0.3, 0.6], [0.4, 0.7], 0, 1))),
        valid(ENTRY, "check_limits_valid_no_torque_check",
              limits(lambda: JointSinusoid([0.0, 0.0], 0.1, 9.0, fade_in=0.0), torque_headroom=None)),
        valid(ENTRY, "check_limits_valid_list_of_times",
              limits(lambda: QuinticMove([0.3, 0.6], [0.4, 0.7], 0, 1), times=[0.0, 0.5, 1.0])),
    ]
    return cases


CASES: list[Case] = (_sinusoid_cases() + _quintic_cases() + _circle_cases() + _tabulated_cases()
                     + _cartesian_cases() + _default_cases() + _sample_cases())
