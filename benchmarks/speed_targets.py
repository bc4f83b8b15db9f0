"""Issue 24's targets, each measured in this one run, with ``python -c pass`` beside them.

    python benchmarks/speed_targets.py            # ~7 minutes on 2 cores
    python benchmarks/speed_targets.py --quick    # fewer repeats, fewer samples (~3 minutes)

Rows (medians where repeated; every command in a fresh interpreter):

- first contact: import + ``RobotModel.load("ur5")`` + a first 1 s FxTSMC-RBF ``simulate``, with
  an empty numba cache (``NUMBA_CACHE_DIR`` a new folder, the background compile off) and in a new
  process once the cache is warm (``benchmarks/first_contact.py`` has the longer table);
- ``fxtrbf reproduce`` (the main job, defaults);
- the packaged UR5 campaign: samples per minute on 2 local workers against the bare Python
  closed loop in one process (the same runs), and the scaling ``rate(2) / (2 rate(1))``;
- ``fxtrbf tune section5_tune --workers 2 --no-validation`` (100 trials; the median of 3 runs,
  1 with ``--quick``);
- a 25 s Section 5.1 FxTSMC-RBF run, the whole call, against the bare floor of
  ``benchmarks/run.py`` (25 000 x (Pinocchio ABA x4 + RNEA) from Python);
- the peak memory of a 64-sample campaign on 2 local workers.

Writes ``speed_targets.md`` and ``speed_targets.json`` into ``--out`` (default
benchmarks/results). The machine is shared: compare the rows with ``python -c pass`` of the
same run.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).parent
sys.path.insert(0, str(HERE))

from campaign_throughput import bare_loop, peak_memory  # noqa: E402
from first_contact import FIRST, run  # noqa: E402

#: The issue's "now" (before this work) and targets, by row.
TARGETS = {
    "first contact, empty cache [s]": ("40", "<= 10"),
    "first contact, new process, warm cache [s]": ("3", "<= 1.5"),
    "fxtrbf reproduce [s]": ("14.6", "<= 5"),
    "UR5 campaign, 2 workers, samples/min vs the Python loop": ("4.6x", ">= 10x"),
    "UR5 campaign, scaling at 2 workers": ("62-83 %", ">= 85 %"),
    "section5_tune, 100 trials, 2 workers, no validation [s]": ("52", "<= 20"),
    "Section 5.1 FxTSMC-RBF whole call / bare floor": ("0.77", "<= 0.33"),
    "peak memory, 64-sample campaign, 2 workers [MB]": ("(measure)", "<= 1024"),
}


def command(argv: list[str]) -> float:
    """Wall time [s] of a command in a fresh process (it must succeed)."""
    started = time.perf_counter()
    subprocess.run(argv, check=True, capture_output=True, text=True,
                   env={**os.environ, "FXTRBF_BACKGROUND_COMPILE": "0"})
    return time.perf_counter() - started


def reproduce_wall(repeat: int) -> list[float]:
    walls = []
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as scratch:
            walls.append(command(["fxtrbf", "reproduce", "--out", f"{scratch}/r", "--quiet"]))
    return walls


def campaign_rates(samples: int, python_samples: int) -> dict[str, float]:
    """Samples per minute: bare Python loop (1 process), campaign on 1 and on 2 local workers."""
    from fxtrbf.app.campaign import load_campaign, run_campaign

    spec = load_campaign("ur5_payload_campaign", samples=samples)
    bare_loop(load_campaign("ur5_payload_campaign", samples=1))  # the cache warm
    python = bare_loop(load_campaign("ur5_payload_campaign", samples=python_samples), "python")
    scratch = Path(tempfile.mkdtemp(prefix="fxtrbf-targets-"))
    try:
        walls = {}
        for workers in (1, 2):
            started = time.perf_counter()
            run_campaign(spec, scratch / f"w{workers}", workers=workers, report=False)
            walls[workers] = time.perf_counter() - started
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    return {"python_per_min": 60 * python_samples / python,
            "one_per_min": 60 * samples / walls[1], "two_per_min": 60 * samples / walls[2]}


def section51_ratio(repeat: int) -> dict[str, float]:
    from run import bare_floor

    from fxtrbf.app.scenario import load_scenario

    scenario = load_scenario("section5")
    robot = scenario.build_nominal()
    ticks = round(scenario.duration / scenario.dt)
    name = next(c.name for c in scenario.controllers if c.kind == "fxtsmc_rbf")
    scenario.run(name, duration=1.0)
    calls, floors = [], []
    for _ in range(repeat):  # alternating, so that the machine's state hits both alike
        started = time.perf_counter()
        scenario.run(name)
        calls.append(time.perf_counter() - started)
        floors.append(bare_floor(robot, ticks))
    return {"call_s": statistics.median(calls), "floor_s": statistics.median(floors)}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats and samples")
    parser.add_argument("--out", default=str(HERE / "results"))
    args = parser.parse_args(argv)
    repeat = 1 if args.quick else 3
    measured: dict[str, object] = {}
    pass_times = [run("pass", None)[0] for _ in range(3)]
    cold = []
    for _ in range(repeat):  # a new empty cache each time: a machine that just installed fxtrbf
        with tempfile.TemporaryDirectory() as empty:
            cold.append(run(FIRST.format(loop="auto"), empty)[0])
    run(FIRST.format(loop="compiled"), None)  # the default cache filled
    warm = [run(FIRST.format(loop="auto"), None)[0] for _ in range(3)]
    reproduce = reproduce_wall(repeat)
    samples = 16 if args.quick else 64
    rates = campaign_rates(samples, samples)  # the Python loop on the same runs
    tunes = []
    for _ in range(repeat):  # a median: one 20 s run falls into a slow spell of the host often
        tune_folder = Path(tempfile.mkdtemp(prefix="fxtrbf-tune-"))
        try:
            tunes.append(command(["fxtrbf", "tune", "section5_tune", "--workers", "2",
                                  "--no-validation", "--quiet", "--out", str(tune_folder / "t")]))
        finally:
            shutil.rmtree(tune_folder, ignore_errors=True)
    tune = statistics.median(tunes)
    ratio = section51_ratio(repeat + 2)
    memory = peak_memory(64)
    rows = {
        "first contact, empty cache [s]": f"{statistics.median(cold):.2f}",
        "first contact, new process, warm cache [s]": f"{statistics.median(warm):.2f}",
        "fxtrbf reproduce [s]": f"{statistics.median(reproduce):.1f}",
        "UR5 campaign, 2 workers, samples/min vs the Python loop":
            f"{rates['two_per_min'] / rates['python_per_min']:.1f}x "
            f"({rates['two_per_min']:.0f} vs {rates['python_per_min']:.0f} samples/min)",
        "UR5 campaign, scaling at 2 workers":
            f"{100 * rates['two_per_min'] / (2 * rates['one_per_min']):.0f} % "
            f"(1 worker {rates['one_per_min']:.0f} samples/min)",
        "section5_tune, 100 trials, 2 workers, no validation [s]": f"{tune:.1f}",
        "Section 5.1 FxTSMC-RBF whole call / bare floor":
            f"{ratio['call_s'] / ratio['floor_s']:.2f} ({ratio['call_s']:.3f} s / "
            f"{ratio['floor_s']:.3f} s)",
        "peak memory, 64-sample campaign, 2 workers [MB]":
            f"{memory['total_mb']:.0f} at most (driver {memory['driver_mb']:.0f}, a worker "
            f"{memory['worker_mb']:.0f}; python -c pass {memory['python_mb']:.0f})",
    }
    measured.update(rows=rows, pass_s=pass_times, cold_s=cold, warm_s=warm,
                    reproduce_s=reproduce, rates=rates, tune_s=tunes, section51=ratio,
                    memory=memory)
    lines = [f"# Issue 24's targets: measured {time.strftime('%Y-%m-%d %H:%M')}, "
             f"`python benchmarks/speed_targets.py{' --quick' if args.quick else ''}`", "",
             f"`python -c pass`: {statistics.median(pass_times):.3f} s (the machine's state); "
             f"load {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores at the end.", "",
             "| measure | before (issue 24) | now | target |", "|---|---|---|---|"]
    for name, value in rows.items():
        before, target = TARGETS[name]
        lines.append(f"| {name} | {before} | {value} | {target} |")
    text = "\n".join(lines) + "\n"
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "speed_targets.md").write_text(text)
    (out / "speed_targets.json").write_text(json.dumps(measured, indent=2) + "\n")
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
