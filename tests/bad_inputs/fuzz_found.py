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
        bad(ENTRY, "robot_limits_ragged_velocity", _limits(velocity=[1.0, []]), P, "velocity",
            known="hardware/interface.py:78: raw ValueError (inhomogeneous shape) from np.size"),
        bad(ENTRY, "robot_limits_huge_int_effort", _limits(effort=[10**400, 1.0]), P, "effort",
            known="hardware/interface.py:85: raw OverflowError (int too large to convert to float)"),
        bad(ENTRY, "robot_limits_string_upper", _limits(upper=[1.0, "2"]), P, "upper",
            known="hardware/interface.py: silently accepted, the string '2' read as 2.0"),
        bad(ENTRY, "robot_limits_bool_effort", _limits(effort=[True, True]), P, "effort",
            known="hardware/interface.py: silently accepted, True read as 1.0"),
        bad(ENTRY, "robot_limits_complex_array_upper", _limits(upper=np.array([1 + 1j, 2.0])), P,
            "upper", known="hardware/interface.py: silently accepted, the imaginary part dropped"),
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
            "boundary_layer", known="control/sliding/reaching.py:62: raw OverflowError from "
                                    "math.isfinite(10**400) in check_settings"),
        bad(ENTRY, "smc_gains_boundary_layer_huge_int", _smc(boundary_layer=huge), P,
            "boundary_layer", known="control/smc.py:49: raw OverflowError from math.isfinite"),
        bad(ENTRY, "fixed_time_gains_delta_huge_int", _fixed_time(delta=huge), P, "delta",
            known="control/fxtsmc.py: FixedTimeGains accepts delta=10**400 (1 < delta < inf "
                  "holds for an int); the first update raises a raw OverflowError in _pack "
                  "(fxtsmc.py:248)"),
        bad(ENTRY, "fixed_time_gains_v1_huge_int", _fixed_time(v1=huge), P, "v1",
            known="control/sliding/reaching.py: check_settings accepts v1=10**400; the first "
                  "update raises a raw OverflowError in _pack (fxtsmc.py:248)"),
        bad(ENTRY, "fixed_time_gains_smoothing_list", _fixed_time(smoothing=[]), P, "smoothing",
            known="control/sliding/reaching.py:39: raw TypeError (unhashable type: 'list') in "
                  "smoothing_code"),
        bad(ENTRY, "fixed_time_gains_scaling_array", _fixed_time(scaling=array), P, "scaling",
            known="control/gains.py:90: raw ValueError (truth value of an array is ambiguous) "
                  "from `scaling not in SCALINGS`"),
        bad(ENTRY, "rbf_leakage_array", _rbf(leakage=array), P, "leakage",
            known="control/sliding/rbf.py:107: raw ValueError (truth value of an array is "
                  "ambiguous); sign= the same at rbf.py:112"),
        bad(ENTRY, "rbf_width_huge_int", _rbf(width=huge), P, "width",
            known="control/sliding/rbf.py:350: raw OverflowError from math.isfinite in _positive "
                  "(every positive field: adaptation_gain, error_scale, ...)"),
        bad(ENTRY, "rbf_sigma_huge_int", _rbf(sigma=huge), P, "sigma",
            known="control/sliding/rbf.py:110: raw OverflowError from math.isfinite"),
        # a finite positive scale: absurd but well defined, so it is accepted (as a float)
        valid(ENTRY, "rbf_error_scale_beyond_int64", _rbf(error_scale=2**64),
              known="control/sliding/rbf.py:254: RBFParameters keeps the int 2**64; building the "
                    "controller raises numba's raw TypingError (an object array); also "
                    "error_rate_scale, velocity_scale, acceleration_scale"),
        bad(ENTRY, "sensor_model_velocity_array", _sensing(velocity=array), P, "velocity",
            known="sim/sensing.py:90: raw ValueError (truth value of an array is ambiguous) from "
                  "`velocity not in VELOCITY_SOURCES`"),
    ]


# ---------------------------------------------------------------------------------- URDF
def _urdf(text: str):
    def call(folder: Path):
        from fxtrbf import RobotModel

        robot = RobotModel.from_urdf_string(text)
        return robot.mass(robot.neutral())

    return call


MISLEADING = ("robot/description.py:165: refused as 'the mass matrix at the neutral pose is not "
              "positive definite: a moving joint carries no mass or inertia', naming neither ")


def _urdf_cases() -> list[Case]:
    M = ModelError
    l2 = '<link name="l2"><inertial><origin xyz="0.1 0 0"/><mass value="1.0"/>'
    return [
        bad(ENTRY, "urdf_inertial_origin_nan",
            _urdf(edited(CHAIN, l2, l2.replace('xyz="0.1 0 0"', 'xyz="nan"'))), M, "l2.*xyz",
            known=MISLEADING + "the link nor its inertial origin (urdfdom drops the inertial; "
                               "also xyz='1 2', 'x', '' and a bad rpy)"),
        bad(ENTRY, "urdf_axis_without_xyz",
            _urdf(edited(CHAIN, '<child link="l1"/><origin xyz="0.2 0 0"/><axis xyz="0 0 1"/>',
                         '<child link="l1"/><origin xyz="0.2 0 0"/><axis/>')), M, "j1.*axis",
            known=MISLEADING + "the joint nor its axis (Pinocchio builds a zero axis; the axis "
                               "check skips an <axis> without xyz)"),
        bad(ENTRY, "urdf_mass_without_value",
            _urdf(edited(paper_urdf(), '<mass value="9.0"/>', "<mass/>")), M, "link2.*mass",
            known=MISLEADING + "the link nor its mass (also an <inertial> without <mass>)"),
        bad(ENTRY, "urdf_huge_link_mass",
            _urdf(edited(CHAIN, l2, l2.replace('value="1.0"', 'value="1.0606427367340464e+16"'))),
            M, "l2", known=MISLEADING + "the link whose mass (1e16 kg beside 0.01 kg m^2) makes "
                                       "the mass matrix numerically singular"),
        bad(ENTRY, "urdf_inertia_missing_ixx",
            _urdf(edited(paper_urdf(), 'ixx="0.007200000000000001" ', "")), M, "link2.*ixx",
            known="robot/loading.py: silently accepted; urdfdom zeroes link2's whole rotational "
                  "inertia (izz 0.313 lost) when one of the six attributes is missing"),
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
        bad(ENTRY, "result_npz_byte_changed", _byte_changed, R, r"run\.npz",
            known="sim/result.py:250: raw zlib.error (Error -3 while decompressing data) escapes "
                  "_read_arrays, which catches BadZipFile, OSError, EOFError, ValueError, KeyError"),
        bad(ENTRY, "result_robot_without_reference", _metadata(_no_reference), R, "reference",
            known="analysis/playback.py:65: raw KeyError 'reference' in robot_of (fxtrbf play "
                  "shows a traceback)"),
        bad(ENTRY, "result_dt_null", _metadata(_dt_null), R, "dt",
            known="sim/result.py:78: loaded, then result.dt and repr(result) raise a raw "
                  "TypeError (float(None)); _check_metadata lets dt = null through"),
        bad(ENTRY, "result_load_empty_path", _empty_path("load"), R, "path|''",
            known="sim/result.py:344: raw ValueError (PosixPath('.') has an empty name) from "
                  "result_paths; also '.' and '/'"),
        bad(ENTRY, "result_save_empty_path", _empty_path("save"), FxtrbfError, "path|''",
            known="sim/result.py:344: raw ValueError (PosixPath('.') has an empty name)"),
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
            r"controllers\.ctc\.gains.*kp|kp",
            known="app/scenario/reader.py:243: raw OverflowError from float(10**400) in "
                  "TableReader.dataclass (every gains, rbf and sensing table, also in campaigns)"),
        bad(ENTRY, "scenario_gain_ragged_list",
            _scenario(changed(SCENARIO, controllers__ctc__gains={**gains, "kp": [[], 20.0]})), S,
            "kp", known="app/scenario/reader.py:236: raw TypeError ('float' object is not "
                        "iterable): a list whose first item is a list is read as a table"),
    ]


# ------------------------------------------------------------------------- command lines
def _cli(name: str, argv: str | list[str], match: str | None = None, **options) -> Case:
    words = argv.split() if isinstance(argv, str) else argv
    options.setdefault("prepare", _files)
    return dataclasses.replace(cli(name, words, match, **options), entry=ENTRY)


def _files(folder: Path) -> None:
    from .cli import _files as files

    files(folder)


def _cli_cases() -> list[Case]:
    return [
        _cli("cli_plot_empty_result_path", ["plot", ""], "result|''",
             known="sim/result.py:344 via app/cli.py _plot: raw ValueError (PosixPath('.') has an "
                   "empty name), a traceback; play '' --html r.html the same"),
        _cli("cli_play_result_robot_without_reference", "play run.npz --html replay.html",
             "reference", prepare=_result_on_disk(_no_reference),
             known="analysis/playback.py:65 via app/cli.py _play: raw KeyError 'reference', a "
                   "traceback"),
        _cli("cli_run_empty_scenario_name", ["run", "", "--duration", "0.05"], "''",
             known="app/scenario/reader.py:49 (find_file): 'scenario file  not found' does not "
                   "show the empty name (tune '' --print: 'study file  not found')"),
        _cli("cli_track_valid_short", "track paper_arm --controller ctc --duration 0.05", ok=True),
    ]


CASES: list[Case] = [*_limits_cases(), *_gains_cases(), *_urdf_cases(), *_result_cases(),
                     *_scenario_cases(), *_cli_cases()]
