"""FxTSMC with the exact model: measured reaching and settling times against the bounds.

The paper's (51) and (44), the tight bounds over every start (``tight_bounds``) and the bound from
each start (``comparison_times``); docs/controllers/bounds.md derives them. The runs are the law's
own loop (saturation off); the last column is the torque it asks over the effort limit.

    python examples/measure_bounds.py
"""

import argparse
import warnings

import numpy as np

from fxtrbf import FixedTimeGains, RobotModel
from fxtrbf.app.bound import measure
from fxtrbf.control.bounds import (
    comparison_times,
    reaching_time_bound,
    settling_time_bound,
    tight_bounds,
)
from fxtrbf.sim.reference import joint_centre

parser = argparse.ArgumentParser()
parser.add_argument("--duration", type=float, default=10.0, help="longest simulated time per run [s]")
args = parser.parse_args()
warnings.simplefilter("ignore")

gains = FixedTimeGains()
print(f"default gains {gains}")
print("| robot | max abs(e0) [rad] | reach [s] | bound from e0 | tight | paper (51) | settle [s] "
      "| bound from e0 | tight | paper (44) | torque / limit |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for name in ("paper_arm", "ur5", "panda"):
    robot = RobotModel.load(name)
    q = joint_centre(robot)
    tight = tight_bounds(gains, robot.n)
    for seed, size in enumerate((0.02, 0.3, 1.0)):
        e0 = np.random.default_rng(seed).uniform(-size, size, robot.n)
        bound = comparison_times(gains, e0)
        reach, settle, peak = measure(robot, gains, q, e0, period=1e-3,
                                      duration=min(args.duration, 1.25 * bound.settle + 0.05))
        print(f"| {name} | {np.abs(e0).max():.3f} | {reach:.3f} | {bound.reach:.4f} | "
              f"{tight.reach:.4f} | {reaching_time_bound(gains, robot.n):.3f} | {settle:.3f} | "
              f"{bound.settle:.4f} | {tight.settle:.4f} | {settling_time_bound(gains, robot.n):.3f} | "
              f"{np.max(peak / robot.effort_limit):.2f} |")
print("(reach: first tick with ||s|| <= phi; settle: every |e_i| <= mu from then on; 1 ms ticks)")
