"""Inputs that property-based fuzzing (``tests/test_fuzz.py``, hypothesis) found, minimised.

Each case is the smallest input hypothesis shrank a failure to (or the one class it stands for),
with what it must do. While it fails it is marked ``known`` (a strict xfail, so that the fix
shows up), and ``tests/test_fuzz.py`` leaves its input class out of its strategies, with a
comment naming the case; once fixed, remove the mark here and the exclusion there.
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from fxtrbf.errors import FxtrbfError, InvalidParameter, InvalidScenario, ModelError, ResultFileError

from .case import Case, bad, cli, valid
from .common import arm, changed, edited, paper_urdf, toml, write
from .scenario import BASE as SCENARIO
from .urdf import CHAIN

ENTRY = "fuzz_found"


# ------------------------------------------------------------------------ robot interface
def _limits(**change):
    def call(folder: Path):
        from fxtrbf.hardware.interface import RobotLimits

        fields = {"effort": [1.0, 1.0], "torque_rate": [1.0, 1.0], "lower": [-1.0, -1.0],
                  "upper": [1.0, 1.0], "velocity": [1.0, 1.0], **change}
        return RobotLimits(**fields)

    return call


def _limits_cases() -> list[Case]:
    P = InvalidParameter
    return [
        valid(ENTRY, "robot_limits_valid", _limits()),
        bad(ENTRY, "robot_limits_ragged_velocity", _limits(velocity=[1.0, []]), P, "velocity"),
        bad(ENTRY, "robot_limits_huge_int_effort", _limits(effort=[10**400, 1.0]), P, "effort"),
        bad(ENTRY, "robot_limits_string_upper", _limits(upper=[1.0, "2"]), P, "upper"),
        bad(ENTRY, "robot_limits_bool_effort", _limits(effort=[True, True]), P, "effort"),
        bad(ENTRY, "robot_limits_complex_array_upper", _limits(upper=np.array([1 + 1j, 2.0])), P,
            "upper"),
        bad(ENTRY, "robot_limits_object_array_lower", _limits(lower=np.array([-1.0, None])), P,
            "lower"),
        valid(ENTRY, "robot_limits_no_torque_rate", _limits(torque_rate=[np.inf, np.inf])),
    ]


# ---------------------------------------------------------------------------------- gains
def _tick(controller):
    return controller.update(0.0, [0.3, 0.6], [0.0, 0.0], [0.31, 0.6], [0.0, 0.0], [0.0, 0.0])


def _fixed_time(**fields):
    def call(folder: Path):
        from fxtrbf import FixedTimeGains, FixedTimeSMC

        return _tick(FixedTimeSMC(arm(), FixedTimeGains(**fields)))

    return call


def _smc(**fields):
    def call(folder: Path):
        from fxtrbf import SlidingModeControl, SMCGains

        return _tick(SlidingModeControl(arm(), SMCGains(**fields)))

    return call


def _rbf(**fields):
    def call(folder: Path):
        from fxtrbf import FixedTimeSMCRBF, RBFParameters

        return _tick(FixedTimeSMCRBF(arm(), rbf=RBFParameters(**fields)))

    return call


def _sensing(**fields):
    def call(folder: Path):
        from fxtrbf.sim.sensing import SensorModel

        return SensorModel(**fields)

    return call


def _gains_cases() -> list[Case]:
    P = InvalidParameter
    huge = 10**400
    array = np.array([1.0, 2.0])
    return [
        bad(ENTRY, "fixed_time_gains_boundary_layer_huge_int", _fixed_time(boundary_layer=huge), P,
            "boundary_layer"),
        bad(ENTRY, "smc_gains_boundary_layer_huge_int", _smc(boundary_layer=huge), P,
            "boundary_layer"),
        bad(ENTRY, "fixed_time_gains_delta_huge_int", _fixed_time(delta=huge), P, "delta"),
        bad(ENTRY, "fixed_time_gains_v1_huge_int", _fixed_time(v1=huge), P, "v1"),
        bad(ENTRY, "fixed_time_gains_smoothing_list", _fixed_time(smoothing=[]), P, "smoothing"),
        bad(ENTRY, "fixed_time_gains_scaling_array", _fixed_time(scaling=array), P, "scaling"),
        bad(ENTRY, "rbf_leakage_array", _rbf(leakage=array), P, "leakage"),
        bad(ENTRY, "rbf_width_huge_int", _rbf(width=huge), P, "width"),
        bad(ENTRY, "rbf_sigma_huge_int", _rbf(sigma=huge), P, "sigma"),
        # a finite positive scale: absurd but well defined, so it is accepted (as a float)
        valid(ENTRY, "rbf_error_scale_beyond_int64", _rbf(error_scale=2**64)),
        bad(ENTRY, "sensor_model_velocity_array", _sensing(velocity=array), P, "velocity"),
    ]


# ---------------------------------------------------------------------------------- URDF
def _urdf(text: str):
    def call(folder: Path):
        from fxtrbf import RobotModel

        robot = RobotModel.from_urdf_string(text)
        return robot.mass(robot.neutral())

    return call


def _urdf_cases() -> list[Case]:
    M = ModelError
    l2 = '<link name="l2"><inertial><origin xyz="0.1 0 0"/><mass value="1.0"/>'
    return [
        bad(ENTRY, "urdf_inertial_origin_nan",
            _urdf(edited(CHAIN, l2, l2.replace('xyz="0.1 0 0"', 'xyz="nan"'))), M, "l2.*xyz"),
        bad(ENTRY, "urdf_axis_without_xyz",
            _urdf(edited(CHAIN, '<child link="l1"/><origin xyz="0.2 0 0"/><axis xyz="0 0 1"/>',
                         '<child link="l1"/><origin xyz="0.2 0 0"/><axis/>')), M, "j1.*axis"),
        bad(ENTRY, "urdf_mass_without_value",
            _urdf(edited(paper_urdf(), '<mass value="9.0"/>', "<mass/>")), M, "link2.*mass"),
        bad(ENTRY, "urdf_huge_link_mass",
            _urdf(edited(CHAIN, l2, l2.replace('value="1.0"', 'value="1.0606427367340464e+16"'))),
            M, "l2"),
        bad(ENTRY, "urdf_inertia_missing_ixx",
            _urdf(edited(paper_urdf(), 'ixx="0.007200000000000001" ', "")), M, "link2.*ixx"),
    ]


# --------------------------------------------------------------------------- result files
def _saved(folder: Path) -> Path:
    from .result_files import _saved as saved

    return saved(folder)


def _load_and_use(npz: Path):
    from fxtrbf.analysis import metrics, playback
    from fxtrbf.sim.result import Result

    result = Result.load(npz)
    repr(result)
    metrics.summary(result)
    playback.robot_of(result)
    return result


def _byte_changed(folder: Path):
    npz = _saved(folder)
    raw = bytearray(npz.read_bytes())
    raw[28] = 0  # the first member's extra-field length: its data now starts 20 bytes early
    npz.write_bytes(bytes(raw))
    return _load_and_use(npz)


def _metadata(edit):
    def call(folder: Path):
        npz = _saved(folder)
        meta = npz.with_suffix(".json")
        document = json.loads(meta.read_text())
        edit(document)
        meta.write_text(json.dumps(document))
        return _load_and_use(npz)

    return call


def _no_reference(document: dict) -> None:
    del document["robot"]["reference"]


def _dt_null(document: dict) -> None:
    document["dt"] = None


def _dt_huge(document: dict) -> None:
    document["dt"] = 10**400


def _result_on_disk(edit):
    """``prepare`` of a command line: the files of the cli corpus, ``run.json`` edited."""

    def prepare(folder: Path) -> None:
        from .cli import _files

        _files(folder)
        meta = folder / "run.json"
        document = json.loads(meta.read_text())
        edit(document)
        meta.write_text(json.dumps(document))

    return prepare


def _empty_path(method: str):
    def call(folder: Path):
        from fxtrbf.sim.result import Result

        if method == "load":
            return Result.load("")
        from .result_files import _result

        return _result().save("")

    return call


def _result_cases() -> list[Case]:
    R = ResultFileError
    return [
        bad(ENTRY, "result_npz_byte_changed", _byte_changed, R, r"run\.npz"),
        bad(ENTRY, "result_robot_without_reference", _metadata(_no_reference), R, "reference"),
        bad(ENTRY, "result_dt_null", _metadata(_dt_null), R, "dt"),
        bad(ENTRY, "result_dt_huge_int", _metadata(_dt_huge), R, "dt"),
        bad(ENTRY, "result_load_empty_path", _empty_path("load"), R, "path|''"),
        bad(ENTRY, "result_save_empty_path", _empty_path("save"), FxtrbfError, "path|''"),
        bad(ENTRY, "result_load_parent_folder", lambda folder: __import__(
            "fxtrbf.sim.result").sim.result.Result.load(".."), R, "path|'..'"),
    ]


# ------------------------------------------------------------------------ scenario files
def _scenario(document: dict):
    def call(folder: Path):
        from fxtrbf.app.scenario import load_scenario

        scenario = load_scenario(write(folder, "scenario.toml", toml(document)))
        return scenario.run(scenario.controllers[0].name, duration=0.02)

    return call


def _scenario_cases() -> list[Case]:
    S = InvalidScenario
    gains = SCENARIO["controllers"]["ctc"]["gains"]
    return [
        bad(ENTRY, "scenario_gain_huge_int",
            _scenario(changed(SCENARIO, controllers__ctc__gains={**gains, "kp": 10**400})), S,
            r"controllers\.ctc\.gains.*kp|kp"),
        bad(ENTRY, "scenario_gain_ragged_list",
            _scenario(changed(SCENARIO, controllers__ctc__gains={**gains, "kp": [[], 20.0]})), S,
            "kp"),
        bad(ENTRY, "scenario_gain_list_of_tables_of_lists",
            _scenario(changed(SCENARIO, controllers__ctc__gains={**gains, "kp": [[[20.0]]]})), S,
            "kp"),
        bad(ENTRY, "scenario_drive_train_empty_name",
            _scenario(changed(SCENARIO, robot__drive_train="")), S, "drive_train.*empty"),
        bad(ENTRY, "scenario_gain_list_huge_int",
            _scenario(changed(SCENARIO, controllers__ctc__gains={**gains, "kp": [20.0, 10**400]})),
            S, "kp"),
    ]


# ------------------------------------------------------------------------- command lines
def _cli(name: str, argv: str | list[str], match: str | None = None, **options) -> Case:
    words = argv.split() if isinstance(argv, str) else argv
    options.setdefault("prepare", _files)
    return dataclasses.replace(cli(name, words, match, **options), entry=ENTRY)


def _files(folder: Path) -> None:
    from .cli import _files as files

    files(folder)


def _reproduce_bad_duration(folder: Path):
    """``reproduce`` with a negative duration: refused before ``out`` exists or a worker starts."""
    from fxtrbf.app.reproduce import reproduce

    out = folder / "rep"
    try:
        return reproduce(out, duration=-1.0, jobs=2, progress=False, html=False)
    finally:
        if out.exists():  # a raw error: the case fails (not a clear refusal)
            raise RuntimeError(f"{out} was created before the arguments were checked")


def _cli_cases() -> list[Case]:
    return [
        bad(ENTRY, "reproduce_duration_checked_before_out", _reproduce_bad_duration,
            InvalidParameter, "duration"),
        _cli("cli_plot_empty_result_path", ["plot", ""], "result|''"),
        _cli("cli_play_result_robot_without_reference", "play run.npz --html replay.html",
             "reference", prepare=_result_on_disk(_no_reference)),
        _cli("cli_run_empty_scenario_name", ["run", "", "--duration", "0.05"], "''"),
        _cli("cli_track_valid_short", "track paper_arm --controller ctc --duration 0.05", ok=True),
    ]


CASES: list[Case] = [*_limits_cases(), *_gains_cases(), *_urdf_cases(), *_result_cases(),
                     *_scenario_cases(), *_cli_cases()]
