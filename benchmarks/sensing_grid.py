"""The controllers under realistic sensing and timing: the grid of docs/sensing.md.

    python benchmarks/sensing_grid.py                      # the library's defaults (~1 minute)
    python benchmarks/sensing_grid.py --boundary-layer 0.2 --adaptation-gain 500   # a variant

UR5 with an unknown 2 kg payload and Panda with 1 kg (at the tool frame, 5 cm out), the default
joint sinusoid of each arm, 5 s runs, metrics over t = 1..5 s. Sensing: clean; noisy q and v;
velocity by finite differences of noisy q; the same through a first-order low-pass; Levant's
differentiator. Periods 1, 2 and 4 ms. Controllers: FxTSMC-RBF in both modes, FxTSMC, CTC, with
default gains (or the overrides given). Prints a Markdown table of every cell and writes
``sensing_grid.json`` and ``sensing_grid.md`` into ``--out``; checks the two targets of the
sensing issue (FxTSMC-RBF residual never tracks worse than FxTSMC; its chattering within 2x
CTC's wherever velocity is estimated) and prints which cells miss them.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import warnings
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from fxtrbf import FixedTimeGains, RBFParameters, RobotModel, SimulationDiverged, metrics, simulate
from fxtrbf.control import build_controller
from fxtrbf.errors import InvalidParameter
from fxtrbf.robot.perturb import payload_plant
from fxtrbf.sim.reference import default_sinusoid
from fxtrbf.sim.sensing import SensorModel

PLANTS = {"ur5": 2.0, "panda": 1.0}
POSITION_NOISE = 1e-4  # rad
SENSING = {
    "clean": SensorModel(),
    "noisy q, v": SensorModel(position_noise=POSITION_NOISE, velocity_noise=5e-3),
    "differences": SensorModel(position_noise=POSITION_NOISE, velocity="difference"),
    "differences + low-pass": SensorModel(position_noise=POSITION_NOISE, velocity="low_pass"),
    "Levant": SensorModel(position_noise=POSITION_NOISE, velocity="levant"),
}
ESTIMATED = ("differences", "differences + low-pass", "Levant")
PERIODS = (1e-3, 2e-3, 4e-3)
CONTROLLERS = (("fxtsmc_rbf", "residual"), ("fxtsmc_rbf", "paper"), ("fxtsmc", None), ("ctc", None))
DURATION, WINDOW = 5.0, (1.0, 5.0)


def run_cell(args: tuple) -> dict:
    """One (robot, sensing, period, controller) run and its metrics."""
    robot_name, sensing_name, period, kind, mode, overrides = args
    warnings.simplefilter("ignore")
    robot = RobotModel.load(robot_name)
    plant, _ = payload_plant(robot, mass=PLANTS[robot_name])
    reference = default_sinusoid(robot)
    gains = rbf = None
    if kind != "ctc" and overrides["gains"]:
        scaling = "inertia" if mode == "paper" else "mass_matrix"
        gains = FixedTimeGains(**overrides["gains"], scaling=scaling)
    if kind == "fxtsmc_rbf" and overrides["rbf"]:
        rbf = RBFParameters(**overrides["rbf"])
    row = {"robot": robot_name, "sensing": sensing_name, "period_ms": period * 1e3,
           "controller": kind if mode is None else f"{kind} ({mode})"}
    try:
        controller = build_controller(kind, robot, period=period, gains=gains, rbf=rbf,
                                      mode=mode or "residual")
    except InvalidParameter as error:
        return {**row, "refused": str(error)}
    started = time.perf_counter()
    try:
        result = simulate(plant, controller, reference, duration=DURATION,
                          sensing=SENSING[sensing_name], record_end_effector=False)
        diverged = ""
    except (SimulationDiverged, InvalidParameter) as error:
        if isinstance(error, InvalidParameter):
            return {**row, "refused": str(error)}
        result, diverged = error.result, str(error)
    window = WINDOW if result.t[-1] >= WINDOW[1] - 2 * period else None
    return {
        **row,
        "rmse": float(np.sqrt(np.mean(metrics.rmse(result, window) ** 2))),
        "dtau_per_tick": float(metrics.torque_change_per_tick(result, window).mean()),
        "total_variation_rate": float(metrics.total_variation_rate(result, window).mean()),
        "power_above_20_hz": float(metrics.high_frequency_power_fraction(result, window).mean()),
        "saturated_fraction": float(np.mean(result.saturated)),
        "diverged": diverged,
        "wall_s": time.perf_counter() - started,
    }


def check_targets(rows: list[dict]) -> list[str]:
    """The cells that miss the two targets, as lines of text."""
    cells: dict = {}
    for row in rows:
        cells.setdefault((row["robot"], row["sensing"], row["period_ms"]), {})[row["controller"]] = row
    misses = []
    for (robot, sensing, period), runs in cells.items():
        ours, fxtsmc, ctc = (runs.get(k, {}) for k in ("fxtsmc_rbf (residual)", "fxtsmc", "ctc"))
        where = f"{robot}, {sensing}, {period:g} ms"
        if "rmse" not in ours:
            misses.append(f"{where}: FxTSMC-RBF (residual) did not run: "
                          f"{ours.get('refused') or ours.get('diverged')}")
            continue
        if "rmse" in fxtsmc and ours["rmse"] > fxtsmc["rmse"]:
            misses.append(f"{where}: RMSE {ours['rmse']:.3g} > FxTSMC's {fxtsmc['rmse']:.3g}")
        if sensing in ESTIMATED and "rmse" in ctc and ours["dtau_per_tick"] > 2 * ctc["dtau_per_tick"]:
            misses.append(f"{where}: chattering {ours['dtau_per_tick']:.3g} N m/tick > 2 x CTC's "
                          f"{ctc['dtau_per_tick']:.3g}")
    return misses


def markdown(rows: list[dict], misses: list[str], command: str) -> str:
    lines = [f"Measured with `{command}` ({time.strftime('%Y-%m-%d')}, {os.cpu_count()} cores). "
             f"Plants: UR5 + {PLANTS['ur5']:g} kg, Panda + {PLANTS['panda']:g} kg; position noise "
             f"{POSITION_NOISE:g} rad where noisy; metrics over t = {WINDOW[0]:g}..{WINDOW[1]:g} s, "
             "means over the joints.", "",
             "| robot | sensing | period [ms] | controller | RMSE [rad] | mean abs(dtau) [N m/tick] "
             "| TV [N m/s] | power > 20 Hz | saturated | note |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if "rmse" not in r:
            lines.append(f"| {r['robot']} | {r['sensing']} | {r['period_ms']:g} | {r['controller']} "
                         f"| refused | | | | | {r['refused'][:90]} |")
            continue
        lines.append(f"| {r['robot']} | {r['sensing']} | {r['period_ms']:g} | {r['controller']} | "
                     f"{r['rmse']:.3g} | {r['dtau_per_tick']:.3g} | {r['total_variation_rate']:.3g} | "
                     f"{r['power_above_20_hz']:.2f} | {100 * r['saturated_fraction']:.1f} % | "
                     f"{'diverged' if r['diverged'] else ''} |")
    lines += ["", "Targets (FxTSMC-RBF residual: RMSE <= FxTSMC's in every cell; mean abs(dtau) "
              "<= 2 x CTC's wherever velocity is estimated): "
              + ("**all met**." if not misses else f"**{len(misses)} cells miss**:")]
    lines += [f"- {m}" for m in misses]
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--boundary-layer", type=float, help="override FixedTimeGains.boundary_layer")
    parser.add_argument("--adaptation-gain", type=float, help="override RBFParameters.adaptation_gain")
    parser.add_argument("--robots", nargs="+", default=list(PLANTS), choices=list(PLANTS))
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--out", default="benchmarks/results")
    args = parser.parse_args()
    overrides = {"gains": {} if args.boundary_layer is None else {"boundary_layer": args.boundary_layer},
                 "rbf": {} if args.adaptation_gain is None else {"adaptation_gain": args.adaptation_gain}}
    cells = [(robot, sensing, period, kind, mode, overrides) for robot in args.robots
             for sensing in SENSING for period in PERIODS for kind, mode in CONTROLLERS]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        rows = list(pool.map(run_cell, cells))
    misses = check_targets(rows)
    command = "python benchmarks/sensing_grid.py" + "".join(
        f" {flag} {value:g}" for flag, value in (("--boundary-layer", args.boundary_layer),
                                                 ("--adaptation-gain", args.adaptation_gain))
        if value is not None)
    text = markdown(rows, misses, command)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "sensing_grid.json").write_text(json.dumps({"command": command, "rows": rows,
                                                      "misses": misses}, indent=2) + "\n")
    (out / "sensing_grid.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
