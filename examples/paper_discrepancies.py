"""Where the paper's own equations disagree, measured at seeded random states of the 2-DoF arm.

    python examples/paper_discrepancies.py
"""

import argparse

import numpy as np

from fxtrbf import RobotModel
from fxtrbf.robot import closed_form
from fxtrbf.robot.paper_arm import TwoLinkParameters

parser = argparse.ArgumentParser()
parser.add_argument("--duration", type=float, default=None, help="unused (uniform CLI for CI)")
parser.add_argument("--states", type=int, default=1000)
args = parser.parse_args()

p = TwoLinkParameters()
rigid, printed = RobotModel.paper_arm(convention="rigid"), RobotModel.paper_arm(convention="paper")
rng = np.random.default_rng(0)
worst = {"rigid vs closed form": 0.0, "paper convention vs (10)-(12)": 0.0,
         "(10) vs rigid M [kg m^2]": 0.0, "(5) vs (11) [N m]": 0.0, "(11) entries vs Pinocchio C": 0.0}
relative = 0.0
for _ in range(args.states):
    q, v = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-2, 2, 2)
    a = rng.uniform(-5, 5, 2)
    for robot, conv, key in ((rigid, "rigid", "rigid vs closed form"),
                             (printed, "paper", "paper convention vs (10)-(12)")):
        err = max(np.abs(robot.mass(q) - closed_form.mass_matrix(p, q, conv)).max(),
                  np.abs(robot.gravity(q) - closed_form.gravity(p, q)).max(),
                  np.abs(robot.bias(q, v) - robot.gravity(q) - closed_form.coriolis_force(p, q, v)).max())
        worst[key] = max(worst[key], err)
    delta = rigid.mass(q) - printed.mass(q)
    worst["(10) vs rigid M [kg m^2]"] = max(worst["(10) vs rigid M [kg m^2]"], np.abs(delta).max())
    relative = max(relative, delta[0, 0] / printed.mass(q)[0, 0])
    right = printed.inverse_dynamics(q, v, a)
    worst["(5) vs (11) [N m]"] = max(worst["(5) vs (11) [N m]"],
                                     np.abs(right - closed_form.torque_eq5_6(p, q, v, a)).max())
    c11 = closed_form.coriolis_matrix_paper(p, q, v) - np.diag(printed.friction)
    worst["(11) entries vs Pinocchio C"] = max(worst["(11) entries vs Pinocchio C"],
                                               np.abs(c11 - printed.coriolis(q, v)).max())
print(f"over {args.states} seeded states, |q| <= pi rad, |qd| <= 2 rad/s, |qdd| <= 5 rad/s^2:")
for key, value in worst.items():
    print(f"  max |{key}| = {value:.3g}")
print(f"  (10) misses I2 = {p.i2} kg m^2 in M11 and M12: up to {100 * relative:.1f} % of M11")
