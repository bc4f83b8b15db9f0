"""Wall and CPU time of ``fxtrbf reproduce`` (issue 24: "reproduce in 5 s").

Each repeat runs, in fresh processes, ``python -c pass`` (the floor of a new interpreter on this
machine at this moment) and ``fxtrbf reproduce --out TMP --quiet``; CPU is the user + system
time of the finished children (``resource.getrusage(RUSAGE_CHILDREN)``: the command, its worker
processes and anything else it waited for). Reported: medians over the repeats, and, from each
output's ``manifest.json`` (``"phases"``, written by ``fxtrbf reproduce``), the median time from
the start of the work at which each phase ended.

``--baseline DIR`` also times another version of fxtrbf (``DIR`` holds its ``fxtrbf`` package,
put first on ``PYTHONPATH``), alternating with this one repeat by repeat, so that a machine
whose load changes over the minutes weighs on both alike.

    python benchmarks/reproduce.py [--repeats 3] [--baseline DIR] [--keep DIR]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def timed(command: list[str], pythonpath: str | None = None) -> tuple[float, float]:
    """Wall and CPU time [s] of ``command`` run to its end (it must succeed)."""
    env = dict(os.environ)
    if pythonpath:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [pythonpath, env.get("PYTHONPATH")]))
    cpu, started = _children_cpu(), time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, env=env)
    return time.perf_counter() - started, _children_cpu() - cpu


#: The ``fxtrbf`` command of either tree: its ``console()`` where it has one (what the installed
#: script runs), else ``sys.exit(main())`` (what the script ran before it).
COMMAND = ("import sys; from fxtrbf.app import cli; "
           "cli.console() if hasattr(cli, 'console') else sys.exit(cli.main())")


def one_repeat(folder: Path, pythonpath: str | None = None) -> dict:
    """``python -c pass``, then ``fxtrbf reproduce`` into ``folder``: times and phases."""
    empty_wall, empty_cpu = timed([sys.executable, "-c", "pass"], pythonpath)
    wall, cpu = timed([sys.executable, "-c", COMMAND, "reproduce", "--out", str(folder),
                       "--quiet"], pythonpath)
    manifest = json.loads((folder / "manifest.json").read_text())
    return {"wall": wall, "cpu": cpu, "python_pass_wall": empty_wall,
            "python_pass_cpu": empty_cpu, "phases": manifest.get("phases", {})}


def summarise(rows: list[dict]) -> dict:
    """Medians of the repeats, and of each phase every repeat reported."""
    medians = {f"median_{key}_s": statistics.median(row[key] for row in rows)
               for key in ("wall", "cpu", "python_pass_wall", "python_pass_cpu")}
    medians["median_phase_end_s"] = {
        name: statistics.median(row["phases"][name] for row in rows)
        for name in rows[-1]["phases"] if all(name in row["phases"] for row in rows)}
    return {**medians, "runs": rows}


def files_of(folder: Path) -> dict[str, int]:
    """Every file of an output folder (POSIX name relative to it) and its size [bytes]."""
    return {p.relative_to(folder).as_posix(): p.stat().st_size
            for p in sorted(folder.rglob("*")) if p.is_file()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--baseline", help="a folder holding another fxtrbf package to time too")
    parser.add_argument("--keep", help="copy the last output folder here (to compare outputs)")
    parser.add_argument("--out", default=str(Path(__file__).parent / "results" / "reproduce.md"))
    args = parser.parse_args()
    versions = {"this tree": None}
    if args.baseline:
        versions = {"baseline": str(Path(args.baseline).resolve()), **versions}
    scratch = Path(tempfile.mkdtemp(prefix="fxtrbf-reproduce-bench-"))
    rows: dict[str, list[dict]] = {name: [] for name in versions}
    try:
        for i in range(args.repeats):
            for name, pythonpath in versions.items():
                folder = scratch / f"{len(rows[name])}-{name.replace(' ', '_')}"
                row = one_repeat(folder, pythonpath)
                rows[name].append(row)
                print(f"repeat {i + 1}, {name}: {row['wall']:.2f} s wall, {row['cpu']:.2f} s CPU "
                      f"(python -c pass {row['python_pass_wall']:.3f} s)", file=sys.stderr)
        files = files_of(folder)  # the last one: this tree's
        if args.keep:
            shutil.rmtree(args.keep, ignore_errors=True)
            shutil.copytree(folder, args.keep)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    results = {name: summarise(rows[name]) for name in versions}
    summary = {
        "repeats": args.repeats, "cpus": os.cpu_count(), "python": platform.python_version(),
        "baseline": versions.get("baseline"), "load_average_after": os.getloadavg(),
        **results, "files": len(files), "bytes": sum(files.values()), "file_sizes": files,
    }
    lines = [
        "# `fxtrbf reproduce`: wall and CPU time",
        "",
        f"`python benchmarks/reproduce.py --repeats {args.repeats}"
        + (" --baseline DIR" if args.baseline else "") + f"`; {os.cpu_count()} CPUs, Python "
        f"{platform.python_version()}, load average after {os.getloadavg()[0]:.2f}. Medians of "
        f"{args.repeats} fresh-process runs of `fxtrbf reproduce --out TMP --quiet`"
        + (", alternating with the baseline (another fxtrbf tree on `PYTHONPATH`)"
           if args.baseline else "") + ".",
        "",
        "| | wall [s] | CPU [s] |",
        "|---|---|---|",
    ]
    for name, result in results.items():
        lines.append(f"| `fxtrbf reproduce`, {name} | {result['median_wall_s']:.2f} | "
                     f"{result['median_cpu_s']:.2f} |")
    python_pass = results["this tree"]
    lines += [f"| `python -c pass` | {python_pass['median_python_pass_wall_s']:.3f} | "
              f"{python_pass['median_python_pass_cpu_s']:.3f} |",
              "", f"Output: {len(files)} files, {sum(files.values()) / 1e6:.1f} MB.", ""]
    phases = results["this tree"]["median_phase_end_s"]
    if phases:
        lines += ["When each phase of this tree's runs ended, in seconds from the start of the "
                  "work (median; the workers draw the figures between the table runs):", "",
                  "| phase | ended at [s] |", "|---|---|"]
        lines += [f"| {name} | {value:.2f} |" for name, value in phases.items()]
        lines.append("")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(lines))
    out.with_suffix(".json").write_text(json.dumps(summary, indent=2) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
