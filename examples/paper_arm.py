"""The paper's 2-DoF arm, Section 5.1: FxTSMC-RBF tracks the circle while link 2 gets heavier.

    python examples/paper_arm.py            # the full 25 s run
    python examples/paper_arm.py --duration 3
"""

import argparse

from fxtrbf import load_scenario, metrics

parser = argparse.ArgumentParser()
parser.add_argument("--duration", type=float, default=None, help="shorten the run [s]")
args = parser.parse_args()

scenario = load_scenario("section5")  # fxtrbf/app/scenarios/section5.toml: every choice documented
window = scenario.metric_window if args.duration is None else None
for name in ("fxtsmc_rbf", "fxtsmc", "smc"):
    result = scenario.run(name, duration=args.duration)
    rmse = metrics.rmse(result, window)
    print(f"{scenario.controller(name).label:<12} RMSE e1 = {rmse[0]:.3g} rad, e2 = {rmse[1]:.3g} rad, "
          f"simulated in {result.metadata['wall_time']:.2f} s")
