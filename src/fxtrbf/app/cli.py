"""The ``fxtrbf`` command line: it parses arguments and calls the library, nothing more."""

from __future__ import annotations

import argparse
import gc
import math
import signal
import sys
import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, NoReturn

import numpy as np

from ..errors import FxtrbfError, InvalidParameter, OutputExists
from ..version import __version__

if TYPE_CHECKING:
    from ..sim.result import Result
    from .output import OutputFolder


def _load_robot(args: argparse.Namespace):
    from ..robot.model import RobotModel

    spec = args.robot
    if spec.endswith(".urdf") or Path(spec).is_file():
        return RobotModel.from_urdf(spec, gravity=args.gravity or (0.0, 0.0, -9.81),
                                    base=args.base, tip=args.tip)
    if args.gravity is not None:
        raise InvalidParameter("--gravity applies to a URDF file; a robot by name has its own")
    return RobotModel.load(spec, base=args.base, tip=args.tip)


def _robot_arguments(parser: argparse.ArgumentParser) -> None:
    """The robot: a name or a URDF file, with gravity for a file and an optional chain."""
    parser.add_argument("robot", help="robot name (paper_arm, ur5, panda, talos, ...) or .urdf path")
    parser.add_argument("--gravity", type=float, nargs=3, metavar=("GX", "GY", "GZ"),
                        help="gravity for a URDF file [m/s^2] (default 0 0 -9.81)")
    parser.add_argument("--base", help="first link of the arm to control (with --tip): a chain "
                                       "of a humanoid, mobile manipulator or tree")
    parser.add_argument("--tip", help="last link of the chain (the end effector)")


def _info(args: argparse.Namespace) -> int:
    robot = _load_robot(args)
    q = robot.neutral()
    print(f"robot: {robot.name}  ({robot.n} joints, end effector '{robot.ee_frame}')")
    print(f"gravity [m/s^2]: {robot.gravity_vector.tolist()}")
    print(f"{'joint':<24}{'lower':>9}{'upper':>9}{'vel':>8}{'effort':>9}{'f_v':>8}{'M_ii(q0)':>11}")
    diag = np.diag(robot.mass(q))
    for j, name in enumerate(robot.joint_names):
        print(f"{name:<24}{robot.lower_position_limit[j]:>9.3f}{robot.upper_position_limit[j]:>9.3f}"
              f"{robot.velocity_limit[j]:>8.2f}{robot.effort_limit[j]:>9.1f}"
              f"{robot.friction[j]:>8.3f}{diag[j]:>11.4g}")
    print(f"G(q0) [N m]: {np.round(robot.gravity(q), 4).tolist()}")
    return 0


def _reproduce(args: argparse.Namespace) -> int:
    from .reproduce import reproduce

    report = reproduce(args.out, scenario=args.scenario, duration=args.duration, jobs=args.jobs,
                       force=args.force, progress=not args.quiet, html=not args.no_html)
    for variant, count in report.wins.items():
        print(f"{variant}: lowest RMSE on both joints in {count} of {report.rows} table cells")
    print(f"wrote {len(report.files)} files to {report.out} in {report.wall_time:.1f} s "
          f"(see {report.out / 'summary.md'})")
    return 0


def _run(args: argparse.Namespace) -> int:
    from ..errors import SimulationDiverged
    from .output import OutputFolder
    from .scenario import load_scenario
    from .track import metrics_table

    scenario = load_scenario(args.scenario)
    names = args.controller or [c.name for c in scenario.controllers]
    for name in names:
        scenario.controller(name)  # an unknown name fails before any run
    folder = OutputFolder(args.out, "run", force=args.force)  # checked before any run
    results = {}
    for name in names:
        try:
            result = scenario.run(name, duration=args.duration)
        except SimulationDiverged as error:
            result = error.result
        results[name] = result
        _save(folder, f"{scenario.name}_{name}", result)
    window = scenario.metric_window if args.duration is None else None
    print(metrics_table(results, window))
    where = f"t = {window[0]:g}..{window[1]:g} s" if window else "the whole run"
    print(f"(metrics over {where}; every metric in {folder.root / 'metrics.csv'})")
    _write_metrics(folder, results, window)
    return _finish(folder, results)


def _write_metrics(folder: OutputFolder, results: dict[str, Result], window) -> None:
    """``metrics.csv`` and ``metrics.json``: the whole metric suite of the runs."""
    from .track import metrics_files

    table, summaries = metrics_files(results, window)
    folder.write_text("metrics.csv", table)
    folder.write_text("metrics.json", summaries)


def _save(folder: OutputFolder, stem: str, result: Result) -> None:
    """Save one result into the command's output folder, saying so (and if it diverged)."""
    path = folder.save_result(result, stem)
    note = "; diverged: partial record" if "diverged" in result.metadata else ""
    print(f"saved {path} ({result.metadata['wall_time']:.2f} s{note})")


def _finish(folder: OutputFolder | None, results: dict[str, Result]) -> int:
    """End ``run`` or ``track``: the manifest (``"diverged"``: the runs that did); the exit status.

    A diverged run is a finished command with a failed result: the folder gets its manifest (its
    records are what they are), the names go to stderr and the status is 1. Without a folder
    (``track`` with no ``--out``) nothing is written.
    """
    diverged = [name for name, result in results.items() if "diverged" in result.metadata]
    if folder is not None:
        folder.finish(diverged=diverged)
    if not diverged:
        return 0
    saved = f"the partial records are saved in {folder.root}" if folder is not None else \
        "nothing was saved (pass --out to keep the partial records)"
    print(f"fxtrbf: error: {', '.join(diverged)} diverged; {saved}", file=sys.stderr)
    return 1


def _factor_map(items: Sequence[str] | None, option: str) -> dict[str, float]:
    values = {}
    for item in items or []:
        link, _, factor = item.partition("=")
        try:
            values[link] = float(factor)
        except ValueError as error:
            raise InvalidParameter(
                f"{option} takes LINK=FACTOR (e.g. link2=1.1), got {item!r}"
            ) from error
    return values


def _track(args: argparse.Namespace) -> int:
    from ..robot import perturb
    from ..sim.reference import CartesianCircle, QuinticMove, Reference, default_sinusoid, joint_centre
    from . import track
    from .output import OutputFolder

    if not (0 < args.duration < math.inf and 0 < args.dt < math.inf):
        raise InvalidParameter(f"--duration and --dt must be finite numbers of seconds > 0, got "
                               f"{args.duration}, {args.dt}")
    for option, value in (("--amplitude", args.amplitude), ("--frequency", args.frequency),
                          ("--radius", args.radius)):
        if not 0 < value < math.inf:
            raise InvalidParameter(f"{option} must be a finite number > 0, got {value}")
    robot = _load_robot(args)
    plant = robot
    notes = []
    if args.plant != "model":
        if args.payload is not None or args.payload_fraction is not None or args.mass_scale \
                or args.length_scale:
            raise InvalidParameter("--payload, --mass-scale and --length-scale change fxtrbf's "
                                   "own plant; with --plant mujoco the MJCF file is the plant")
        plant, robot = track.mujoco_plant(args.plant, robot,
                                          nominal_drive_train=args.nominal_drive_train == "plant")
        notes.append(f"MuJoCo ({plant.name}); nominal drive train: {args.nominal_drive_train}")
    if args.payload is not None or args.payload_fraction is not None:
        plant, mass = perturb.payload_plant(
            robot, mass=args.payload, fraction=args.payload_fraction or 0.25,
            link=args.payload_link, com=args.payload_com)
        notes.append(f"+{mass:.3g} kg payload on {args.payload_link or robot.ee_frame}")
    for link, factor in _factor_map(args.mass_scale, "--mass-scale").items():
        plant = perturb.scale_link_mass(plant, link, factor)
        notes.append(f"m({link}) x{factor:g}")
    for link, factor in _factor_map(args.length_scale, "--length-scale").items():
        plant = perturb.scale_link_length(plant, link, factor)
        notes.append(f"l({link}) x{factor:g}")
    centre = joint_centre(robot)
    reference: Reference
    if args.reference == "sinusoid":
        reference = default_sinusoid(robot, amplitude=args.amplitude, frequency=args.frequency)
    elif args.reference == "quintic":
        reference = QuinticMove(centre - args.amplitude, centre + args.amplitude, 0.5,
                                max(args.duration - 1.0, 0.5))
    else:
        reference = CartesianCircle(robot, centre, radius=args.radius, hold=1.0,
                                    duration=max(args.duration - 2.0, 1.0))
    print(f"{robot.name}: {robot.n} joints, reference {args.reference}, plant: "
          f"{', '.join(notes) or 'exact model'}, dt = {args.dt * 1e3:g} ms, {args.duration:g} s")
    from ..sim.sensing import SensorModel

    sensing = SensorModel(position_noise=args.position_noise, velocity_noise=args.velocity_noise,
                          counts_per_revolution=args.counts, velocity=args.velocity,
                          cutoff=args.cutoff, lipschitz=args.lipschitz, delay=args.delay,
                          jitter=args.jitter, seed=args.seed)
    if not sensing.is_exact:
        print(f"sensing: {sensing}")
    # checked before any run; no --out, nothing written
    folder = OutputFolder(args.out, "track", force=args.force) if args.out else None
    from .scenario import load_controllers

    tuned = load_controllers(args.gains) if args.gains else ()
    results = track.compare(robot, plant, reference, controllers=args.controller,
                            duration=args.duration, period=args.dt, mode=args.mode,
                            sensing=sensing, substeps=args.substeps, tuned=tuned)
    window = (min(1.0, args.duration / 2), args.duration)
    print(track.metrics_table(results, window))
    print(f"(metrics over t = {window[0]:g}..{window[1]:g} s)")
    if folder is not None:
        for name, result in results.items():
            _save(folder, f"{robot.name}_{name}", result)
        _write_metrics(folder, results, window)
    return _finish(folder, results)


def _drive(args: argparse.Namespace) -> int:
    from ..hardware.safety import SafetySettings
    from .drive import run_drive
    from .output import OutputFolder

    if not (0 < args.duration < math.inf):
        raise InvalidParameter(f"--duration must be a finite number of seconds > 0, got "
                               f"{args.duration}")
    for option, value in (("--amplitude", args.amplitude), ("--frequency", args.frequency)):
        if not 0 < value < math.inf:
            raise InvalidParameter(f"{option} must be a finite number > 0, got {value}")
    if args.gains is not None and not Path(args.gains).is_file():
        raise InvalidParameter(f"--gains {args.gains}: no such file (a TOML file with "
                               "[controllers.NAME] tables)")
    folder = OutputFolder(args.out, "drive", force=args.force)  # checked before connecting
    robot = _drive_robot(args)
    print(f"driving {robot.name}: {args.controller}, {args.reference}, {args.duration:g} s "
          f"(Ctrl-C: controlled stop)", flush=True)
    run = run_drive(robot, folder, kind=args.controller, gains=args.gains,
                    reference=args.reference, duration=args.duration, amplitude=args.amplitude,
                    frequency=args.frequency, safety=SafetySettings())
    print(run.table)
    timing = run.result.metadata["timing"]
    safety = run.result.metadata["safety"]
    print(f"(metrics over t = {run.window[0]:g}..{run.window[1]:g} s; tick computation p50 "
          f"{timing.get('p50_us', 0):.0f} us, p99.9 {timing.get('p999_us', 0):.0f} us, max "
          f"{timing.get('max_us', 0):.0f} us; torque-rate limited ticks "
          f"{safety['rate_limited_ticks']}, missed ticks {safety['missed_ticks']})")
    print(f"saved to {folder.root}")
    if run.stopped:
        print(f"fxtrbf: error: the motion stopped early: {run.stopped}; the record is saved in "
              f"{folder.root}", file=sys.stderr)
        return 1
    return 0


def _drive_robot(args: argparse.Namespace):
    """The robot of ``fxtrbf drive``: a Franka at an address, or a simulated arm."""
    if args.robot == "franka":
        from ..hardware.franka import FrankaRobot

        if args.plant != "model" or args.adds_gravity or args.payload:
            raise InvalidParameter("--plant, --adds-gravity and --payload describe a simulated "
                                   "robot (fxtrbf drive sim ROBOT); a Franka is what it is")
        return FrankaRobot(args.target, connect_timeout=args.connect_timeout,
                           hand=not args.no_hand, payload=args.known_load,
                           drive_train=None if args.drive_train == "fr3" else {})
    from ..hardware.simulated import SimulatedRobot
    from ..robot import perturb
    from . import track

    args.robot, args.gravity, args.base, args.tip = args.target, None, None, None
    robot = _load_robot(args)
    plant = robot
    if args.plant != "model":
        plant, robot = track.mujoco_plant(args.plant, robot)
    if args.payload:
        if args.plant != "model":
            raise InvalidParameter("--payload changes fxtrbf's own plant; with --plant mujoco "
                                   "the MJCF file is the plant")
        plant = perturb.add_payload(robot, robot.ee_frame, args.payload)
    simulated = SimulatedRobot(plant, adds_gravity=args.adds_gravity,
                               limits=SimulatedRobot.limits_of(plant, robot, args.torque_rate))
    simulated.model = robot  # the nominal model (with the file's drive train, for MuJoCo)
    return simulated


def _plot(args: argparse.Namespace) -> int:
    from ..analysis import plots
    from ..files import atomic_path
    from ..sim.result import Result
    from .output import claim

    result = Result.load(args.result)
    target = Path(args.out) if args.out else Path(args.result).with_suffix(".png")
    if target.exists() and not args.force:
        raise_exists(target)
    claim(target)  # beside a result saved by run or track: the folder's --force removes it too
    with atomic_path(target) as temporary:  # a kill leaves no truncated PNG
        plots.save(plots.overview(result), temporary)
    print(target)
    return 0


def raise_exists(path: Path) -> None:
    """Refuse to overwrite a user's file."""
    raise OutputExists(f"{path} exists; pass --force to overwrite it or --out to choose another")


def _play(args: argparse.Namespace) -> int:
    from ..analysis import playback, viewer_server
    from ..sim.result import Result
    from .output import claim

    # every check before loading and drawing anything
    playback.check_fps(args.fps, "--fps")
    if args.html and args.host is not None:
        raise InvalidParameter("--host applies to the live viewer; an --html replay needs no server")
    if args.html and Path(args.html).exists() and not args.force:
        raise_exists(Path(args.html))
    host = viewer_server.check_host(args.host or viewer_server.LOCALHOST)
    result = Result.load(args.result)
    if args.html:
        claim(args.html)  # in an output folder of fxtrbf's: its --force removes it too
        path = playback.export_html(result, args.html, fps=args.fps, geometry=args.geometry,
                                    ghost=not args.no_ghost, overwrite=args.force)
        print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB); open it in a browser")
        return 0
    # Ctrl-C must end playback through KeyboardInterrupt and SIGTERM through SystemExit, so that
    # the server is stopped in a `finally` (it would die with us anyway), even when this process
    # inherited SIGINT ignored or set to the default action.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, _exit_on_sigterm)
    playback.play(result, speed=args.speed, fps=args.fps, geometry=args.geometry,
                  ghost=not args.no_ghost, loops=args.loops, host=host,
                  on_url=lambda url: print(f"meshcat viewer: {url}  (Ctrl-C to stop)", flush=True),
                  wait_for_browser=args.wait)
    return 0


def _exit_on_sigterm(signum: int, frame) -> None:
    """SIGTERM ends the command as `kill` asks (status 128 + 15), after the cleanups."""
    print("fxtrbf: terminated", file=sys.stderr)
    sys.exit(128 + signum)


def _scenarios(args: argparse.Namespace) -> int:
    from .scenario import packaged_scenarios, scenario_path

    if args.name:
        sys.stdout.write(scenario_path(args.name).read_text())
        return 0
    for name in packaged_scenarios():
        print(name)
    print("\nprint one with `fxtrbf scenarios NAME > my.toml`, edit it, run `fxtrbf run my.toml`")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``fxtrbf``."""
    from ..control.registry import CONTROLLERS, MODES

    parser = argparse.ArgumentParser(
        prog="fxtrbf",
        description="Fixed-time sliding mode control with an adaptive RBF network, for any arm.",
    )
    parser.add_argument("--version", action="version", version=f"fxtrbf {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)

    info = commands.add_parser("info", help="describe a robot (name or URDF file)")
    _robot_arguments(info)
    info.set_defaults(func=_info)

    rep = commands.add_parser("reproduce", help="run the paper's Section 5 (figures and tables)")
    rep.add_argument("--out", default="reproduce", help="output folder (default: ./reproduce)")
    rep.add_argument("--scenario", default="section5", help="scenario name or file")
    rep.add_argument("--duration", type=float, help="shorten each run [s] (smoke test)")
    rep.add_argument("--jobs", type=int, default=2, help="worker processes (default 2)")
    rep.add_argument("--force", action="store_true",
                     help="replace an earlier output in --out as a whole")
    rep.add_argument("--no-html", action="store_true", help="skip the HTML replay")
    rep.add_argument("--quiet", action="store_true", help="no progress bar")
    rep.set_defaults(func=_reproduce)

    run = commands.add_parser("run", help="run a scenario file and save its results")
    run.add_argument("scenario", help="scenario name (see `fxtrbf scenarios`) or .toml file")
    run.add_argument("--controller", action="append", help="controller name (repeatable)")
    run.add_argument("--out", default="results", help="output folder (default: ./results)")
    run.add_argument("--duration", type=float, help="override the duration [s]")
    run.add_argument("--force", action="store_true",
                     help="replace an earlier output in --out as a whole")
    run.set_defaults(func=_run)

    tr = commands.add_parser("track", help="compare controllers on any arm under uncertainty")
    _robot_arguments(tr)
    tr.add_argument("--controller", nargs="+", default=list(CONTROLLERS),
                    choices=list(CONTROLLERS), help="controllers to compare")
    tr.add_argument("--mode", default="residual", choices=list(MODES),
                    help="FxTSMC-RBF mode (default residual)")
    tr.add_argument("--gains", metavar="FILE",
                    help="also run the [controllers.NAME] tables of FILE under their names (a "
                         "tuning study's best_gains.toml, or a scenario file)")
    tr.add_argument("--reference", default="sinusoid", choices=["sinusoid", "quintic", "circle"])
    tr.add_argument("--amplitude", type=float, default=0.3, help="joint amplitude [rad]")
    tr.add_argument("--frequency", type=float, default=0.2, help="sinusoid frequency [Hz]")
    tr.add_argument("--radius", type=float, default=0.1, help="end-effector circle radius [m]")
    tr.add_argument("--payload", type=float, help="payload only the plant knows [kg]")
    tr.add_argument("--payload-fraction", type=float,
                    help="payload as a fraction of the last three links' mass")
    tr.add_argument("--payload-link", help="link or frame that carries it (default: tool)")
    tr.add_argument("--payload-com", type=float, nargs=3, default=(0.0, 0.0, 0.05),
                    metavar=("X", "Y", "Z"), help="payload centre of mass in that frame [m]")
    tr.add_argument("--mass-scale", action="append", metavar="LINK=FACTOR",
                    help="scale a link's mass in the plant (repeatable)")
    tr.add_argument("--length-scale", action="append", metavar="LINK=FACTOR",
                    help="scale a link's length in the plant (repeatable)")
    tr.add_argument("--plant", default="model", metavar="PLANT",
                    help="the simulated arm: 'model' (fxtrbf's own plant of the URDF, default), "
                         "'mujoco' (the URDF compiled by MuJoCo) or 'mujoco:FILE.xml' (an MJCF "
                         "file, with its armature, damping and friction)")
    tr.add_argument("--nominal-drive-train", default="plant", choices=["plant", "none"],
                    help="with a MuJoCo plant: give the nominal model the file's armature and "
                         "damping ('plant', default) or the URDF's alone ('none')")
    tr.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
    tr.add_argument("--dt", type=float, default=1e-3, help="control period [s]")
    tr.add_argument("--substeps", type=int, default=None,
                    help="RK4 steps per control period (default: 1, or as many as the plant's "
                         "viscous friction needs)")
    sensing = tr.add_argument_group("sensing (what the controller measures; docs/sensing.md)")
    sensing.add_argument("--position-noise", type=float, default=0.0, metavar="RAD",
                         help="standard deviation of the noise on q [rad]")
    sensing.add_argument("--velocity-noise", type=float, default=0.0, metavar="RAD_S",
                         help="standard deviation of the noise on a measured v [rad/s]")
    sensing.add_argument("--counts", type=int, default=0,
                         help="encoder counts per revolution (default: no quantisation)")
    sensing.add_argument("--velocity", default="measured",
                         choices=["measured", "difference", "low_pass", "levant"],
                         help="velocity from the drive, or estimated from q")
    sensing.add_argument("--cutoff", type=float, default=100.0, help="low_pass cutoff [Hz]")
    sensing.add_argument("--lipschitz", type=float, default=50.0,
                         help="levant: bound on |q_ddot| [rad/s^2]")
    sensing.add_argument("--delay", type=int, default=0, help="measurement delay [ticks]")
    sensing.add_argument("--jitter", type=float, default=0.0, help="tick-time jitter [s]")
    sensing.add_argument("--seed", type=int, default=0, help="seed of noise and jitter")
    tr.add_argument("--out", help="folder to save the results in (for plot and play)")
    tr.add_argument("--force", action="store_true",
                    help="replace an earlier output in --out as a whole")
    tr.set_defaults(func=_track)

    dr = commands.add_parser("drive", help="drive a robot (a Franka FR3, or a simulated arm) "
                                           "with one controller, behind the safety layer")
    dr.add_argument("robot", choices=["franka", "sim"],
                    help="franka: an FR3 (or franky-sim) through libfranka's protocol; sim: a "
                         "simulated robot behind the same interface")
    dr.add_argument("target", help="franka: the robot's address (127.0.0.1 for franky-sim); "
                                   "sim: a robot name or .urdf file")
    dr.add_argument("--out", required=True, help="output folder (the record, metrics, safety)")
    dr.add_argument("--force", action="store_true",
                    help="replace an earlier output in --out as a whole")
    dr.add_argument("--duration", type=float, default=10.0, help="time on the reference [s]")
    dr.add_argument("--controller", default="fxtsmc_rbf",
                    help="controller kind (fxtsmc_rbf, fxtsmc, smc, ctc), or a table of --gains")
    dr.add_argument("--gains", metavar="FILE", help="a TOML file with [controllers.NAME] tables")
    dr.add_argument("--reference", default="sinusoid", choices=["sinusoid", "quintic"])
    dr.add_argument("--amplitude", type=float, default=0.3, help="joint amplitude [rad]")
    dr.add_argument("--frequency", type=float, default=0.2, help="sinusoid frequency [Hz]")
    franka = dr.add_argument_group("franka")
    franka.add_argument("--no-hand", action="store_true",
                        help="the arm carries no Franka Hand (its 0.73 kg leave the model)")
    franka.add_argument("--known-load", type=float, default=0.0, metavar="KG",
                        help="a further load at the flange that the nominal model includes [kg]")
    franka.add_argument("--drive-train", default="fr3", choices=["fr3", "none"],
                        help="the FR3's rotor inertia and damping in the nominal model (MuJoCo "
                             "Menagerie's values, default) or the URDF alone")
    franka.add_argument("--connect-timeout", type=float, default=10.0,
                        help="seconds to wait for the robot")
    sim = dr.add_argument_group("sim")
    sim.add_argument("--plant", default="model", metavar="PLANT",
                     help="'model' (fxtrbf's plant), 'mujoco' or 'mujoco:FILE.xml'")
    sim.add_argument("--adds-gravity", action="store_true",
                     help="the simulated robot adds gravity to the command, like a Franka")
    sim.add_argument("--payload", type=float, default=0.0, metavar="KG",
                     help="a load on the plant's end effector that the controller does not know")
    sim.add_argument("--torque-rate", type=float, default=1000.0,
                     help="the simulated robot's torque-rate limit [N m/s] (default 1000)")
    dr.set_defaults(func=_drive)

    plot = commands.add_parser("plot", help="draw a saved result as PNG")
    plot.add_argument("result", help="result file (.npz or .json)")
    plot.add_argument("--out", help="PNG path (default: beside the result)")
    plot.add_argument("--force", action="store_true", help="overwrite an existing PNG")
    plot.set_defaults(func=_plot)

    play = commands.add_parser("play", help="watch a saved result in meshcat (live or HTML)")
    play.add_argument("result", help="result file (.npz or .json)")
    play.add_argument("--html", help="write a self-contained HTML replay here instead")
    play.add_argument("--speed", type=float, default=1.0, help="playback speed (default 1)")
    play.add_argument("--fps", type=float, default=30.0,
                      help="frames per simulated second, 1 to 240 (default 30)")
    play.add_argument("--geometry", choices=("visual", "collision"), help="meshes to draw")
    play.add_argument("--no-ghost", action="store_true", help="no translucent reference arm")
    play.add_argument("--loops", type=int, default=1, help="times to play it (live)")
    play.add_argument("--wait", type=float, default=3.0,
                      help="seconds to wait for a browser before playing (live)")
    play.add_argument("--host", metavar="ADDRESS",
                      help="address the live viewer listens on (default 127.0.0.1: this machine "
                           "only; 0.0.0.0: every interface)")
    play.add_argument("--force", action="store_true", help="overwrite an existing HTML file")
    play.set_defaults(func=_play)

    scen = commands.add_parser("scenarios", help="list packaged scenario files, or print one")
    scen.add_argument("name", nargs="?", help="print this scenario file")
    scen.set_defaults(func=_scenarios)

    from .campaign.command import add_parser as add_campaign_parser

    add_campaign_parser(commands)
    from .tune.command import add_parser as add_tune_parser

    add_tune_parser(commands)
    from .bound import add_parser as add_bound_parser

    add_bound_parser(commands)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``fxtrbf`` command; returns the exit status."""
    args = build_parser().parse_args(argv)
    original = warnings.showwarning

    def show(message, category, filename, lineno, file=None, line=None):
        print(f"fxtrbf: warning: {message}", file=sys.stderr)

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("default")
            warnings.filterwarnings("ignore", category=DeprecationWarning)
            warnings.showwarning = show
            return int(args.func(args) or 0)
    except FxtrbfError as error:
        print(f"fxtrbf: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("fxtrbf: interrupted", file=sys.stderr)
        return 130
    finally:
        warnings.showwarning = original


def console() -> NoReturn:
    """The ``fxtrbf`` command: :func:`main`, then exit without the collector's last sweep.

    At exit Python's garbage collector walks every object the imports made (numba's, LLVM's,
    matplotlib's, Pinocchio's): 0.3 s after a ``reproduce``, against 0.05 s when they are
    frozen first (``gc.freeze``). Every file is written and closed by then; the process exits.
    """
    status = main()
    gc.freeze()
    sys.exit(status)


if __name__ == "__main__":  # pragma: no cover
    console()
