"""Running a campaign: check, store the samples, run what is missing, report, mark complete.

:func:`run_campaign` is ``fxtrbf campaign`` in Python. Its steps:

1. Read and check the campaign file, then build every controller once on the nominal model and
   check the reference against its limits: a bad file fails here, before any worker starts.
2. Prepare ``out`` (:class:`~fxtrbf.app.output.OutputFolder`): new, or ``--resume`` of the same
   campaign (the stored fingerprint of the file, its scenario and the overrides must match), or
   ``--force`` to replace an earlier output whole.
3. Draw and store every sample (new campaign), then send the (sample, controller) pairs that have
   no row yet, in chunks, to this process, a local pool or a Dask cluster; commit each chunk.
4. Write the report, the exports and the worst samples, then ``manifest.json``.
"""

from __future__ import annotations

import contextlib
import shlex
from concurrent.futures import Executor
from pathlib import Path

import numpy as np

from ...errors import CampaignDatabaseError, FxtrbfError, InvalidParameter, InvalidScenario
from ...version import __version__
from ..executors import cluster_executor
from ..output import OutputFolder
from ..progress import Progress
from ..scenario.reader import as_given
from .evaluate import Chunk
from .execute import run_chunks
from .load import load_campaign
from .report import write_report
from .results import DATABASE, CampaignResults, results_from_store
from .sampling import draw_samples
from .spec import CampaignSpec
from .store import CampaignStore

#: Largest number of local worker processes.
MAX_WORKERS = 256


def run_campaign(
    campaign: str | Path | CampaignSpec,
    out: str | Path,
    *,
    samples: int | None = None,
    duration: float | None = None,
    dt: float | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    executor: Executor | None = None,
    resume: bool = False,
    force: bool = False,
    progress: bool = False,
    report: bool = True,
) -> CampaignResults:
    """Run a campaign into the folder ``out`` and return its results.

    Args:
        campaign: A packaged campaign name, a campaign file, or a :class:`CampaignSpec`.
        out: Output folder (``campaign.sqlite``, ``report.md``, figures, ``worst/``).
        samples: Override the file's number of samples.
        duration: Override the scenario's run duration [s].
        dt: Override the control period [s].
        workers: Local worker processes (1: in this process).
        scheduler: Address of a Dask scheduler (``tcp://HOST:PORT``); overrides ``workers``.
        executor: Any ``concurrent.futures`` executor to run chunks on (a Dask client's, say).
        resume: Go on with the unfinished (or finished) campaign in ``out``.
        force: Replace an earlier output in ``out`` whole.
        progress: Show a progress bar with ETA on stderr.
        report: Write the report, figures and worst samples (False: database only).

    Raises:
        InvalidScenario: A bad campaign or scenario file.
        InvalidParameter: Bad options (workers, scheduler address).
        OutputExists: ``out`` holds an earlier output and neither ``resume`` nor ``force``.
        CampaignDatabaseError: ``resume`` on a database of another campaign, corrupt or foreign.
        CampaignInterrupted: Ctrl-C or workers that kept dying; what was stored is kept.
    """
    check_run_options(workers, resume, force)
    if scheduler is not None and executor is not None:
        raise InvalidParameter("give scheduler= or executor=, not both")
    if isinstance(campaign, CampaignSpec):
        if samples is not None or duration is not None or dt is not None:
            raise InvalidParameter("samples=, duration= and dt= apply to a campaign file; change "
                                   "a CampaignSpec with dataclasses.replace")
        spec = campaign
    else:
        spec = load_campaign(campaign, samples=samples, duration=duration, dt=dt)
    preflight(spec)
    if resume:
        check_resumable(Path(out) / DATABASE, spec)
    with contextlib.ExitStack() as stack:
        if scheduler is not None and executor is None:
            executor = stack.enter_context(cluster_executor(scheduler))  # reachable, or fail now
        folder = OutputFolder(out, "campaign", force=force, resume=resume)
        store = stack.enter_context(contextlib.closing(_open_store(folder, spec)))
        todo = missing_work(store, spec)
        bar = Progress(sum(len(c) for _, _, c in todo), progress)

        def commit(rows: list[dict]) -> None:
            store.add_runs(rows)
            bar.advance(len(rows))

        chunks = [Chunk(spec, tuple(todo[i:i + spec.chunk])) for i in range(0, len(todo), spec.chunk)]
        run_chunks(chunks, commit, workers=workers, executor=executor)
        results = results_from_store(store, settings=report_settings(spec))
    if report:
        write_report(results, folder, spec, _command(spec, out))
    runs = sum(int(np.sum(results.complete(c))) for c in results.controllers)
    folder.finish(campaign=spec.name, samples=len(results.samples), runs=runs)
    return results


def check_run_options(workers: int, resume: bool, force: bool) -> None:
    """Refuse a bad worker count, or ``resume`` with ``force`` (campaigns and tuning).

    Raises:
        InvalidParameter: The option and its valid values.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= MAX_WORKERS:
        raise InvalidParameter(f"workers must be an integer in [1, {MAX_WORKERS}], got {workers!r}")
    if resume and force:
        raise InvalidParameter("give --resume (go on) or --force (start again), not both")


def preflight(spec: CampaignSpec) -> None:
    """Build each controller on the nominal model and check the reference, before any worker.

    Raises:
        InvalidScenario: A controller refuses its period along the reference (its own check), or
            the reference leaves the model's limits; the message names the controller.
    """
    sc = spec.scenario
    nominal, reference = sc.nominal_and_reference()
    times = np.linspace(0.0, sc.duration, 101)
    table = reference.tabulate(times)
    points = sc.period_points(reference)  # those of the runs' own check
    for name in spec.controllers:
        try:
            controller = sc.controller(name).build(nominal, sc.dt, operating_points=points)
            reference.check_limits(controller.model, times, table=table)
        except InvalidScenario:
            raise
        except FxtrbfError as error:
            raise InvalidScenario(f"{spec.path or spec.name}: controller {name!r}: {error}") from error


def missing_work(store: CampaignStore, spec: CampaignSpec) -> list[tuple[int, dict, tuple[str, ...]]]:
    """``(sample, parameters, controllers)`` for every sample with a controller still to run."""
    done = store.done()
    ids, values = store.samples()
    work = []
    for sample, row in zip(ids, values):
        left = tuple(c for c in spec.controllers if (int(sample), c) not in done)
        if left:
            work.append((int(sample), dict(zip(spec.columns, map(float, row))), left))
    return work


def check_resumable(path: Path, spec: CampaignSpec) -> None:
    """Refuse to resume from a database of another campaign (before the folder is touched).

    Raises:
        CampaignDatabaseError: The database is foreign, corrupt, or its fingerprint (campaign
            file, scenario file, ``samples`` and ``duration`` overrides) differs from ``spec``'s.
    """
    if not path.exists():
        return
    store = CampaignStore.open(path)
    try:
        if store.meta("fingerprint") != spec.fingerprint:
            raise CampaignDatabaseError(
                f"{path} belongs to another campaign (what varies, its scenario, --samples, "
                "--duration or --dt differ from this run's); resume with the same file and options, or "
                "pass --force to start again, or choose another --out")
    finally:
        store.close()


def _open_store(folder: OutputFolder, spec: CampaignSpec) -> CampaignStore:
    path = folder.path(DATABASE)
    folder.adopt(DATABASE)
    folder.adopt(DATABASE + "-journal")
    if path.exists():
        check_resumable(path, spec)
        return CampaignStore.open(path)
    return CampaignStore.create(path, spec.fingerprint, spec.source_text, spec.columns,
                                draw_samples(spec), __version__, report_settings(spec))


def report_settings(spec: CampaignSpec) -> dict:
    """What a report needs besides the runs: controllers, labels, success bound (JSON-ready)."""
    return {
        "name": spec.name, "controllers": list(spec.controllers),
        "labels": {c.name: c.label for c in spec.scenario.controllers},
        "success_rmse": spec.success_rmse, "settling_band": spec.settling_band,
        "sampler": spec.sampler, "seed": spec.seed, "samples": spec.samples,
    }


def _command(spec: CampaignSpec, out: str | Path) -> str:
    return shlex.join(["fxtrbf", "campaign", as_given(spec.path, "campaigns") if spec.path
                       else spec.name, "--out", str(out),
                       *spec.options])
