"""``fxtrbf reproduce``: the paper's Section 5 (Figs. 4-17, Tables 2-3) in one command.

It runs every controller of a scenario file (``section5`` by default) on the Section 5.1 plant
and on the ten plants of Tables 2-3, in parallel processes, and writes into one folder: PNG
figures, the tables as Markdown and CSV beside the paper's printed values, ``summary.md``, and
the Section 5.1 results (``.npz`` + ``.json``) for ``fxtrbf plot`` and ``fxtrbf play``.
"""

from __future__ import annotations

import csv
import functools
import io
import math
import multiprocessing
import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import metrics
from .errors import OutputExists, SimulationDiverged
from .result import Result
from .scenario import PlantSpec, Scenario, load_scenario

#: The paper's reported wall time of one simulation [s] (Section 5.2, MATLAB).
PAPER_WALL_TIME = {"fxtsmc_rbf": 35.86, "fxtsmc": 21.56, "smc": 8.28}


@dataclass(frozen=True)
class RunRequest:
    """One simulation to run: a controller on a plant (``row``/``factor`` for table runs)."""

    controller: str
    plant: PlantSpec
    row: str | None = None
    factor: float | None = None
    keep_result: bool = False


@dataclass
class RunOutcome:
    """What a run gives back: its metrics, wall time, and the result when asked for."""

    request: RunRequest
    rmse: np.ndarray
    wall_time: float
    diverged: str = ""
    result: Result | None = None


@dataclass
class Report:
    """What :func:`reproduce` did: its outcomes, claim counts and total wall time."""

    out: Path
    section51: dict[str, RunOutcome]
    tables: dict[tuple[str | None, float | None, str], RunOutcome]
    wins: dict[str, int]
    rows: int
    wall_time: float
    files: list[Path]


@functools.lru_cache(maxsize=4)
def _scenario(path: str) -> Scenario:
    return load_scenario(path)


def _run(args: tuple[str, RunRequest, float | None]) -> RunOutcome:
    path, request, duration = args
    scenario = _scenario(path)
    started = time.perf_counter()
    try:
        result = scenario.run(request.controller, plant=request.plant, duration=duration,
                              record_end_effector=request.row is None)
        diverged = ""
    except SimulationDiverged as error:
        result, diverged = error.result, str(error)
    wall = float(result.metadata.get("wall_time", time.perf_counter() - started))
    window = scenario.metric_window
    try:
        error_rms = metrics.rmse(result, window) if not diverged else np.full(result.n, np.inf)
    except ValueError:  # a shortened smoke run may end before the window starts
        error_rms = metrics.rmse(result)
    keep = request.keep_result or bool(diverged)
    return RunOutcome(request, error_rms, wall, diverged, result if keep else None)


class _Progress:
    """A one-line text progress bar on stderr."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.done, self.enabled = total, 0, enabled
        self.started = time.perf_counter()

    def advance(self, label: str) -> None:
        self.done += 1
        if not self.enabled:
            return
        width = 30
        filled = int(width * self.done / self.total)
        elapsed = time.perf_counter() - self.started
        sys.stderr.write(f"\r[{'#' * filled}{'.' * (width - filled)}] {self.done}/{self.total} "
                         f"runs  {elapsed:5.1f} s  {label:<40.40s}")
        if self.done == self.total:
            sys.stderr.write("\n")
        sys.stderr.flush()


def reproduce(
    out: str | Path = "reproduce",
    *,
    scenario: str | Path = "section5",
    duration: float | None = None,
    jobs: int = 2,
    force: bool = False,
    progress: bool = True,
    html: bool = True,
    log: Callable[[str], None] | None = None,
) -> Report:
    """Run Section 5 and write figures, tables and a summary into ``out``.

    Args:
        out: Output folder; created if missing.
        scenario: Scenario name or file (must have a ``[tables]`` section).
        duration: Shorten every run to this many seconds (smoke tests); default: the file's.
        jobs: Worker processes (1 runs in this process).
        force: Overwrite fxtrbf's own files in a folder that already has them.
        progress: Show a progress bar on stderr.
        html: Also write the self-contained HTML replay of the FxTSMC-RBF run.
        log: Called with one line per written file (default: nothing).

    Raises:
        OutputExists: ``out`` already holds a reproduction and ``force`` is false.
    """
    out = Path(out)
    sc = load_scenario(scenario)
    existing = [name for name in ("summary.md", "table2.md", "figures", "results")
                if (out / name).exists()]
    if existing and not force:
        raise OutputExists(
            f"{out} already holds a reproduction ({', '.join(existing)}); choose another --out or "
            "pass --force to overwrite fxtrbf's files there (nothing else is touched)"
        )
    requests = [RunRequest(c.name, sc.plant, keep_result=True) for c in sc.controllers]
    if sc.tables is not None:
        last_row = sc.tables.rows[-1].label if sc.tables.rows else None
        for row, factor, plant in sc.table_cases():
            for name in sc.tables.controllers:
                requests.append(RunRequest(name, plant, row.label, factor,
                                           keep_result=row.label == last_row))
    started = time.perf_counter()
    bar = _Progress(len(requests), progress)
    out.mkdir(parents=True, exist_ok=True)
    files: list[Path] = []
    section51: dict[str, RunOutcome] = {}

    def section51_done(outcomes: list[RunOutcome]) -> None:
        # drawn while the workers run the table cases
        section51.update({o.request.controller: o for o in outcomes})
        files.extend(_write_results(out, section51))
        files.extend(_write_section51_figures(out, sc, section51))
        if html:
            files.extend(_write_replay(out, sc, section51))

    outcomes = _run_all(str(sc.path), requests, duration, jobs, bar, len(sc.controllers),
                        section51_done)
    tables: dict[tuple[str | None, float | None, str], RunOutcome] = {
        (o.request.row, o.request.factor, o.request.controller): o
        for o in outcomes if o.request.row is not None}
    files += _write_table_figures(out, sc, tables)
    wins, rows = _claim(sc, tables)
    if sc.tables is not None:
        files += _write_tables(out, sc, tables)
    wall = time.perf_counter() - started
    report = Report(out, section51, tables, wins, rows, wall, files)
    files.append(_write_summary(out, sc, report, duration))
    if log:
        for path in files:
            log(str(path))
    return report


def _run_all(path: str, requests: list[RunRequest], duration: float | None, jobs: int,
             bar: _Progress, first: int,
             first_done: Callable[[list[RunOutcome]], None]) -> list[RunOutcome]:
    """Run every request, in worker processes when ``jobs > 1``.

    ``first_done`` gets the first ``first`` outcomes as soon as they are in (the parent process
    draws with them while the workers go on).
    """
    from .kernels import warm_up

    warm_up()  # compile or load the kernels once, before the workers fork
    work = [(path, request, duration) for request in requests]
    label = lambda r: f"{r.controller} {r.row or 'Section 5.1'} {r.factor or ''}"  # noqa: E731
    outcomes: list[RunOutcome] = []

    def collect(outcome: RunOutcome) -> None:
        outcomes.append(outcome)
        bar.advance(label(outcome.request))
        if len(outcomes) == first:
            first_done(list(outcomes))

    if jobs <= 1:
        for item in work:
            collect(_run(item))
        return outcomes
    context = multiprocessing.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    with ProcessPoolExecutor(max_workers=jobs, mp_context=context) as pool:
        futures = [pool.submit(_run, item) for item in work]
        for future in futures:  # in submission order: the Section 5.1 runs come first
            collect(future.result())
    return outcomes


# ---------------------------------------------------------------------- outputs
def _labels(sc: Scenario) -> dict[str, str]:
    return {c.name: c.label for c in sc.controllers}


def _write_results(out: Path, section51: dict[str, RunOutcome]) -> list[Path]:
    files = []
    for name, outcome in section51.items():
        if outcome.result is not None:
            path = outcome.result.save(out / "results" / f"section5_1_{name}", overwrite=True)
            files += [path, path.with_suffix(".json")]
    return files


def _write_section51_figures(out: Path, sc: Scenario, section51) -> list[Path]:
    """Figs. 4-13 from the Section 5.1 runs."""
    from . import plots
    from .perturb import LinearRamp

    labels = _labels(sc)
    folder = out / "figures"
    files = []
    runs = {labels[n]: o.result for n, o in section51.items() if o.result is not None}
    rbf = [n for n in section51 if n.startswith("fxtsmc_rbf")]
    main = section51[rbf[0]].result if rbf else next(iter(runs.values()))
    learned = {labels[n]: section51[n].result for n in rbf} or runs
    ramp = sc.plant.mass_ramp
    if ramp:
        factor = LinearRamp(ramp["start"], ramp["end"], ramp["t0"], ramp["t1"])
        files.append(plots.save(plots.mass_variation(main.t, factor, ramp["link"]),
                                folder / "fig04_mass_variation.png"))
    files.append(plots.save(plots.end_effector_path(learned), folder / "fig05_end_effector_path.png"))
    panels = [("fig06_x_position", "ee", 0, "X-axis position of the end effector"),
              ("fig07_y_position", "ee", 1, "Y-axis position of the end effector"),
              ("fig08_q1", "q", 0, "First arm - angular position"),
              ("fig09_q2", "q", 1, "Second arm - angular position"),
              ("fig10_v1", "v", 0, "First arm - angular velocity"),
              ("fig11_v2", "v", 1, "Second arm - angular velocity")]
    for name, quantity, index, title in panels:
        files.append(plots.save(plots.time_series(learned, quantity, index, title=title),
                                folder / f"{name}.png"))
    main_label = main.metadata.get("controller_label", "")
    files.append(plots.save(plots.torques(main, title=f"Control signal, {main_label}"),
                            folder / "fig12_torque.png"))
    files.append(plots.save(plots.sliding_surface(main, title=main_label),
                            folder / "fig13_sliding_surface.png"))
    return files


def _write_table_figures(out: Path, sc: Scenario, tables) -> list[Path]:
    """Figs. 14-17: the last row of Tables 2-3 (all of m1, m2, l1, l2), q1 and q2."""
    from . import plots

    if sc.tables is None or not sc.tables.rows:
        return []
    labels = _labels(sc)
    folder = out / "figures"
    files = []
    last = sc.tables.rows[-1].label
    for number, factor in ((14, 0.9), (16, 1.1)):
        compared = {labels[c]: tables[(last, factor, c)].result for c in sc.tables.controllers
                    if tables[(last, factor, c)].result is not None}
        word = "decrease" if factor < 1 else "increase"
        for joint in (0, 1):
            title = f"A {abs(factor - 1) * 100:.0f} % {word} in {last}: q{joint + 1}"
            files.append(plots.save(plots.time_series(compared, "q", joint, title=title),
                                    folder / f"fig{number + joint}_q{joint + 1}_{word}.png"))
    return files


def _paper_value(row, factor: float, controller: str) -> tuple[float, float] | None:
    base = controller if controller in ("fxtsmc", "smc", "fxtsmc_rbf") else None
    return row.paper.get(factor, {}).get(base) if base else None


def _claim(sc: Scenario, tables) -> tuple[dict[str, int], int]:
    """For each FxTSMC-RBF variant: rows where it beats FxTSMC and SMC on both joints."""
    if sc.tables is None:
        return {}, 0
    baselines = [c for c in sc.tables.controllers if not c.startswith("fxtsmc_rbf")]
    variants = [c for c in sc.tables.controllers if c.startswith("fxtsmc_rbf")]
    wins = {v: 0 for v in variants}
    rows = 0
    for factor in sc.tables.factors:
        for row in sc.tables.rows:
            rows += 1
            for v in variants:
                mine = tables[(row.label, factor, v)].rmse
                if all(np.all(mine < tables[(row.label, factor, b)].rmse) for b in baselines):
                    wins[v] += 1
    return wins, rows


def _write_tables(out: Path, sc: Scenario, tables) -> list[Path]:
    spec = sc.tables
    if spec is None:
        return []
    labels = _labels(sc)
    files = []
    for number, factor in zip((2, 3), spec.factors):
        word = "decrease" if factor < 1 else "increase"
        header = ["Parameters"]
        for c in spec.controllers:
            header += [f"{labels[c]} e1", f"{labels[c]} e2"]
        lines = [
            f"# Table {number}: RMSE [1e-3 rad] when parameters {word} by "
            f"{abs(factor - 1) * 100:.0f} %",
            "",
            "Each cell: ours / the paper's printed value (— where the paper has no such "
            "controller). Lowest of ours per column pair in **bold**. † marks a printed value "
            "we believe is a typo.",
            "",
            "| " + " | ".join(header) + " |",
            "|" + "---|" * len(header),
        ]
        rows_csv = []
        for row in spec.rows:
            values = {c: tables[(row.label, factor, c)].rmse * 1e3 for c in spec.controllers}
            best = [min(values[c][j] for c in spec.controllers) for j in (0, 1)]
            cells = [row.label]
            for c in spec.controllers:
                paper = _paper_value(row, factor, c)
                mark = row.marks.get(factor, {}).get(c, "")
                for j in (0, 1):
                    ours = _fmt(values[c][j])
                    if values[c][j] == best[j]:
                        ours = f"**{ours}**"
                    printed = "—" if paper is None else f"{paper[j]:g}" + ("†" if mark and j == 0 else "")
                    cells.append(f"{ours} / {printed}")
                    rows_csv.append([number, row.label, c, j + 1, values[c][j],
                                     "" if paper is None else paper[j], mark if j == 0 else ""])
            lines.append("| " + " | ".join(cells) + " |")
        notes = [f"† {row.label}, {labels.get(c, c)}: {text}"
                 for row in spec.rows for c, text in row.marks.get(factor, {}).items()]
        if notes:
            lines += [""] + notes
        md = out / f"table{number}.md"
        md.write_text("\n".join(lines) + "\n")
        buffer = io.StringIO()
        writer = csv.writer(buffer)
        writer.writerow(["table", "parameters", "controller", "joint", "rmse_ours_1e-3_rad",
                         "rmse_paper_1e-3_rad", "paper_note"])
        writer.writerows(rows_csv)
        path_csv = out / f"table{number}.csv"
        path_csv.write_text(buffer.getvalue())
        files += [md, path_csv]
    return files


def _write_replay(out: Path, sc: Scenario, section51) -> list[Path]:
    rbf = [n for n in section51 if n.startswith("fxtsmc_rbf") and section51[n].result is not None]
    if not rbf:
        return []
    try:
        from .playback import export_html
    except ImportError:  # pragma: no cover - meshcat is a dependency
        return []
    path = out / "replay.html"
    export_html(section51[rbf[0]].result, path, overwrite=True)
    return [path]


def _fmt(value: float) -> str:
    if not math.isfinite(value):
        return "diverged"
    return f"{value:.3g}"


def _write_summary(out: Path, sc: Scenario, report: Report, duration: float | None) -> Path:
    labels = _labels(sc)
    lines = [
        "# Section 5 reproduced",
        "",
        f"Scenario `{sc.name}` ({sc.path}); command: `fxtrbf reproduce --out {out}`"
        + (f" --duration {duration:g}" if duration else "") + ".",
        f"Total wall time: {report.wall_time:.1f} s for {len(report.section51) + len(report.tables)} "
        "runs (parallel workers).",
        "",
    ]
    if duration:
        lines += [f"**Smoke run: every run was shortened to {duration:g} s; the numbers below are "
                  "not the paper's experiment.**", ""]
    spec = sc.tables
    if report.rows and spec is not None:
        baselines = [c for c in spec.controllers if not c.startswith("fxtsmc_rbf")]
        lines += ["## The paper's claim, measured", "",
                  "Rows of Tables 2-3 where the controller has the lowest RMSE on both joints "
                  f"against {', '.join(labels[c] for c in baselines)}:",
                  ""]
        for variant, count in report.wins.items():
            lines.append(f"- **{labels[variant]}**: {count} of {report.rows} rows")
        lines.append("")
        lines += ["## Lowest RMSE per row", "", "| Table | Parameters | lowest e1 | lowest e2 |",
                  "|---|---|---|---|"]
        for number, factor in zip((2, 3), spec.factors):
            for row in spec.rows:
                cells = []
                for j in (0, 1):
                    best = min(spec.controllers,
                               key=lambda c: report.tables[(row.label, factor, c)].rmse[j])
                    value = report.tables[(row.label, factor, best)].rmse[j] * 1e3
                    cells.append(f"{labels[best]} ({_fmt(value / 1e3)} rad)")
                lines.append(f"| {number} | {row.label} | {cells[0]} | {cells[1]} |")
        lines += ["", "Full tables: [table2.md](table2.md), [table3.md](table3.md) (CSV beside "
                  "them). The paper reports ~1.2-1.7e-3 rad (e1) for FxTSMC-RBF.", ""]
    lines += ["## Section 5.1 (link-2 mass ramp)", "",
              "| Controller | RMSE e1 [rad] | RMSE e2 [rad] | max e [rad] | RMS torque [N m] | "
              "chattering [N m/tick] | wall time [s] | paper's time [s] |",
              "|---|---|---|---|---|---|---|---|"]
    for name, outcome in report.section51.items():
        result = outcome.result
        if result is None:
            continue
        paper = PAPER_WALL_TIME.get(name if name in PAPER_WALL_TIME else name.split("_residual")[0])
        if outcome.diverged:
            lines.append(f"| {labels[name]} | diverged: {outcome.diverged} |||||||")
            continue
        window = sc.metric_window if duration is None else None
        lines.append(
            f"| {labels[name]} | {outcome.rmse[0]:.3g} | {outcome.rmse[1]:.3g} | "
            f"{metrics.max_error(result, window).max():.3g} | "
            + ", ".join(f"{x:.3g}" for x in metrics.rms_torque(result, window)) + " | "
            + ", ".join(f"{x:.3g}" for x in metrics.chattering_index(result, window)) + " | "
            f"{outcome.wall_time:.3f} | {paper if paper else '—'} |"
        )
    lines += ["", "Wall time: the closed-loop simulation of one run in this process (1 kHz "
              "control, RK4); the paper's times are its MATLAB runs.", ""]
    lines += ["## Choices the paper leaves open (from the scenario file)", ""]
    lines += _choices(sc)
    lines += ["", "## Figures", ""]
    lines += [f"- [{p.name}](figures/{p.name})" for p in sorted((out / "figures").glob("*.png"))]
    path = out / "summary.md"
    path.write_text("\n".join(lines) + "\n")
    return path


def _choices(sc: Scenario) -> list[str]:
    ref = sc.reference
    lines = [
        f"- Control period {sc.dt * 1e3:g} ms (zero-order hold), RK4 with {sc.substeps} "
        f"substep(s), {sc.duration:g} s per run.",
        f"- RMSE window: {sc.metric_window} s.",
        f"- Reference: {ref}.",
        f"- Initial state: reference at t = 0 plus {sc.q_offset} rad, at rest.",
        f"- Section 5.1 plant: {sc.plant.describe()}.",
    ]
    if sc.tables is not None:
        lines.append(f"- Tables 2-3: factors {list(sc.tables.factors)}, link-2 ramp "
                     f"{'on' if sc.tables.mass_ramp else 'off'}; a length change scales the "
                     "joint offset, the centre of mass and the inertia about it (by factor^2).")
    for spec in sc.controllers:
        gains = dict(spec.gains.__dict__)
        mode = f", mode {spec.mode}" if spec.type == "fxtsmc_rbf" else ""
        text = f"- {spec.label} (`{spec.type}`{mode}): gains {gains}"
        if spec.rbf is not None:
            rbf = {k: v for k, v in spec.rbf.__dict__.items() if v is not None}
            text += f"; RBF {rbf}, W(0) = 0, update +F_W phi s^T"
        lines.append(text + ".")
    return lines
