"""``fxtrbf reproduce``: the paper's Section 5 (Figs. 4-17, Tables 2-3) in one command.

It runs every controller of a scenario file (``section5`` by default) on the Section 5.1 plant
and on the plants of Tables 2-3 (every row at every factor of the file), in parallel processes,
and writes into one folder: PNG figures, one table per factor as Markdown and CSV beside the
paper's printed values (:mod:`.paper_tables`), ``summary.md``, the metric suite of the Section
5.1 runs (``metrics.csv``, ``metrics.json``), and the Section 5.1 results (``.npz`` +
``.json``) for ``fxtrbf plot`` and ``fxtrbf play``.

The worker processes draw too: each figure and the HTML replay is an :class:`Output`, queued
as soon as the runs it shows are in, behind only a few runs (the runs it needs go first), so
that the figures are drawn while the table runs go on and both cores stay busy to the end;
this process saves the results and writes what the workers send back. ``manifest.json`` gives
the time each phase ended (``"phases"``, seconds from the start of the work).

The folder is an :class:`~.output.OutputFolder`: checked (and an earlier reproduction replaced
whole with ``force``) before the first run, every file written under a temporary name and
renamed, and ``manifest.json`` written last, only when everything else is written. An
interrupted reproduction (Ctrl-C, a crash) leaves no manifest and no truncated file.
"""

from __future__ import annotations

import csv
import functools
import io
import math
import time
from collections import deque
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Future, wait
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..analysis import metrics
from ..errors import InvalidParameter, SimulationDiverged
from ..sim.result import Result
from ..validation import check_number
from . import paper_tables
from .executors import local_pool
from .output import OutputFolder
from .progress import Progress
from .scenario import PlantSpec, Scenario, load_scenario
from .scenario.spec import TableRowSpec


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
    """What :func:`reproduce` did: its outcomes, claim counts and total wall time.

    ``phases`` gives, for each phase, when it ended [s from the start of the work]: workers
    started, Section 5.1 runs, all runs, all outputs, tables and summary (they overlap).
    """

    out: Path
    section51: dict[str, RunOutcome]
    tables: dict[tuple[str | None, float | None, str], RunOutcome]
    wins: dict[str, int]
    rows: int
    wall_time: float
    files: list[Path]
    phases: dict[str, float] = field(default_factory=dict)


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
        out: Output folder; created if missing (:class:`~.output.OutputFolder`).
        scenario: Scenario name or file (must have a ``[tables]`` section).
        duration: Shorten every run to this many seconds [s] (smoke tests); default: the file's.
        jobs: Worker processes (1 runs in this process).
        force: Replace an earlier fxtrbf output in ``out`` as a whole (its files are removed
            before the first run; files fxtrbf did not write are never touched).
        progress: Show a progress bar on stderr.
        html: Also write the self-contained HTML replay of the FxTSMC-RBF run.
        log: Called with one line per written file (default: nothing).

    Returns:
        What was run and written; ``out/manifest.json`` lists every file with its SHA-256 and
        the runs that diverged (``"diverged"``).

    Raises:
        OutputExists: ``out`` is a file, holds files fxtrbf did not write, or holds an earlier
            output and ``force`` is false.
        OutputNotWritable: ``out`` cannot be written (found before the first run).
        InvalidParameter: ``duration``, ``jobs`` or a flag out of range (before ``out`` is
            created).
    """
    # every argument is checked before ``out`` is created or a worker starts
    if isinstance(jobs, bool) or not isinstance(jobs, int) or not 1 <= jobs <= 256:
        raise InvalidParameter(f"jobs (--jobs) must be an integer in [1, 256], got {jobs!r}")
    if duration is not None:
        duration = check_number("duration (--duration)", duration, low=0.0, low_open=True,
                                unit="s")
    for name, flag in (("force", force), ("progress", progress), ("html", html)):
        if not isinstance(flag, bool):
            raise InvalidParameter(f"{name} must be True or False, got {flag!r}")
    sc = load_scenario(scenario)
    folder = OutputFolder(out, "reproduce", force=force)
    out = folder.root
    requests = _requests(sc)
    outputs = _outputs(sc, requests, html)
    started = time.perf_counter()
    phases: dict[str, float] = {}

    def mark(phase: str) -> None:
        phases[phase] = time.perf_counter() - started

    bar = Progress(len(requests) + len(outputs), progress, what="steps", title="reproduce")
    files: list[Path] = []
    section51: dict[str, RunOutcome] = {}
    first = len(sc.controllers)

    def run_done(index: int, outcomes: dict[int, RunOutcome]) -> None:
        bar.advance(1, _label(requests[index]))
        if not section51 and all(i in outcomes for i in range(first)):
            mark("Section 5.1 runs")
            section51.update({outcomes[i].request.controller: outcomes[i] for i in range(first)})
            bar.show("saving the Section 5.1 results ...")
            files.extend(_write_results(folder, section51))
            files.extend(_write_metrics(folder, section51, sc.metric_window if duration is None
                                        else None))

    written: dict[int, Path] = {}

    def output_done(index: int, content: bytes | str) -> None:
        written[index] = _write_output(folder, outputs[index].name, content)
        bar.advance(1, outputs[index].name)

    outcomes = _run_all(str(sc.path), requests, duration, jobs, outputs, run_done, output_done,
                        mark)
    files += [written[i] for i in sorted(written)]  # in the plan's order, however they finished
    tables: dict[tuple[str | None, float | None, str], RunOutcome] = {
        (o.request.row, o.request.factor, o.request.controller): o
        for o in outcomes if o.request.row is not None}
    wins, rows = _claim(sc, tables)
    if sc.tables is not None:
        files += _write_tables(folder, sc, tables)
    wall = time.perf_counter() - started
    report = Report(out, section51, tables, wins, rows, wall, files, phases)
    files.append(_write_summary(folder, sc, report, duration))
    mark("tables and summary")
    diverged = [_label(o.request) for o in outcomes if o.diverged]
    folder.finish(scenario=str(sc.path), duration=duration, runs=len(outcomes), diverged=diverged,
                  phases={name: round(value, 3) for name, value in phases.items()})
    if log:
        for path in files:
            log(str(path))
    return report


def _requests(sc: Scenario) -> list[RunRequest]:
    """Every run: the Section 5.1 plant first, then every table row at every factor.

    The last row of the tables (drawn in Figs. 14-17) keeps its results.
    """
    requests = [RunRequest(c.name, sc.plant, keep_result=True) for c in sc.controllers]
    if sc.tables is not None:
        last_row = sc.tables.rows[-1].label if sc.tables.rows else None
        for row, factor, plant in sc.table_cases():
            for name in sc.tables.controllers:
                requests.append(RunRequest(name, plant, row.label, factor,
                                           keep_result=row.label == last_row))
    return requests


def _label(request: RunRequest) -> str:
    """A run in a line: controller, then the table row and factor or Section 5.1."""
    where = f"{request.row} x{request.factor:g}" if request.row is not None else "Section 5.1"
    return f"{request.controller} {where}"


def _run_all(path: str, requests: list[RunRequest], duration: float | None, jobs: int,
             outputs: list[Output], run_done: Callable[[int, dict[int, RunOutcome]], None],
             output_done: Callable[[int, bytes | str], None],
             mark: Callable[[str], None]) -> list[RunOutcome]:
    """Run every request and draw every output, in worker processes when ``jobs > 1``.

    The runs an output draws from go first (:func:`_run_order`), and only
    :data:`RUNS_AHEAD` runs per worker wait in the pool at a time: an output is queued as soon
    as its runs are in, behind a few runs, not behind all of them. The figures are then drawn
    while the other runs go on, and the work ends on runs of ~50 ms rather than on figures of
    ~0.3 s, so that both cores stay busy to the end. The outputs of the same runs go to a
    worker together, :data:`OUTPUTS_PER_CALL` at a time, with the runs sent once for them all
    (a Section 5.1 result is 4.8 MB to pickle, send and unpickle). This process gets
    ``run_done(index, outcomes so far)`` after each run and ``output_done(index, PNG bytes or
    HTML text)`` after each output (it writes them), in the order they finish; ``mark(phase)``
    when the workers are started, the runs are all in and the outputs are all drawn.
    """
    work = [(path, request, duration) for request in requests]
    order = _run_order(requests, outputs)
    outcomes: dict[int, RunOutcome] = {}
    drawn: set[int] = set()

    def ready() -> list[tuple[tuple[int, ...], tuple[list[Output], list[Result]]]]:
        """The outputs not yet started whose runs are all in, as calls of :func:`_draw`.

        Each call is ``(output indices, (outputs, the runs they all draw from))``.
        """
        new = [i for i, output in enumerate(outputs)
               if i not in drawn and all(k in outcomes for k in output.runs)]
        drawn.update(new)
        by_runs: dict[tuple[int, ...], list[int]] = {}
        for i in new:
            by_runs.setdefault(outputs[i].runs, []).append(i)
        calls = []
        for runs, members in by_runs.items():
            results = [_result_of(outcomes[k]) for k in runs]
            for start in range(0, len(members), OUTPUTS_PER_CALL):
                part = tuple(members[start:start + OUTPUTS_PER_CALL])
                calls.append((part, ([outputs[i] for i in part], results)))
        return calls

    if jobs <= 1:
        from ..sim.kernels import warm_up

        warm_up()  # compile or load every kernel now: the runs then take the compiled loop
        mark("workers started")
        for index in order:
            outcomes[index] = _run(work[index])
            run_done(index, outcomes)
            for indices, call in ready():
                for i, content in zip(indices, _draw(call)):
                    output_done(i, content)
        mark("all runs")
        mark("all outputs")
        return [outcomes[i] for i in range(len(work))]
    if outputs:
        from ..analysis import plots

        plots.prepare()  # import matplotlib once here: the workers fork with it
    with local_pool(jobs) as pool:  # forked with every kernel loaded (on Linux)
        waiting = deque(order)
        runs: dict[Future, int] = {}  # the runs in the pool, by future

        def submit_runs() -> None:
            while waiting and len(runs) < RUNS_AHEAD * jobs:
                index = waiting.popleft()
                runs[pool.submit(_run, work[index])] = index

        submit_runs()
        mark("workers started")
        pending: dict[Future, tuple[int, ...]] = {}  # the outputs being drawn
        try:
            while runs or pending:
                done, _ = wait([*runs, *pending], return_when=FIRST_COMPLETED)
                for future in sorted((f for f in done if f in runs), key=runs.__getitem__):
                    index = runs.pop(future)
                    outcomes[index] = future.result()
                    run_done(index, outcomes)
                    if len(outcomes) == len(work):
                        mark("all runs")
                    pending.update({pool.submit(_draw, call): indices
                                    for indices, call in ready()})
                submit_runs()
                for future in [f for f in done if f in pending]:
                    for i, content in zip(pending.pop(future), future.result()):
                        output_done(i, content)
            mark("all outputs")
        except BaseException:  # Ctrl-C or a failure: drop the queued work, do not wait for it
            pool.shutdown(wait=False, cancel_futures=True)
            raise
    return [outcomes[i] for i in range(len(work))]


#: Runs per worker that wait in the pool at most (:func:`_run_all`): enough that a worker
#: never waits for this process to hand it the next, few enough that an output queued behind
#: them starts soon.
RUNS_AHEAD = 2


def _run_order(requests: list[RunRequest], outputs: list[Output]) -> list[int]:
    """The order to run the requests in: those the outputs wait for first.

    The Section 5.1 runs, then the other runs the outputs draw from (the last table row, of
    Figs. 14-17), then the rest in the plan's order.
    """
    section51 = [i for i, request in enumerate(requests) if request.row is None]
    first = list(dict.fromkeys([*section51, *(i for output in outputs for i in output.runs)]))
    taken = set(first)
    return first + [i for i in range(len(requests)) if i not in taken]


def _result_of(outcome: RunOutcome) -> Result:
    if outcome.result is None:  # pragma: no cover - the plan draws only from kept results
        raise RuntimeError(f"{_label(outcome.request)} kept no result to draw")
    return outcome.result


# ---------------------------------------------------------------------- outputs
def _write_metrics(folder: OutputFolder, section51: dict[str, RunOutcome], window) -> list[Path]:
    """``metrics.csv`` and ``metrics.json``: the whole metric suite of the Section 5.1 runs."""
    from .track import metrics_files

    table, summaries = metrics_files(
        {name: o.result for name, o in section51.items() if o.result is not None}, window)
    return [folder.write_text("metrics.csv", table), folder.write_text("metrics.json", summaries)]


def _labels(sc: Scenario) -> dict[str, str]:
    return {c.name: c.label for c in sc.controllers}


def _write_results(folder: OutputFolder, section51: dict[str, RunOutcome]) -> list[Path]:
    files = []
    for name, outcome in section51.items():
        if outcome.result is not None:
            path = folder.save_result(outcome.result, f"results/section5_1_{name}")
            files += [path, path.with_suffix(".json")]
    return files


@dataclass(frozen=True)
class Output:
    """A file drawn from runs once they are in: a figure (PNG) or the HTML replay.

    Attributes:
        name: Its path in the output folder (``figures/fig06_x_position.png``).
        runs: The requests it is drawn from (indices into the list of runs).
        labels: The legend label of each of those runs.
        draw: A module-level function ``draw(runs, *args)`` of the runs by label, returning
            the file's content; module-level, so that a worker process can be sent it.
        args: What else ``draw`` takes.
    """

    name: str
    runs: tuple[int, ...]
    labels: tuple[str, ...]
    draw: Callable[..., bytes | str]
    args: tuple = ()


#: Outputs one worker call draws at most (:func:`_run_all`): outputs of the same runs go
#: together, so that the runs are sent once for them; three keep both workers busy to the end.
OUTPUTS_PER_CALL = 3


def _draw(call: tuple[list[Output], list[Result]]) -> list[bytes | str]:
    """The contents of outputs that draw from the same runs (in a worker process, or here)."""
    outputs, results = call
    return [output.draw(dict(zip(output.labels, results)), *output.args) for output in outputs]


def _outputs(sc: Scenario, requests: list[RunRequest], html: bool) -> list[Output]:
    """Figs. 4-17 and the replay, each with the runs it is drawn from.

    Figs. 4-13 and the replay draw from the Section 5.1 runs (the first requests): the
    FxTSMC-RBF variants where there are any, else every controller. Figs. 14-17 draw from the
    last table row, per factor: the paper's factors 0.9 and 1.1 give Figs. 14-15 and 16-17;
    other factors get figures named after the factor.
    """
    labels = _labels(sc)
    section51 = {c.name: i for i, c in enumerate(sc.controllers)}
    rbf = [n for n in section51 if sc.controller(n).kind == "fxtsmc_rbf"]
    learned = rbf or list(section51)
    main = learned[0]

    def output(name: str, names: list[str], draw: Callable[..., bytes | str], *args) -> Output:
        return Output(name, tuple(section51[n] for n in names), tuple(labels[n] for n in names),
                      draw, args)

    plan = []
    ramp = sc.plant.mass_ramp
    if ramp:
        plan.append(output("figures/fig04_mass_variation.png", [main], _mass_variation, ramp))
    plan.append(output("figures/fig05_end_effector_path.png", learned, _end_effector_path))
    for name, quantity, index, title in (
            ("fig06_x_position", "ee", 0, "X-axis position of the end effector"),
            ("fig07_y_position", "ee", 1, "Y-axis position of the end effector"),
            ("fig08_q1", "q", 0, "First arm - angular position"),
            ("fig09_q2", "q", 1, "Second arm - angular position"),
            ("fig10_v1", "v", 0, "First arm - angular velocity"),
            ("fig11_v2", "v", 1, "Second arm - angular velocity")):
        plan.append(output(f"figures/{name}.png", learned, _time_series, quantity, index, title))
    plan.append(output("figures/fig12_torque.png", [main], _torques))
    plan.append(output("figures/fig13_sliding_surface.png", [main], _sliding_surface))
    if html and rbf:
        plan.append(output("replay.html", [rbf[0]], _replay))
    if sc.tables is None or not sc.tables.rows:
        return plan
    last = sc.tables.rows[-1].label
    for factor in sc.tables.factors:
        compared = [(i, labels[r.controller]) for i, r in enumerate(requests)
                    if r.row == last and r.factor == factor]
        number = {0.9: 14, 1.1: 16}.get(factor)
        word = "decrease" if factor < 1 else "increase"
        for joint in (0, 1):
            title = f"A {_describe_factor(factor)} in {last}: q{joint + 1}"
            name = (f"fig{number + joint}_q{joint + 1}_{word}" if number
                    else f"fig_q{joint + 1}_x{factor:g}")
            plan.append(Output(f"figures/{name}.png", tuple(i for i, _ in compared),
                               tuple(label for _, label in compared), _time_series,
                               ("q", joint, title)))
    return plan


def _write_output(folder: OutputFolder, name: str, content: bytes | str) -> Path:
    """Write an output's content as ``name`` (atomically)."""
    if isinstance(content, str):
        return folder.write_text(name, content)
    return folder.write_bytes(name, content)


# The drawing functions of the outputs: the runs by label -> the file's content.
def _mass_variation(runs: dict[str, Result], ramp) -> bytes:
    """Fig. 4: the link's mass over the time of the (first) run."""
    from ..analysis import plots

    first = next(iter(runs.values()))
    return plots.png(plots.mass_variation(first.t, ramp.factor(), ramp.link))


def _end_effector_path(runs: dict[str, Result]) -> bytes:
    from ..analysis import plots

    return plots.png(plots.end_effector_path(runs))


def _time_series(runs: dict[str, Result], quantity: str, index: int, title: str) -> bytes:
    from ..analysis import plots

    return plots.png(plots.time_series(runs, quantity, index, title=title))


def _torques(runs: dict[str, Result]) -> bytes:
    from ..analysis import plots

    main = next(iter(runs.values()))
    label = main.metadata.get("controller_label", "")
    return plots.png(plots.torques(main, title=f"Control signal, {label}"))


def _sliding_surface(runs: dict[str, Result]) -> bytes:
    from ..analysis import plots

    main = next(iter(runs.values()))
    return plots.png(plots.sliding_surface(main, title=main.metadata.get("controller_label", "")))


def _replay(runs: dict[str, Result]) -> str:
    """The self-contained HTML replay of the (first) run."""
    from ..analysis.playback import replay_html

    return replay_html(next(iter(runs.values())))


def table_name(factor: float) -> str:
    """The file stem of the table of ``factor``: the paper's number where it has one."""
    number = paper_tables.PAPER_TABLE_NUMBERS.get(factor)
    return f"table{number}" if number else f"table_x{factor:g}"


def _describe_factor(factor: float) -> str:
    word = "decrease" if factor < 1 else "increase"
    return f"{abs(factor - 1) * 100:.0f} % {word}"


def _paper(sc: Scenario, row: TableRowSpec, factor: float,
           name: str) -> tuple[tuple[float, float] | None, str]:
    """The paper's printed value for one of our controllers in a row, and our mark on it."""
    spec = sc.controller(name)
    key = paper_tables.row_key(row.mass, row.length)
    return (paper_tables.printed_value(key, factor, spec.kind, spec.mode),
            paper_tables.mark(key, factor, spec.kind, spec.mode))


def _claim(sc: Scenario, tables) -> tuple[dict[str, int], int]:
    """For each FxTSMC-RBF variant: rows where it beats every other controller on both joints."""
    if sc.tables is None:
        return {}, 0
    variants = [c for c in sc.tables.controllers if sc.controller(c).kind == "fxtsmc_rbf"]
    baselines = [c for c in sc.tables.controllers if c not in variants]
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


def _agreement(sc: Scenario, tables) -> list[str]:
    """Lines that say, pair by pair, where our ranking of two controllers agrees with the paper's."""
    spec = sc.tables
    if spec is None:
        return []
    labels = _labels(sc)
    lines = []
    names = list(spec.controllers)
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            for joint in (0, 1):
                agree = disagree = 0
                ours_a = paper_a = 0
                for row in spec.rows:
                    for factor in spec.factors:
                        pa, _ = _paper(sc, row, factor, a)
                        pb, _ = _paper(sc, row, factor, b)
                        if pa is None or pb is None:
                            continue
                        ours = tables[(row.label, factor, a)].rmse[joint] < \
                            tables[(row.label, factor, b)].rmse[joint]
                        paper = pa[joint] < pb[joint]
                        ours_a += ours
                        paper_a += paper
                        agree += ours == paper
                        disagree += ours != paper
                total = agree + disagree
                if total == 0:
                    continue
                if disagree == 0:
                    verdict = "we agree in every cell"
                elif disagree > agree:
                    verdict = f"**we disagree**: {disagree} of {total} cells ranked the other way"
                else:
                    verdict = f"we mostly agree: {disagree} of {total} cells ranked the other way"
                lines.append(
                    f"- e{joint + 1}, {labels[a]} vs {labels[b]}: the paper has {labels[a]} lower "
                    f"in {paper_a} of {total} cells, we have it lower in {ours_a}; {verdict}."
                )
    return lines


def _write_tables(folder: OutputFolder, sc: Scenario, tables) -> list[Path]:
    spec = sc.tables
    if spec is None:
        return []
    labels = _labels(sc)
    files = []
    for factor in spec.factors:
        name = table_name(factor)
        number = paper_tables.PAPER_TABLE_NUMBERS.get(factor)
        header = ["Parameters"]
        for c in spec.controllers:
            header += [f"{labels[c]} e1", f"{labels[c]} e2"]
        title = f"Table {number}" if number else f"Factor {factor:g}"
        lines = [
            f"# {title}: RMSE [1e-3 rad] when parameters change by {_describe_factor(factor)}",
            "",
            "Each cell: ours / the paper's printed value (— where the paper has none: our "
            "residual mode, or a row or factor the paper does not have). Lowest of ours per "
            "joint in **bold**. † marks a printed value we believe is a typo.",
            "",
            "| " + " | ".join(header) + " |",
            "|" + "---|" * len(header),
        ]
        rows_csv = []
        notes = []
        for row in spec.rows:
            values = {c: tables[(row.label, factor, c)].rmse * 1e3 for c in spec.controllers}
            best = [min(values[c][j] for c in spec.controllers) for j in (0, 1)]
            cells = [row.label]
            for c in spec.controllers:
                paper, mark = _paper(sc, row, factor, c)
                if mark:
                    notes.append(f"† {row.label}, {labels[c]}: {mark}")
                for j in (0, 1):
                    ours = _fmt(values[c][j])
                    if values[c][j] == best[j]:
                        ours = f"**{ours}**"
                    printed = "—" if paper is None else f"{paper[j]:g}" + ("†" if mark and j == 0 else "")
                    cells.append(f"{ours} / {printed}")
                    rows_csv.append([title, row.label, c, j + 1, values[c][j],
                                     "" if paper is None else paper[j], mark if j == 0 else ""])
            lines.append("| " + " | ".join(cells) + " |")
        if notes:
            lines += [""] + notes
        md = folder.write_text(f"{name}.md", "\n".join(lines) + "\n")
        buffer = io.StringIO()
        writer = csv.writer(buffer)
        writer.writerow(["table", "parameters", "controller", "joint", "rmse_ours_1e-3_rad",
                         "rmse_paper_1e-3_rad", "paper_note"])
        writer.writerows(rows_csv)
        files += [md, folder.write_text(f"{name}.csv", buffer.getvalue())]
    return files


def _fmt(value: float) -> str:
    if not math.isfinite(value):
        return "diverged"
    return f"{value:.3g}"


def _write_summary(folder: OutputFolder, sc: Scenario, report: Report,
                   duration: float | None) -> Path:
    labels = _labels(sc)
    lines = [
        "# Section 5 reproduced",
        "",
        f"Scenario `{sc.name}` ({sc.path}); command: `fxtrbf reproduce --out {folder.root}`"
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
        variants = [c for c in spec.controllers if sc.controller(c).kind == "fxtsmc_rbf"]
        baselines = [c for c in spec.controllers if c not in variants]
        lines += ["## The paper's claim, measured", "",
                  "Table cells (row x factor) where the controller has the lowest RMSE on both "
                  f"joints against {', '.join(labels[c] for c in baselines)}:",
                  ""]
        for variant, count in report.wins.items():
            lines.append(f"- **{labels[variant]}**: {count} of {report.rows} cells")
        lines += ["", "## Where we agree and disagree with the paper", "",
                  "For each pair of controllers the paper also ran, and each joint: how often "
                  "each ranks one below the other over the table cells.", ""]
        lines += _agreement(sc, report.tables) or ["- (no printed values for these rows and "
                                                   "factors)"]
        lines += ["", "## Lowest RMSE per cell", "", "| Table | Parameters | lowest e1 | lowest e2 |",
                  "|---|---|---|---|"]
        for factor in spec.factors:
            for row in spec.rows:
                cells = []
                for j in (0, 1):
                    best = min(spec.controllers,
                               key=lambda c: report.tables[(row.label, factor, c)].rmse[j])
                    value = report.tables[(row.label, factor, best)].rmse[j]
                    cells.append(f"{labels[best]} ({_fmt(value)} rad)")
                lines.append(f"| {table_name(factor)} | {row.label} | {cells[0]} | {cells[1]} |")
        links = ", ".join(f"[{table_name(f)}.md]({table_name(f)}.md)" for f in spec.factors)
        lines += ["", f"Full tables: {links} (CSV beside them).", ""]
    lines += ["## Section 5.1 (link-2 mass ramp)", "",
              "| Controller | RMSE e1 [rad] | RMSE e2 [rad] | max e [rad] | RMS torque [N m] | "
              "mean abs(dtau) [N m/tick] | TV [N m/s] | power > 20 Hz | wall time [s] | "
              "paper's time [s] |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    for name, outcome in report.section51.items():
        result = outcome.result
        if result is None:
            continue
        kind = sc.controller(name)
        paper = paper_tables.PAPER_WALL_TIME.get(paper_tables.printed_kind(kind.kind, kind.mode) or "")
        if outcome.diverged:
            lines.append(f"| {labels[name]} | diverged: {outcome.diverged} |||||||||")
            continue
        window = sc.metric_window if duration is None else None
        lines.append(
            f"| {labels[name]} | {outcome.rmse[0]:.3g} | {outcome.rmse[1]:.3g} | "
            f"{metrics.max_error(result, window).max():.3g} | "
            + ", ".join(f"{x:.3g}" for x in metrics.rms_torque(result, window)) + " | "
            + ", ".join(f"{x:.3g}" for x in metrics.torque_change_per_tick(result, window)) + " | "
            + ", ".join(f"{x:.3g}" for x in metrics.total_variation_rate(result, window)) + " | "
            + ", ".join(f"{x:.2g}" for x in metrics.high_frequency_power_fraction(result, window))
            + f" | {outcome.wall_time:.3f} | {paper if paper else '—'} |"
        )
    lines += ["", "Wall time: the closed-loop simulation of one run in this process (1 kHz "
              "control, RK4); the paper's times are its MATLAB runs.", ""]
    lines += ["## Choices the paper leaves open (from the scenario file)", ""]
    lines += _choices(sc)
    lines += ["", "## Figures", ""]
    lines += [f"- [{p.name}](figures/{p.name})" for p in sorted(report.files) if p.suffix == ".png"]
    return folder.write_text("summary.md", "\n".join(lines) + "\n")


def _choices(sc: Scenario) -> list[str]:
    ref = sc.reference
    lines = [
        f"- Control period {sc.dt * 1e3:g} ms (zero-order hold), RK4 with "
        f"{sc.substeps or 'as many'} substep(s){'' if sc.substeps else ' as the plant needs'}, "
        f"{sc.duration:g} s per run.",
        f"- RMSE window: {sc.metric_window} s.",
        f"- Reference: {ref}.",
        f"- Initial state: reference at t = 0 plus {sc.q_offset} rad, at rest.",
        f"- Section 5.1 plant: {sc.plant.describe()}.",
    ]
    if sc.tables is not None:
        lines.append(f"- Tables: factors {list(sc.tables.factors)}, link-2 ramp "
                     f"{'on' if sc.tables.mass_ramp else 'off'}; a length change scales the "
                     "joint offset, the centre of mass and the inertia about it (by factor^2).")
    for spec in sc.controllers:
        gains = dict(spec.gains.__dict__)
        mode = f", mode {spec.mode}" if spec.adaptive else ""
        text = f"- {spec.label} (`{spec.kind}`{mode}): gains {gains}"
        if spec.rbf is not None:
            rbf = {k: v for k, v in spec.rbf.__dict__.items() if v is not None}
            text += f"; RBF {rbf}, W(0) = 0, update +F_W phi s^T"
        lines.append(text + ".")
    return lines
