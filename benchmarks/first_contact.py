"""First contact: import, load UR5 and a first 1 s FxTSMC-RBF simulate, in fresh processes.

    python benchmarks/first_contact.py            # ~2 minutes

Each measurement is a new interpreter; "empty cache" points NUMBA_CACHE_DIR at a new empty
folder (a machine that just installed fxtrbf), "warm" at one a previous process filled. Rows:

- ``python -c pass``: the machine's state;
- empty cache, ``loop="auto"`` (the default): the Python loop, its kernels compiled, the closed
  loop left to a background compile (turned off here with FXTRBF_BACKGROUND_COMPILE=0, so that
  it does not compete with the next measurement; the next row shows what it costs);
- empty cache, ``loop="compiled"``: what the first run cost before (it waits for every kernel);
- warm cache, ``loop="auto"``: a new process once the cache is full (the compiled loop).

Medians of ``--repeat`` runs (1 for the slow "compiled" row). Writes ``first_contact.json``
and ``first_contact.md`` into ``--out`` (default benchmarks/results).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FIRST = """
import time
started = time.perf_counter()
from fxtrbf import RobotModel, FixedTimeSMCRBF, simulate, default_sinusoid
robot = RobotModel.load("ur5")
loaded = time.perf_counter()
result = simulate(robot, FixedTimeSMCRBF(robot), default_sinusoid(robot), duration=1.0, loop="{loop}")
print(loaded - started, time.perf_counter() - loaded, result.metadata["loop"])
"""


def run(code: str, cache: str | None, background: bool = False) -> tuple[float, str]:
    """Wall time of a new interpreter running ``code`` [s], and its last output line."""
    environment = dict(os.environ)
    environment["FXTRBF_BACKGROUND_COMPILE"] = "1" if background else "0"
    if cache is not None:
        environment["NUMBA_CACHE_DIR"] = cache
    started = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=environment, check=True)
    return time.perf_counter() - started, (done.stdout.strip().splitlines() or [""])[-1]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(Path(__file__).parent / "results"))
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    rows = {}
    rows["python -c pass"] = [run("pass", None)[0] for _ in range(args.repeat)]
    cold = []
    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory() as empty:
            cold.append(run(FIRST.format(loop="auto"), empty))
    rows["empty cache, loop='auto' (Python loop; closed loop compiled aside)"] = [t for t, _ in cold]
    with tempfile.TemporaryDirectory() as empty:
        wall, line = run(FIRST.format(loop="compiled"), empty)
        rows["empty cache, loop='compiled' (before: waits for every kernel)"] = [wall]
        warm = [run(FIRST.format(loop="auto"), empty) for _ in range(args.repeat)]
    rows["warm cache, new process, loop='auto' (compiled loop)"] = [t for t, _ in warm]
    loops = {"cold": cold[0][1].split()[-1], "warm": warm[0][1].split()[-1]}
    medians = {name: statistics.median(times) for name, times in rows.items()}
    lines = [f"# First contact: measured {time.strftime('%Y-%m-%d %H:%M')}, "
             f"load {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores", "",
             "import + `RobotModel.load(\"ur5\")` + a first 1 s FxTSMC-RBF `simulate`, each in a new "
             "interpreter (medians):", "", "| measure | wall [s] | runs |", "|---|---|---|"]
    for name, times in rows.items():
        lines.append(f"| {name} | {medians[name]:.2f} | {', '.join(f'{t:.2f}' for t in times)} |")
    lines += ["", f"Loops that ran: empty cache {loops['cold']}, warm cache {loops['warm']}."]
    text = "\n".join(lines) + "\n"
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / "first_contact.json").write_text(json.dumps({"rows": rows, "medians": medians,
                                                         "loops": loops}, indent=2) + "\n")
    (out / "first_contact.md").write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
