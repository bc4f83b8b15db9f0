"""Driving a robot: drive(), SafetySettings, RobotLimits, SimulatedRobot, MujocoPlant, FrankaRobot,
RobotModel.with_drive_train and ``fxtrbf drive``: every bad input refused before any motion."""

from __future__ import annotations

import math

import numpy as np

from fxtrbf.errors import InvalidParameter, InvalidState, ModelError, RobotUnreachable

from .case import Case, bad, cli, valid
from .common import arm, hold, paper_urdf, write

ENTRY = "hardware"
NAN, INF = math.nan, math.inf

BAD_POSITIVE = (("zero", 0.0), ("negative", -1.0), ("nan", NAN), ("inf", INF), ("string", "1"),
                ("bool", True), ("none", None), ("complex", 1j), ("list", [1.0]),
                ("huge_int", 10**400))


def _robot(**options):
    from fxtrbf.hardware.simulated import SimulatedRobot

    options.setdefault("q0", hold().sample(0.0)[0])
    return SimulatedRobot(arm(), **options)


def _drive(**change):
    def call(folder):
        from fxtrbf import FixedTimeSMCRBF
        from fxtrbf.hardware.drive import drive

        arguments = {"robot": _robot(), "controller": FixedTimeSMCRBF(arm()), "reference": hold(),
                     "duration": 0.05, **change}
        return drive(**arguments)
    return call


def _drive_cases() -> list[Case]:
    from fxtrbf import FixedTimeSMCRBF, RobotModel

    cases = [
        bad(ENTRY, "drive_robot_a_name", _drive(robot="franka"), InvalidParameter, "RobotInterface"),
        bad(ENTRY, "drive_robot_a_model", _drive(robot=arm()), InvalidParameter, "RobotInterface"),
        bad(ENTRY, "drive_controller_a_function", _drive(controller=lambda *a: 0), InvalidParameter,
            "Controller"),
        bad(ENTRY, "drive_reference_a_list", _drive(reference=[0.0, 0.0]), InvalidParameter,
            "Reference"),
        bad(ENTRY, "drive_controller_of_another_arm",
            lambda d: _drive(controller=FixedTimeSMCRBF(RobotModel.load("ur5")))(d),
            InvalidParameter, "joints"),
        bad(ENTRY, "drive_controller_another_period",
            lambda d: _drive(controller=FixedTimeSMCRBF(arm(), period=2e-3))(d), InvalidParameter,
            "period"),
        bad(ENTRY, "drive_safety_a_dict", _drive(safety={"stop_gain": 5.0}), InvalidParameter,
            "SafetySettings"),
        bad(ENTRY, "drive_stop_requested_a_bool", _drive(stop_requested=True), InvalidParameter,
            "stop_requested"),
        bad(ENTRY, "drive_metadata_a_list", _drive(metadata=[1]), InvalidParameter, "metadata"),
        valid(ENTRY, "drive_valid", _drive()),
        valid(ENTRY, "drive_valid_numpy_duration", _drive(duration=np.float64(0.05))),
    ]
    for name, value in BAD_POSITIVE + (("an_hour_and_more", 3601.0),):
        cases.append(bad(ENTRY, f"drive_duration_{name}", _drive(duration=value), InvalidParameter,
                         "duration"))
    for name, value in BAD_POSITIVE[:7]:
        cases.append(bad(ENTRY, f"drive_approach_speed_{name}", _drive(approach_speed=value),
                         InvalidParameter, "approach_speed"))
    return cases


def _settings_cases() -> list[Case]:
    def settings(**options):
        from fxtrbf.hardware.safety import SafetySettings

        return lambda folder: SafetySettings(**options)

    cases = [valid(ENTRY, "safety_defaults", settings()),
             valid(ENTRY, "safety_numpy_values", settings(stop_gain=np.float64(10.0),
                                                          max_late_ticks=3))]
    for field in ("stop_gain", "stop_speed", "hold_gain", "max_stop_time"):
        for name, value in BAD_POSITIVE:
            cases.append(bad(ENTRY, f"safety_{field}_{name}", settings(**{field: value}),
                             InvalidParameter, field))
    for field in ("position_margin", "hold_time"):
        for name, value in (("negative", -0.1), ("nan", NAN), ("inf", INF), ("string", "0.1")):
            cases.append(bad(ENTRY, f"safety_{field}_{name}", settings(**{field: value}),
                             InvalidParameter, field))
    for name, value in (("zero", 0.0), ("above_one", 1.5), ("nan", NAN), ("string", "0.9")):
        cases.append(bad(ENTRY, f"safety_velocity_fraction_{name}",
                         settings(velocity_fraction=value), InvalidParameter, "velocity_fraction"))
    for name, value in (("one", 1.0), ("nan", NAN), ("inf", INF), ("string", "10")):
        cases.append(bad(ENTRY, f"safety_watchdog_ticks_{name}", settings(watchdog_ticks=value),
                         InvalidParameter, "watchdog_ticks"))
    for name, value in (("zero", 0), ("float", 2.5), ("bool", True), ("string", "3")):
        cases.append(bad(ENTRY, f"safety_max_late_ticks_{name}", settings(max_late_ticks=value),
                         InvalidParameter, "max_late_ticks"))
    for name, value in (("zero", 0.0), ("nan", NAN), ("string", "1ms")):
        cases.append(bad(ENTRY, f"safety_late_tick_{name}", settings(late_tick=value),
                         InvalidParameter, "late_tick"))
    return cases


def _limits_cases() -> list[Case]:
    good = {"effort": [10.0, 10.0], "torque_rate": [1000.0, 1000.0], "lower": [-1.0, -1.0],
            "upper": [1.0, 1.0], "velocity": [2.0, 2.0]}

    def limits(**change):
        from fxtrbf.hardware.interface import RobotLimits

        return lambda folder: RobotLimits(**{**good, **change})

    cases = [valid(ENTRY, "limits_valid", limits()),
             valid(ENTRY, "limits_valid_infinite_rate", limits(torque_rate=[INF, INF]))]
    for field in ("effort", "torque_rate", "velocity"):
        for name, value in (("zero", [0.0, 1.0]), ("negative", [-1.0, 1.0]), ("nan", [NAN, 1.0]),
                            ("short", [1.0]), ("strings", ["a", "b"]),
                            ("huge_int", [10**400, 1.0]), ("bools", [True, True]),
                            ("ragged", [1.0, [1.0]]), ("complex", [1.0, 1j]),
                            ("a_table", [[1.0, 1.0]])):
            cases.append(bad(ENTRY, f"limits_{field}_{name}", limits(**{field: value}),
                             InvalidParameter, field if name != "short" else "sizes"))
    cases.append(bad(ENTRY, "limits_lower_above_upper", limits(lower=[2.0, -1.0]),
                     InvalidParameter, "below"))
    return cases


def _simulated_cases() -> list[Case]:
    from fxtrbf.hardware.interface import RobotLimits

    cases = [valid(ENTRY, "simulated_valid", lambda d: _robot()),
             valid(ENTRY, "simulated_valid_adds_gravity", lambda d: _robot(adds_gravity=True))]
    for name, value in (("a_name", "paper_arm"), ("none", None), ("a_number", 3)):
        cases.append(bad(ENTRY, f"simulated_plant_{name}",
                         lambda d, v=value: __import__("fxtrbf.hardware.simulated", fromlist=["x"]
                                                       ).SimulatedRobot(v),
                         InvalidParameter, "plant"))
    for name, value in (("zero", 0.0), ("negative", -1e-3), ("nan", NAN), ("string", "1ms"),
                        ("a_second", 1.0), ("tiny", 1e-9)):
        cases.append(bad(ENTRY, f"simulated_period_{name}", lambda d, v=value: _robot(period=v),
                         InvalidParameter, "period"))
    for name, value in (("zero", 0), ("float", 1.5), ("bool", True), ("huge", 10**6)):
        cases.append(bad(ENTRY, f"simulated_substeps_{name}", lambda d, v=value: _robot(substeps=v),
                         InvalidParameter, "substeps"))
    cases += [
        bad(ENTRY, "simulated_adds_gravity_a_string", lambda d: _robot(adds_gravity="yes"),
            InvalidParameter, "adds_gravity"),
        bad(ENTRY, "simulated_limits_of_another_arm", lambda d: _robot(limits=RobotLimits(
            effort=[1.0], torque_rate=[1.0], lower=[-1.0], upper=[1.0], velocity=[1.0])),
            InvalidParameter, "limits"),
        bad(ENTRY, "simulated_q0_short", lambda d: _robot(q0=[0.0]), InvalidState, "q0"),
        bad(ENTRY, "simulated_q0_nan", lambda d: _robot(q0=[NAN, 0.0]), InvalidState, "q0"),
    ]
    return cases


def _drive_train_cases() -> list[Case]:
    cases = [valid(ENTRY, "drive_train_valid", lambda d: arm().with_drive_train(armature=[0.1, 0.1])),
             valid(ENTRY, "drive_train_friction_only",
                   lambda d: arm().with_drive_train(friction=[0.2, 0.2]))]
    for name, value, error in (("negative", [-0.1, 0.1], ModelError),
                               ("short", [0.1], InvalidState), ("nan", [NAN, 0.1], InvalidState),
                               ("strings", ["a", "b"], InvalidState)):
        cases.append(bad(ENTRY, f"drive_train_armature_{name}",
                         lambda d, v=value: arm().with_drive_train(armature=v), error, "armature"))
    return cases


def _mujoco_cases() -> list[Case]:
    def plant(source: str, **options):
        def call(folder):
            from fxtrbf import RobotModel
            from fxtrbf.sim.mujoco_plant import MujocoPlant

            if source == "urdf":
                robot = RobotModel.from_urdf(write(folder, "arm.urdf", paper_urdf()),
                                             gravity=(0, -9.81, 0))
                return MujocoPlant.from_urdf(robot, **options)
            path = write(folder, "model.xml", source) if source.startswith("<") else folder / source
            return MujocoPlant.from_mjcf(path, arm(), **options)
        return call

    two_hinges = ('<mujoco><worldbody><body><joint name="joint1" type="hinge"/>'
                  '<geom size="0.1" mass="1"/><body pos="1 0 0"><joint name="joint2" type="hinge"/>'
                  '<geom size="0.1" mass="1"/></body></body></worldbody></mujoco>')
    cases = [
        valid(ENTRY, "mujoco_valid_urdf", plant("urdf")),
        valid(ENTRY, "mujoco_valid_mjcf", plant(two_hinges)),
        bad(ENTRY, "mujoco_file_missing", plant("missing.xml"), ModelError, "not found"),
        bad(ENTRY, "mujoco_not_xml", plant("<mujoco><worldbody>"), ModelError, "model.xml"),
        bad(ENTRY, "mujoco_joint_unknown", plant(two_hinges, joints=["joint1", "elbow"]),
            ModelError, "no hinge or slide joint"),
        bad(ENTRY, "mujoco_joint_count", plant(two_hinges, joints=["joint1"]), ModelError,
            "controlled joints"),
        bad(ENTRY, "mujoco_integrator_unknown", plant("urdf", integrator="euler"), InvalidParameter,
            "integrator"),
        bad(ENTRY, "mujoco_contacts_a_string", plant("urdf", contacts="no"), InvalidParameter,
            "contacts"),
        bad(ENTRY, "mujoco_model_a_name", lambda d: __import__(
            "fxtrbf.sim.mujoco_plant", fromlist=["x"]).MujocoPlant.from_urdf("paper_arm"),
            InvalidParameter, "model"),
    ]
    for parameter in ("armature", "damping", "frictionloss"):
        for name, value, error in (("negative", -1.0, InvalidParameter),
                                   ("nan", NAN, InvalidState), ("short", [1.0], InvalidState)):
            cases.append(bad(ENTRY, f"mujoco_{parameter}_{name}", plant("urdf", **{parameter: value}),
                             error, parameter))
    return cases


def _franka_cases() -> list[Case]:
    def franka(host, **options):
        def call(folder):
            from fxtrbf.hardware.franka import FrankaRobot

            return FrankaRobot(host, **options)
        return call

    cases = []
    for name, value in (("empty", ""), ("none", None), ("a_number", 127), ("spaces", "a host")):
        cases.append(bad(ENTRY, f"franka_host_{name}", franka(value), InvalidParameter, "host"))
    for name, value in (("zero", 0.0), ("negative", -1.0), ("nan", NAN), ("a_day", 86400.0)):
        cases.append(bad(ENTRY, f"franka_connect_timeout_{name}", franka("127.0.0.2",
                                                                          connect_timeout=value),
                         InvalidParameter, "connect_timeout"))
    for name, value in (("zero", 0.0), ("above_max", 5000.0), ("nan", NAN)):
        cases.append(bad(ENTRY, f"franka_cutoff_{name}", franka("127.0.0.2", cutoff_frequency=value),
                         InvalidParameter, "cutoff_frequency"))
    cases.append(bad(ENTRY, "franka_nobody_there", franka("127.0.0.2", connect_timeout=2.0),
                     RobotUnreachable, "127.0.0.2"))
    return cases


def _cli_cases() -> list[Case]:
    def c(name: str, argv: str, match: str | None = None, **options) -> Case:
        return cli(f"drive_{name}", argv.split(), match, **options)

    usage = {"usage": True}
    return [
        c("no_robot", "drive", "required", **usage),
        c("robot_unknown", "drive kuka 127.0.0.1 --out d", "invalid choice", **usage),
        c("no_out", "drive sim paper_arm", "--out", **usage),
        c("duration_zero", "drive sim paper_arm --out d --duration 0", "duration"),
        c("duration_nan", "drive sim paper_arm --out d --duration nan", "duration"),
        c("duration_text", "drive sim paper_arm --out d --duration long", "--duration", **usage),
        c("amplitude_negative", "drive sim paper_arm --out d --amplitude -1", "--amplitude"),
        c("frequency_inf", "drive sim paper_arm --out d --frequency inf", "--frequency"),
        c("gains_missing", "drive sim paper_arm --out d --gains nowhere.toml", "--gains"),
        c("controller_unknown", "drive sim paper_arm --out d --duration 0.05 --controller pid",
          "pid"),
        c("robot_unknown_sim", "drive sim nope --out d --duration 0.05", "unknown robot"),
        c("plant_unknown", "drive sim paper_arm --out d --duration 0.05 --plant bullet", "--plant"),
        c("plant_on_a_franka", "drive franka 127.0.0.2 --out d --plant mujoco", "simulated"),
        c("franka_nobody_there", "drive franka 127.0.0.2 --out d --connect-timeout 2",
          "127.0.0.2"),
        c("reference_unknown", "drive sim paper_arm --out d --reference circle", "invalid choice",
          **usage),
        c("valid", "drive sim paper_arm --out d --duration 0.05", ok=True),
    ]


CASES = (_drive_cases() + _settings_cases() + _limits_cases() + _simulated_cases()
         + _drive_train_cases() + _mujoco_cases() + _franka_cases() + _cli_cases())
