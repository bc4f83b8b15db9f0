"""Scenario files (``load_scenario``): every table and key, and the files that must be accepted.

Each case is a small scenario (the paper's arm holding a pose, one controller) with one change,
written as TOML; the case loads it and runs its first controller for ``SHORT`` seconds, so an
error found only when the scenario is built (an unknown link, a reference out of the limits)
counts too. Valid files include the packaged scenarios and the issue's wrongly refused ones.
"""

from __future__ import annotations

from pathlib import Path

from fxtrbf.errors import InvalidParameter, InvalidScenario, LinkNotFound, ModelError, RobotNotFound

from .case import Case, bad, valid
from .common import DELETE, SHORT, changed, paper_urdf, toml, write

ENTRY = "scenario"

#: The scenario every case changes.
BASE = {
    "name": "probe",
    "description": "the paper's arm holding a pose",
    "run": {"duration": SHORT, "dt": 0.001, "substeps": 1, "error_bound": 1.0},
    "robot": {"name": "paper_arm"},
    "reference": {"kind": "quintic", "start": [0.3, 0.6], "goal": [0.35, 0.65], "t0": 0.0,
                  "duration": 1.0},
    "controllers": {"ctc": {"type": "ctc", "label": "CTC", "gains": {"kp": 100.0, "kd": 20.0}}},
}
SINUSOID = {"kind": "joint_sinusoid", "centre": [0.3, 0.6], "amplitude": [0.05, 0.05],
            "frequency": [0.5, 0.5], "phase": [0.0, 1.0], "fade_in": 0.5}
CIRCLE = {"kind": "two_link_circle", "centre": [0.5, 0.5], "radius": 0.2, "hold": 5.0,
          "duration": 20.0, "start_angle": 0.0, "elbow": 1}
RBF_CONTROLLER = {"type": "fxtsmc_rbf", "label": "RBF", "mode": "residual",
                  "gains": {"c1": 5.0, "k1": 20.0}, "rbf": {"nodes": 7, "width": 1.0}}


def _run_file(path: Path):
    from fxtrbf.app.scenario import load_scenario

    scenario = load_scenario(path)
    return scenario.run(scenario.controllers[0].name, duration=SHORT)


def _scenario(document: dict | str | bytes, *, urdf: str | None = None):
    """A case's call: write the scenario (and ``arm.urdf`` beside it), load it and run it."""

    def call(folder: Path):
        if urdf is not None:
            write(folder, "arm.urdf", urdf)
        text = toml(document) if isinstance(document, dict) else document
        return _run_file(write(folder, "scenario.toml", text))

    return call


def _case(label: str, raises, match: str | None = None, /, **changes) -> Case:
    """A bad scenario: :data:`BASE` with ``changes`` (see :func:`changed`)."""
    return bad(ENTRY, label, _scenario(changed(BASE, **changes)), raises, match)


def _key_cases() -> list[Case]:
    S = InvalidScenario
    cases = [
        # the file itself
        bad(ENTRY, "file_missing", lambda d: _run_file(d / "none.toml"), S, "not found"),
        bad(ENTRY, "file_is_a_folder", lambda d: _run_file(d), S, "not found"),
        bad(ENTRY, "empty_file", _scenario(""), S, "run.duration: missing"),
        bad(ENTRY, "not_toml", _scenario("name = [unclosed"), S, "not valid TOML"),
        bad(ENTRY, "not_utf8", _scenario(toml(BASE).replace("holding", "tenant \xe9").encode(
            "latin-1")), S, "not UTF-8"),
        bad(ENTRY, "binary_garbage", _scenario(b"\x00\x01\x02\xff\xfe"), S, "UTF-8|TOML"),
        bad(ENTRY, "deeply_nested_array", _scenario("x = " + "[" * 100_000 + "]" * 100_000), S,
            "too deeply"),
        bad(ENTRY, "huge_integer", _scenario(toml(BASE).replace("duration = 0.05",
                                                                "duration = " + "9" * 400)),
            S, "run.duration"),
        _case("unknown_top_key", S, "extra: unknown key", extra=1),
        _case("unknown_top_table", S, "plants: unknown key", plants={"mass_scale": {}}),
        # top level
        _case("name_with_slash", S, "name.*no / or ..", name="../escape"),
        _case("name_absolute", S, "name", name="/tmp/x"),
        _case("name_empty", S, "name", name=""),
        _case("name_number", S, "name: must be a string", name=5),
        _case("description_number", S, "description: must be a string", description=5),
        _case("run_not_a_table", S, r"\[run\] must be a table", run=5),
        # [run]
        _case("run_duration_missing", S, "run.duration: missing", run__duration=DELETE),
        _case("run_duration_zero", S, "run.duration: must be > 0", run__duration=0.0),
        _case("run_duration_negative", S, "run.duration", run__duration=-1.0),
        _case("run_duration_string", S, "run.duration: must be a number", run__duration="1"),
        _case("run_duration_bool", S, "run.duration: must be a number", run__duration=True),
        _case("run_duration_nan", S, "run.duration: must be finite", run__duration=float("nan")),
        _case("run_duration_inf", S, "run.duration: must be finite", run__duration=float("inf")),
        _case("run_duration_huge", S, "run.duration: asks for", run__duration=1e9),
        _case("run_dt_zero", S, "run.dt", run__dt=0.0),
        _case("run_dt_above_0.1", S, "run.dt: must be <= 0.1", run__dt=0.2),
        _case("run_dt_string", S, "run.dt", run__dt="0.001"),
        _case("run_dt_tiny", S, "run.duration: asks for", run__dt=1e-300),
        _case("run_substeps_zero", S, "run.substeps", run__substeps=0),
        _case("run_substeps_huge", S, "run.substeps", run__substeps=10**8),
        _case("run_substeps_float", S, "run.substeps", run__substeps=2.0),
        _case("run_metric_window_one", S, "run.metric_window: must have 2", run__metric_window=[1.0]),
        _case("run_metric_window_reversed", S, "run.metric_window: must be .start, end.",
              run__metric_window=[2.0, 1.0]),
        _case("run_metric_window_string", S, "run.metric_window", run__metric_window="all"),
        _case("run_error_bound_zero", S, "run.error_bound", run__error_bound=0.0),
        _case("run_unknown_key", S, "run.steps: unknown key", run__steps=5),
        # [robot]
        _case("robot_missing", S, "robot.name: give either", robot=DELETE),
        _case("robot_empty", S, "robot.name: give either", robot={}),
        bad(ENTRY, "robot_name_unknown", _scenario(changed(BASE, robot={"name": "nope"})),
            RobotNotFound, "unknown robot 'nope'"),
        _case("robot_name_number", S, "robot.name: must be a string", robot={"name": 5}),
        _case("robot_name_and_urdf", S, "robot.urdf: unknown key",
              robot={"name": "paper_arm", "urdf": "arm.urdf"}),
        bad(ENTRY, "robot_urdf_missing", _scenario(changed(BASE, robot={"urdf": "none.urdf"})),
            ModelError, "URDF file not found"),
        _case("robot_urdf_number", S, "robot.urdf: must be a string", robot={"urdf": 5}),
        _case("robot_gravity_short", S, "robot.gravity: must have 3",
              robot={"urdf": "arm.urdf", "gravity": [0.0, -9.81]}),
        _case("robot_gravity_strings", S, "robot.gravity: must be a list of numbers",
              robot={"urdf": "arm.urdf", "gravity": ["0", "0", "-9.81"]}),
        _case("robot_gravity_nan", S, "robot.gravity: must hold finite",
              robot={"urdf": "arm.urdf", "gravity": [0.0, float("nan"), 0.0]}),
        _case("robot_package_dirs_string", S, "robot.package_dirs: must be a list of strings",
              robot={"urdf": "arm.urdf", "package_dirs": "meshes"}),
        _case("robot_locked_joints_string", S, "robot.locked_joints: must be a list of strings",
              robot={"urdf": "arm.urdf", "locked_joints": "joint1"}),
        bad(ENTRY, "robot_locked_joints_unknown",
            _scenario(changed(BASE, robot={"urdf": "arm.urdf", "locked_joints": ["nope"]}),
                      urdf=paper_urdf()), LinkNotFound, "no joint 'nope'"),
        bad(ENTRY, "robot_ee_frame_unknown",
            _scenario(changed(BASE, robot={"urdf": "arm.urdf", "ee_frame": "nope"}),
                      urdf=paper_urdf()), LinkNotFound, "no frame 'nope'"),
        bad(ENTRY, "robot_urdf_negative_mass",
            _scenario(changed(BASE, robot={"urdf": "arm.urdf"}),
                      urdf=paper_urdf().replace('<mass value="9.0"/>', '<mass value="-9.0"/>')),
            ModelError, "link2"),
        _case("robot_unknown_key", S, "robot.model: unknown key",
              robot={"name": "paper_arm", "model": "x"}),
        # [reference]
        _case("reference_missing", S, "reference.kind: missing", reference=DELETE),
        _case("reference_kind_unknown", S, "reference.kind: must be one of", reference__kind="spline"),
        _case("reference_unknown_key", S, "reference.speed: unknown key", reference__speed=1.0),
        _case("quintic_start_missing", S, "reference.start: missing", reference__start=DELETE),
        _case("quintic_goal_strings", S, "reference.goal: must be a list of numbers",
              reference__goal=["0.3", "0.6"]),
        _case("quintic_goal_short", S, "goal|one length", reference__goal=[0.3]),
        _case("quintic_t0_negative", S, "reference.t0: must be >= 0", reference__t0=-1.0),
        _case("quintic_duration_missing", S, "reference.duration: missing",
              reference__duration=DELETE),
        _case("quintic_duration_zero", S, "reference.duration: must be > 0", reference__duration=0.0),
        bad(ENTRY, "quintic_outside_limits",
            _scenario(changed(BASE, reference__goal=[9.0, 0.6], reference__duration=0.01)),
            InvalidParameter, "limit of joint1"),
        _case("sinusoid_amplitude_missing", S, "reference.amplitude: missing",
              reference={**SINUSOID, "amplitude": DELETE}),
        _case("sinusoid_frequency_negative", S, "frequency",
              reference={**SINUSOID, "frequency": [-1.0, 0.5]}),
        _case("sinusoid_amplitude_three", S, "amplitude",
              reference={**SINUSOID, "amplitude": [0.1, 0.1, 0.1]}),
        _case("sinusoid_centre_three", S, "reference.centre has 3 numbers; paper_arm has 2",
              reference={**SINUSOID, "centre": [0.0, 0.0, 0.0]}),
        _case("sinusoid_phase_string", S, "reference.phase: must be a list of numbers",
              reference={**SINUSOID, "phase": "zero"}),
        _case("sinusoid_fade_in_negative", S, "reference.fade_in: must be >= 0",
              reference={**SINUSOID, "fade_in": -1.0}),
        _case("circle_centre_three", S, "reference.centre: must have 2",
              reference={**CIRCLE, "centre": [0.5, 0.5, 0.0]}),
        _case("circle_radius_zero", S, "reference.radius: must be > 0", reference={**CIRCLE,
                                                                                 "radius": 0.0}),
        _case("circle_hold_negative", S, "reference.hold", reference={**CIRCLE, "hold": -1.0}),
        _case("circle_elbow_zero", S, "reference.elbow: must be 1", reference={**CIRCLE, "elbow": 0}),
        _case("circle_elbow_two", S, "reference.elbow", reference={**CIRCLE, "elbow": 2}),
        _case("circle_elbow_string", S, "reference.elbow", reference={**CIRCLE, "elbow": "up"}),
        _case("circle_start_angle_string", S, "reference.start_angle",
              reference={**CIRCLE, "start_angle": "east"}),
        _case("circle_outside_workspace", S, "workspace", reference={**CIRCLE, "centre": [2.0, 0.0]}),
        bad(ENTRY, "circle_on_a_6_joint_arm",
            _scenario(changed(BASE, robot={"name": "ur5"}, reference=CIRCLE)), S, "2-joint arm"),
        # [initial]
        _case("initial_q_offset_short", S, "initial.q_offset needs 2", initial={"q_offset": [0.1]}),
        _case("initial_q_offset_strings", S, "initial.q_offset: must be a list",
              initial={"q_offset": ["0.1", "0.1"]}),
        _case("initial_unknown_key", S, "initial.v_offset: unknown key", initial={"v_offset": [0, 0]}),
        # [plant]
        _case("plant_mass_scale_zero", S, "plant.mass_scale.link2: must be > 0",
              plant={"mass_scale": {"link2": 0.0}}),
        _case("plant_mass_scale_string", S, "plant.mass_scale.link2: must be a number",
              plant={"mass_scale": {"link2": "1.1"}}),
        _case("plant_mass_scale_unknown_link", S, "plant.*nope.*valid links",
              plant={"mass_scale": {"nope": 1.1}}),
        _case("plant_mass_scale_1e300", S, "plant.*factor", plant={"mass_scale": {"link2": 1e300}}),
        _case("plant_length_scale_negative", S, "plant.length_scale.link1: must be > 0",
              plant={"length_scale": {"link1": -1.0}}),
        _case("plant_length_scale_unknown_link", S, "plant.*nope",
              plant={"length_scale": {"nope": 1.1}}),
        _case("plant_payload_mass_missing", S, r"plant.payload\[0\].mass: missing",
              plant={"payload": [{"link": "ee_link"}]}),
        _case("plant_payload_link_missing", S, r"plant.payload\[0\].link: missing",
              plant={"payload": [{"mass": 1.0}]}),
        _case("plant_payload_mass_zero", S, r"plant.payload\[0\].mass: must be > 0",
              plant={"payload": [{"link": "ee_link", "mass": 0.0}]}),
        _case("plant_payload_com_short", S, r"plant.payload\[0\].com: must have 3",
              plant={"payload": [{"link": "ee_link", "mass": 1.0, "com": [0.0, 0.0]}]}),
        _case("plant_payload_link_unknown", S, "plant.*nope",
              plant={"payload": [{"link": "nope", "mass": 1.0}]}),
        _case("plant_payload_unknown_key", S, r"plant.payload\[0\].inertia: unknown key",
              plant={"payload": [{"link": "ee_link", "mass": 1.0, "inertia": [1, 1, 1]}]}),
        _case("plant_payload_not_tables", S, "plant.payload: must be an array of tables",
              plant={"payload": 5}),
        _case("plant_mass_ramp_missing_t1", S, "plant.mass_ramp.t1: missing",
              plant={"mass_ramp": {"link": "link2", "start": 1.0, "end": 1.1, "t0": 0.0}}),
        _case("plant_mass_ramp_t1_before_t0", S, "plant.mass_ramp.t1: must be > t0",
              plant={"mass_ramp": {"link": "link2", "start": 1.0, "end": 1.1, "t0": 1.0, "t1": 0.5}}),
        _case("plant_mass_ramp_start_zero", S, "plant.mass_ramp.start",
              plant={"mass_ramp": {"link": "link2", "start": 0.0, "end": 1.1, "t0": 0.0, "t1": 1.0}}),
        _case("plant_mass_ramp_link_unknown", S, "plant.*nope",
              plant={"mass_ramp": {"link": "nope", "start": 1.0, "end": 1.1, "t0": 0.0, "t1": 1.0}}),
        _case("plant_unknown_key", S, "plant.masses: unknown key", plant={"masses": {}}),
        # [[disturbance]]
        _case("disturbance_kind_missing", S, r"disturbance\[0\].kind: missing",
              disturbance=[{"amplitude": [1.0, 1.0]}]),
        _case("disturbance_kind_unknown", S, r"disturbance\[0\].kind: must be one of",
              disturbance=[{"kind": "noise"}]),
        _case("disturbance_amplitude_missing", S, r"disturbance\[0\].amplitude: missing",
              disturbance=[{"kind": "sinusoid"}]),
        _case("disturbance_amplitude_three", S, "disturbance 0 must return", disturbance=[
            {"kind": "sinusoid", "amplitude": [1.0, 1.0, 1.0]}]),
        _case("disturbance_frequency_negative", S, r"disturbance\[0\].frequency: must be >= 0",
              disturbance=[{"kind": "sinusoid", "amplitude": [1.0, 1.0], "frequency": -1.0}]),
        _case("disturbance_torque_strings", S, r"disturbance\[0\].torque: must be a list",
              disturbance=[{"kind": "step", "torque": ["1", "1"]}]),
        _case("disturbance_t0_negative", S, r"disturbance\[0\].t0", disturbance=[
            {"kind": "step", "torque": [1.0, 1.0], "t0": -1.0}]),
        _case("disturbance_unknown_key", S, r"disturbance\[0\].phase: unknown key", disturbance=[
            {"kind": "sinusoid", "amplitude": [1.0, 1.0], "phase": 1.0}]),
        # [noise], [sensing]
        _case("noise_std_negative", S, "noise.position_std: must be >= 0",
              noise={"position_std": -1e-3}),
        _case("noise_seed_negative", S, "noise.seed", noise={"seed": -1}),
        _case("noise_seed_huge", S, "noise.seed", noise={"seed": 2**63 + 1}),
        _case("noise_unknown_key", S, "noise.std: unknown key", noise={"std": 1e-3}),
        _case("noise_and_sensing", S, "not both", noise={"position_std": 1e-3},
              sensing={"position_noise": 1e-3}),
        _case("sensing_negative_noise", S, "sensing.*position_noise", sensing={"position_noise": -1.0}),
        _case("sensing_velocity_unknown", S, "sensing.*velocity", sensing={"velocity": "kalman"}),
        _case("sensing_delay_float", S, "sensing.*delay", sensing={"delay": 1.5}),
        _case("sensing_counts_string", S, "sensing.*counts_per_revolution",
              sensing={"counts_per_revolution": "4096"}),
        _case("sensing_unknown_key", S, "sensing.*unknown key", sensing={"bandwidth": 10.0}),
        _case("sensing_table_value", S, "sensing.*table", sensing={"cutoff": {"hz": 10}}),
        _case("sensing_jitter_too_large", S, "sensing: .*jitter", sensing={"jitter": 0.01}),
        _case("quintic_start_three", S, "reference.start has 3 numbers",
              reference__start=[0.3, 0.6, 0.0], reference__goal=[0.3, 0.6, 0.0]),
        # [controllers]
        _case("controllers_missing", S, "at least one", controllers=DELETE),
        _case("controllers_empty", S, "at least one", controllers={}),
        _case("controller_name_with_slash", S, "controllers", controllers={"../x": {"type": "ctc"}}),
        _case("controller_type_missing", S, "controllers.ctc.type: missing", controllers__ctc__type=DELETE),
        _case("controller_type_unknown", S, "controllers.ctc.type: must be one of",
              controllers__ctc__type="pid"),
        _case("controller_label_number", S, "controllers.ctc.label: must be a string",
              controllers__ctc__label=5),
        _case("controller_mode_on_ctc", S, "controllers.ctc.mode: unknown key",
              controllers__ctc__mode="paper"),
        _case("controller_unknown_key", S, "controllers.ctc.period: unknown key",
              controllers__ctc__period=0.001),
        _case("controller_not_a_table", S, "must be a table", controllers={"ctc": 5}),
        _case("gains_not_a_table", S, "must be a table", controllers__ctc__gains=5),
        _case("gains_unknown_key", S, "controllers.ctc.gains.kv: unknown key",
              controllers__ctc__gains__kv=1.0),
        _case("gains_negative", S, "controllers.ctc.gains.*kp", controllers__ctc__gains__kp=-1.0),
        _case("gains_string", S, "controllers.ctc.gains.*kp", controllers__ctc__gains__kp="100"),
        _case("gains_bool", S, "controllers.ctc.gains.*kp", controllers__ctc__gains__kp=True),
        _case("gains_table_value", S, "controllers.ctc.gains.*kp", controllers__ctc__gains__kp={"a": 1}),
        _case("gains_nested_lists", S, "controllers.ctc.gains.*kp",
              controllers__ctc__gains__kp=[[1.0], [2.0]]),
        _case("gains_1e300", S, "controllers.ctc.gains.*kp", controllers__ctc__gains__kp=1e300),
        _case("gains_three_on_two_joints", S, "controllers.ctc: kp",
              controllers__ctc__gains__kp=[1.0, 2.0, 3.0]),
        _case("gains_too_large_for_dt", S, "controllers.ctc: control period .* too long",
              run__dt=0.05, controllers__ctc__gains__kp=10000.0),
        _case("rbf_mode_unknown", S, "controllers.rbf.mode: must be one of",
              controllers={"rbf": {**RBF_CONTROLLER, "mode": "hybrid"}}),
        _case("rbf_nodes_zero", S, "controllers.rbf.rbf.*nodes",
              controllers={"rbf": {**RBF_CONTROLLER, "rbf": {"nodes": 0}}}),
        _case("rbf_nodes_float", S, "controllers.rbf.rbf.*nodes",
              controllers={"rbf": {**RBF_CONTROLLER, "rbf": {"nodes": 7.5}}}),
        _case("rbf_nodes_huge", S, "controllers.rbf.rbf.*nodes",
              controllers={"rbf": {**RBF_CONTROLLER, "rbf": {"nodes": 10**6}}}),
        _case("rbf_leakage_unknown", S, "controllers.rbf.rbf.*leakage",
              controllers={"rbf": {**RBF_CONTROLLER, "rbf": {"leakage": "tau"}}}),
        _case("rbf_unknown_key", S, "controllers.rbf.rbf.layers: unknown key",
              controllers={"rbf": {**RBF_CONTROLLER, "rbf": {"layers": 2}}}),
        _case("rbf_centres_wrong_width", S, "controllers.rbf: RBF centres",
              controllers={"rbf": {**RBF_CONTROLLER, "rbf": {"centres": [[0.0, 0.0]]}}}),
        _case("rbf_on_fxtsmc", S, "controllers.f.rbf: unknown key",
              controllers={"f": {"type": "fxtsmc", "rbf": {"nodes": 7}}}),
        _case("fxtsmc_mu_too_large", S, "controllers.f.gains.*mu",
              controllers={"f": {"type": "fxtsmc", "gains": {"mu": 0.5}}}),
        _case("fxtsmc_scaling_unknown", S, "controllers.f.gains.*scaling",
              controllers={"f": {"type": "fxtsmc", "gains": {"scaling": "joint"}}}),
        _case("rbf_paper_mode_mass_matrix", S, "mass_matrix",
              controllers={"rbf": {**RBF_CONTROLLER, "mode": "paper",
                                   "gains": {"scaling": "mass_matrix"}}}),
        # [tables]
        _case("tables_factors_empty", S, "tables.factors: needs at least one", tables={"factors": []}),
        _case("tables_factors_zero", S, "tables.factors: must be > 0", tables={"factors": [0.0]}),
        _case("tables_factors_repeated", S, "tables.factors: must be distinct",
              tables={"factors": [1.1, 1.1]}),
        _case("tables_factors_strings", S, "tables.factors: must be a list of numbers",
              tables={"factors": ["0.9"]}),
        _case("tables_mass_ramp_string", S, "tables.mass_ramp: must be true or false",
              tables={"mass_ramp": "yes"}),
        _case("tables_controllers_unknown", S, "tables.controllers: 'pid' is not",
              tables={"controllers": ["pid"]}),
        _case("tables_rows_label_missing", S, r"tables.rows\[0\].label: missing",
              tables={"rows": [{"mass": ["link1"]}]}),
        _case("tables_rows_mass_string", S, r"tables.rows\[0\].mass: must be a list of strings",
              tables={"rows": [{"label": "m1", "mass": "link1"}]}),
        _case("tables_rows_unknown_key", S, r"tables.rows\[0\].inertia: unknown key",
              tables={"rows": [{"label": "m1", "inertia": ["link1"]}]}),
        _case("tables_unknown_key", S, "tables.columns: unknown key", tables={"columns": 2}),
    ]
    return cases


def _valid_cases() -> list[Case]:
    from fxtrbf.app.scenario import packaged_scenarios

    urdf_robot = {"urdf": "arm.urdf"}
    cases = [
        valid(ENTRY, f"valid_packaged_{name}",
              lambda d, n=name: _run_packaged(n)) for name in packaged_scenarios()
    ]
    cases += [
        valid(ENTRY, "valid_base", _scenario(BASE)),
        valid(ENTRY, "valid_urdf_without_gravity", _scenario(changed(BASE, robot=urdf_robot),
                                                             urdf=paper_urdf())),
        valid(ENTRY, "valid_urdf_with_every_key",
              _scenario(changed(BASE, robot={"urdf": "arm.urdf", "gravity": [0.0, -9.81, 0.0],
                                             "package_dirs": ["meshes"], "locked_joints": [],
                                             "ee_frame": "ee_link"}), urdf=paper_urdf())),
        valid(ENTRY, "valid_urdf_with_missing_meshes",
              _scenario(changed(BASE, robot=urdf_robot), urdf=paper_urdf().replace(
                  '<geometry><sphere radius="0.06"/></geometry>',
                  '<geometry><mesh filename="package://nowhere/joint.stl"/></geometry>'))),
        valid(ENTRY, "valid_sinusoid_without_phase",
              _scenario(changed(BASE, reference={**SINUSOID, "phase": DELETE}))),
        valid(ENTRY, "valid_sinusoid_without_centre_and_fade_in",
              _scenario(changed(BASE, reference={**SINUSOID, "centre": DELETE, "fade_in": DELETE}))),
        valid(ENTRY, "valid_sinusoid_scalars",
              _scenario(changed(BASE, reference={"kind": "joint_sinusoid", "centre": [0.3, 0.6],
                                                 "amplitude": 0.05, "frequency": 0.5}))),
        valid(ENTRY, "valid_quintic_without_t0", _scenario(changed(BASE, reference__t0=DELETE))),
        valid(ENTRY, "valid_circle_defaults",
              _scenario(changed(BASE, reference={"kind": "two_link_circle"}))),
        valid(ENTRY, "valid_payload_without_com",
              _scenario(changed(BASE, plant={"payload": [{"link": "ee_link", "mass": 0.5}]}))),
        valid(ENTRY, "valid_every_plant_key",
              _scenario(changed(BASE, plant={
                  "mass_scale": {"link1": 1.1}, "length_scale": {"link2": 0.95},
                  "payload": [{"link": "ee_link", "mass": 0.5, "com": [0.0, 0.0, 0.01]}],
                  "mass_ramp": {"link": "link2", "start": 1.0, "end": 1.1, "t0": 0.0, "t1": 1.0}}))),
        valid(ENTRY, "valid_disturbances",
              _scenario(changed(BASE, disturbance=[
                  {"kind": "sinusoid", "amplitude": [0.5, 0.5]},
                  {"kind": "step", "torque": [0.1, 0.1]}]))),
        valid(ENTRY, "valid_noise", _scenario(changed(BASE, noise={"position_std": 1e-5,
                                                                   "seed": 3}))),
        valid(ENTRY, "valid_sensing", _scenario(changed(BASE, sensing={
            "position_noise": 1e-5, "counts_per_revolution": 262144, "velocity": "low_pass",
            "cutoff": 50.0, "delay": 1, "jitter": 1e-5, "seed": 4}))),
        valid(ENTRY, "valid_every_controller_kind", _scenario(changed(BASE, controllers={
            "rbf": RBF_CONTROLLER, "paper": {"type": "fxtsmc_rbf", "mode": "paper"},
            "f": {"type": "fxtsmc", "gains": {}}, "s": {"type": "smc"}, "c": {"type": "ctc"}}))),
        valid(ENTRY, "valid_gains_ints", _scenario(changed(BASE, controllers__ctc__gains={
            "kp": 100, "kd": [20, 20]}))),
        valid(ENTRY, "valid_tables", _scenario(changed(BASE, tables={
            "factors": [0.9, 1.1], "mass_ramp": False, "controllers": ["ctc"],
            "rows": [{"label": "m1", "mass": ["link1"], "length": []}]}))),
        valid(ENTRY, "valid_metric_window", _scenario(changed(BASE, run__metric_window=[0.0, 0.05]))),
        valid(ENTRY, "valid_name_with_dots", _scenario(changed(BASE, name="probe_1.5+x"))),
    ]
    return cases


def _run_packaged(name: str):
    from fxtrbf.app.scenario import load_scenario

    scenario = load_scenario(name)
    nominal = scenario.build_nominal()
    reference = scenario.build_reference(nominal)
    for controller in scenario.controllers:  # each built and run for a few ticks
        scenario.run_on(nominal, reference, controller.name, duration=SHORT)
    return scenario


CASES: list[Case] = _key_cases() + _valid_cases()
