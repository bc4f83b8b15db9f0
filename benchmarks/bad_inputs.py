"""The bad-input corpus outside pytest: every case classified, counted per entry point.

    python benchmarks/bad_inputs.py                     # the whole corpus (well under a minute)
    python benchmarks/bad_inputs.py --entry urdf cli    # some entry points only
    python benchmarks/bad_inputs.py --out /tmp/bad      # write bad_inputs.md elsewhere

The corpus is ``tests/bad_inputs/`` (one module per entry point; ``tests/test_bad_inputs.py``
runs the same cases in CI). Each case runs in a fresh temporary folder inside one worker
process, which reports on a pipe of its own when a case starts and how it ended. A case still
running after ``--timeout`` seconds is a *hang*: the worker is killed (its whole process group)
and a new one goes on with the next case; a worker that dies inside a case (a crash in C code,
the memory limit) counts that case as a raw traceback. The worker runs with an address-space
limit (``--memory-limit``), so that a case that allocates without bound fails there rather than
on this machine.

Outcomes (see ``tests/bad_inputs/case.py``): *clear error* (the fxtrbf exception the case
names, with a matching message; for the CLI: status 2 and one ``fxtrbf: error:`` line),
*other fxtrbf error* (fxtrbf's own exception, but of another class or with a message that does
not name the key or value), *silent accept*, *raw traceback* (any exception that is not
fxtrbf's), *hang*, and for valid inputs *accepted* or *wrongly rejected*. Prints a Markdown
table of the counts per entry point and the failing cases, and writes them to
``OUT/bad_inputs.md`` (default ``benchmarks/results``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import select
import signal
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Columns of the table: (outcome, header).
COLUMNS = (
    ("clear", "clear errors"),
    ("other_error", "other fxtrbf errors"),
    ("silent", "silent accepts"),
    ("traceback", "raw tracebacks"),
    ("hang", "hangs"),
    ("accepted", "valid accepted"),
    ("rejected", "valid wrongly rejected"),
)


# ---------------------------------------------------------------------------------- worker
def worker(result_fd: int, memory_limit: float) -> None:
    """Run the case ids read from stdin (a file), one JSON line per event on ``result_fd``."""
    if memory_limit > 0:
        import resource

        limit = int(memory_limit * 2**30)
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    sys.path.insert(0, str(ROOT))
    from tests.bad_inputs import all_cases, outcome

    cases = {case.id: case for case in all_cases()}
    report = os.fdopen(result_fd, "w", buffering=1)
    warnings.simplefilter("ignore")
    for line in sys.stdin:
        case_id = line.strip()
        if not case_id:
            continue
        report.write(json.dumps({"start": case_id}) + "\n")
        started = time.perf_counter()
        with tempfile.TemporaryDirectory(prefix="fxtrbf-bad-") as folder:
            try:
                result = outcome(cases[case_id], Path(folder))
                kind, detail = result.kind, result.detail
            except BaseException as error:  # noqa: BLE001 - the harness itself must not stop
                kind, detail = "traceback", f"outside the case: {type(error).__name__}: {error}"
        report.write(json.dumps({"id": case_id, "kind": kind, "detail": detail,
                                 "seconds": time.perf_counter() - started}) + "\n")


# ---------------------------------------------------------------------------------- runner
class Worker:
    """A worker process fed with case ids; its events come on a pipe of their own."""

    def __init__(self, ids: list[str], memory_limit: float) -> None:
        read, write = os.pipe()
        with tempfile.TemporaryFile("w+") as todo:  # a file, not a pipe: no deadlock on its size
            todo.write("".join(f"{i}\n" for i in ids))
            todo.seek(0)
            self.process = subprocess.Popen(
                [sys.executable, str(Path(__file__).resolve()), "--worker", str(write),
                 "--memory-limit", str(memory_limit)],
                stdin=todo, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                pass_fds=(write,), cwd=ROOT, start_new_session=True,
            )
        os.close(write)
        self.events = os.fdopen(read, "r")

    def next_event(self, timeout: float) -> dict | None:
        """The next event, ``{}`` at the end of the stream, or None after ``timeout`` seconds."""
        ready, _, _ = select.select([self.events], [], [], timeout)
        if not ready:
            return None
        line = self.events.readline()
        return json.loads(line) if line else {}

    def kill(self) -> None:
        """Kill the worker and everything it started (its process group)."""
        try:
            os.killpg(self.process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        self.process.wait()
        self.events.close()


def run(ids: list[str], timeout: float, memory_limit: float) -> dict[str, dict]:
    """Every case's ``{"kind", "detail", "seconds"}``, workers restarted after hangs and crashes."""
    results: dict[str, dict] = {}
    remaining = list(ids)
    while remaining:
        work = Worker(remaining, memory_limit)
        current, started = None, time.perf_counter()
        while True:
            left = timeout - (time.perf_counter() - started) if current else 120.0
            event = work.next_event(max(left, 0.0))
            if event is None:  # the current case passed its time limit
                results[current] = {"kind": "hang", "detail": f"still running after {timeout:g} s",
                                    "seconds": timeout}
                break
            if not event:  # the worker ended
                if current is not None:
                    code = work.process.wait()
                    results[current] = {"kind": "traceback", "seconds": 0.0,
                                        "detail": f"the worker process died (exit status {code})"}
                break
            if "start" in event:
                current, started = event["start"], time.perf_counter()
            else:
                results[event["id"]] = {k: event[k] for k in ("kind", "detail", "seconds")}
                current = None
        work.kill()
        remaining = [i for i in remaining if i not in results]
    return results


# ---------------------------------------------------------------------------------- report
def table(cases, results: dict[str, dict], entry_points) -> str:
    """The Markdown table of the counts per entry point."""
    header = ["entry point", "cases (bad + valid)"] + [title for _, title in COLUMNS]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    totals = {kind: 0 for kind, _ in COLUMNS}
    total_bad = total_valid = 0
    for entry, _ in entry_points:
        mine = [c for c in cases if c.entry == entry]
        if not mine:
            continue
        counts = {kind: 0 for kind, _ in COLUMNS}
        for case in mine:
            counts[results[case.id]["kind"]] += 1
        bad = sum(not c.valid for c in mine)
        total_bad, total_valid = total_bad + bad, total_valid + len(mine) - bad
        for kind in counts:
            totals[kind] += counts[kind]
        lines.append(f"| {entry} | {len(mine)} ({bad} + {len(mine) - bad}) | "
                     + " | ".join(str(counts[kind]) for kind, _ in COLUMNS) + " |")
    lines.append(f"| **total** | **{total_bad + total_valid} ({total_bad} + {total_valid})** | "
                 + " | ".join(f"**{totals[kind]}**" for kind, _ in COLUMNS) + " |")
    return "\n".join(lines)


def failures(cases, results: dict[str, dict]) -> str:
    """The cases that did not do what they must, with what they did (and known owners)."""
    rows = []
    for case in cases:
        result = results[case.id]
        if result["kind"] in ("clear", "accepted"):
            continue
        detail = result["detail"].replace("|", "\\|")
        known = f" **Known, not ours:** {case.known}." if case.known else ""
        rows.append(f"- `{case.id}` ({result['kind']}): {detail}.{known}")
    return "\n".join(rows) if rows else "None: every bad input gives its clear error and every " \
                                        "valid input is accepted."


def machine() -> str:
    """A short description of where the corpus ran."""
    import numpy
    import pinocchio

    return (f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
            f"numpy {numpy.__version__}, pinocchio {pinocchio.__version__}")


def main(argv: list[str] | None = None) -> int:
    """Run the corpus, print and write the report; exit status 1 if any case fails."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--entry", nargs="+", help="entry points to run (default: all)")
    parser.add_argument("--timeout", type=float, default=20.0,
                        help="seconds after which a case is a hang (default 20)")
    parser.add_argument("--memory-limit", type=float, default=8.0,
                        help="address-space limit of the worker [GiB] (0: none; default 8)")
    parser.add_argument("--out", type=Path, default=ROOT / "benchmarks" / "results",
                        help="folder for bad_inputs.md")
    parser.add_argument("--worker", type=int, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker is not None:
        worker(args.worker, args.memory_limit)
        return 0

    sys.path.insert(0, str(ROOT))
    from tests.bad_inputs import ENTRY_POINTS, all_cases

    cases = all_cases()
    if args.entry:
        unknown = sorted(set(args.entry) - {entry for entry, _ in ENTRY_POINTS})
        if unknown:
            parser.error(f"unknown entry point {unknown[0]!r}; valid: "
                         f"{', '.join(entry for entry, _ in ENTRY_POINTS)}")
        cases = [case for case in cases if case.entry in args.entry]
    started = time.perf_counter()
    results = run([case.id for case in cases], args.timeout, args.memory_limit)
    wall = time.perf_counter() - started
    command = "python benchmarks/bad_inputs.py" + (
        f" --entry {' '.join(args.entry)}" if args.entry else "") + (
        f" --timeout {args.timeout:g}" if args.timeout != 20.0 else "")
    slowest = sorted(cases, key=lambda c: -results[c.id]["seconds"])[:3]
    text = "\n\n".join([
        f"Measured with `{command}` on {machine()}: {len(cases)} cases in {wall:.1f} s, each in "
        f"a fresh folder, {args.timeout:g} s before a case counts as a hang. Slowest: "
        + ", ".join(f"`{c.id}` {results[c.id]['seconds']:.1f} s" for c in slowest) + ".",
        "### Outcomes per entry point",
        table(cases, results, ENTRY_POINTS),
        "### Cases that do not do what they must",
        failures(cases, results),
    ]) + "\n"
    print(text)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "bad_inputs.md").write_text(text)
    print(f"wrote {args.out / 'bad_inputs.md'}", file=sys.stderr)
    return 0 if all(results[c.id]["kind"] in ("clear", "accepted") for c in cases) else 1


if __name__ == "__main__":
    sys.exit(main())
