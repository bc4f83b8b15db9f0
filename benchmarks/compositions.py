"""Every valid surface x reaching-law pair, with two compensators, on two arms: docs/compositions.md.

    python benchmarks/compositions.py                         # both arms (~3 minutes, one core)
    python benchmarks/compositions.py --arm ur5 --duration 5  # one arm, shorter runs

* ``paper_arm``: the Section 5.1 scenario (``fxtrbf run section5``: the 2-DoF arm of Table 1,
  the end-effector circle, link 2's mass ramping +5.5 % to +11 %), started 0.05 rad off the
  reference on both joints so that the reaching phase is measured; 25 s, metrics over 5-25 s.
* ``ur5``: the ``ur5_payload`` scenario (joint sinusoid, an unknown 2 kg payload at ``tool0``)
  with realistic sensing: encoder noise 1e-4 rad and the velocity from differences of the
  noisy positions through a 100 Hz low-pass (``SensorModel(position_noise=1e-4,
  velocity="low_pass")``, docs/sensing.md), started 0.05 rad off on every joint; 10 s,
  metrics over 1-10 s.

Each pair runs with the nominal-model and the RBF-residual compensator, ``scaling =
"mass_matrix"``, every part at its default gains, and one boundary layer for every law of an arm
(0.05 on the paper's arm, the scenario's; 1.0 on UR5, FxTSMC's default for noisy sensing). The
gains are not tuned per pair: the table compares the structures at one setting, not their best.
The paper's arm also runs the scenario's own FxTSMC and FxTSMC-RBF (paper mode, its gains in
N m) for reference.

Columns: RMSE over all joints [rad]; reaching time, the first time after which every ``|s_i|``
stays within a band (units of s: rad/s, rad for the nonsingular terminal surface; 0.05 on the
paper's arm, 0.5 on UR5, above the noise that sensing puts on s) [s]; chattering,
the total variation rate of the applied torque summed over joints [N m/s]; effort,
``integral tau^2 dt`` summed over joints [N^2 m^2 s]. Writes ``compositions.md`` and
``compositions.json`` into ``--out``.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from fxtrbf import metrics
from fxtrbf.app.scenario import ControllerSpec, load_scenario
from fxtrbf.control.sliding import REACHING_LAWS, SURFACES, Composition, compensators
from fxtrbf.errors import FxtrbfError, SimulationDiverged
from fxtrbf.sim.sensing import SensorModel

ROOT = Path(__file__).resolve().parent
#: Per arm: scenario, sensing, duration [s], boundary layer of every law, initial offset [rad],
#: reaching band [units of s] (above the noise of s: ~0.1 rad/s from the UR5's sensing).
ARMS = {
    "paper_arm": ("section5", None, 25.0, 0.05, 0.05, 0.05),
    "ur5": ("ur5_payload", SensorModel(position_noise=1e-4, velocity="low_pass"), 10.0, 1.0, 0.05,
            0.5),
}
COMPENSATORS = ("nominal", "rbf_residual")
PAPER = ("fixed_time", "fixed_time")  # the paper's surface and law


def pairs() -> list[tuple[str, str]]:
    """Every (surface, law) pair the composition rules accept."""
    found = []
    for surface in SURFACES:
        for law in REACHING_LAWS:
            try:
                Composition(surface, law, "nominal")
            except FxtrbfError:
                continue
            found.append((surface, law))
    return found


def composition(surface: str, law: str, compensator: str, boundary_layer: float) -> Composition:
    """The pair at its default gains, with the arm's boundary layer."""
    reaching = dataclasses.replace(REACHING_LAWS[law](), boundary_layer=boundary_layer)
    part = compensators.RBF("residual") if compensator == "rbf_residual" else compensator
    return Composition(SURFACES[surface](), reaching, part, "mass_matrix")


def measure(scenario, nominal, reference, name: str, band: float) -> dict:
    """Run one controller of ``scenario`` and reduce it to the four numbers."""
    start = time.perf_counter()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = scenario.run_on(nominal, reference, name, record_end_effector=False)
    except SimulationDiverged as error:
        return {"status": "diverged", "detail": str(error).splitlines()[0][:160]}
    except FxtrbfError as error:
        return {"status": "refused", "detail": str(error).splitlines()[0][:160]}
    window = scenario.metric_window
    return {
        "status": "ok",
        "rmse": float(np.sqrt(np.mean(metrics.rmse(result, window) ** 2))),
        "reaching_time": float(np.max(metrics.reaching_time(result, band))),
        "chattering": float(np.sum(metrics.total_variation_rate(result, window))),
        "effort": float(np.sum(metrics.control_effort(result, window))),
        "saturated": metrics.time_saturated(result, window),
        "wall": time.perf_counter() - start,
    }


def run_arm(arm: str, duration: float | None) -> list[dict]:
    """Every row of one arm."""
    scenario_name, sensing, default_duration, layer, offset, band = ARMS[arm]
    base = load_scenario(scenario_name)
    specs, rows = [], []
    for surface, law in pairs():
        for compensator in COMPENSATORS:
            key = f"{surface}__{law}__{compensator}"
            specs.append(ControllerSpec(key, "sliding_mode", key,
                                        gains=composition(surface, law, compensator, layer)))
            rows.append({"arm": arm, "surface": surface, "reaching": law,
                         "compensator": compensator})
    if arm == "paper_arm":  # the scenario's own controllers, its gains
        for spec in base.controllers:
            if spec.name in ("fxtsmc", "fxtsmc_rbf"):
                specs.append(spec)
                rows.append({"arm": arm, "surface": "fixed_time", "reaching": "fixed_time",
                             "compensator": f"scenario's {spec.label}"})
    nominal = base.build_nominal()
    scenario = dataclasses.replace(base, controllers=tuple(specs), q_offset=(offset,) * nominal.n,
                                   duration=duration or default_duration, noise=None,
                                   sensing=sensing)
    reference = scenario.build_reference(nominal)
    for spec, row in zip(specs, rows):
        row.update(measure(scenario, nominal, reference, spec.name, band))
        print(f"{arm:9s} {row['surface']:20s} {row['reaching']:14s} {row['compensator']:24s} "
              + (f"rmse {row['rmse']:.3e}  tv {row['chattering']:.3g}  ({row['wall']:.1f} s)"
                 if row["status"] == "ok" else row["status"]), flush=True)
    return rows


def _number(x: float, digits: int = 3) -> str:
    return "inf" if math.isinf(x) else f"{x:.{digits}g}"


#: Chattering within this factor of another's counts as equal (on the paper's arm the smooth
#: feed-forward torque of the circle dominates the total variation of every composition).
EQUAL = 1.01


def findings(rows: list[dict]) -> list[str]:
    """Which composition wins on accuracy, on chattering, on both; and against the paper's."""
    lines = []
    for arm in dict.fromkeys(r["arm"] for r in rows):
        ok = [r for r in rows if r["arm"] == arm and r["status"] == "ok"
              and not r["compensator"].startswith("scenario")]
        if not ok:
            continue

        def name(r):
            return f"{r['surface']} + {r['reaching']} + {r['compensator']}"

        def numbers(r):
            return f"RMSE {r['rmse']:.3g} rad, chattering {r['chattering']:.3g} N m/s"

        best = min(ok, key=lambda r: r["rmse"])
        calm = min(ok, key=lambda r: r["chattering"])
        tied = [r for r in ok if r["chattering"] <= EQUAL * calm["chattering"]]
        both = min(ok, key=lambda r: r["rmse"] * r["chattering"])
        failed = [r for r in rows if r["arm"] == arm and r["status"] != "ok"]
        lines.append(f"**{arm}**: most accurate {name(best)} ({numbers(best)}). Least chattering "
                     f"{name(calm)} ({numbers(calm)})"
                     + (f"; {len(tied)} of {len(ok)} compositions are within 1 % of it, so "
                        "chattering does not separate them" if len(tied) > 3 else "")
                     + f". On both (the lowest RMSE x chattering): {name(both)} ({numbers(both)})."
                     + (f" {len(failed)} runs did not finish: "
                        + "; ".join(f"{name(r)} ({r['status']})" for r in failed) + "."
                        if failed else ""))
        for compensator in COMPENSATORS:
            paper = [r for r in ok if (r["surface"], r["reaching"]) == PAPER
                     and r["compensator"] == compensator]
            if not paper:
                continue
            p = paper[0]
            better = [r for r in ok if r["compensator"] == compensator and r is not p
                      and r["rmse"] < p["rmse"] and r["chattering"] <= EQUAL * p["chattering"]]
            lines.append(f"  - the paper's pair (fixed-time surface + law) with the {compensator} "
                         f"compensator: {numbers(p)}; "
                         + (f"{len(better)} pair{'s' if len(better) > 1 else ''} more accurate "
                            "at no more chattering (within 1 %): "
                            + "; ".join(f"{r['surface']} + {r['reaching']} ({r['rmse']:.3g} rad, "
                                        f"{r['chattering']:.3g} N m/s)"
                                        for r in sorted(better, key=lambda r: r["rmse"]))
                            if better else "no pair is more accurate at no more chattering") + ".")
    return lines


def report(rows: list[dict], wall: float, command: str) -> str:
    """The Markdown report."""
    out = ["# Compositions: every valid surface x reaching-law pair", "",
           f"Measured by `{command}` in {wall:.0f} s (one process). Settings: "
           "benchmarks/compositions.py's docstring and docs/compositions.md. Default gains of "
           "every part (not tuned per pair), `scaling = \"mass_matrix\"`.", ""]
    for arm in dict.fromkeys(r["arm"] for r in rows):
        _, sensing, duration, layer, offset, band = ARMS[arm]
        out += [f"## {arm}", "",
                f"Boundary layer {layer:g} for every law; initial offset {offset:g} rad; reaching "
                f"band {band:g}; "
                + ("realistic sensing (noise 1e-4 rad, low-pass differences)" if sensing
                   else "true state") + ".", "",
                "| surface | reaching law | compensator | RMSE [rad] | reaching time [s] | "
                "chattering [N m/s] | effort [N² m² s] | saturated [s] |",
                "|---|---|---|---|---|---|---|---|"]
        for r in (r for r in rows if r["arm"] == arm):
            head = f"| {r['surface']} | {r['reaching']} | {r['compensator']} |"
            if r["status"] != "ok":
                out.append(f"{head} {r['status']}: {r['detail']} | | | | |")
                continue
            out.append(f"{head} {r['rmse']:.3g} | {_number(r['reaching_time'])} | "
                       f"{r['chattering']:.3g} | {r['effort']:.3g} | {r['saturated']:.3g} |")
        out.append("")
    out += ["## Findings", "", *findings(rows), ""]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    """Run the grid and write the report."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arm", choices=tuple(ARMS), action="append",
                        help="an arm (repeatable; default: both)")
    parser.add_argument("--duration", type=float, default=None,
                        help="run length [s] (default: 25 on the paper's arm, 10 on UR5)")
    parser.add_argument("--out", type=Path, default=ROOT / "results")
    args = parser.parse_args(argv)
    start = time.perf_counter()
    rows = [row for arm in (args.arm or ARMS) for row in run_arm(arm, args.duration)]
    wall = time.perf_counter() - start
    command = "python benchmarks/compositions.py" + (
        " " + " ".join(argv if argv is not None else sys.argv[1:])).rstrip()
    args.out.mkdir(parents=True, exist_ok=True)
    text = report(rows, wall, command)
    (args.out / "compositions.md").write_text(text, encoding="utf-8")
    (args.out / "compositions.json").write_text(json.dumps(rows, indent=1), encoding="utf-8")
    print("\n".join(findings(rows)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
