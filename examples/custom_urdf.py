"""Your own arm from a URDF file: a small 3-DoF arm shipped in urdf/, with a 0.5 kg payload.

    python examples/custom_urdf.py --duration 8
"""

import argparse
from pathlib import Path

from fxtrbf import RobotModel
from fxtrbf.app.track import compare, metrics_table
from fxtrbf.robot.perturb import payload_plant
from fxtrbf.sim.reference import default_sinusoid

parser = argparse.ArgumentParser()
parser.add_argument("--duration", type=float, default=8.0, help="simulated time [s]")
args = parser.parse_args()

urdf = Path(__file__).resolve().parents[1] / "urdf" / "three_dof_arm.urdf"
robot = RobotModel.from_urdf(urdf, gravity=(0, 0, -9.81), ee_frame="tool")
plant, mass = payload_plant(robot, mass=0.5)
print(f"{robot}: payload {mass} kg on '{robot.ee_frame}'")
results = compare(robot, plant, default_sinusoid(robot), duration=args.duration)
print(metrics_table(results, window=(1.0, args.duration)))
