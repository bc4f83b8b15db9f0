"""Model queries: every checked method of ``RobotModel`` with vectors of every bad kind.

Each query is tried with each bad value in each of its vector arguments (the others valid), so a
check forgotten on one argument of one method shows up as its own case.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fxtrbf.errors import InvalidState, LinkNotFound, ModelError

from .case import Case, bad, valid
from .common import arm

ENTRY = "model"

GOOD = (0.3, -0.2)

#: Bad values of a 2-vector: (name, value, regex of the message).
BAD_VECTORS = (
    ("short", [0.1], "shape"),
    ("long", [0.1, 0.2, 0.3], "shape"),
    ("empty", [], "shape"),
    ("matrix", [[0.1, 0.2]], "real numbers|shape"),
    ("scalar", 0.1, "vector of 2 real numbers"),
    ("none", None, "vector of 2 real numbers"),
    ("dict", {"a": 1}, "vector of 2 real numbers"),
    ("nan", [float("nan"), 0.1], "NaN or inf"),
    ("inf", [0.1, float("inf")], "NaN or inf"),
    ("minus_inf_array", np.array([-np.inf, 0.0]), "NaN or inf"),
    ("strings", ["0.1", "0.1"], "real numbers"),
    ("string", "0.1", "real numbers"),
    ("string_array", np.array(["0.1", "0.1"]), "dtype"),
    ("bools", [True, False], "real numbers"),
    ("bool_array", np.array([True, False]), "dtype"),
    ("complex", [0.1 + 1j, 0.1], "real numbers"),
    ("complex_array", np.array([0.1 + 1j, 0.1]), "dtype"),
    ("huge_int", [10**400, 0], "too large"),
    ("object_array", np.array([0.1, "x"], dtype=object), "dtype"),
    ("float32_nan", np.array([np.nan, 0], dtype=np.float32), "NaN or inf"),
)

#: The checked queries: name -> (call, number of vector arguments).
QUERIES = {
    "mass": (lambda r, x: r.mass(x[0]), 1),
    "coriolis": (lambda r, x: r.coriolis(x[0], x[1]), 2),
    "gravity": (lambda r, x: r.gravity(x[0]), 1),
    "bias": (lambda r, x: r.bias(x[0], x[1]), 2),
    "friction_torque": (lambda r, x: r.friction_torque(x[0]), 1),
    "forward_dynamics": (lambda r, x: r.forward_dynamics(x[0], x[1], x[2]), 3),
    "inverse_dynamics": (lambda r, x: r.inverse_dynamics(x[0], x[1], x[2]), 3),
    "frame_position": (lambda r, x: r.frame_position(x[0]), 1),
    "frame_jacobian": (lambda r, x: r.frame_jacobian(x[0]), 1),
}


def _query(method: str, position: int, value):
    call, count = QUERIES[method]

    def run(folder: Path):
        args = [list(GOOD)] * count
        args[position] = value
        return call(arm(), args)

    return run


def _vector_cases() -> list[Case]:
    cases = []
    for method, (_, count) in QUERIES.items():
        for position in range(count):
            for name, value, match in BAD_VECTORS:
                cases.append(bad(ENTRY, f"{method}_arg{position}_{name}",
                                 _query(method, position, value), InvalidState, match))
        cases.append(valid(ENTRY, f"{method}_valid_lists", _query(method, 0, list(GOOD))))
        cases.append(valid(ENTRY, f"{method}_valid_int_array",
                           _query(method, 0, np.array([0, 1]))))
        cases.append(valid(ENTRY, f"{method}_valid_float32",
                           _query(method, 0, np.array(GOOD, dtype=np.float32))))
    return cases


def _overflow_cases() -> list[Case]:
    """Finite inputs whose result is not finite: an error, never a silent NaN."""
    big = [1e300, 1e300]
    return [
        bad(ENTRY, "forward_dynamics_v_1e300", _query("forward_dynamics", 1, big), InvalidState,
            "not finite"),
        bad(ENTRY, "forward_dynamics_tau_1e308",
            lambda d: arm().forward_dynamics(GOOD, GOOD, [1e308, -1e308]), InvalidState,
            "not finite"),
        bad(ENTRY, "inverse_dynamics_a_1e308", _query("inverse_dynamics", 2, [1e308, 1e308]),
            InvalidState, "not finite"),
        bad(ENTRY, "inverse_dynamics_v_1e300", _query("inverse_dynamics", 1, big), InvalidState,
            "not finite"),
        bad(ENTRY, "bias_v_1e300", _query("bias", 1, big), InvalidState, "not finite"),
        bad(ENTRY, "coriolis_v_1e300", _query("coriolis", 1, [1e308, 1e308]), InvalidState,
            "not finite"),
        valid(ENTRY, "friction_torque_v_1e308_valid", _query("friction_torque", 0, [1e308, 1e308])),
        # an angle of 1e300 rad is a finite angle: the answer is finite, so it is accepted
        valid(ENTRY, "mass_q_1e300_valid", _query("mass", 0, big)),
        valid(ENTRY, "frame_position_q_1e300_valid", _query("frame_position", 0, big)),
    ]


def _frame_cases() -> list[Case]:
    r = arm
    return [
        bad(ENTRY, "frame_position_unknown_frame", lambda d: r().frame_position(GOOD, "nope"),
            LinkNotFound, "no frame 'nope'.*valid frames"),
        bad(ENTRY, "frame_position_frame_int", lambda d: r().frame_position(GOOD, 3), LinkNotFound,
            "valid frames"),
        bad(ENTRY, "frame_jacobian_unknown_frame", lambda d: r().frame_jacobian(GOOD, "nope"),
            LinkNotFound, "no frame 'nope'"),
        bad(ENTRY, "frame_id_unknown", lambda d: r().frame_id("nope"), LinkNotFound,
            "nope.*valid frames"),
        bad(ENTRY, "frame_id_none", lambda d: r().frame_id(None), LinkNotFound, "valid frames"),
        bad(ENTRY, "joint_id_unknown", lambda d: r().joint_id("nope"), LinkNotFound,
            "valid links.*valid joints"),
        bad(ENTRY, "joint_id_int", lambda d: r().joint_id(1), LinkNotFound, "valid joints"),
        bad(ENTRY, "joint_id_fixed_base", lambda d: r().joint_id("base_link"), LinkNotFound,
            "base_link.*valid links"),
        bad(ENTRY, "frame_path_1d", lambda d: r().frame_path(GOOD), InvalidState, r"\(N, 2\)"),
        bad(ENTRY, "frame_path_wrong_width", lambda d: r().frame_path([[0.1, 0.2, 0.3]]),
            InvalidState, "shape"),
        bad(ENTRY, "frame_path_nan", lambda d: r().frame_path([[np.nan, 0.1]]), InvalidState,
            "NaN or inf"),
        bad(ENTRY, "frame_path_strings", lambda d: r().frame_path([["0.1", "0.2"]]), InvalidState,
            "real numbers"),
        bad(ENTRY, "frame_path_bools", lambda d: r().frame_path([[True, False]]), InvalidState,
            "real numbers"),
        bad(ENTRY, "frame_path_complex", lambda d: r().frame_path([[1j, 0.0]]), InvalidState,
            "real numbers"),
        bad(ENTRY, "frame_path_huge_int", lambda d: r().frame_path([[10**400, 0]]), InvalidState,
            "too large|real numbers"),
        bad(ENTRY, "frame_path_ragged", lambda d: r().frame_path([[0.1, 0.2], [0.1]]), InvalidState,
            r"qs\[1\].*shape"),
        bad(ENTRY, "frame_path_none", lambda d: r().frame_path(None), InvalidState, "qs must be"),
        bad(ENTRY, "frame_path_unknown_frame", lambda d: r().frame_path([GOOD], "nope"),
            LinkNotFound, "nope.*valid frames"),
        valid(ENTRY, "frame_path_valid", lambda d: r().frame_path(np.zeros((4, 2)))),
        valid(ENTRY, "frame_path_valid_empty", lambda d: r().frame_path(np.zeros((0, 2)))),
        valid(ENTRY, "frame_position_valid_named", lambda d: r().frame_position(GOOD, "link1")),
    ]


def _construction_cases() -> list[Case]:
    import pinocchio as pin

    def model(**options):
        from fxtrbf import RobotModel

        return lambda d: RobotModel(arm().pinocchio_model, **options)

    def floating(d):
        from fxtrbf import RobotModel

        m = pin.Model()
        m.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "base")
        return RobotModel(m)

    def spherical(d):
        from fxtrbf import RobotModel

        m = pin.Model()
        j = m.addJoint(0, pin.JointModelSpherical(), pin.SE3.Identity(), "ball")
        m.appendBodyToJoint(j, pin.Inertia.Random(), pin.SE3.Identity())
        return RobotModel(m)

    def empty(d):
        from fxtrbf import RobotModel

        return RobotModel(pin.Model())

    def negative_mass_edit(d):
        def edit(m):
            m.inertias[2] = pin.Inertia(-1.0, np.zeros(3), np.eye(3))

        return arm().modified(edit)

    def nan_limit_edit(d):
        def edit(m):
            low = m.lowerPositionLimit.copy()
            low[0] = np.nan
            m.lowerPositionLimit = low

        return arm().modified(edit)

    return [
        bad(ENTRY, "init_not_a_model", lambda d: __import__("fxtrbf").RobotModel("ur5"), ModelError,
            "pinocchio.Model"),
        bad(ENTRY, "init_empty_model", empty, ModelError, "no movable joint"),
        bad(ENTRY, "init_free_flyer", floating, ModelError, "floating base"),
        bad(ENTRY, "init_spherical", spherical, ModelError, "nq=4 != nv=3"),
        bad(ENTRY, "init_friction_negative", model(friction=[-1.0, 0.0]), ModelError, "friction"),
        bad(ENTRY, "init_friction_nan", model(friction=[np.nan, 0.0]), InvalidState, "friction"),
        bad(ENTRY, "init_friction_strings", model(friction=["1", "0"]), InvalidState, "friction"),
        bad(ENTRY, "init_ee_frame_unknown", model(ee_frame="nope"), LinkNotFound, "nope"),
        bad(ENTRY, "modified_negative_mass", negative_mass_edit, ModelError, "mass"),
        bad(ENTRY, "modified_nan_limit", nan_limit_edit, ModelError, "position limits"),
        bad(ENTRY, "with_friction_negative", lambda d: arm().with_friction([-0.1, 0.0]), ModelError,
            "friction"),
        bad(ENTRY, "with_friction_short", lambda d: arm().with_friction([0.1]), InvalidState,
            "friction"),
        bad(ENTRY, "with_friction_inf", lambda d: arm().with_friction([np.inf, 0.1]), InvalidState,
            "friction"),
        valid(ENTRY, "init_valid_copy", model()),
        valid(ENTRY, "with_friction_valid_zero", lambda d: arm().with_friction([0, 0])),
        valid(ENTRY, "copy_valid", lambda d: arm().copy()),
    ]


CASES: list[Case] = _vector_cases() + _overflow_cases() + _frame_cases() + _construction_cases()
