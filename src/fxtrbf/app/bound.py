"""``fxtrbf bound``: the settling-time bounds of FxTSMC on an arm, against what simulation measures.

For a robot and FxTSMC gains it prints, per phase, the paper's bound ((51), (44)), the tight
bound (:func:`fxtrbf.control.bounds.tight_bounds`) and the worst time measured over a sweep of
initial errors: the exact model as plant, a constant reference at the middle of the joint ranges,
starts at rest ``q0 = q_d + e0`` (:func:`sweep`). With ``--reach`` and ``--slide`` it finds the
gains whose bounds are those times (:func:`~fxtrbf.control.bounds.gains_for_settling_time`),
sweeps them, and with ``--out`` writes them as a gains file (``[controllers.fxtsmc]``, read by
:func:`fxtrbf.app.scenario.load_controllers`, ``fxtrbf track --gains``, ``fxtrbf drive --gains``).

The runs are the law's own closed loop: saturation is off, so that the loop is the one the
bounds are about, and each run's peak torque is recorded against the effort limits. The
initial errors are a scrambled Halton sample of the workspace box (``scipy.stats.qmc``), a quarter
of them scaled down to the largest start the effort limits allow along their direction, and the
worst corner of the largest box the limits allow on every joint.
"""

from __future__ import annotations

import argparse
import math
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..control.bounds import (
    ComparisonTimes,
    comparison_times,
    gains_for_settling_time,
    reaching_time_bound,
    settling_time_bound,
    starting_torque,
    tight_bounds,
)
from ..control.fxtsmc import FixedTimeGains, FixedTimeSMC
from ..errors import InvalidParameter
from ..robot.model import RobotModel
from ..sim.reference import QuinticMove, joint_centre
from ..sim.simulator import simulate

#: Share of the sweep's starts scaled down to the effort limits along their direction.
TORQUE_LIMITED_SHARE = 0.25


@dataclass(frozen=True)
class Run:
    """One start of a sweep and what it measured.

    Attributes:
        e0: Initial error ``q0 - q_d`` [rad] (at rest).
        reach: First tick with ``||s|| <= phi`` [s].
        settle: First tick after which every ``|e_i| <= mu`` [s] (inf: not within the run).
        bound: The comparison system's bounds from this start (continuous time).
        peak_torque: Largest ``|tau_i|`` the law asked over the run, per joint [N m].
        within_limits: Whether the peak stayed within every effort limit.
        torque_limited: Whether the start was scaled to the effort limits.
    """

    e0: np.ndarray
    reach: float
    settle: float
    bound: ComparisonTimes
    peak_torque: np.ndarray
    within_limits: bool
    torque_limited: bool


@dataclass(frozen=True)
class Sweep:
    """Runs of FxTSMC from many starts on one arm.

    Attributes:
        robot: The robot's name.
        n: Its number of joints.
        gains: The gains.
        period: Control period [s].
        reference: The constant reference ``q_d`` [rad].
        allowed_box: Largest ``E`` such that every start at rest with ``|e_i| <= E`` asks at
            most the effort limits at the first tick [rad].
        runs: The runs.
    """

    robot: str
    n: int
    gains: FixedTimeGains
    period: float
    reference: np.ndarray
    allowed_box: float
    runs: tuple[Run, ...]

    def worst(self, what: str, *, within_limits: bool = False) -> float:
        """The largest measured ``"reach"`` or ``"settle"`` [s] (of the runs within the limits)."""
        values = [getattr(run, what) for run in self.runs if run.within_limits or not within_limits]
        return max(values) if values else math.nan

    def excess(self, what: str) -> float:
        """Largest measured time minus its run's bound [s] (> 0: the sampled loop was later)."""
        return max(getattr(run, what) - getattr(run.bound, what) for run in self.runs)

    def largest_error(self) -> float:
        """Largest ``max_i |e0_i|`` of the sweep [rad]."""
        return max(float(np.max(np.abs(run.e0))) for run in self.runs)


def workspace(robot: RobotModel, reference: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The box of initial errors ``[low, high]`` [rad]: the joint ranges (within +-pi) minus ``q_d``."""
    low = np.maximum(robot.lower_position_limit, -math.pi) - reference
    high = np.minimum(robot.upper_position_limit, math.pi) - reference
    return low, high


def need(controller: FixedTimeSMC, reference: np.ndarray, e0: np.ndarray) -> float:
    """``max_i |tau_i| / effort_i`` the law asks at rest at ``q_d + e0`` at the first tick."""
    zero = np.zeros(len(reference))
    torque = controller.preview(0.0, reference + e0, zero, reference, zero, zero).commanded
    return float(np.max(np.abs(torque) / controller.model.effort_limit))


def allowed_scale(controller: FixedTimeSMC, reference: np.ndarray, e0: np.ndarray) -> float:
    """Largest ``rho`` in (0, 1] with ``need(rho e0) <= 1`` (bisection, to 1e-4 relative)."""
    if need(controller, reference, e0) <= 1.0:
        return 1.0
    low, high = 0.0, 1.0
    while high - low > 1e-4 * high:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if need(controller, reference, middle * e0) <= 1.0 else (low, middle)
    return low


def allowed_box(controller: FixedTimeSMC, reference: np.ndarray, largest: float) -> float:
    """Largest ``E <= largest`` whose worst corner asks at most the effort limits [rad]."""
    def fits(size: float) -> bool:
        torque, _ = starting_torque(controller, reference, size)
        return bool(np.all(np.abs(torque) <= controller.model.effort_limit))

    if fits(largest):
        return largest
    low, high = 0.0, largest
    while high - low > 1e-4 * high:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if fits(middle) else (low, middle)
    return low


def initial_errors(robot: RobotModel, gains: FixedTimeGains, reference: np.ndarray, samples: int,
                   *, period: float = 1e-3, seed: int = 0, largest: float | None = None
                   ) -> tuple[np.ndarray, np.ndarray, float]:
    """The sweep's starts: ``(e0 (samples, n) [rad], torque_limited (samples,), allowed box [rad])``.

    A scrambled Halton sample of the workspace box (or of ``|e_i| <= largest`` within it); a
    quarter of the points scaled down to the largest start the effort limits allow along their
    direction; and the last point the worst corner of the largest box the limits allow.
    """
    from scipy.stats import qmc

    low, high = workspace(robot, reference)
    if largest is not None:
        low, high = np.maximum(low, -largest), np.minimum(high, largest)
    unit = qmc.Halton(d=robot.n, scramble=True, seed=seed).random(samples)
    e0 = low + unit * (high - low)
    controller = FixedTimeSMC(robot, gains, period, saturate=False)
    limited = np.zeros(samples, dtype=bool)
    count = max(1, int(round(TORQUE_LIMITED_SHARE * samples))) if samples > 1 else 0
    for k in range(samples - count, samples - 1):
        e0[k] *= allowed_scale(controller, reference, e0[k])
        limited[k] = True
    box = allowed_box(controller, reference, float(np.min(np.minimum(-low, high))))
    _, corner = starting_torque(controller, reference, box)
    e0[-1], limited[-1] = corner, True
    return e0, limited, box


def measure(robot: RobotModel, gains: FixedTimeGains, reference: np.ndarray, e0: np.ndarray, *,
            period: float, duration: float) -> tuple[float, float, np.ndarray]:
    """One run at rest from ``q_d + e0``: ``(reach [s], settle [s], peak |tau| [N m])``.

    ``reach`` is the first tick with ``||s|| <= phi``; ``settle`` the first tick after the last
    one with some ``|e_i| > mu`` (inf if the run ends outside).
    """
    controller = FixedTimeSMC(robot, gains, period, saturate=False)
    hold = QuinticMove(list(reference), list(reference), 0.0, 1.0)  # a constant reference
    result = simulate(robot, controller, hold,
                      duration=duration, q0=reference + e0, check_limits=False,
                      record_end_effector=False, loop="auto",
                      error_bound=2.0 * float(np.max(np.abs(e0))) + 1.0)
    norm = np.linalg.norm(result.s, axis=1)
    inside = np.flatnonzero(norm <= gains.boundary_layer)
    reach = float(result.t[inside[0]]) if len(inside) else math.inf
    outside = np.flatnonzero(np.any(np.abs(result.e) > gains.mu, axis=1))
    if not len(outside):
        settle = 0.0
    elif outside[-1] + 1 < len(result.t):
        settle = float(result.t[outside[-1] + 1])
    else:
        settle = math.inf
    return reach, settle, np.max(np.abs(result.tau_commanded), axis=0)


def sweep(robot: RobotModel, gains: FixedTimeGains | None = None, samples: int = 200, *,
          period: float = 1e-3, seed: int = 0, largest: float | None = None) -> Sweep:
    """FxTSMC with the exact model from ``samples`` starts at rest (:func:`initial_errors`).

    Each run lasts 1.25 times its comparison bound on settling plus 50 ms, long enough to see
    that it stays settled.

    Raises:
        InvalidParameter: ``samples`` not a positive integer, or gains the bounds do not cover.
    """
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise InvalidParameter(f"samples must be a positive integer, got {samples!r}")
    gains = FixedTimeGains() if gains is None else gains
    tight_bounds(gains, robot.n)  # refuses the scalings the bounds do not cover, before any run
    reference = joint_centre(robot)
    e0, limited, box = initial_errors(robot, gains, reference, samples, period=period, seed=seed,
                                      largest=largest)
    runs = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the runs leave the joint limits on purpose
        for start, torque_limited in zip(e0, limited):
            bound = comparison_times(gains, start)
            reach, settle, peak = measure(robot, gains, reference, start, period=period,
                                          duration=1.25 * bound.settle + 0.05)
            runs.append(Run(start, reach, settle, bound, peak,
                            bool(np.all(peak <= robot.effort_limit)), bool(torque_limited)))
    return Sweep(robot.name, robot.n, gains, period, reference, box, tuple(runs))


def report(sweep: Sweep | None, gains: FixedTimeGains, n: int, robot: str) -> str:
    """The per-phase table: the paper's bound, the tight bound, the worst measured time."""
    tight = tight_bounds(gains, n)
    lines = [f"FxTSMC settling-time bounds on {robot} ({n} joints)",
             f"{'phase':<10}{'paper [s]':>12}{'tight [s]':>12}{'measured worst [s]':>20}"]
    measured = {what: (f"{sweep.worst(what):.4f}" if sweep else "-") for what in ("reach", "settle")}
    lines.append(f"{'reaching':<10}{reaching_time_bound(gains, n):>12.4f}{tight.reach:>12.4f}"
                 f"{measured['reach']:>20}")
    lines.append(f"{'settling':<10}{settling_time_bound(gains, n):>12.4f}{tight.settle:>12.4f}"
                 f"{measured['settle']:>20}")
    lines.append(f"(reaching: to ||s|| <= phi = {gains.boundary_layer:g} rad/s; settling: every "
                 f"|e_i| <= mu = {gains.mu:g} rad for good; tight: over every initial state; "
                 f"two-phase form {tight.reaching_lub:.4f} + {tight.sliding_lub:.4f} s)")
    if sweep is not None:
        inside = sum(run.within_limits for run in sweep.runs)
        lines.append(
            f"{len(sweep.runs)} starts at rest, max |e0_i| {sweep.largest_error():.3f} rad; "
            f"{inside} within the effort limits (worst reach {sweep.worst('reach', within_limits=True):.4f}"
            f" s, settle {sweep.worst('settle', within_limits=True):.4f} s); the limits allow "
            f"|e_i| <= {sweep.allowed_box:.4f} rad on every joint")
        lines.append(f"measured minus each start's comparison bound: reach "
                     f"{1e3 * sweep.excess('reach'):+.2f} ms, settle "
                     f"{1e3 * sweep.excess('settle'):+.2f} ms at most (the {1e3 * sweep.period:g} "
                     "ms sampled loop)")
    return "\n".join(lines)


def gains_file(gains: FixedTimeGains, comment: str) -> str:
    """A gains TOML: one ``[controllers.fxtsmc]`` table (``type = "fxtsmc"``, ``gains = {...}``)."""
    from .scenario import ControllerSpec
    from .tune.output import controller_table

    spec = ControllerSpec("fxtsmc", "fxtsmc", "fxtsmc (fxtrbf bound)", gains=gains)
    return f"# {comment}\n" + controller_table(spec)


def output_folder(out: str | Path):
    """The output folder ``out``, checked before any work; an earlier output there is refused.

    Raises:
        OutputExists: ``out`` is a file, holds an earlier output or files fxtrbf did not write.
    """
    from ..errors import OutputExists
    from .output import OutputFolder

    try:
        return OutputFolder(out, "bound")
    except OutputExists as error:
        raise OutputExists(f"{error}".split("; ")[0] + ": fxtrbf bound writes only into a new or "
                           "empty folder; choose another --out") from None


def add_parser(commands) -> None:
    """Add the ``bound`` subcommand to the ``fxtrbf`` parser's ``commands``."""
    bound = commands.add_parser(
        "bound", help="FxTSMC settling-time bounds: the paper's, the tight ones, measured",
        description="Print per phase the paper's bound (51)/(44), the tight bound and the worst "
                    "time measured from --samples starts at rest (exact model, constant "
                    "reference). With --reach and --slide: the gains whose bounds are those "
                    "times, swept, and with --out written as DIR/gains.toml.")
    bound.add_argument("robot", help="robot name (paper_arm, ur5, panda, ...) or .urdf path")
    bound.add_argument("--gains", metavar="FILE",
                       help="FxTSMC gains: the first fxtsmc table of a TOML file with "
                            "[controllers.NAME] tables (default: the default gains)")
    bound.add_argument("--reach", type=float, metavar="S",
                       help="asked bound on the time to reach the boundary layer [s]")
    bound.add_argument("--slide", type=float, metavar="S",
                       help="asked bound on the time from there to |e_i| <= mu [s]")
    bound.add_argument("--largest-error", type=float, metavar="RAD",
                       help="design the gains for starts at rest with |e_i| <= RAD and check the "
                            "effort limits there (default: every initial state, limits unchecked)")
    bound.add_argument("--samples", type=int, default=200,
                       help="starts of the sweep (default 200; 0: no simulation)")
    bound.add_argument("--dt", type=float, default=1e-3, help="control period [s]")
    bound.add_argument("--out", metavar="DIR", help="write the gains found to DIR/gains.toml")
    bound.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """``fxtrbf bound``: print the table (and the gains); returns the exit status."""
    if (args.reach is None) != (args.slide is None):
        raise InvalidParameter("give --reach and --slide together (the two phases' times [s])")
    if args.out and args.reach is None:
        raise InvalidParameter("--out writes the gains found for --reach and --slide; give them")
    if isinstance(args.samples, bool) or args.samples < 0:
        raise InvalidParameter(f"--samples must be >= 0, got {args.samples}")
    robot = load_robot(args.robot)
    gains = load_gains(args.gains)
    folder = output_folder(args.out) if args.out else None  # checked before the work
    if args.reach is not None:
        gains = gains_for_settling_time(args.reach, args.slide, robot.n, gains, period=args.dt,
                                        robot=robot, reference=joint_centre(robot),
                                        largest_error=args.largest_error)
        bounds = tight_bounds(gains, robot.n)
        print(f"gains for reach {args.reach:g} s + slide {args.slide:g} s: {gains_text(gains)}")
        print(f"their bounds: reach {bounds.reach:.4f} s, settle {bounds.settle:.4f} s (every "
              "initial state)")
    else:
        FixedTimeSMC(robot, gains, args.dt)  # the period check, before any work
    result = (sweep(robot, gains, args.samples, period=args.dt, largest=args.largest_error)
              if args.samples else None)
    print(report(result, gains, robot.n, robot.name))
    if folder is not None:
        comment = (f"fxtrbf bound {robot.name} --reach {args.reach:g} --slide {args.slide:g}"
                   + (f" --largest-error {args.largest_error:g}" if args.largest_error else ""))
        path = folder.write_text("gains.toml", gains_file(gains, comment))
        folder.finish()
        print(f"wrote {path}")
    return 0


def load_robot(spec: str) -> RobotModel:
    """A robot by name, or from a URDF file."""
    if spec.endswith(".urdf") or Path(spec).is_file():
        return RobotModel.from_urdf(spec)
    return RobotModel.load(spec)


def load_gains(path: str | None) -> FixedTimeGains:
    """The gains of the first ``type = "fxtsmc"`` table of ``path`` (None: the defaults).

    Raises:
        InvalidScenario: The file is missing or invalid.
        InvalidParameter: It has no fxtsmc table.
    """
    if path is None:
        return FixedTimeGains()
    from .scenario import load_controllers

    for spec in load_controllers(path):
        if spec.kind == "fxtsmc":
            return spec.gains if spec.gains is not None else FixedTimeGains()
    raise InvalidParameter(f"{path} has no [controllers.NAME] table with type = \"fxtsmc\"")


def gains_text(gains: FixedTimeGains) -> str:
    """The scaled gains in one line."""
    def show(value) -> str:
        if isinstance(value, (tuple, list)):
            return "(" + ", ".join(f"{x:.5g}" for x in value) + ")"
        return f"{value:.5g}"

    return ", ".join(f"{name}={show(getattr(gains, name))}" for name in ("k1", "k2", "k3", "c1", "c2"))

