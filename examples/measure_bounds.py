"""FxTSMC with the exact model: measured reaching and settling times against the bounds (51), (44).

    python examples/measure_bounds.py
"""

import argparse
import warnings

import numpy as np

from fxtrbf import FixedTimeGains, FixedTimeSMC, QuinticMove, RobotModel, simulate
from fxtrbf.control.bounds import reaching_time_bound, settling_time_bound, sliding_time_bound

parser = argparse.ArgumentParser()
parser.add_argument("--duration", type=float, default=10.0, help="simulated time per run [s]")
args = parser.parse_args()
warnings.simplefilter("ignore")

gains = FixedTimeGains()
print(f"default gains {gains}")
print(f"bounds for n = 2: reaching (51) {reaching_time_bound(gains, 2):.3f} s, sliding (55) "
      f"{sliding_time_bound(gains, 2):.3f} s, settling (44) {settling_time_bound(gains, 2):.3f} s")
print("| robot | max abs(e0) [rad] | reach s ~ 0 [s] | bound (51) [s] | all abs(e) <= mu [s] "
      "| bound (44) [s] |")
print("|---|---|---|---|---|---|")
for name in ("paper_arm", "ur5", "panda"):
    robot = RobotModel.load(name)
    q = 0.5 * (robot.lower_position_limit + robot.upper_position_limit) * 0.5 + 0.1
    for seed, size in enumerate((0.02, 0.3, 1.0)):
        e0 = np.random.default_rng(seed).uniform(-size, size, robot.n)
        result = simulate(robot, FixedTimeSMC(robot, gains), QuinticMove(q, q, 0, 1),
                          duration=args.duration, q0=q + e0, check_limits=False)
        s_norm = np.linalg.norm(result.s, axis=1)
        reached = np.flatnonzero(s_norm <= gains.boundary_layer)
        t_reach = result.t[reached[0]] if len(reached) else np.inf
        outside = np.flatnonzero(np.any(np.abs(result.e) > gains.mu, axis=1))
        t_settle = result.t[outside[-1] + 1] if len(outside) else 0.0
        print(f"| {name} | {np.abs(e0).max():.3f} | {t_reach:.3f} | "
              f"{reaching_time_bound(gains, robot.n):.3f} | {t_settle:.3f} | "
              f"{settling_time_bound(gains, robot.n):.3f} |")
print("(reaching: first tick with ||s|| <= boundary layer; the bounds are in rad units)")
