"""The command line: ``fxtrbf.app.cli.main(argv)`` for every subcommand, with bad options.

A refused command line exits with status 2 and one error line on stderr, no traceback
(:mod:`.case`). Every command line that could start work is given a tiny duration and sample
count, so that a bad option that is silently accepted costs little. Each runs inside its own
working folder.
"""

from __future__ import annotations

from pathlib import Path

from .campaign import BASE as CAMPAIGN
from .campaign import SCENARIO_TWO
from .case import Case, cli
from .common import edited, paper_urdf, toml, write
from .result_files import _saved
from .scenario import BASE as SCENARIO
from .tune import BASE as STUDY

NEGATIVE_MASS = edited(paper_urdf(), '<mass value="9.0"/>', '<mass value="-9.0"/>')



def _files(folder: Path) -> None:
    """What the command lines read: a scenario, a campaign, a study, URDFs and a result."""
    write(folder, "scenario.toml", toml(SCENARIO_TWO))
    write(folder, "bad_scenario.toml", toml({**SCENARIO, "run": {"duration": -1.0}}))
    write(folder, "campaign.toml", toml(CAMPAIGN))
    write(folder, "study.toml", toml(STUDY))
    write(folder, "arm.urdf", paper_urdf())
    write(folder, "negative_mass.urdf", NEGATIVE_MASS)
    write(folder, "a_file", "not a folder")
    write(folder, "broken.npz", b"PK\x03\x04 truncated")
    write(folder, "broken.json", '{"format": "fxtrbf-result", "version": 1}')
    _saved(folder)  # run.npz, run.json
    write(folder, "tiny_tables.toml", toml({**SCENARIO, "tables": {
        "factors": [1.1], "controllers": ["ctc"], "rows": [{"label": "m1", "mass": ["link1"]}]}}))


def _mesh_run(folder: Path) -> None:
    """``mesh_run.npz``: a run of a URDF arm whose joint spheres are meshes that do not exist."""
    from fxtrbf import RobotModel, simulate
    from fxtrbf.control import ComputedTorque

    from .common import hold

    _files(folder)
    text = edited(paper_urdf(), '<geometry><sphere radius="0.06"/></geometry>',
                  '<geometry><mesh filename="package://nowhere/joint.stl"/></geometry>')
    robot = RobotModel.from_urdf(write(folder, "mesh_arm.urdf", text), gravity=(0, -9.81, 0))
    simulate(robot, ComputedTorque(robot), hold(), duration=0.02).save(folder / "mesh_run")


def c(name: str, argv: str, match: str | None = None, **options) -> Case:
    """A command line (split on spaces) run after :func:`_files`."""
    return cli(name, argv.split(), match, prepare=_files, **options)


def _cases() -> list[Case]:
    usage = {"usage": True}
    short = "--duration 0.05"
    cases = [
        c("no_subcommand", "", "required", **usage),
        c("unknown_subcommand", "fly", "invalid choice", **usage),
        c("unknown_option", "info paper_arm --colour red", "unrecognized arguments", **usage),
        # info
        c("info_unknown_robot", "info nope", "unknown robot 'nope'"),
        c("info_missing_urdf", "info nowhere.urdf", "URDF file not found"),
        c("info_negative_mass_urdf", "info negative_mass.urdf", "link2"),
        c("info_gravity_with_a_name", "info paper_arm --gravity 0 0 -9.81", "--gravity applies"),
        c("info_gravity_nan", "info arm.urdf --gravity 0 nan 0", "gravity"),
        c("info_gravity_text", "info arm.urdf --gravity 0 down 0", "--gravity", **usage),
        c("info_gravity_two_numbers", "info arm.urdf --gravity 0 -9.81", "--gravity", **usage),
        c("info_base_without_tip", "info ur5 --base base_link", "give both base and tip"),
        c("info_tip_unknown", "info ur5 --base base_link --tip nope", "no link 'nope'"),
        c("info_a_scenario_file", "info scenario.toml", "not valid XML"),
        c("info_valid", "info paper_arm", ok=True),
        c("info_valid_urdf", "info arm.urdf --gravity 0 -9.81 0", ok=True),
        # reproduce
        c("reproduce_jobs_zero",
          f"reproduce --out rep --jobs 0 --scenario tiny_tables.toml --no-html --quiet {short}",
          "jobs"),
        c("reproduce_jobs_text", "reproduce --out rep --jobs two", "--jobs", **usage),
        c("reproduce_duration_negative", "reproduce --out rep --duration -1", "duration"),
        c("reproduce_duration_nan", "reproduce --out rep --duration nan --no-html --quiet",
          "duration"),
        c("reproduce_duration_inf", "reproduce --out rep --duration inf --no-html --quiet",
          "duration"),
        c("reproduce_duration_zero", "reproduce --out rep --duration 0 --no-html --quiet",
          "duration"),
        c("reproduce_scenario_unknown", f"reproduce --out rep --scenario nope {short}", "not found"),
        c("reproduce_scenario_invalid", f"reproduce --out rep --scenario bad_scenario.toml {short}",
          "run.duration"),
        c("reproduce_out_a_file", f"reproduce --out a_file {short}", "a_file"),
        # run
        c("run_scenario_unknown", "run nope --out res", "not found"),
        c("run_scenario_invalid", "run bad_scenario.toml --out res", "run.duration"),
        c("run_controller_unknown", f"run scenario.toml --controller pid --out res {short}", "pid"),
        c("run_duration_negative", "run scenario.toml --duration -1 --out res", "duration"),
        c("run_duration_zero", "run scenario.toml --duration 0 --out res", "duration"),
        c("run_duration_nan", "run scenario.toml --duration nan --out res", "duration"),
        c("run_duration_huge", "run scenario.toml --duration 1e12 --out res", "duration|ticks"),
        c("run_duration_text", "run scenario.toml --duration long --out res", "--duration", **usage),
        c("run_out_a_file", f"run scenario.toml --out a_file {short}", "a_file"),
        c("run_valid", f"run scenario.toml --out res {short}", ok=True),
        # track
        c("track_unknown_robot", f"track nope {short}", "unknown robot"),
        c("track_dt_zero", f"track paper_arm --controller ctc --dt 0 {short}", "--dt"),
        c("track_dt_nan", f"track paper_arm --controller ctc --dt nan {short}", "dt"),
        c("track_duration_negative", "track paper_arm --controller ctc --duration -1", "duration"),
        c("track_duration_inf", "track paper_arm --controller ctc --duration inf", "duration"),
        c("track_duration_inf_circle",
          "track paper_arm --controller ctc --reference circle --duration inf", "duration"),
        c("track_substeps_zero", f"track paper_arm --controller ctc --substeps 0 {short}",
          "substeps"),
        c("track_amplitude_negative", f"track paper_arm --controller ctc --amplitude -1 {short}",
          "amplitude"),
        c("track_amplitude_nan", f"track paper_arm --controller ctc --amplitude nan {short}",
          "amplitude"),
        c("track_frequency_zero", f"track paper_arm --controller ctc --frequency 0 {short}",
          "frequency"),
        c("track_radius_negative",
          f"track paper_arm --controller ctc --reference circle --radius -0.1 {short}", "radius"),
        c("track_radius_nan",
          f"track paper_arm --controller ctc --reference circle --radius nan {short}", "radius"),
        c("track_quintic_amplitude_nan",
          f"track paper_arm --controller ctc --reference quintic --amplitude nan {short}",
          "amplitude"),
        c("track_payload_negative", f"track paper_arm --controller ctc --payload -1 {short}",
          "payload"),
        c("track_payload_fraction_nan",
          f"track paper_arm --controller ctc --payload-fraction nan {short}", "fraction|payload"),
        c("track_payload_link_unknown",
          f"track paper_arm --controller ctc --payload 1 --payload-link nope {short}", "nope"),
        c("track_payload_com_nan",
          f"track paper_arm --controller ctc --payload 1 --payload-com nan 0 0 {short}", "com"),
        c("track_mass_scale_no_factor", f"track paper_arm --controller ctc --mass-scale link2 {short}",
          "LINK=FACTOR"),
        c("track_mass_scale_text", f"track paper_arm --controller ctc --mass-scale link2=big {short}",
          "LINK=FACTOR"),
        c("track_mass_scale_unknown_link",
          f"track paper_arm --controller ctc --mass-scale nope=1.1 {short}", "nope"),
        c("track_mass_scale_zero", f"track paper_arm --controller ctc --mass-scale link2=0 {short}",
          "factor"),
        c("track_length_scale_nan",
          f"track paper_arm --controller ctc --length-scale link1=nan {short}", "factor"),
        c("track_position_noise_negative",
          f"track paper_arm --controller ctc --position-noise -1 {short}", "position_noise"),
        c("track_counts_negative", f"track paper_arm --controller ctc --counts -1 {short}",
          "counts_per_revolution"),
        c("track_cutoff_zero", f"track paper_arm --controller ctc --velocity low_pass --cutoff 0 "
                               f"{short}", "cutoff"),
        c("track_lipschitz_nan", f"track paper_arm --controller ctc --velocity levant --lipschitz nan "
                                 f"{short}", "lipschitz"),
        c("track_delay_negative", f"track paper_arm --controller ctc --delay -1 {short}", "delay"),
        c("track_jitter_too_large", f"track paper_arm --controller ctc --jitter 0.01 {short}",
          "jitter"),
        c("track_seed_negative", f"track paper_arm --controller ctc --seed -1 {short}", "seed"),
        c("track_velocity_unknown", f"track paper_arm --velocity kalman {short}", "--velocity",
          **usage),
        c("track_controller_unknown", f"track paper_arm --controller pid {short}", "--controller",
          **usage),
        c("track_mode_unknown", f"track paper_arm --mode hybrid {short}", "--mode", **usage),
        c("track_out_a_file", f"track paper_arm --controller ctc --out a_file {short}", "a_file"),
        c("track_valid", f"track paper_arm --controller ctc {short}", ok=True),
        # plot
        c("plot_missing_result", "plot none.npz", "not found"),
        c("plot_truncated_result", "plot broken.npz", "broken"),
        c("plot_out_exists", "plot run.npz --out a_file", "exists"),
        # play
        c("play_missing_result", "play none.npz --html replay.html", "not found"),
        c("play_truncated_result", "play broken.npz --html replay.html", "broken"),
        c("play_fps_zero", "play run.npz --fps 0 --wait 0", "fps"),
        c("play_fps_huge", "play run.npz --fps 1e7 --wait 0", "fps"),
        c("play_fps_nan", "play run.npz --fps nan --wait 0", "fps"),
        c("play_speed_zero", "play run.npz --speed 0 --wait 0", "speed"),
        c("play_speed_nan", "play run.npz --speed nan --wait 0", "speed"),
        c("play_host_foreign", "play run.npz --host 203.0.113.7 --wait 0", "203.0.113.7|host"),
        c("play_host_with_html", "play run.npz --html replay.html --host 127.0.0.1", "--host"),
        c("play_html_exists", "play run.npz --html a_file", "exists"),
        c("play_geometry_unknown", "play run.npz --geometry mesh", "--geometry", **usage),
        c("play_speed_zero_wait_negative", "play run.npz --speed 0 --wait -1", "wait|speed"),
        c("play_wait_negative", "play run.npz --wait -1", "wait"),
        c("play_wait_nan", "play run.npz --wait nan", "wait"),
        c("play_loops_zero", "play run.npz --wait 0 --loops 0", "loops"),
        cli("play_html_meshes_missing", "play mesh_run.npz --html replay.html".split(),
            "meshes cannot be loaded", prepare=_mesh_run),
        c("plot_valid", "plot run.npz --out run.png", ok=True),
        c("play_valid_html", "play run.npz --html replay.html", ok=True),
        # scenarios
        c("scenarios_unknown", "scenarios nope", "not found"),
        c("scenarios_valid", "scenarios", ok=True),
        c("scenarios_valid_print", "scenarios section5", ok=True),
        # campaign
        c("campaign_without_out", "campaign campaign.toml", "--out"),
        c("campaign_unknown", "campaign nope --out camp", "not found"),
        c("campaign_samples_zero", "campaign campaign.toml --out camp --samples 0", "samples"),
        c("campaign_samples_text", "campaign campaign.toml --out camp --samples many", "--samples",
          **usage),
        c("campaign_duration_negative", "campaign campaign.toml --out camp --duration -1",
          "duration"),
        c("campaign_dt_zero", "campaign campaign.toml --out camp --dt 0 --duration 0.05", "dt"),
        c("campaign_workers_zero", "campaign campaign.toml --out camp --workers 0 --duration 0.05",
          "workers"),
        c("campaign_resume_and_force",
          "campaign campaign.toml --out camp --resume --force --duration 0.05", "not both"),
        c("campaign_scheduler_bad",
          "campaign campaign.toml --out camp --scheduler nowhere --duration 0.05", "scheduler"),
        c("campaign_out_a_file", "campaign campaign.toml --out a_file --duration 0.05", "a_file"),
        c("campaign_valid_list", "campaign", ok=True),
        c("campaign_valid_print", "campaign section5_campaign --print", ok=True),
        # tune
        c("tune_without_out", "tune study.toml", "--out"),
        c("tune_unknown", "tune nope --out tuned", "not found"),
        c("tune_trials_zero", "tune study.toml --out tuned --trials 0", "trials"),
        c("tune_duration_negative", "tune study.toml --out tuned --duration -1", "duration"),
        c("tune_dt_zero", "tune study.toml --out tuned --dt 0 --duration 0.05", "dt"),
        c("tune_workers_zero", "tune study.toml --out tuned --workers 0 --trials 1 --duration 0.05",
          "workers"),
        c("tune_resume_and_force",
          "tune study.toml --out tuned --resume --force --trials 1 --duration 0.05", "not both"),
        c("tune_out_a_file", "tune study.toml --out a_file --trials 1 --duration 0.05", "a_file"),
        c("tune_valid_list", "tune", ok=True),
        c("tune_valid_print", "tune section5_tune --print", ok=True),
    ]
    return cases


CASES: list[Case] = _cases()
