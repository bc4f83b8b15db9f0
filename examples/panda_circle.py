"""Panda tracks a 10 cm end-effector circle (inverse kinematics on the nominal model) with an
unknown 1 kg payload in its hand.

    python examples/panda_circle.py --duration 10
"""

import argparse

import numpy as np

from fxtrbf import FixedTimeSMCRBF, RobotModel, add_payload, metrics, simulate
from fxtrbf.sim.reference import CartesianCircle, joint_centre

parser = argparse.ArgumentParser()
parser.add_argument("--duration", type=float, default=10.0, help="simulated time [s]")
args = parser.parse_args()

robot = RobotModel.load("panda")
plant = add_payload(robot, "panda_hand_tcp", 1.0)
circle = CartesianCircle(robot, joint_centre(robot), radius=0.1, hold=1.0,
                         duration=max(args.duration - 2.0, 1.0))
result = simulate(plant, FixedTimeSMCRBF(robot), circle, duration=args.duration)
path_error = np.linalg.norm(result.ee - result.ee_reference, axis=1)
print(f"joint RMSE {np.sqrt(np.mean(metrics.rmse(result) ** 2)):.3g} rad; end-effector error "
      f"max {path_error.max() * 1e3:.3g} mm, final {path_error[-1] * 1e3:.3g} mm")
