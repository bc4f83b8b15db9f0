"""On a robot: the FR3 through libfranka's protocol (franky-sim), in MuJoCo, and on fxtrbf's plant.

    python benchmarks/hardware.py                 # everything (~4 minutes)
    python benchmarks/hardware.py --long 0        # without the 60 s run

Measures what docs/hardware.md reports, in one run:

1. **franky-sim** (a MuJoCo FR3 speaking libfranka's protocol, its own process on 127.0.0.1):
   ``drive`` with FxTSMC-RBF, FxTSMC and CTC at default gains on the FR3 URDF's
   ``default_sinusoid``, 10 s at 1 kHz: RMSE over t = 1..10 s, torque-rate limited ticks, the
   ticks' computation time (p50, p99.9, max), missed ticks; then one ``--long`` s run of
   FxTSMC-RBF for the missed ticks and the timing over a minute.
2. **The sim-to-sim gap**: the same controllers and nominal model in ``simulate`` on fxtrbf's own
   plant (the nominal model itself: URDF + hand + drive train) and on the MuJoCo plant of the
   same MJCF, beside franky-sim; and each with a nominal model that lacks the drive train
   (the URDF alone, what a user starts from).
3. **Each safety path**: every fault of tests/test_drive.py injected on the MuJoCo FR3 behind
   the robot interface (adding gravity like a Franka): the stop it causes, and how many ticks
   until the arm was held.

Writes ``hardware.json`` and ``hardware.md`` into ``--out`` (default benchmarks/results).
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from fxtrbf import metrics, simulate
from fxtrbf.control import build_controller
from fxtrbf.hardware.drive import drive
from fxtrbf.hardware.franka import FrankaRobot, fr3_model
from fxtrbf.hardware.franky_sim import FrankySim
from fxtrbf.hardware.interface import Command, RobotState
from fxtrbf.hardware.simulated import SimulatedRobot
from fxtrbf.sim.mujoco_plant import MujocoPlant, franky_sim_fr3
from fxtrbf.sim.reference import default_sinusoid

CONTROLLERS = ("fxtsmc_rbf", "fxtsmc", "ctc")
DURATION, WINDOW = 10.0, (1.0, 10.0)


def rmse(result, window=WINDOW) -> float:
    """RMSE over all joints in the window [rad]."""
    return float(np.sqrt(np.mean(metrics.rmse(result, window=window) ** 2)))


def fr3_urdf() -> str:
    import franky_sim

    return (Path(franky_sim.__file__).parent / "assets" / "fr3_clean.urdf").read_text()


def drive_on_franky_sim(kinds, duration, drive_train) -> dict:
    """Each controller through the protocol; one franky-sim for all (it keeps its physics)."""
    rows = {}
    with FrankySim() as sim:
        for kind in kinds:
            robot = FrankaRobot(sim.host, drive_train=drive_train)
            try:
                model = robot.model
                reference = default_sinusoid(model)
                samples = reference.tabulate(np.linspace(0.0, duration, 101))
                controller = build_controller(kind, model, operating_points=samples)
                result = drive(robot, controller, reference, duration=duration)
            finally:
                robot.close()
                del robot
            safety = result.metadata["safety"]
            window = (1.0, duration)
            rows[kind] = {
                "rmse": rmse(result, window),
                "max_error": float(metrics.max_error(result, window).max()),
                "rate_limited_ticks": safety["rate_limited_ticks"],
                "clipped_ticks": safety["clipped_ticks"],
                "missed_ticks": safety["missed_ticks"],
                "late_ticks": safety["late_ticks"],
                "events": [e["kind"] for e in safety["events"]],
                "timing_us": result.metadata["timing"],
                "ticks": len(result.t),
                "wall_s": result.metadata["wall_time"],
            }
            print(f"franky-sim {kind:11s} drive_train={drive_train is None}: "
                  f"RMSE {rows[kind]['rmse']:.3g} rad, timing {rows[kind]['timing_us']}", flush=True)
    return rows


def simulate_plants(nominal, nominal_without) -> dict:
    """Each controller on fxtrbf's own plant and on the MuJoCo plant (with and without the train)."""
    reference = default_sinusoid(nominal)
    samples = reference.tabulate(np.linspace(0.0, DURATION, 101))
    mujoco = MujocoPlant.from_mjcf(franky_sim_fr3(), nominal)
    rows: dict = {}
    for label, model in (("with drive train", nominal), ("URDF alone", nominal_without)):
        for kind in CONTROLLERS:
            for plant_name, plant in (("fxtrbf", nominal), ("mujoco", mujoco)):
                controller = build_controller(kind, model, operating_points=samples)
                result = simulate(plant, controller, reference, duration=DURATION)
                rows.setdefault(label, {}).setdefault(kind, {})[plant_name] = rmse(result)
        print(f"simulate ({label}): {rows[label]}", flush=True)
    return rows


class Faulty(SimulatedRobot):
    """The MuJoCo FR3 behind the robot interface, with one fault at tick ``at``."""

    def __init__(self, plant, fault: str, at: int, **options) -> None:
        super().__init__(plant, **options)
        self.fault, self.at = fault, at

    def state(self) -> RobotState:
        state = super().state()
        if self.fault == "NaN measurement" and self.ticks == self.at:
            return RobotState(state.time, state.q, np.full(7, np.nan))
        return state

    def apply(self, command: Command) -> None:
        if self.fault == "late tick (robot clock jumps 50 ms)" and self.ticks == self.at:
            self.time += 0.05
        if self.fault == "connection dropped" and self.ticks == self.at:
            from fxtrbf.errors import RobotConnectionLost

            raise RobotConnectionLost("dropped (injected)")
        super().apply(command)


def safety_paths(nominal) -> list[dict]:
    """Each injected fault on the MuJoCo FR3 (adding gravity): the stop and its ticks."""
    from fxtrbf import FixedTimeSMCRBF
    from fxtrbf.hardware.safety import SafetySettings
    from fxtrbf.sim.reference import QuinticMove

    class Failing(FixedTimeSMCRBF):
        def __init__(self, model, fault, at):
            super().__init__(model)
            self.fault, self.at, self.calls = fault, at, 0

        def step(self, t, q, v, q_d, qd_d, qdd_d):
            self.calls += 1
            if self.calls > self.at:
                if self.fault == "NaN estimate (controller)":
                    v = np.full(len(v), np.nan)
                elif self.fault == "raising controller":
                    raise RuntimeError("injected")
                elif self.fault == "slow ticks (3 ms each)":
                    time.sleep(0.003)
            return super().step(t, q, v, q_d, qd_d, qdd_d)

    plant = MujocoPlant.from_mjcf(franky_sim_fr3(), nominal)
    reference = default_sinusoid(nominal)
    q0 = reference.sample(0.0)[0]
    limits = SimulatedRobot.limits_of(plant, nominal, torque_rate=1000.0)
    rows = []
    faults = ["NaN measurement", "late tick (robot clock jumps 50 ms)", "connection dropped",
              "NaN estimate (controller)", "raising controller", "slow ticks (3 ms each)",
              "joint at its limit", "stop asked (Ctrl-C)"]
    for fault in faults:
        at = 2000
        robot_fault = fault if fault in ("NaN measurement", "late tick (robot clock jumps 50 ms)",
                                         "connection dropped") else None
        controller = Failing(nominal, fault, at) if "controller" in fault or "slow" in fault \
            else FixedTimeSMCRBF(nominal)
        reference_used, start, check = reference, q0, True
        stop_requested = None
        if fault == "joint at its limit":
            upper = limits.upper[0]
            start = q0.copy()
            start[0] = upper - 0.4
            goal = start.copy()
            goal[0] = upper + 0.3
            reference_used, check = QuinticMove(list(start), list(goal), 0.0, 2.0), False
        if fault == "stop asked (Ctrl-C)":
            count = {"n": 0}

            def stop_requested(count=count):
                count["n"] += 1
                return count["n"] > at

        robot = (Faulty(plant, robot_fault, at, q0=start, adds_gravity=True, limits=limits)
                 if robot_fault else
                 SimulatedRobot(plant, q0=start, adds_gravity=True, limits=limits))
        result = drive(robot, controller, reference_used, duration=4.0, check_limits=check,
                       stop_requested=stop_requested,
                       safety=SafetySettings(max_late_ticks=5))
        safety = result.metadata["safety"]
        event = safety["events"][0] if safety["events"] else {}
        held = None if safety["hold_tick"] is None else safety["hold_tick"] - safety["stop_tick"]
        done = None if safety["done_tick"] is None else safety["done_tick"] - safety["stop_tick"]
        rows.append({"fault": fault, "event": event.get("kind"), "tick": event.get("tick"),
                     "held_after_ticks": held, "handed_back_after_ticks": done,
                     "speed_at_end": float(np.abs(result.v[-1]).max()),
                     "q1_max_minus_limit": float(result.q[:, 0].max() - limits.upper[0])})
        print(f"safety: {rows[-1]}", flush=True)
    return rows


def report(data: dict) -> str:
    """The Markdown of docs/hardware.md's tables."""
    lines = [f"# On a robot: measured {data['date']}", "",
             f"Machine: {data['machine']}. `python -c pass`: {data['python_startup_ms']:.0f} ms.",
             "", "## 1. franky-sim through libfranka's protocol (10 s, 1 kHz, default gains)", "",
             "| controller | RMSE t=1..10 s [rad] | max abs(e) [rad] | rate-limited ticks | "
             "missed ticks | tick p50 / p99.9 / max [us] | events |",
             "|---|---|---|---|---|---|---|"]
    for kind, row in data["franky_sim"].items():
        timing = row["timing_us"]
        lines.append(f"| {kind} | {row['rmse']:.3g} | {row['max_error']:.3g} | "
                     f"{row['rate_limited_ticks']} | {row['missed_ticks']} | "
                     f"{timing['p50_us']:.0f} / {timing['p999_us']:.0f} / {timing['max_us']:.0f} | "
                     f"{', '.join(row['events'])} |")
    fx = data["franky_sim"]
    lines += ["", f"FxTSMC-RBF / FxTSMC: {fx['fxtsmc_rbf']['rmse'] / fx['fxtsmc']['rmse']:.3f}; "
                  f"FxTSMC-RBF / CTC: {fx['fxtsmc_rbf']['rmse'] / fx['ctc']['rmse']:.3f}."]
    if data.get("long"):
        row = data["long"]
        timing = row["timing_us"]
        lines += ["", f"A {data['long_duration']:g} s run of FxTSMC-RBF: RMSE {row['rmse']:.3g} rad, "
                      f"missed ticks {row['missed_ticks']}, late ticks {row['late_ticks']}, "
                      f"tick p50 / p99 / p99.9 / max {timing['p50_us']:.0f} / {timing['p99_us']:.0f} / "
                      f"{timing['p999_us']:.0f} / {timing['max_us']:.0f} us over {timing['ticks']} ticks."]
    lines += ["", "## 2. The same controllers on three plants (RMSE t = 1..10 s [rad])", "",
              "| nominal model | controller | fxtrbf's plant | MuJoCo | franky-sim |",
              "|---|---|---|---|---|"]
    for label, per_kind in data["simulate"].items():
        protocol = data["franky_sim"] if label == "with drive train" else data["franky_sim_urdf"]
        for kind, plants in per_kind.items():
            over = protocol.get(kind, {}).get("rmse")
            lines.append(f"| {label} | {kind} | {plants['fxtrbf']:.3g} | {plants['mujoco']:.3g} | "
                         + (f"{over:.3g}" if over is not None else "—") + " |")
    lines += ["", "## 3. Each safety path (MuJoCo FR3 behind the robot interface, fault at tick 2000)",
              "", "| fault | stop | at tick | ticks until held | ticks until handed back | "
              "speed at the end [rad/s] |", "|---|---|---|---|---|---|"]
    for row in data["safety"]:
        lines.append(f"| {row['fault']} | {row['event']} | {row['tick']} | "
                     f"{row['held_after_ticks']} | {row['handed_back_after_ticks']} | "
                     f"{row['speed_at_end']:.2g} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(Path(__file__).parent / "results"))
    parser.add_argument("--long", type=float, default=60.0,
                        help="seconds of the long FxTSMC-RBF run (0: none)")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    started = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], check=True)  # the machine's state, for the record
    startup = time.perf_counter() - started
    urdf = fr3_urdf()
    nominal = fr3_model(urdf)
    without = fr3_model(urdf, drive_train={})
    data: dict = {"date": time.strftime("%Y-%m-%d %H:%M"), "python_startup_ms": startup * 1e3,
                  "machine": f"{os.cpu_count()} cores, load {os.getloadavg()[0]:.2f}"}
    data["franky_sim"] = drive_on_franky_sim(CONTROLLERS, DURATION, None)
    data["franky_sim_urdf"] = drive_on_franky_sim(("fxtsmc_rbf",), DURATION, {})
    if args.long > 0:
        data["long_duration"] = args.long
        data["long"] = drive_on_franky_sim(("fxtsmc_rbf",), args.long, None)["fxtsmc_rbf"]
    data["simulate"] = simulate_plants(nominal, without)
    data["safety"] = safety_paths(nominal)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "hardware.json").write_text(json.dumps(data, indent=2) + "\n")
    text = report(data)
    (out / "hardware.md").write_text(text)
    print(text)
    print(f"({time.perf_counter() - started:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
