"""UR5 with an unknown 2 kg payload: FxTSMC-RBF against FxTSMC, SMC and computed torque.

    python examples/ur5_payload.py --duration 10
"""

import argparse

from fxtrbf import RobotModel, add_payload
from fxtrbf.app.track import compare, metrics_table
from fxtrbf.sim.reference import default_sinusoid

parser = argparse.ArgumentParser()
parser.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
args = parser.parse_args()

robot = RobotModel.load("ur5")                              # the nominal model
plant = add_payload(robot, "tool0", 2.0, com=(0, 0, 0.05))  # only the plant knows the payload
reference = default_sinusoid(robot)                         # inside the joint and speed limits
results = compare(robot, plant, reference, duration=args.duration)
print(metrics_table(results, window=(1.0, args.duration)))
