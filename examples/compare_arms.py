"""The measured table of docs/arms.md: FxTSMC-RBF against FxTSMC, SMC and CTC on several arms of
example-robot-data, each carrying an unknown payload of 25 % of its last three links' mass, with
default gains at 1 kHz; then the model-free paper mode on UR5.

    python examples/compare_arms.py                # 10 s per run, writes nothing
    python examples/compare_arms.py --markdown docs/arms_table.md
"""

import argparse
import warnings
from pathlib import Path

import numpy as np

from fxtrbf import InvalidParameter, RBFParameters, RobotModel, SimulationDiverged, simulate
from fxtrbf.app.track import compare, metrics_table
from fxtrbf.control import FixedTimeGains, FixedTimeSMCRBF
from fxtrbf.robot.perturb import payload_plant
from fxtrbf.sim.reference import default_sinusoid

parser = argparse.ArgumentParser()
parser.add_argument("--duration", type=float, default=10.0, help="simulated time per run [s]")
parser.add_argument("--markdown", help="also write the tables to this Markdown file")
args = parser.parse_args()
warnings.simplefilter("ignore")
window = (min(1.0, args.duration / 2), args.duration)
lines = []

for name in ("paper_arm", "ur5", "panda", "z1"):
    robot = RobotModel.load(name)
    plant, mass = payload_plant(robot, fraction=0.25)
    results = compare(robot, plant, default_sinusoid(robot), duration=args.duration)
    lines += [f"#### {name} ({robot.n} joints), payload {mass:.2f} kg on {robot.ee_frame}", "",
              metrics_table(results, window), ""]

# The model-free paper mode on a 6-DoF arm: with defaults, and with what it needs.
robot = RobotModel.load("ur5")
plant, mass = payload_plant(robot, fraction=0.25)
reference = default_sinusoid(robot)
tight = FixedTimeGains(scaling="inertia", boundary_layer=0.05)
strong = FixedTimeGains(scaling="inertia", boundary_layer=0.05, k1=40.0, k2=40.0, k3=4.0)
fast = RBFParameters(adaptation_gain=20000.0)
variants = {
    "defaults (inertia scale, phi = 1, F_W = 400, 7 nodes of width 1)": lambda: FixedTimeSMCRBF(
        robot, mode="paper"),
    "phi = 0.05, F_W = 20000": lambda: FixedTimeSMCRBF(robot, tight, fast, mode="paper"),
    "phi = 0.05, F_W = 20000, gains x2": lambda: FixedTimeSMCRBF(robot, strong, fast, mode="paper"),
    "phi = 0.05, F_W = 20000, gains x2, 15 nodes of width 2": lambda: FixedTimeSMCRBF(
        robot, strong, RBFParameters(adaptation_gain=20000.0, nodes=15, width=2.0), mode="paper"),
}
lines += [f"#### UR5, model-free paper mode, payload {mass:.2f} kg", "",
          "| variant | RMSE [rad] | max abs(e) [rad] | note |", "|---|---|---|---|"]
for label, make in variants.items():
    note = ""
    try:
        result = simulate(plant, make(), reference, duration=args.duration)
    except InvalidParameter as error:
        lines.append(f"| {label} | | | refused: {error} |")
        continue
    except SimulationDiverged as error:
        result, note = error.result, "diverged"
    e = result.e[result.t >= window[0]] if len(result) > window[0] / result.dt else result.e
    lines.append(f"| {label} | {np.sqrt(np.mean(e ** 2)):.3g} | {np.abs(e).max():.3g} | {note} |")
lines.append("")
text = "\n".join(lines)
print(text)
print(f"(errors in rad over t = {window[0]:g}..{window[1]:g} s; command: python "
      f"examples/compare_arms.py --duration {args.duration:g})")
if args.markdown:
    Path(args.markdown).write_text(text + "\n")
