"""Every fixed-base arm and every arm sub-chain of example-robot-data, with default gains.

    python examples/survey_arms.py                           # 5 s per run, prints the table
    python examples/survey_arms.py --markdown docs/arms_survey.md

Each arm carries an unknown payload of 25 % of the mass of its last three links (5 cm out of the
end effector) and tracks its default joint sinusoid at 1 kHz. An arm either tracks (RMSE of
FxTSMC-RBF in both modes, FxTSMC and CTC over t = 1..5 s; the largest commanded torque over the
effort limit) or is refused before simulating, with its reason.
"""

import argparse
import warnings
from pathlib import Path

import numpy as np

from fxtrbf import FxtrbfError, RobotModel, SimulationDiverged, default_sinusoid, metrics, simulate
from fxtrbf.control import build_controller
from fxtrbf.robot.perturb import payload_plant

#: (label, robot name, base link, tip link, RK4 substeps)
ARMS = [
    ("ur3", "ur3", None, None, 1), ("ur3_limited", "ur3_limited", None, None, 1),
    ("ur3_gripper", "ur3_gripper", None, None, 1), ("ur5", "ur5", None, None, 1),
    ("ur5_limited", "ur5_limited", None, None, 1), ("ur5_gripper", "ur5_gripper", None, None, 1),
    ("ur10", "ur10", None, None, 1), ("ur10_limited", "ur10_limited", None, None, 1),
    ("panda", "panda", None, None, 1), ("z1", "z1", None, None, 1),
    ("kinova", "kinova", None, None, 1), ("bravo7_no_ee", "bravo7_no_ee", None, None, 1),
    ("bravo7_gripper", "bravo7_gripper", None, None, 1),
    ("xarm7 (6 substeps)", "xarm7", None, None, 6), ("finger_edu", "finger_edu", None, None, 1),
    ("asr_twodof", "asr_twodof", None, None, 1),
    ("double_pendulum", "double_pendulum", None, None, 1),
    ("double_pendulum_continuous", "double_pendulum_continuous", None, None, 1),
    ("double_pendulum_simple", "double_pendulum_simple", None, None, 1),
    ("so100 arm", "so100", "base", "gripper", 1),
    ("so101 arm", "so101", "base_link", "gripper_link", 1),
    ("talos left arm", "talos", "torso_2_link", "arm_left_7_link", 1),
    ("talos right arm", "talos", "torso_2_link", "arm_right_7_link", 1),
    ("tiago arm (4 substeps)", "tiago", "torso_lift_link", "arm_7_link", 4),
    ("baxter left arm", "baxter", "torso", "left_wrist", 1),
    ("baxter right arm", "baxter", "torso", "right_wrist", 1),
    ("b1_z1 arm", "b1_z1", "base", "link06", 1),
    ("anymal_kinova arm", "anymal_kinova", "base", "j2s6s200_link_6", 1),
    ("talos (no chain)", "talos", None, None, 1), ("baxter (no chain)", "baxter", None, None, 1),
]
CONTROLLERS = (("fxtsmc_rbf", "residual"), ("fxtsmc_rbf", "paper"), ("fxtsmc", "residual"),
               ("ctc", "residual"))


def survey_one(name, base, tip, substeps, duration):
    """``(status, {controller: rmse or reason}, torque ratio)`` of one arm."""
    window = (1.0, duration)
    try:
        robot = RobotModel.load(name, base=base, tip=tip)
        reference = default_sinusoid(robot)
        reference.check_limits(robot, np.linspace(0.0, duration, 1001))
        plant, _ = payload_plant(robot, fraction=0.25)
    except FxtrbfError as error:
        return "refused", {"reason": str(error)}, None
    points = reference.tabulate(np.linspace(0.0, duration, 101))
    rmse, ratio = {}, 0.0
    for kind, mode in CONTROLLERS:
        label = kind if kind != "fxtsmc_rbf" else f"{kind} ({mode})"
        try:
            controller = build_controller(kind, robot, mode=mode, operating_points=points)
            result = simulate(plant, controller, reference, duration=duration, substeps=substeps,
                              record_end_effector=False)
            rmse[label] = float(np.sqrt(np.mean(metrics.rmse(result, window) ** 2)))
            if label == "fxtsmc_rbf (residual)":
                ratio = float(np.max(np.abs(result.tau_commanded) / robot.effort_limit))
        except SimulationDiverged:
            rmse[label] = "diverged"
        except FxtrbfError as error:
            rmse[label] = f"refused: {str(error)[:120]}"
    return "tracks", rmse, ratio


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--duration", type=float, default=5.0, help="simulated time per run [s]")
    parser.add_argument("--markdown", help="also write the table to this Markdown file")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    labels = [k if k != "fxtsmc_rbf" else f"{k} ({m})" for k, m in CONTROLLERS]
    lines = ["| arm | status | " + " | ".join(f"RMSE {label} [rad]" for label in labels)
             + " | FxTSMC-RBF (residual): max commanded torque / effort limit | note |",
             "|---|---|" + "---|" * len(labels) + "---|---|"]
    counts = {"tracks": 0, "refused": 0, "beats": 0}
    for label, name, base, tip, substeps in ARMS:
        status, values, ratio = survey_one(name, base, tip, substeps, args.duration)
        counts[status] += 1
        if status == "refused":
            lines.append(f"| {label} | refused | " + " | ".join("" for _ in labels)
                         + f" | | {values['reason'][:230]} |")
            continue
        cells = [f"{v:.3g}" if isinstance(v, float) else v for v in (values[k] for k in labels)]
        ours, fxtsmc = values["fxtsmc_rbf (residual)"], values["fxtsmc"]
        beats = isinstance(ours, float) and isinstance(fxtsmc, float) and ours < fxtsmc
        counts["beats"] += beats
        note = ("FxTSMC-RBF (residual) beats FxTSMC" if beats
                else "**FxTSMC-RBF (residual) does not beat FxTSMC**")
        lines.append(f"| {label} | tracks | " + " | ".join(cells) + f" | {ratio:.2f} | {note} |")
    summary = (f"{counts['tracks']} of {len(ARMS)} arms load and run, {counts['refused']} are refused "
               f"before simulating; FxTSMC-RBF (residual) beats FxTSMC on {counts['beats']} of the "
               f"{counts['tracks']}.")
    text = "\n".join(lines + ["", summary, "",
                              f"(command: python examples/survey_arms.py --duration {args.duration:g})"])
    print(text)
    if args.markdown:
        Path(args.markdown).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
