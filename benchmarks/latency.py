"""Latency of ONE control tick, percentile by percentile, and the bytes each tick allocates.

    python benchmarks/latency.py                  # 10^6 ticks per configuration (several minutes)
    python benchmarks/latency.py --quick          # 50 000 ticks per configuration
    python benchmarks/latency.py --ticks 2000 --out /tmp/latency   # a smoke run
    python benchmarks/latency.py --quick --where  # also: which lines allocate what a tick keeps

For every robot (``paper_arm``, 2 DoF; ``panda``, 7 DoF), controller (FxTSMC-RBF residual and
paper modes, FxTSMC, CTC) and call (``update``: the checked per-tick interface; ``step``: the
unchecked fast path), a fresh controller is warmed up, then every one of ``--ticks`` ticks is
timed alone with :func:`time.perf_counter_ns`, once with the garbage collector enabled and once
with it disabled (:func:`gc.disable` around the measured loop only). The two are measured in
alternating chunks, so that a slow spell of this shared machine hits both alike. Reported:
p50, p99, p99.9 and the maximum [us], and the number of collections the collector ran.

The inputs are realistic and precomputed: the reference is :func:`fxtrbf.sim.reference.default_sinusoid`
tabulated at 1 kHz over two of its periods (after its fade-in); the measured state is the
reference plus seeded noise (0.01 rad, 0.05 rad/s), mirrored in the second period so that the
open-loop state does not bias the adaptation; each row is its own float array, so the loop
allocates nothing. The tick time advances by 1 ms every tick, so the adaptation advances.

The allocation is measured on separate loops (tracemalloc slows each call, so not in the timed
loop), with the collector enabled and disabled:

* *retained per tick*: net growth of the traced heap (Python objects and numpy data) over the
  loop, divided by the ticks, and the same for :func:`sys.getallocatedblocks` (Python objects);
  the target is 0;
* *transient per tick*: the peak of the traced heap within one tick above its level before the
  tick (median over the ticks, the cost of the script's own bookkeeping subtracted): the
  :class:`~fxtrbf.control.base.ControlOutput` each tick returns is a new small object with
  fresh arrays, replacing the previous one, so this is expected to be a few hundred bytes;
* *loop peak*: the peak of the traced heap over the whole loop above its start [B];
* *objects kept per tick*: Python objects a tick leaves alive while its output is held (the
  output and its arrays), a lower bound on the allocations per tick.

Prints Markdown tables and writes ``latency.json`` and ``latency.md`` into ``--out``. The
timings include one :func:`time.perf_counter_ns` call (its cost is reported as the timer floor).
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import platform
import sys
import time
import tracemalloc
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pinocchio as pin

from fxtrbf import ComputedTorque, FixedTimeSMC, FixedTimeSMCRBF, RobotModel
from fxtrbf.sim.kernels import warm_up
from fxtrbf.sim.reference import default_sinusoid

COMMAND = "python benchmarks/latency.py"
#: Control period [s]: the time of tick k is ``T0 + k * PERIOD``.
PERIOD = 1e-3
ROBOTS = ("paper_arm", "panda")
CONTROLLERS: dict[str, Callable] = {
    "FxTSMC-RBF (residual)": lambda robot: FixedTimeSMCRBF(robot),
    "FxTSMC-RBF (paper)": lambda robot: FixedTimeSMCRBF(robot, mode="paper"),
    "FxTSMC": lambda robot: FixedTimeSMC(robot),
    "CTC": lambda robot: ComputedTorque(robot),
}
CALLS = ("update", "step")
#: Noise of the measured position [rad] and velocity [rad/s] about the reference.
NOISE = (0.01, 0.05)
#: Number of alternating gc-on / gc-off chunks of the timed loop.
ROUNDS = 10


class Inputs:
    """The precomputed arguments of every tick for one robot.

    Args:
        robot: The robot.
        seed: Seed of the measurement noise.

    Attributes:
        rows: One tuple ``(q, v, q_d, qd_d, qdd_d)`` of separate float arrays per table row.
        t0: Time of the first row [s] (the end of the reference's fade-in).
    """

    def __init__(self, robot: RobotModel, seed: int = 0) -> None:
        reference = default_sinusoid(robot)
        self.t0 = reference.fade_in
        # one period of the (plain, after its fade-in) sinusoid, in ticks
        cycle = int(round(1.0 / (float(np.min(reference.frequency)) * PERIOD)))
        times = self.t0 + np.arange(2 * cycle) * PERIOD
        q_d, qd_d, qdd_d = reference.tabulate(times)
        rng = np.random.default_rng(seed)
        noise_q = rng.normal(0.0, NOISE[0], (cycle, robot.n))
        noise_v = rng.normal(0.0, NOISE[1], (cycle, robot.n))
        q = q_d + np.vstack([noise_q, -noise_q])
        v = qd_d + np.vstack([noise_v, -noise_v])
        self.rows = [tuple(np.array(table[i], dtype=float) for table in (q, v, q_d, qd_d, qdd_d))
                     for i in range(len(times))]


def timed_ticks(call, rows: list, t0: float, k0: int, count: int, latencies: np.ndarray,
                offset: int) -> int:
    """Run ticks ``k0 .. k0 + count - 1``, each timed alone into ``latencies[offset:]`` [ns].

    Returns the next tick index.
    """
    clock = time.perf_counter_ns
    m = len(rows)
    j = offset
    for k in range(k0, k0 + count):
        q, v, q_d, qd_d, qdd_d = rows[k % m]
        t = t0 + k * PERIOD
        start = clock()
        call(t, q, v, q_d, qd_d, qdd_d)  # the controller keeps this output as last_output
        latencies[j] = clock() - start
        j += 1
    return k0 + count


def plain_ticks(call, rows: list, t0: float, k0: int, count: int) -> int:
    """Run ticks ``k0 .. k0 + count - 1`` untimed; returns the next tick index."""
    m = len(rows)
    for k in range(k0, k0 + count):
        q, v, q_d, qd_d, qdd_d = rows[k % m]
        call(t0 + k * PERIOD, q, v, q_d, qd_d, qdd_d)
    return k0 + count


def peak_ticks(call, rows: list, t0: float, k0: int, count: int, peaks: np.ndarray) -> int:
    """Run ticks under tracemalloc; ``peaks[j]``: heap peak within tick j above its start [B]."""
    m = len(rows)
    traced, reset = tracemalloc.get_traced_memory, tracemalloc.reset_peak
    j = 0
    for k in range(k0, k0 + count):
        q, v, q_d, qd_d, qdd_d = rows[k % m]
        t = t0 + k * PERIOD
        reset()
        before = traced()[0]
        call(t, q, v, q_d, qd_d, qdd_d)
        peaks[j] = traced()[1] - before
        j += 1
    return k0 + count


def kept_ticks(call, rows: list, t0: float, k0: int, kept: list) -> int:
    """Run ``len(kept)`` ticks, holding every output in ``kept``; returns the next tick index."""
    m = len(rows)
    for j in range(len(kept)):
        k = k0 + j
        q, v, q_d, qd_d, qdd_d = rows[k % m]
        kept[j] = call(t0 + k * PERIOD, q, v, q_d, qd_d, qdd_d)
    return k0 + len(kept)


def no_op(t, q, v, q_d, qd_d, qdd_d):
    """A call of the controllers' signature that does nothing (the measurement floor)."""
    return None


def percentiles(latencies_ns: np.ndarray) -> dict:
    """p50, p99, p99.9, p99.99, max and mean [us] of one tick (observed values, not interpolated)."""
    us = latencies_ns / 1e3
    p50, p99, p999, p9999 = np.percentile(us, [50, 99, 99.9, 99.99], method="inverted_cdf")
    return {"p50_us": float(p50), "p99_us": float(p99), "p999_us": float(p999),
            "p9999_us": float(p9999), "max_us": float(us.max()), "mean_us": float(us.mean())}


def collections() -> int:
    """Collections the garbage collector has run so far, all generations."""
    return sum(generation["collections"] for generation in gc.get_stats())


def set_gc(enabled: bool) -> None:
    """Collect, then enable or disable the garbage collector."""
    gc.collect()
    if enabled:
        gc.enable()
    else:
        gc.disable()


def fixed_work(t, q, v, q_d, qd_d, qdd_d):
    """A call of the controllers' signature doing a fixed amount of pure-Python work.

    Timed like the controllers, it shows the machine's own jitter: the tail a tick of that
    duration gets from the OS and the hypervisor alone.
    """
    total = 0
    for i in range(200):
        total += i
    return total


def steal_jiffies() -> int | None:
    """CPU time the hypervisor gave to others (the ``steal`` column of /proc/stat), or None."""
    try:
        fields = Path("/proc/stat").read_text().split("\n", 1)[0].split()
        return int(fields[8])
    except (OSError, IndexError, ValueError):
        return None


def cpu_jiffies() -> int | None:
    """Total CPU time of /proc/stat's first line [jiffies], or None."""
    try:
        return sum(int(x) for x in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:9])
    except (OSError, ValueError):
        return None


def timer_floor(ticks: int) -> dict:
    """Percentiles of an empty timed region: two back-to-back ``perf_counter_ns`` calls."""
    clock = time.perf_counter_ns
    latencies = np.empty(ticks, dtype=np.int64)
    for j in range(ticks):
        start = clock()
        latencies[j] = clock() - start
    return percentiles(latencies)


def measure_latency(call, inputs: Inputs, k: int, ticks: int) -> tuple[int, dict]:
    """Time ``ticks`` ticks with the collector enabled and ``ticks`` with it disabled.

    Returns the next tick index and ``{True: stats with gc on, False: stats with gc off}``.
    """
    latencies = {True: np.empty(ticks, dtype=np.int64), False: np.empty(ticks, dtype=np.int64)}
    runs = {True: 0, False: 0}
    rounds = max(1, min(ROUNDS, ticks // 1000))
    bounds = [ticks * i // rounds for i in range(rounds + 1)]
    try:
        for start, stop in zip(bounds[:-1], bounds[1:]):
            for enabled in (True, False):
                set_gc(enabled)
                before = collections()
                k = timed_ticks(call, inputs.rows, inputs.t0, k, stop - start, latencies[enabled], start)
                runs[enabled] += collections() - before
    finally:
        gc.enable()
    stats = {}
    for enabled in (True, False):
        stats[enabled] = {**percentiles(latencies[enabled]), "collections": runs[enabled],
                          "ticks": ticks}
    return k, stats


def measure_allocation(call, inputs: Inputs, k: int, ticks: int, enabled: bool,
                       floor: float) -> tuple[int, dict]:
    """Bytes and objects allocated per tick, with the collector enabled or disabled.

    ``floor`` is the per-tick peak the measurement itself shows on a no-op call [B].
    Returns the next tick index and the figures.
    """
    rows, t0 = inputs.rows, inputs.t0
    try:
        set_gc(enabled)
        settle = max(1, ticks // 10)  # untimed ticks first: the baseline after one-off allocations
        k = plain_ticks(call, rows, t0, k, settle)
        blocks = sys.getallocatedblocks()
        k = plain_ticks(call, rows, t0, k, ticks)
        retained_blocks = (sys.getallocatedblocks() - blocks) / ticks

        tracemalloc.start()
        k = plain_ticks(call, rows, t0, k, settle)
        start = tracemalloc.get_traced_memory()[0]
        k = plain_ticks(call, rows, t0, k, ticks)
        current, peak = tracemalloc.get_traced_memory()
        peaks = np.empty(ticks, dtype=np.int64)
        k = peak_ticks(call, rows, t0, k, ticks, peaks)
        tracemalloc.stop()

        kept: list = [None] * min(ticks, 1000)
        set_gc(enabled)
        blocks = sys.getallocatedblocks()
        k = kept_ticks(call, rows, t0, k, kept)
        kept_objects = (sys.getallocatedblocks() - blocks) / len(kept)
        del kept
    finally:
        gc.enable()
    return k, {
        "retained_bytes_per_tick": (current - start) / ticks,
        "retained_blocks_per_tick": retained_blocks,
        "transient_bytes_per_tick": float(np.median(peaks)) - floor,
        "transient_bytes_max": float(peaks.max()) - floor,
        "loop_peak_bytes": int(peak - start),
        "objects_kept_per_tick": kept_objects,
        "allocation_ticks": ticks,
    }


def allocation_floor(inputs: Inputs, ticks: int) -> float:
    """Median per-tick peak of :func:`peak_ticks` on a call that does nothing [B]."""
    peaks = np.empty(ticks, dtype=np.int64)
    tracemalloc.start()
    peak_ticks(no_op, inputs.rows, inputs.t0, 0, ticks, peaks)
    tracemalloc.stop()
    return float(np.median(peaks))


def where(call, inputs: Inputs, k: int, ticks: int = 1000, top: int = 6) -> tuple[int, list[str]]:
    """The lines that allocate what ``ticks`` ticks keep alive while their outputs are held."""
    kept: list = [None] * ticks
    tracemalloc.start(25)
    before = tracemalloc.take_snapshot()
    k = kept_ticks(call, inputs.rows, inputs.t0, k, kept)
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    here = tracemalloc.Filter(False, __file__)
    after, before = after.filter_traces([here]), before.filter_traces([here])
    lines = []
    for diff in after.compare_to(before, "traceback")[:top]:
        frames = [f"{Path(frame.filename).parent.name}/{Path(frame.filename).name}:{frame.lineno}"
                  for frame in diff.traceback if frame.filename != __file__]
        lines.append(f"{diff.size_diff / ticks:6.1f} B/tick {diff.count_diff / ticks:4.1f} blocks/tick  "
                     + " <- ".join(reversed(frames[-3:])))
    return k, lines


def benchmark(ticks: int, warmup: int, allocation_ticks: int, show_where: bool) -> list[dict]:
    """Every row: one (robot, controller, call, gc on/off)."""
    rows = []
    for name in ROBOTS:
        robot = RobotModel.load(name)
        inputs = Inputs(robot)
        floor = allocation_floor(inputs, allocation_ticks)
        for label, build in CONTROLLERS.items():
            for call_name in CALLS:
                controller = build(robot)  # fresh: every call kind sees the same history
                call = getattr(controller, call_name)
                k = plain_ticks(call, inputs.rows, inputs.t0, 0, warmup)
                k, latency = measure_latency(call, inputs, k, ticks)
                allocation = {}
                for enabled in (True, False):
                    k, allocation[enabled] = measure_allocation(call, inputs, k, allocation_ticks,
                                                                enabled, floor)
                if show_where:
                    k, lines = where(call, inputs, k)
                    print(f"{name} {label} {call_name}: allocations kept per tick, by line")
                    print("\n".join("    " + line for line in lines))
                last = controller.last_output
                for enabled in (True, False):
                    rows.append({
                        "robot": name, "n": robot.n, "controller": label, "call": call_name,
                        "gc": "on" if enabled else "off", **latency[enabled], **allocation[enabled],
                        "total_ticks": k, "saturated_fraction": controller.saturated_ticks / k,
                        "final_weight_norm": last.weight_norm if last is not None else math.nan,
                    })
                print(f"  {name:9s} {label:22s} {call_name:6s} p50 {latency[True]['p50_us']:6.2f} us "
                      f"p99.9 {latency[True]['p999_us']:6.2f} us (gc on) / "
                      f"{latency[False]['p999_us']:6.2f} us (gc off)", file=sys.stderr, flush=True)
    return rows


def markdown(results: dict) -> str:
    """The results as Markdown tables."""
    timer, work = results["timer_floor"], results["fixed_work"]
    first = results["rows"][0]
    lines = [f"Measured with `{results['command']}` on {results['machine']} ({results['date']}). "
             f"{first['ticks']} ticks per row, each timed alone after {results['warmup']} warm-up "
             f"ticks; the timer floor (two back-to-back `perf_counter_ns`) is p50 "
             f"{timer['p50_us'] * 1e3:.0f} ns, p99.9 {timer['p999_us'] * 1e3:.0f} ns, max "
             f"{timer['max_us']:.1f} us. Machine jitter: a fixed pure-Python call timed alike "
             f"(gc on) has p50 {work['p50_us']:.2f}, p99 {work['p99_us']:.2f}, p99.9 "
             f"{work['p999_us']:.2f}, max {work['max_us']:.1f} us"
             + (f"; the hypervisor stole {100 * results['steal_fraction']:.1f} % of the CPU time "
                "during the run" if "steal_fraction" in results else "")
             + (f"; 1-minute load average {results['load_average'][0]:.2f} before, "
                f"{results['load_average'][1]:.2f} after." if "load_average" in results else "."), "",
             "### Latency of one tick [us]", "",
             "| robot | controller | call | gc | p50 | p99 | p99.9 | max | collections |",
             "|---|---|---|---|---|---|---|---|---|"]
    for row in results["rows"]:
        lines.append(f"| {row['robot']} | {row['controller']} | {row['call']} | {row['gc']} | "
                     f"{row['p50_us']:.2f} | {row['p99_us']:.2f} | {row['p999_us']:.2f} | "
                     f"{row['max_us']:.1f} | {row['collections']} |")
    lines += ["", f"### Allocation per tick (tracemalloc, {first['allocation_ticks']} ticks)", "",
              "| robot | controller | call | gc | retained [B/tick] | retained [blocks/tick] "
              "| transient [B/tick] | transient max [B] | loop peak [B] | objects kept/tick |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for row in results["rows"]:
        lines.append(f"| {row['robot']} | {row['controller']} | {row['call']} | {row['gc']} | "
                     f"{row['retained_bytes_per_tick']:.3f} | {row['retained_blocks_per_tick']:.4f} | "
                     f"{row['transient_bytes_per_tick']:.0f} | {row['transient_bytes_max']:.0f} | "
                     f"{row['loop_peak_bytes']} | {row['objects_kept_per_tick']:.1f} |")
    lines += ["", "Retained: net growth over the loop (target 0). Transient: median peak within one "
              "tick above the level before it (the new ControlOutput and its arrays, and "
              "temporaries). Objects kept: Python objects one tick leaves alive while its output "
              "is held.", "",
              "The measured state does not respond to the torque (open loop), so the adaptive "
              "weights drift without leakage (largest final |W| "
              f"{max(row['final_weight_norm'] for row in results['rows']):.3g}) and the torque is "
              f"clipped on up to {100 * max(row['saturated_fraction'] for row in results['rows']):.1f} % "
              "of the ticks of a row; the cost of a tick does not depend on these values."]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and write ``latency.json`` and ``latency.md``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=int, default=1_000_000, help="timed ticks per row")
    parser.add_argument("--quick", action="store_true", help="50 000 ticks per row")
    parser.add_argument("--warmup", type=int, default=5000, help="untimed ticks first")
    parser.add_argument("--allocation-ticks", type=int, default=10_000,
                        help="ticks of each allocation loop (at most --ticks)")
    parser.add_argument("--where", action="store_true",
                        help="print the lines that allocate what each tick keeps")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results"),
                        help="folder for latency.*")
    args = parser.parse_args(argv)
    ticks = 50_000 if args.quick else args.ticks
    if ticks < 1 or args.warmup < 1 or args.allocation_ticks < 1:
        parser.error("--ticks, --warmup and --allocation-ticks must be >= 1")
    warnings.simplefilter("ignore")  # reference reduced to the limits, torque clipped
    warm_up()
    command = COMMAND + (" --quick" if args.quick else
                         f" --ticks {ticks}" if ticks != parser.get_default("ticks") else "")
    results = {
        "command": command,
        "machine": f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
                   f"Python {platform.python_version()}, pinocchio {pin.__version__}",
        "date": time.strftime("%Y-%m-%d"),
        "warmup": args.warmup,
        "timer_floor": timer_floor(ticks),
    }
    steal, total = steal_jiffies(), cpu_jiffies()
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    results["rows"] = benchmark(ticks, args.warmup, min(args.allocation_ticks, ticks), args.where)
    robot = RobotModel.load(ROBOTS[0])
    _, jitter = measure_latency(fixed_work, Inputs(robot), 0, ticks)
    results["fixed_work"] = jitter[True]
    if load is not None:  # 1-minute load average before and after: other work on the machine
        results["load_average"] = [round(load[0], 2), round(os.getloadavg()[0], 2)]
    if steal is not None and total is not None:
        results["steal_fraction"] = (steal_jiffies() - steal) / max(1, cpu_jiffies() - total)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "latency.json").write_text(json.dumps(results, indent=2) + "\n")
    text = markdown(results)
    (out / "latency.md").write_text(text)
    print(text)
    print(f"(written to {out}/latency.json and latency.md; command: {command})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
