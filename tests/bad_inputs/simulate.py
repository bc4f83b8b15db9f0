"""``simulate``: every keyword with bad values; failures mid-run end in ``SimulationDiverged``.

Every run is on the paper's arm holding a pose for a few dozen ticks (``SHORT``), so a bad value
that is silently accepted costs milliseconds.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fxtrbf.errors import InvalidParameter, InvalidState, LinkNotFound, SimulationDiverged
from fxtrbf.sim.reference import JointSinusoid, QuinticMove, Reference

from .case import Case, bad, valid
from .common import SHORT, arm, hold, robot

ENTRY = "simulate"

NAN, INF = float("nan"), float("inf")


def _run(**options):
    """``simulate`` of CTC on the paper's arm, holding a pose, with ``options`` changed."""

    def call(folder: Path):
        from fxtrbf import simulate
        from fxtrbf.control import ComputedTorque

        args = {"plant": arm(), "controller": ComputedTorque(arm()), "reference": hold(),
                "duration": SHORT}
        args.update(options)
        plant, controller, reference = args.pop("plant"), args.pop("controller"), args.pop("reference")
        return simulate(plant, controller, reference, **args)

    return call


class NanMidway(Reference):
    """A hold whose samples are NaN from t = 0.02 s on (a reference that breaks mid-run)."""

    n = 2

    def tabulate(self, times):
        q, qd, qdd = hold().tabulate(times)
        q[np.asarray(times) >= 0.02] = np.nan
        return q, qd, qdd


def _disturbance(value):
    return lambda t: value


def _cases() -> list[Case]:
    from fxtrbf.control import ComputedTorque, FixedTimeSMC
    from fxtrbf.sim.sensing import MeasurementNoise, SensorModel

    cases = [
        bad(ENTRY, "plant_a_name", _run(plant="paper_arm"), InvalidParameter, "plant"),
        bad(ENTRY, "plant_none", _run(plant=None), InvalidParameter, "plant"),
        bad(ENTRY, "plant_wrong_joints", _run(plant=robot("ur5")), InvalidParameter,
            "same number of joints"),
        bad(ENTRY, "controller_a_name", _run(controller="ctc"), InvalidParameter, "controller"),
        bad(ENTRY, "controller_wrong_robot",
            lambda d: _run(controller=ComputedTorque(robot("ur5")))(d), InvalidParameter,
            "same number of joints"),
        bad(ENTRY, "plant_without_at", _run(plant=hold()), InvalidParameter, "plant"),
        bad(ENTRY, "reference_a_list", _run(reference=[0.3, 0.6]), InvalidParameter, "reference"),
        bad(ENTRY, "reference_none", _run(reference=None), InvalidParameter, "reference"),
        bad(ENTRY, "reference_wrong_joints", _run(reference=QuinticMove([0.0], [0.0], 0.0, 1.0)),
            InvalidParameter, "same number of joints"),
        bad(ENTRY, "reference_outside_limits",
            _run(reference=QuinticMove([0.3, 0.6], [4.0, 0.6], 0.0, 0.04)), InvalidParameter,
            "limit"),
        bad(ENTRY, "reference_nan_midway", _run(reference=NanMidway()), InvalidParameter,
            "must be finite"),
        bad(ENTRY, "reference_nan_midway_unchecked", _run(reference=NanMidway(), check_limits=False),
            InvalidParameter, "reference's position of joint1 is nan at t=0.020"),
        bad(ENTRY, "reference_frequency_1e300", _run(reference=JointSinusoid([0.3, 0.6], 0.1, 1e300)),
            InvalidParameter, "finite|speed"),
    ]
    for name, value in (("zero", 0.0), ("negative", -1.0), ("nan", NAN), ("inf", INF),
                        ("string", "1"), ("bool", True), ("none", None), ("complex", 1j),
                        ("huge", 1e9), ("huge_int", 10**400)):
        cases.append(bad(ENTRY, f"duration_{name}", _run(duration=value), InvalidParameter,
                         "duration"))
    for name, value in (("zero", 0), ("negative", -1), ("float", 1.5), ("bool", True),
                        ("string", "2"), ("ten_million", 10**7), ("huge_int", 10**400)):
        cases.append(bad(ENTRY, f"substeps_{name}", _run(substeps=value), InvalidParameter,
                         "substeps"))
    for name, value in (("unknown", "fast"), ("none", None), ("bool", True), ("number", 1),
                        ("upper_case", "COMPILED")):
        cases.append(bad(ENTRY, f"loop_{name}", _run(loop=value), InvalidParameter, "loop must"))
    cases += [
        bad(ENTRY, "loop_compiled_with_a_python_disturbance",
            _run(loop="compiled", disturbances=[lambda t: np.zeros(2)]), InvalidParameter,
            "loop='compiled'.*disturbance"),
        valid(ENTRY, "valid_loop_python", _run(loop="python")),
        valid(ENTRY, "valid_loop_compiled", _run(loop="compiled")),
    ]
    for key in ("q0", "v0"):
        for name, value, match in (("short", [0.3], "shape"), ("nan", [NAN, 0.0], "NaN"),
                                   ("strings", ["0.3", "0.6"], "real numbers"),
                                   ("bools", [True, False], "real numbers"),
                                   ("complex", [1j, 0.0], "real numbers"),
                                   ("huge_int", [10**400, 0], "too large")):
            cases.append(bad(ENTRY, f"{key}_{name}", _run(**{key: value}), InvalidState, match))
    cases += [
        bad(ENTRY, "q0_far_away", _run(q0=[3.0, -3.0]), SimulationDiverged, "error_bound"),
        bad(ENTRY, "v0_1e300", _run(v0=[1e300, 0.0]), InvalidState, "v0"),  # refused before the run
    ]
    for name, value in (("zero", 0.0), ("negative", -1.0), ("nan", NAN), ("string", "1"),
                        ("bool", True), ("none", None)):
        cases.append(bad(ENTRY, f"error_bound_{name}", _run(error_bound=value), InvalidParameter,
                         "error_bound"))
    cases += [
        bad(ENTRY, "disturbances_a_number", _run(disturbances=5.0), InvalidParameter,
            "disturbances"),
        bad(ENTRY, "disturbances_a_function", _run(disturbances=_disturbance(np.zeros(2))),
            InvalidParameter, "disturbances"),
        bad(ENTRY, "disturbance_not_callable", _run(disturbances=[np.zeros(2)]), InvalidParameter,
            "disturbance"),
        bad(ENTRY, "disturbance_wrong_length", _run(disturbances=[_disturbance(np.zeros(3))]),
            InvalidParameter, "disturbance"),
        bad(ENTRY, "disturbance_nan", _run(disturbances=[_disturbance(np.array([NAN, 0.0]))]),
            InvalidParameter, "disturbance"),
        bad(ENTRY, "disturbance_strings", _run(disturbances=[_disturbance(["1", "2"])]),
            InvalidParameter, "disturbance"),
        bad(ENTRY, "disturbance_raises", _run(disturbances=[lambda t: 1 / 0]), InvalidParameter,
            "disturbance"),
        bad(ENTRY, "noise_a_number", _run(noise=0.01), InvalidParameter, "noise"),
        bad(ENTRY, "noise_and_sensing", _run(noise=MeasurementNoise(0.01), sensing=SensorModel()),
            InvalidParameter, "not both"),
        bad(ENTRY, "sensing_a_dict", _run(sensing={"position_noise": 0.01}), InvalidParameter,
            "sensing"),
        bad(ENTRY, "sensing_jitter_above_half_period", _run(sensing=SensorModel(jitter=6e-4)),
            InvalidParameter, "jitter"),
        bad(ENTRY, "frame_unknown", _run(frame="nope"), LinkNotFound, "nope"),
        bad(ENTRY, "frame_int", _run(frame=3), LinkNotFound, "3"),
        bad(ENTRY, "nominal_a_name", _run(nominal="paper_arm"), InvalidParameter, "nominal"),
        bad(ENTRY, "nominal_wrong_joints", _run(nominal=robot("ur5")), InvalidParameter, "nominal"),
        bad(ENTRY, "progress_not_callable", _run(progress=5), InvalidParameter, "progress"),
        bad(ENTRY, "metadata_a_list", _run(metadata=[1, 2]), InvalidParameter, "metadata"),
        bad(ENTRY, "check_limits_string", _run(check_limits="no"), InvalidParameter, "check_limits"),
        bad(ENTRY, "record_end_effector_string", _run(record_end_effector="no"), InvalidParameter,
            "record_end_effector"),
        bad(ENTRY, "disturbance_returns_a_list", _run(disturbances=[_disturbance([0.5, 0.5])]),
            InvalidParameter, "numpy array"),
        bad(ENTRY, "disturbance_nan_midway",
            _run(disturbances=[lambda t: np.full(2, np.nan if t > 0.02 else 0.0)]),
            SimulationDiverged, "non-finite"),
        # a stiff plant gets the substeps it needs, unless too few are asked for
        bad(ENTRY, "plant_too_stiff", lambda d: _run(plant=arm().with_friction([1e4, 1e4]),
                                                     substeps=1)(d), InvalidParameter, "too stiff"),
        valid(ENTRY, "valid_plant_stiff_substeps_picked",
              lambda d: _run(plant=arm().with_friction([1e4, 1e4]))(d)),
        bad(ENTRY, "controller_period_too_long",
            lambda d: _run(controller=FixedTimeSMC(arm(), period=0.2))(d), InvalidParameter,
            "too long"),
        valid(ENTRY, "valid_defaults", _run()),
        valid(ENTRY, "valid_every_keyword", _run(
            q0=[0.31, 0.59], v0=[0.0, 0.0], substeps=2, disturbances=[_disturbance(np.ones(2))],
            sensing=SensorModel(position_noise=1e-4, velocity="low_pass"), error_bound=2.0,
            frame="link2", nominal=arm(), progress=lambda fraction: None, metadata={"case": 1},
            check_limits=False, record_end_effector=False)),
        valid(ENTRY, "valid_noise", _run(noise=MeasurementNoise(1e-4, 1e-3, seed=3))),
        valid(ENTRY, "valid_int_duration", lambda d: _run(
            duration=1, controller=ComputedTorque(arm(), period=0.05))(d)),
        valid(ENTRY, "valid_numpy_duration", _run(duration=np.float64(SHORT))),
        valid(ENTRY, "valid_no_error_bound", _run(error_bound=INF)),
        valid(ENTRY, "valid_disturbance_tuple", _run(disturbances=(_disturbance(np.ones(2)),))),
        valid(ENTRY, "valid_disturbance_scalar", _run(disturbances=[_disturbance(0.5)])),
        valid(ENTRY, "valid_time_varying_plant", lambda d: _run(plant=_ramp())(d)),
    ]
    return cases


def _ramp():
    from fxtrbf.robot.perturb import LinearRamp, TimeVaryingMass

    return TimeVaryingMass(arm(), "link2", LinearRamp(1.0, 1.1, 0.0, 0.04))


CASES: list[Case] = _cases()


def _disturbance_cases() -> list[Case]:
    """Disturbances checked where they are made: finite real torques, a finite time."""
    from fxtrbf.sim.disturbances import SinusoidalDisturbance, StepDisturbance

    cases = []
    for name, value in (("string", "abc"), ("bools", [True, False]), ("complex", [1j, 0.0]),
                        ("nan", [np.nan, 0.0]), ("inf", np.inf), ("empty", []), ("none", None),
                        ("huge", [1e300, 0.0]), ("nested", [[1.0, 2.0]])):
        cases.append(bad(ENTRY, f"step_disturbance_torque_{name}",
                         lambda d, v=value: StepDisturbance(v, 0.0), InvalidParameter, "torque"))
        cases.append(bad(ENTRY, f"sinusoidal_disturbance_amplitude_{name}",
                         lambda d, v=value: SinusoidalDisturbance(v, 1.0), InvalidParameter,
                         "amplitude"))
    for name, value in (("nan", np.nan), ("string", "0"), ("inf", np.inf)):
        cases.append(bad(ENTRY, f"step_disturbance_t0_{name}",
                         lambda d, v=value: StepDisturbance([1.0, 0.0], v), InvalidParameter, "t0"))
    for name, value in (("negative", -1.0), ("nan", np.nan), ("string", "1")):
        cases.append(bad(ENTRY, f"sinusoidal_disturbance_frequency_{name}",
                         lambda d, v=value: SinusoidalDisturbance([1.0, 0.0], v), InvalidParameter,
                         "frequency"))
    cases += [
        valid(ENTRY, "step_disturbance_valid_numpy", lambda d: StepDisturbance(np.array([1.0, 2.0]))),
        valid(ENTRY, "sinusoidal_disturbance_valid_scalar", lambda d: SinusoidalDisturbance(0.5)),
        bad(ENTRY, "q0_beyond_physical", _run(q0=[1e200, 0.0]), InvalidState, "q0"),
        bad(ENTRY, "v0_beyond_physical", _run(v0=[0.0, 1e155]), InvalidState, "v0"),
    ]
    return cases


CASES += _disturbance_cases()


def _memory_cases() -> list[Case]:
    """A run whose records would not fit in memory is refused before anything is allocated."""
    from fxtrbf.control import FixedTimeSMC
    from fxtrbf.sim.simulator import simulate

    def long_run(folder: Path):
        ur5 = robot("ur5")
        reference = QuinticMove(ur5.neutral(), ur5.neutral(), 0.0, 1.0)
        return simulate(ur5, FixedTimeSMC(ur5, period=1e-5), reference, duration=999.0,
                        check_limits=False)  # 1e8 ticks of 6 joints: about 50 GiB of records

    return [bad(ENTRY, "records_beyond_memory", long_run, InvalidParameter, "memory")]


CASES += _memory_cases()
