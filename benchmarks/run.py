"""Speed of fxtrbf: controller steps, compiled and Python closed loops against their floor, reproduce.

    python benchmarks/run.py                 # everything (about three minutes)
    python benchmarks/run.py --quick         # fewer repeats
    python benchmarks/run.py --out benchmarks/results

Prints a Markdown table and writes ``results.json`` and ``results.md`` into ``--out``. Every
figure is a median over repeated measurements after a warm-up, measured in this one process
(except ``fxtrbf reproduce``, timed as a command), so ratios compare like with like. Peak memory
is the Python heap peak (tracemalloc, numpy arrays included) of one measured call, or the peak
resident size of the ``fxtrbf reproduce`` process.
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np
import pinocchio as pin

from fxtrbf import (
    ComputedTorque,
    FixedTimeSMC,
    FixedTimeSMCRBF,
    RBFParameters,
    RobotModel,
    SlidingModeControl,
    add_payload,
    load_scenario,
    simulate,
)
from fxtrbf.app.paper_tables import PAPER_WALL_TIME, printed_kind
from fxtrbf.sim.kernels import warm_up
from fxtrbf.sim.reference import default_sinusoid, joint_centre

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.numpy_laws import NumpyFixedTime  # noqa: E402  (the laws restated in numpy)

COMMAND = "python benchmarks/run.py"


def median_time(call, number: int, repeat: int) -> float:
    """Median over ``repeat`` batches of the time of one call [s]."""
    return interleaved({"call": call}, number, repeat)["call"]


def interleaved(calls: dict, number: int, repeat: int) -> dict:
    """Median time of one call [s] for each of ``calls``, measured in alternating batches.

    Each round times one batch of every call in turn, so that a slow spell of this shared
    machine hits all of them alike and their ratios stay meaningful.
    """
    for call in calls.values():
        call()
    samples: dict = {name: [] for name in calls}
    for _ in range(repeat):
        for name, call in calls.items():
            start = time.perf_counter()
            for _ in range(number):
                call()
            samples[name].append((time.perf_counter() - start) / number)
    return {name: statistics.median(values) for name, values in samples.items()}


def peak_python_memory(call) -> float:
    """Peak Python heap during one call [MB]."""
    tracemalloc.start()
    call()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak / 1e6


def controller_steps(repeat: int) -> list[dict]:
    rows = []
    for name in ("paper_arm", "ur5", "panda"):
        robot = RobotModel.load(name)
        model = robot.pinocchio_model
        data = model.createData()
        rng = np.random.default_rng(0)
        q_d = joint_centre(robot)
        qd_d, qdd_d = rng.normal(0, 0.3, robot.n), rng.normal(0, 1.0, robot.n)
        q, v = q_d + rng.normal(0, 0.01, robot.n), qd_d + rng.normal(0, 0.05, robot.n)
        controllers = {
            "FxTSMC-RBF (residual)": FixedTimeSMCRBF(robot),
            "FxTSMC-RBF (paper)": FixedTimeSMCRBF(robot, mode="paper"),
            "FxTSMC": FixedTimeSMC(robot),
            "SMC": SlidingModeControl(robot),
            "CTC": ComputedTorque(robot),
            "FxTSMC-RBF (residual), numpy (tests/numpy_laws.py)": NumpyFixedTime(robot, rbf=RBFParameters()),
        }

        def floor_call():
            pin.crba(model, data, q)
            pin.nonLinearEffects(model, data, q, v)

        calls = {"floor": floor_call}
        for label, controller in controllers.items():
            clock = itertools.count()  # every tick 1 ms after the last: the adaptation advances
            calls[label] = (lambda c, k: lambda: c.step(next(k) * 1e-3, q, v, q_d, qd_d, qdd_d))(
                controller, clock)
            calls[label + " checked"] = (lambda c, k: lambda: c(next(k) * 1e-3, q, v, q_d, qd_d,
                                                                qdd_d))(controller, clock)
        times = interleaved(calls, 5000, repeat)
        for label in controllers:
            step = calls[label]
            rows.append({"robot": name, "controller": label, "step_us": times[label] * 1e6,
                         "checked_call_us": times[label + " checked"] * 1e6,
                         "floor_us": times["floor"] * 1e6,
                         "ratio": times[label] / times["floor"],
                         "peak_mb": peak_python_memory(step)})
    return rows


def bare_floor(robot: RobotModel, ticks: int) -> float:
    """The floor of any Python-loop design [s]: ``ticks`` x (Pinocchio's ABA x4 + RNEA), nothing else.

    Four ABA calls are one RK4 step of the plant, the RNEA call is a model-based control law;
    the states are fixed, so this is the cost of the calls and of the loop around them.
    """
    model = robot.pinocchio_model
    data = model.createData()
    q, v, tau = robot.neutral(), np.zeros(robot.n), np.zeros(robot.n)
    aba, rnea = pin.aba, pin.rnea
    start = time.perf_counter()
    for _ in range(ticks):
        aba(model, data, q, v, tau)
        aba(model, data, q, v, tau)
        aba(model, data, q, v, tau)
        aba(model, data, q, v, tau)
        rnea(model, data, q, v, tau)
    return time.perf_counter() - start


def section51_runs(repeat: int) -> list[dict]:
    """The compiled loop, the Python loop and the bare floor, in alternating batches."""
    scenario = load_scenario("section5")
    robot = scenario.build_nominal()
    ticks = round(scenario.duration / scenario.dt)
    rows = []
    loops: dict = {}

    def runner(name, loop):
        def run():
            loops.setdefault((name, loop), []).append(
                scenario.run(name, loop=loop).metadata["wall_time"])
        return run

    calls = {"floor": lambda: bare_floor(robot, ticks)}
    for spec in scenario.controllers:
        scenario.run(spec.name, duration=1.0)  # warm-up
        for loop in ("compiled", "python"):
            calls[(spec.name, loop)] = runner(spec.name, loop)
    times = interleaved(calls, 1, repeat)
    for spec in scenario.controllers:
        paper = PAPER_WALL_TIME.get(printed_kind(spec.kind, spec.mode) or "")
        compiled, python = times[(spec.name, "compiled")], times[(spec.name, "python")]
        rows.append({"controller": spec.label, "run_s": compiled,
                     "loop_s": statistics.median(loops[(spec.name, "compiled")]),
                     "python_run_s": python,
                     "python_loop_s": statistics.median(loops[(spec.name, "python")]),
                     "floor_s": times["floor"], "of_floor": compiled / times["floor"],
                     "paper_s": paper, "speedup": paper / compiled if paper else None,
                     "peak_mb": peak_python_memory(lambda: scenario.run(spec.name))})
    return rows


def one_second(repeat: int) -> list[dict]:
    """One simulated second at 1 kHz with FxTSMC-RBF on 2, 6 and 7 joints: compiled, Python, floor."""
    rows = []
    for name in ("paper_arm", "ur5", "panda"):
        robot = RobotModel.load(name)
        reference = default_sinusoid(robot)
        plant = add_payload(robot, robot.ee_frame, 1.0)
        calls = {"floor": lambda: bare_floor(robot, 1000)}
        for loop in ("compiled", "python"):
            calls[loop] = (lambda loop: lambda: simulate(plant, FixedTimeSMCRBF(robot), reference,
                                                         duration=1.0, loop=loop))(loop)
        times = interleaved(calls, 1, repeat)
        loop_wall = statistics.median(
            simulate(plant, FixedTimeSMCRBF(robot), reference, duration=1.0).metadata["wall_time"]
            for _ in range(repeat))
        rows.append({"robot": name, "joints": robot.n, "compiled_s": times["compiled"],
                     "compiled_loop_us_per_tick": loop_wall * 1e3,
                     "python_s": times["python"], "floor_s": times["floor"],
                     "speedup": times["python"] / times["compiled"],
                     "peak_mb": peak_python_memory(calls["compiled"])})
    return rows


def cold_start() -> dict:
    """Seconds to compile every kernel in a fresh process with an empty numba cache, then cached."""
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for key in ("cold_s", "cached_s"):
            start = time.perf_counter()
            subprocess.run([sys.executable, "-c", "import fxtrbf.sim.kernels as k; k.warm_up()"],
                           check=True, env=env)
            out[key] = time.perf_counter() - start
    return out


def reproduce_command(repeat: int) -> dict:
    samples, peaks = [], []
    exe = shutil.which("fxtrbf") or f"{sys.executable} -m fxtrbf.app.cli"
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as folder:
            start = time.perf_counter()
            process = subprocess.Popen([*exe.split(), "reproduce", "--out", f"{folder}/r", "--quiet"],
                                       stdout=subprocess.DEVNULL)
            _, status, usage = os.wait4(process.pid, 0)
            samples.append(time.perf_counter() - start)
            peaks.append(usage.ru_maxrss / 1e3)
            if status != 0:
                raise RuntimeError("fxtrbf reproduce failed")
    return {"command": "fxtrbf reproduce", "wall_s": statistics.median(samples),
            "peak_rss_mb": max(peaks), "runs": 44}


def import_times(repeat: int) -> dict:
    """Wall time of ``import fxtrbf`` and of building the first controller, in fresh processes [s].

    The kernels are in numba's cache (the warm-up of this script put them there), as after the
    first run on a machine.
    """
    probes = {
        "import_fxtrbf_s": "import fxtrbf",
        "first_controller_s": "import fxtrbf; r = fxtrbf.RobotModel.load('paper_arm'); "
                              "c = fxtrbf.FixedTimeSMCRBF(r); c(0.0, [0.1, 0.2], [0, 0], [0.1, 0.2], "
                              "[0, 0], [0, 0])",
        "python_s": "pass",
    }
    out = {}
    for name, code in probes.items():
        samples = []
        for _ in range(repeat):
            start = time.perf_counter()
            subprocess.run([sys.executable, "-c", code], check=True)
            samples.append(time.perf_counter() - start)
        out[name] = statistics.median(samples)
    return out


def markdown(results: dict) -> str:
    lines = [f"Measured with `{COMMAND}` on {results['machine']} ({results['date']}). "
             "Medians; ratios within this one run.", ""]
    lines += ["### One control step (Pinocchio calls included)", "",
              "| robot | controller | step [us] | checked call [us] | crba+nonLinearEffects [us] "
              "| ratio to floor | peak heap [MB] |", "|---|---|---|---|---|---|---|"]
    for row in results["steps"]:
        lines.append(f"| {row['robot']} | {row['controller']} | {row['step_us']:.2f} | "
                     f"{row['checked_call_us']:.2f} | {row['floor_us']:.2f} | {row['ratio']:.1f}x | "
                     f"{row['peak_mb']:.3f} |")
    lines += ["", "### One 25 s Section 5.1 run at 1 kHz (RK4, scenario section5)", "",
              "Compiled: the compiled closed loop (`simulate`'s default); Python: the same run "
              "with `loop=\"python\"`; floor: a bare Python loop of 25 000 x (Pinocchio ABA x4 + "
              "RNEA), the least any Python-loop design costs. \"Run\" is the whole call "
              "(reference, period checks, end-effector paths), \"loop\" the ticks alone.", "",
              "| controller | compiled run [s] | compiled loop [s] | Python run [s] | "
              "Python loop [s] | floor [s] | compiled / floor | paper [s] | speed-up on the paper "
              "| peak heap [MB] |", "|---|---|---|---|---|---|---|---|---|---|"]
    for row in results["section51"]:
        paper = f"{row['paper_s']:.2f}" if row["paper_s"] else "—"
        speedup = f"{row['speedup']:.0f}x" if row["speedup"] else "—"
        lines.append(f"| {row['controller']} | {row['run_s']:.3f} | {row['loop_s']:.3f} | "
                     f"{row['python_run_s']:.3f} | {row['python_loop_s']:.3f} | "
                     f"{row['floor_s']:.3f} | {row['of_floor']:.2f} | {paper} | {speedup} | "
                     f"{row['peak_mb']:.1f} |")
    lines += ["", "### One simulated second at 1 kHz, FxTSMC-RBF (residual), 1 kg payload", "",
              "| robot | joints | compiled [s] | compiled loop per tick [us] | Python loop [s] | "
              "floor [s] | compiled speed-up | peak heap [MB] |",
              "|---|---|---|---|---|---|---|---|"]
    for row in results["one_second"]:
        lines.append(f"| {row['robot']} | {row['joints']} | {row['compiled_s']:.4f} | "
                     f"{row['compiled_loop_us_per_tick']:.2f} | {row['python_s']:.3f} | "
                     f"{row['floor_s']:.4f} | {row['speedup']:.0f}x | {row['peak_mb']:.1f} |")
    imports, cold = results["imports"], results["cold_start"]
    lines += ["", "### Other", "",
              f"- Fresh process: `import fxtrbf` {imports['import_fxtrbf_s']:.3f} s, the first "
              f"FxTSMC-RBF tick on the paper's arm (numba and Pinocchio loaded, kernels from the "
              f"cache) {imports['first_controller_s']:.2f} s; `python -c pass` "
              f"{imports['python_s']:.3f} s.",
              f"- Cold start: compiling every kernel (`fxtrbf.sim.kernels.warm_up()`) in a fresh process "
              f"with an empty numba cache {cold['cold_s']:.1f} s; the same from the cache "
              f"{cold['cached_s']:.1f} s."]
    if results.get("reproduce"):
        rep = results["reproduce"]
        lines.append(f"- `fxtrbf reproduce` ({rep['runs']} runs of 25 s, figures, tables, HTML "
                     f"replay, 2 worker processes): {rep['wall_s']:.1f} s, peak RSS "
                     f"{rep['peak_rss_mb']:.0f} MB.")
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--no-reproduce", action="store_true", help="skip timing the command")
    parser.add_argument("--out", default="benchmarks/results", help="folder for results.*")
    args = parser.parse_args()
    repeat = 3 if args.quick else 7
    warnings.simplefilter("ignore")
    warm_up()
    results = {
        "command": COMMAND + (" --quick" if args.quick else ""),
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
                   f"Python {platform.python_version()}, pinocchio {pin.__version__}",
        "date": time.strftime("%Y-%m-%d"),
        "steps": controller_steps(repeat),
        "section51": section51_runs(3 if args.quick else 5),
        "one_second": one_second(repeat),
        "imports": import_times(repeat),
        "cold_start": cold_start(),
        "reproduce": None if args.no_reproduce else reproduce_command(1 if args.quick else 3),
    }
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "results.json").write_text(json.dumps(results, indent=2) + "\n")
    text = markdown(results)
    (out / "results.md").write_text(text)
    print(text)
    print(f"(written to {out}/results.json and results.md; command: {results['command']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
