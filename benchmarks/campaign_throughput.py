"""Campaign throughput on the packaged UR5 campaign: 1 worker, 2 local workers, Dask (2 workers).

A *sample* is one sampled plant with the campaign's four controllers (FxTSMC-RBF, FxTSMC, SMC,
CTC), each a 10 s run at 1 kHz. Measured in one run, on the same samples:

- a bare loop of ``simulate`` calls over the same runs (the floor: no campaign machinery), with
  the compiled closed loop (as campaigns run) and with the Python one (as they ran before);
- the campaign in this process (``workers=1``): its overhead per sample against the bare loop;
- a local pool of 2 spawned processes, and a Dask LocalCluster of 2 worker processes: samples
  per minute and scaling efficiency ``rate(2) / (2 rate(1))``, start-up included.

Peak memory: the largest resident set of this process and of any worker process it started
(``getrusage``), for the packaged campaign's 64 samples.

    python benchmarks/campaign_throughput.py [--samples 64] [--out benchmarks/results/campaign_throughput.md]
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from fxtrbf.app.campaign import load_campaign, run_campaign
from fxtrbf.app.campaign.run import preflight
from fxtrbf.app.campaign.sampling import draw_samples


def bare_loop(spec, loop: str = "auto") -> float:
    """Wall time of the same runs as plain ``Scenario.run_on`` calls (no storage, no chunks).

    ``loop="python"`` runs them in the Python closed loop (what campaigns ran before the
    compiled one), ``"auto"`` as campaigns run them now.
    """
    samples = draw_samples(spec)
    nominal, reference = spec.scenario.nominal_and_reference()
    started = time.perf_counter()
    for i, row in enumerate(samples):
        scenario = spec.scenario_for(dict(zip(spec.columns, map(float, row))), i)
        for controller in spec.controllers:
            scenario.run_on(nominal, reference, controller, record_end_effector=False, loop=loop)
    return time.perf_counter() - started


def campaign(spec, folder: Path, **kwargs) -> float:
    started = time.perf_counter()
    run_campaign(spec, folder, report=False, **kwargs)
    return time.perf_counter() - started


PEAK = """
import resource, sys, tempfile
from pathlib import Path
from fxtrbf.app.campaign import load_campaign, run_campaign
spec = load_campaign("ur5_payload_campaign", samples=int(sys.argv[1]))
run_campaign(spec, Path(tempfile.mkdtemp()) / "c", workers=2, report=True, progress=False)
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
      resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)
"""


def peak_memory(samples: int) -> dict[str, float]:
    """Peak resident sets [MB] of a fresh campaign run on 2 local workers (driver, a worker)."""
    done = subprocess.run([sys.executable, "-c", PEAK, str(samples)], capture_output=True,
                          text=True, check=True)
    driver, worker = (int(x) / 1024 for x in done.stdout.split()[-2:])
    python = subprocess.run([sys.executable, "-c", "import resource; print(resource.getrusage("
                             "resource.RUSAGE_SELF).ru_maxrss)"], capture_output=True, text=True,
                            check=True)
    return {"driver_mb": driver, "worker_mb": worker, "total_mb": driver + 2 * worker,
            "python_mb": int(python.stdout) / 1024}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=64, help="the packaged campaign has 64")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "campaign_throughput.md"))
    args = parser.parse_args()
    spec = load_campaign("ur5_payload_campaign", samples=args.samples)
    scratch = Path(tempfile.mkdtemp(prefix="fxtrbf-throughput-"))
    try:
        bare_loop(load_campaign("ur5_payload_campaign", samples=1))  # warm the compile cache
        times = {"bare simulate loop, Python closed loop": bare_loop(spec, "python"),
                 "bare simulate loop": bare_loop(spec)}
        started = time.perf_counter()
        preflight(spec)
        fixed = time.perf_counter() - started
        times["campaign, 1 worker (this process)"] = campaign(spec, scratch / "one")
        times["campaign, 2 local workers"] = campaign(spec, scratch / "two", workers=2)
        from distributed import Client, LocalCluster

        started = time.perf_counter()
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=None, host="127.0.0.1") as cluster, Client(cluster) as client:
            cluster_up = time.perf_counter() - started
            executor = client.get_executor(pure=False)
            cold = campaign(spec, scratch / "dask", executor=executor)
            times["campaign, Dask LocalCluster 2 workers (cluster start included)"] = cold + cluster_up
            times["campaign, Dask LocalCluster 2 workers (workers warm)"] = campaign(
                spec, scratch / "dask-warm", executor=executor)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)

    one = times["campaign, 1 worker (this process)"]
    memory = peak_memory(args.samples)
    lines = [
        f"# Campaign throughput: {args.samples} samples of `ur5_payload_campaign` "
        f"(4 controllers x 10 s at 1 kHz per sample)", "",
        "`python benchmarks/campaign_throughput.py` (one run; start-up of pools and clusters "
        "included)", "",
        "| how | wall [s] | samples/min | vs 1 worker |", "|---|---|---|---|",
    ]
    for name, wall in times.items():
        lines.append(f"| {name} | {wall:.1f} | {60 * args.samples / wall:.1f} | {one / wall:.2f}x |")
    bare = times["bare simulate loop"]
    python = times["bare simulate loop, Python closed loop"]
    lines += ["",
              f"- The compiled closed loop against the Python one, same runs: "
              f"{python / bare:.1f}x the samples per minute in one process; a campaign on 2 "
              f"local workers does {python / times['campaign, 2 local workers']:.1f}x the "
              "samples per minute of the Python loop in one process",
              f"- Overhead of the campaign against the bare loop, 1 worker: {100 * (one / bare - 1):+.1f} % "
              f"in all; of that, {fixed:.2f} s is paid once (building and checking each "
              f"controller before any worker starts), so per sample: "
              f"{100 * ((one - fixed) / bare - 1):+.1f} %",
              f"- Scaling efficiency at 2 local workers: "
              f"{100 * one / (2 * times['campaign, 2 local workers']):.0f} %",
              f"- Scaling efficiency at 2 Dask workers: {100 * one / (2 * (cold + cluster_up)):.0f} % "
              f"with the cluster's start ({cluster_up:.1f} s) and the workers' first imports, "
              f"{100 * one / (2 * times['campaign, Dask LocalCluster 2 workers (workers warm)']):.0f} % "
              "on a warm cluster (a second campaign on it)",
              f"- Peak memory of a {args.samples}-sample campaign on 2 local workers, each process "
              f"measured in a fresh interpreter: driver {memory['driver_mb']:.0f} MB, largest "
              f"worker {memory['worker_mb']:.0f} MB, at most {memory['total_mb']:.0f} MB in all "
              f"(`python -c pass`: {memory['python_mb']:.0f} MB)"]
    text = "\n".join(lines) + "\n"
    print(text)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text)


if __name__ == "__main__":
    main()
