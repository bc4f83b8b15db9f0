"""FxTSMC's settling-time bounds against simulation: the paper's, the tight ones, measured.

    python benchmarks/bounds.py                  # three arms, 200 starts each (~3 minutes, 2 processes)
    python benchmarks/bounds.py --samples 50     # quicker

For the paper's arm, UR5 and Panda with the default gains: the paper's bounds (51), (44), the
tight bounds over every initial state (``fxtrbf.control.bounds.tight_bounds``), the bound from the
sweep's worst start (``comparison_times``) and the worst time measured over ``--samples`` starts
at rest (``fxtrbf.app.bound.sweep``: the exact model, a constant reference at the middle of the
joint ranges, 1 kHz, saturation off so that the loop is the law's; Halton starts over the
workspace, a quarter scaled to the effort limits). Then the comparison systems simulated on their
own (the bounds attained), and for asked settling times of 0.1, 0.2 and 0.5 s per arm the gains
``gains_for_settling_time`` returns (designed for starts at rest in the workspace box), the worst
settling measured over the same sweep, and the torque they cost.

Writes ``bounds.md`` and ``bounds.json`` into ``--out`` (default ``benchmarks/results``) and the
figure ``docs/img/bounds_settling.png``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from fxtrbf import FixedTimeGains, FixedTimeSMC, RobotModel
from fxtrbf.app.bound import Sweep, measure, sweep, workspace
from fxtrbf.control.bounds import (
    ComparisonLaw,
    comparison_times,
    gains_for_settling_time,
    reaching_time_bound,
    settling_time_bound,
    tight_bounds,
    tight_reaching_time,
)
from fxtrbf.errors import InvalidParameter
from fxtrbf.sim.reference import joint_centre

ROOT = Path(__file__).resolve().parent
FIGURE = ROOT.parent / "docs" / "img" / "bounds_settling.png"
ARMS = ("paper_arm", "ur5", "panda")
ASKED = (0.1, 0.2, 0.5)
#: Starts [rad/s] of the comparison system under a 1 kHz hold.
HOLD_STARTS = (10.0, 50.0)
#: Share of an asked settling time given to the reaching phase.
REACH_SHARE = 0.25


def half_widths(robot: RobotModel) -> np.ndarray:
    """The workspace box's half-width per joint [rad] (the larger side)."""
    low, high = workspace(robot, joint_centre(robot))
    return np.maximum(-low, high)


def summary(result: Sweep) -> dict:
    """What a sweep measured, as plain numbers."""
    runs = result.runs
    return {
        "samples": len(runs),
        "largest_error": result.largest_error(),
        "allowed_box": result.allowed_box,
        "worst_reach": result.worst("reach"), "worst_settle": result.worst("settle"),
        "worst_start_reach_bound": max(r.bound.reach for r in runs),
        "worst_start_settle_bound": max(r.bound.settle for r in runs),
        "excess_reach": result.excess("reach"), "excess_settle": result.excess("settle"),
        "within_limits": int(sum(r.within_limits for r in runs)),
        "worst_settle_within_limits": result.worst("settle", within_limits=True),
        "peak_torque": float(max(np.max(r.peak_torque) for r in runs)),
        "peak_torque_ratio": float(max(np.max(r.peak_torque / _limit(result.robot)) for r in runs)),
        "points": [[float(np.max(np.abs(r.e0))), r.reach, r.settle, r.bound.reach, r.bound.settle,
                    bool(r.within_limits)] for r in runs],
    }


_LIMITS: dict[str, np.ndarray] = {}


def _limit(name: str) -> np.ndarray:
    if name not in _LIMITS:
        _LIMITS[name] = RobotModel.load(name).effort_limit
    return _LIMITS[name]


def default_task(name: str, samples: int) -> dict:
    """The default gains on one arm: bounds and the sweep."""
    robot = RobotModel.load(name)
    gains = FixedTimeGains()
    tight = tight_bounds(gains, robot.n)
    result = sweep(robot, gains, samples)
    sizes = np.linspace(0.02, float(np.max(half_widths(robot))), 40)
    corner = [[float(e), *_corner(gains, robot.n, e)] for e in sizes]
    fine = {}
    for what in ("reach", "settle"):  # the start the 1 ms hold delayed most, at 0.1 ms
        run = max(result.runs, key=lambda r: getattr(r, what) - getattr(r.bound, what))
        reach, settle, _ = measure(robot, gains, result.reference, run.e0, period=1e-4,
                                   duration=1.25 * run.bound.settle + 0.05)
        fine[f"{what}_worst_excess_start"] = {
            "e0": run.e0.tolist(), "bound": getattr(run.bound, what),
            "at_1ms": getattr(run, what), "at_0.1ms": reach if what == "reach" else settle}
    return {"robot": name, **fine, "n": robot.n, "paper_reach": reaching_time_bound(gains, robot.n),
            "paper_settle": settling_time_bound(gains, robot.n), "tight_reach": tight.reach,
            "tight_settle": tight.settle, "reaching_lub": tight.reaching_lub,
            "sliding_lub": tight.sliding_lub, "corner_bound": corner, **summary(result)}


def _corner(gains: FixedTimeGains, n: int, size: float) -> tuple[float, float]:
    times = comparison_times(gains, np.full(n, size))
    return times.reach, times.settle


def asked_task(name: str, asked: float, samples: int) -> dict:
    """Gains for an asked settling time on one arm, swept."""
    robot = RobotModel.load(name)
    box = half_widths(robot)
    reach, slide = REACH_SHARE * asked, (1.0 - REACH_SHARE) * asked
    started = time.perf_counter()
    gains = gains_for_settling_time(reach, slide, robot.n, largest_error=box)
    design = time.perf_counter() - started
    result = sweep(robot, gains, samples)
    try:
        gains_for_settling_time(reach, slide, robot.n, robot=robot, reference=joint_centre(robot),
                                largest_error=box)
        within = "fits"
    except InvalidParameter as error:
        within = str(error).split("; the shortest with this split is ")[-1]
    return {"robot": name, "asked": asked, "reach": reach, "slide": slide,
            "k1": gains.k1, "k3": gains.k3, "c1": gains.c1, "c2": gains.c2,
            "design_seconds": design, "designed_settle": comparison_times(gains, box).settle,
            "tight_settle": tight_bounds(gains, robot.n).settle,
            "rate_at_zero": FixedTimeSMC(robot, gains).fastest_rate,
            "within_effort_limits": within, **summary(result)}


def comparison_alone() -> list[dict]:
    """The comparison systems simulated on their own: the bounds are attained."""
    gains = FixedTimeGains()
    rows = []
    for n in (1, 2, 6, 7):
        law = ComparisonLaw.of(gains, n)
        phi = gains.boundary_layer
        start = 1e6
        continuous = _rk4_crossing(law.vector_rate, start, phi)
        hold = {f"hold_{r0:g}": _euler_ticks(law.vector_rate, r0, phi, 1e-3) * 1e-3
                for r0 in HOLD_STARTS}
        quadrature = {f"quadrature_{r0:g}": tight_reaching_time(gains, n, r0) for r0 in HOLD_STARTS}
        rows.append({"n": n, "reaching_lub": tight_reaching_time(gains, n),
                     "quadrature_from_1e6": tight_reaching_time(gains, n, start),
                     "rk4_from_1e6": continuous, "tight_reach": tight_bounds(gains, n).reach,
                     "diagonal_ray": _diagonal_ray(gains, n), **hold, **quadrature})
    return rows


def _rk4_crossing(rate, start: float, target: float) -> float:
    """Time for ``r_dot = -rate(r)`` from ``start`` to ``target``: RK4, steps of 0.2 % of r."""
    t, r = 0.0, start
    while True:
        h = 2e-3 * r / rate(r)
        k1 = -rate(r)
        k2 = -rate(max(r + 0.5 * h * k1, 0.0))
        k3 = -rate(max(r + 0.5 * h * k2, 0.0))
        k4 = -rate(max(r + h * k3, 0.0))
        step = r + h * (k1 + 2 * k2 + 2 * k3 + k4) / 6
        if step <= target:  # the last step, interpolated (r is smooth and monotone)
            return t + h * (r - target) / (r - step)
        t, r = t + h, step


def _euler_ticks(rate, start: float, target: float, dt: float) -> int:
    """Ticks of ``r <- r - dt rate(r)`` (the held rate of a zero-order hold) until ``r <= target``."""
    r, ticks = start, 0
    while r > target:
        r -= dt * rate(r)
        ticks += 1
    return ticks


def _diagonal_ray(gains: FixedTimeGains, n: int) -> float:
    """Reach time of the closed loop from ``s_i = inf`` on every joint (an invariant ray)."""
    from scipy.integrate import quad

    k1, k2, k3, phi = gains.k1, gains.k2, gains.k3, gains.boundary_layer
    v1, v2 = gains.v1, gains.v2

    def rate(x: float) -> float:
        return k1 * x**v1 + k2 * x * max(x, phi) ** (v2 - 1) + k3 * x / max(math.sqrt(n) * x, phi)

    low = phi / math.sqrt(n)
    return (quad(lambda x: 1 / rate(x), low, 1.0, limit=200)[0]
            + quad(lambda u: 2 / (u**3 * rate(1 / u**2)), 0.0, 1.0, limit=200)[0])


def figure(defaults: list[dict], path: Path) -> None:
    """Settling (top) and reaching (bottom) time against the initial error, per arm."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, len(defaults), figsize=(4.2 * len(defaults), 6.4), sharey="row")
    for column, row in zip(axes.T, defaults):
        points = np.array([p[:5] for p in row["points"]], dtype=float)
        inside = np.array([p[5] for p in row["points"]], dtype=bool)
        corner = np.array(row["corner_bound"])
        for ax, index, tight, paper, name in (
                (column[0], 2, row["tight_settle"], row["paper_settle"], "settling"),
                (column[1], 1, row["tight_reach"], row["paper_reach"], "reaching")):
            ax.semilogy(points[~inside, 0], points[~inside, index], ".", ms=4, color="C0",
                        label="measured (beyond the effort limits)")
            ax.semilogy(points[inside, 0], points[inside, index], "o", ms=4, mfc="none",
                        color="C2", label="measured (within the limits)")
            ax.semilogy(corner[:, 0], corner[:, index], "-", color="C1",
                        label="tight bound for |e_i| <= E (from the corner)")
            ax.axhline(tight, color="C3", ls="--", label="tight bound, every start")
            ax.axhline(paper, color="k", ls=":", label=f"paper ({'44' if index == 2 else '51'})")
            ax.set_xlabel("E = max_i |e0_i| [rad]")
            ax.set_title(f"{row['robot']} ({row['n']} joints): {name}")
            ax.grid(True, which="both", alpha=0.3)
        column[0].set_ylabel("settling time to |e_i| <= mu [s]")
        column[1].set_ylabel("time to ||s|| <= phi [s]")
    axes[0, 0].legend(fontsize=7, loc="lower right")
    fig.suptitle("FxTSMC, default gains, exact model, 1 kHz, starts at rest", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def markdown(data: dict) -> str:
    """The report."""
    out = ["# FxTSMC settling-time bounds against simulation", "",
           f"Measured by `{data['command']}` in {data['wall_seconds']:.0f} s ({data['workers']} "
           "processes). Default gains (`FixedTimeGains()`: c1 5, c2 1, mu 0.1, delta 1.5, "
           "k1 = k2 = 20, k3 2, v1 1.5, v2 0.5, phi 1 rad/s, `mass_matrix`), the exact model as "
           "plant, a constant reference at the middle of the joint ranges, 1 kHz, starts at rest, "
           "saturation off (the law's loop; the torque it asks is recorded). Reaching: first tick "
           "with ||s|| <= phi; settling: first tick after which every |e_i| <= mu. "
           "docs/controllers/bounds.md derives the bounds.", "",
           "## Default gains", "",
           "| robot | n | starts | max abs(e0) [rad] | reach: paper (51) | tight, every start | "
           "bound, worst start | measured worst | settle: paper (44) | tight, every start | "
           "bound, worst start | measured worst | measured - bound, max [ms] | within the "
           "limits: starts, worst settle [s] | limits allow abs(e_i) <= [rad] |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in data["defaults"]:
        out.append(
            f"| {r['robot']} | {r['n']} | {r['samples']} | {r['largest_error']:.2f} | "
            f"{r['paper_reach']:.3f} | {r['tight_reach']:.4f} | {r['worst_start_reach_bound']:.4f} | "
            f"{r['worst_reach']:.3f} | {r['paper_settle']:.3f} | {r['tight_settle']:.4f} | "
            f"{r['worst_start_settle_bound']:.4f} | {r['worst_settle']:.3f} | "
            f"{1e3 * r['excess_reach']:+.1f} / {1e3 * r['excess_settle']:+.1f} | "
            f"{r['within_limits']}, {r['worst_settle_within_limits']:.3f} | {r['allowed_box']:.3f} |")
    out += ["", "The start the 1 ms hold delayed most, again at 0.1 ms (bound / 1 ms / 0.1 ms) [s]: "
            + "; ".join(f"{r['robot']} reach {_fine(r, 'reach')}, settle {_fine(r, 'settle')}"
                        for r in data["defaults"]) + "."]
    out += ["", "Tight bounds over every start, the paper's structure: reaching "
            + ", ".join(f"{r['robot']} {r['reaching_lub']:.4f} s" for r in data["defaults"])
            + f" (`reaching_lub`), sliding {data['defaults'][0]['sliding_lub']:.4f} s "
              "(`sliding_lub`, the closed form)."]
    out += ["", "## The comparison systems on their own", "",
            "`r_dot = -F(r)` (the reaching comparison): the quadrature from 1e6 rad/s against an "
            "RK4 integration; the least upper bound; the closed loop's bound from infinity "
            "(`tight_bounds().reach`) and the closed loop along the diagonal ray (every "
            "`s_i` equal, an invariant set: attained); the 1 kHz hold (`r -= dt F(r)` per tick, "
            "the first tick with r <= phi) against the quadrature, from 10 and 50 rad/s.", "",
            "| n | quadrature from 1e6 [s] | RK4 from 1e6 [s] | least upper bound [s] | "
            "tight_bounds().reach [s] | diagonal ray [s] | hold from 10 / quadrature [s] | "
            "hold from 50 / quadrature [s] |", "|---|---|---|---|---|---|---|---|"]
    for r in data["comparison"]:
        out.append(f"| {r['n']} | {r['quadrature_from_1e6']:.6f} | {r['rk4_from_1e6']:.6f} | "
                   f"{r['reaching_lub']:.6f} | {r['tight_reach']:.6f} | {r['diagonal_ray']:.6f} | "
                   f"{r['hold_10']:.3f} / {r['quadrature_10']:.4f} | "
                   f"{r['hold_50']:.3f} / {r['quadrature_50']:.4f} |")
    out += ["", "## Gains for an asked settling time", "",
            f"`gains_for_settling_time(reach = {REACH_SHARE:g} T, slide = {1 - REACH_SHARE:g} T, n, "
            "largest_error = the workspace half-widths)` (10 periods of margin for the sampled "
            "loop), then the same sweep. Torque: the largest the law asks over the sweep "
            "(saturation off), and its ratio to the effort limit. Within the limits: what "
            "`gains_for_settling_time(..., robot=robot)` answers for the same box.", "",
            "| robot | asked T [s] | k1 = k2 | k3 | c1 | c2 | bound, workspace [s] | tight, every "
            "start [s] | measured worst settle [s] | measured worst reach [s] | torque peak "
            "[N m] | x limit | within the effort limits, shortest |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in data["asked"]:
        out.append(f"| {r['robot']} | {r['asked']:g} | {r['k1']:.4g} | {r['k3']:.4g} | "
                   f"{r['c1']:.4g} | {r['c2']:.4g} | {r['designed_settle']:.4f} | "
                   f"{r['tight_settle']:.4f} | {r['worst_settle']:.3f} | {r['worst_reach']:.3f} | "
                   f"{r['peak_torque']:.3g} | {r['peak_torque_ratio']:.3g} | "
                   f"{r['within_effort_limits']} |")
    out += ["", "![settling time against the initial error](../../docs/img/bounds_settling.png)",
            ""]
    return "\n".join(out)


def _fine(row: dict, what: str) -> str:
    start = row[f"{what}_worst_excess_start"]
    return f"{start['bound']:.4f} / {start['at_1ms']:.3f} / {start['at_0.1ms']:.4f}"


def run_task(task: tuple) -> dict:
    """One task in a worker: ``("default", arm, samples)`` or ``("asked", arm, T, samples)``."""
    warnings.simplefilter("ignore")
    if task[0] == "default":
        return default_task(task[1], task[2])
    return asked_task(task[1], task[2], task[3])


def main(argv: list[str] | None = None) -> int:
    """Run everything and write the report, the data and the figure."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=200, help="starts per sweep (default 200)")
    parser.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    parser.add_argument("--out", type=Path, default=ROOT / "results")
    parser.add_argument("--figure", type=Path, default=FIGURE)
    args = parser.parse_args(argv)
    started = time.perf_counter()
    from fxtrbf.sim.kernels import warm_up

    warm_up()
    tasks = [("default", arm, args.samples) for arm in ARMS]
    tasks += [("asked", arm, asked, args.samples) for arm in ARMS for asked in ASKED]
    if args.workers > 1:
        with ProcessPoolExecutor(args.workers) as pool:
            results = list(pool.map(run_task, tasks))
    else:
        results = [run_task(task) for task in tasks]
    data = {"defaults": results[:len(ARMS)], "asked": results[len(ARMS):],
            "comparison": comparison_alone()}
    data["wall_seconds"] = time.perf_counter() - started
    data["workers"] = args.workers
    data["command"] = "python benchmarks/bounds.py" + (
        " " + " ".join(argv if argv is not None else sys.argv[1:])).rstrip()
    args.out.mkdir(parents=True, exist_ok=True)
    text = markdown(data)
    (args.out / "bounds.md").write_text(text, encoding="utf-8")
    (args.out / "bounds.json").write_text(json.dumps(data, indent=1), encoding="utf-8")
    figure(data["defaults"], args.figure)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
