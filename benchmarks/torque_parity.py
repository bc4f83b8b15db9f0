"""The presets' torques in this tree against another fxtrbf tree (issue 25: one sliding-mode path).

    git worktree add /tmp/before d4e812b
    python benchmarks/torque_parity.py --baseline /tmp/before/src

Runs the same 2 s simulations (compiled and Python loop) and 30 direct ticks of nine preset
configurations (FxTSMC, FxTSMC-RBF in both modes, SMC; several scalings, smoothing and leakage)
on the paper's arm and UR5 with perturbed plants, in a fresh process per tree (``PYTHONPATH``),
and prints the largest difference per quantity: 0 means bit-identical.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

RECORD = """
import sys, warnings
import numpy as np
warnings.simplefilter("ignore")
from fxtrbf import (FixedTimeGains, FixedTimeSMC, FixedTimeSMCRBF, RBFParameters,
                    SlidingModeControl, SMCGains, RobotModel, simulate)
from fxtrbf.robot.perturb import add_payload, scale_link_mass
from fxtrbf.sim.reference import default_sinusoid

arm, ur5 = RobotModel.paper_arm(), RobotModel.load("ur5")
plants = {"paper_arm": scale_link_mass(arm, "link2", 1.3), "ur5": add_payload(ur5, "tool0", 2.0)}
cases = {
    "fxtsmc": lambda m: FixedTimeSMC(m),
    "fxtsmc_add": lambda m: FixedTimeSMC(m, FixedTimeGains(boundary_layer=0.05, smoothing="add")),
    "fxtsmc_inertia": lambda m: FixedTimeSMC(m, FixedTimeGains(scaling="inertia")),
    "fxtsmc_none": lambda m: FixedTimeSMC(m, FixedTimeGains(scaling="none", k1=5, k2=5, k3=1)),
    "rbf": lambda m: FixedTimeSMCRBF(m),
    "rbf_sigma": lambda m: FixedTimeSMCRBF(m, rbf=RBFParameters(leakage="sigma", sigma=0.1)),
    "rbf_paper": lambda m: FixedTimeSMCRBF(m, mode="paper"),
    "smc": lambda m: SlidingModeControl(m),
    "smc_inertia": lambda m: SlidingModeControl(m, SMCGains(scaling="inertia")),
}
data = {}
for robot, nominal in (("paper_arm", arm), ("ur5", ur5)):
    for name, make in cases.items():
        for loop in ("compiled", "python"):
            r = simulate(plants[robot], make(nominal), default_sinusoid(nominal), duration=2.0,
                         loop=loop)
            key = f"{robot}/{name}/{loop}"
            data[key + "/tau"], data[key + "/q"], data[key + "/weight_norm"] = r.tau, r.q, r.weight_norm
        controller, rng = make(nominal), np.random.default_rng(1)
        data[f"{robot}/{name}/ticks/tau"] = np.array(
            [controller.step(k * 1e-3, *[rng.normal(size=nominal.n) for _ in range(5)]).commanded
             for k in range(30)])
np.savez(sys.argv[1], **data)
"""


def record(source: str | None, path: Path) -> None:
    environment = dict(os.environ)
    if source:
        environment["PYTHONPATH"] = source
    subprocess.run([sys.executable, "-c", RECORD, str(path)], check=True, env=environment)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", required=True, help="the other tree's src folder")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as scratch:
        before, after = Path(scratch) / "before.npz", Path(scratch) / "after.npz"
        record(args.baseline, before)
        record(None, after)
        a, b = np.load(before), np.load(after)
        worst: dict[str, tuple[float, str]] = {}
        for key in a.files:
            what = "/".join(key.split("/")[2:])  # e.g. compiled/tau, ticks/tau
            difference = float(np.max(np.abs(a[key] - b[key])))
            if difference >= worst.get(what, (-1.0, ""))[0]:
                worst[what] = (difference, key)
    print("| quantity | largest difference | where |\n|---|---|---|")
    for what, (difference, key) in sorted(worst.items()):
        print(f"| {what} | {difference:.2e} | {key} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
