"""Running a gain-tuning study with optuna: trials on training plants, robust cost, pruning.

The driver asks optuna for a trial, builds its controller (the controller's own period check
may refuse it: pruned at once, with the reason), and sends one task per training sample to the
same executors as campaigns (this process, a local pool, a Dask cluster). As a trial's samples
come back it is

- **pruned** when a run diverged or failed, when its saturated fraction passes
  ``max_saturation``, when it chatters more than ``max_chattering`` times the defaults on the
  same plants, or when optuna's median pruner finds its running cost worse than the
  median of earlier trials at the same step (each reason kept in the trial's ``prune_reason``);
- **told** its robust statistic (the ``quantile`` of the per-sample cost) when all are done.

Trial 0 runs the scenario's own gains: its per-sample medians normalise the cost's metrics.
The study lives in ``DIR/study.sqlite`` (optuna's RDB storage); the driver works on a copy in
memory and writes each trial to the file as it starts and ends (:mod:`.record`): a killed driver
loses only the trials in flight, which a resumed study runs again with the same gains.
"""

from __future__ import annotations

import contextlib
import dataclasses
import math
import warnings
from collections import deque
from collections.abc import Callable
from concurrent.futures import FIRST_COMPLETED, Executor, Future, wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any

import numpy as np

from ...errors import CampaignDatabaseError, FxtrbfError, InvalidParameter
from ..campaign.evaluate import Chunk, run_chunk
from ..campaign.sampling import draw_samples
from ..campaign.statistics import quantiles
from ..executors import CampaignInterrupted, cluster_executor, local_pool
from ..progress import Progress
from .record import StudyRecord
from .spec import TuneSpec

STUDY_FILE = "study.sqlite"
#: Training samples a trial reports before the median rule may prune it.
WARMUP_STEPS = 2


class _Deferred(Executor):
    """This process as an executor (``workers = 1``), running a task when the driver asks.

    Tasks run one by one in :meth:`run_next`, so the runs left of a pruned trial never run.
    """

    def __init__(self) -> None:
        self._queue: deque[tuple[Future, Callable, tuple]] = deque()

    def submit(self, fn, /, *args, **kwargs):  # type: ignore[override]
        future: Future = Future()
        self._queue.append((future, fn, args))
        return future

    def run_next(self) -> None:
        """Run the oldest task not cancelled."""
        while self._queue:
            future, fn, args = self._queue.popleft()
            if future.set_running_or_notify_cancel():
                try:
                    future.set_result(fn(*args))
                except Exception as error:  # noqa: BLE001 - handed over through the future
                    future.set_exception(error)
                return


@dataclasses.dataclass
class _Active:
    """A trial in flight: its optuna trial, its futures and the rows back so far.

    ``defaults``: it runs the scenario's own gains (trial 0).
    """

    trial: Any
    defaults: bool
    futures: dict[Future, int]
    rows: dict[int, dict] = dataclasses.field(default_factory=dict)
    reported: int = 0


def optuna_study(spec: TuneSpec, storage_path: Path):
    """Create or load the optuna study in ``storage_path`` (refusing another study's file).

    Returns ``(study, storage)``: the study and the file's :func:`sqlite_storage`, which the
    caller goes on with (each opening checks the file's schema, ~0.3 s before the first trial).
    """
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    existed = storage_path.exists()
    try:
        storage = sqlite_storage(storage_path)
        if existed:
            names = optuna.study.get_all_study_names(storage)
            if names != [spec.name]:
                raise CampaignDatabaseError(
                    f"{storage_path} holds the studies {names}, not only {spec.name!r}: resume with "
                    "the same study file, --force to start again, or another --out")
        study = optuna.create_study(storage=storage, study_name=spec.name, load_if_exists=True,
                                    directions=_directions(spec))
    except CampaignDatabaseError:
        raise
    except Exception as error:  # sqlalchemy/optuna raise their own types for a foreign file
        raise CampaignDatabaseError(f"{storage_path} is not an optuna study of fxtrbf ({error}); "
                                    "start again with --force or choose another --out") from error
    if existed and study.user_attrs.get("fingerprint") != spec.fingerprint:
        raise CampaignDatabaseError(
            f"{storage_path} holds a study of another tuning file (its campaign, space, cost, "
            "--duration or --dt differ); resume with the same file and options, --force to start "
            "again, or another --out")
    if not existed:
        study.set_user_attr("fingerprint", spec.fingerprint)
        study.set_user_attr("space", [r.name for r in spec.space.searched])
    return study, storage


def _directions(spec: TuneSpec) -> list[Any]:
    return ["minimize"] if spec.mode == "single" else ["minimize", "minimize"]


def _sampler_and_pruner(spec: TuneSpec) -> tuple[Any, Any]:
    import optuna

    if spec.sampler == "cmaes":
        sampler: Any = optuna.samplers.CmaEsSampler(seed=spec.seed, warn_independent_sampling=False)
    elif spec.sampler == "random":
        sampler = optuna.samplers.RandomSampler(seed=spec.seed)
    else:
        sampler = optuna.samplers.TPESampler(seed=spec.seed, multivariate=True)
    pruner: Any = (optuna.pruners.MedianPruner(n_startup_trials=5, n_warmup_steps=WARMUP_STEPS)
                   if spec.mode == "single" else optuna.pruners.NopPruner())
    return sampler, pruner


def sqlite_storage(path: Path):
    """The optuna RDB storage on the SQLite file ``path``, set up for many small transactions.

    optuna commits every suggested value, report and attribute on its own (about 55 per trial
    here). The file is in write-ahead-log mode with ``synchronous = NORMAL``: a commit appends
    to the log without waiting for the disk, and the database stays consistent when the process
    is killed at any point (what a resumed study relies on); only a crash of the whole machine
    may lose the last trials, which then run again. With SQLite's defaults each commit waited
    about a millisecond for the disk, most of the driver's time.
    """
    import optuna
    import sqlalchemy

    storage = optuna.storages.RDBStorage(f"sqlite:///{path}", engine_kwargs={
        "connect_args": {"timeout": 30.0}})

    def tune(connection, _record) -> None:
        cursor = connection.cursor()
        cursor.execute("PRAGMA journal_mode=WAL")
        cursor.execute("PRAGMA synchronous=NORMAL")
        cursor.close()

    sqlalchemy.event.listen(storage.engine, "connect", tune)
    storage.engine.dispose()  # the connection that created the tables: reopened with the pragmas
    return storage


def run_study(spec: TuneSpec, storage_path: Path, *, workers: int = 1,
              scheduler: str | None = None, executor: Executor | None = None,
              progress: bool = False, running: Callable[[], None] | None = None):
    """Run the study's missing trials; returns the optuna study.

    ``running`` is called once, when the first trial's runs are submitted (a local pool's
    workers are forked by then): what the driver may do while its workers run.

    Raises:
        CampaignInterrupted: Ctrl-C or workers that kept dying (the finished trials are kept).
    """
    import optuna

    _, storage = optuna_study(spec, storage_path)  # created, or checked to be this study's
    record = StudyRecord.open(storage, spec.name, *_sampler_and_pruner(spec), _directions(spec))
    study = record.study
    samples = draw_samples(spec.training)
    work = [(i, dict(zip(spec.training.columns, map(float, row)))) for i, row in enumerate(samples)]
    finished = [t for t in study.trials if t.state in (optuna.trial.TrialState.COMPLETE,
                                                          optuna.trial.TrialState.PRUNED)]
    if not any(t.user_attrs.get("defaults") for t in study.trials):
        study.enqueue_trial(spec.space.defaults(), user_attrs={"defaults": True})
    left = spec.trials - len(finished)
    bar = Progress(max(left, 0), progress, what="trials", title=f"tune {spec.name}")
    with contextlib.ExitStack() as stack:
        if executor is None:
            if scheduler is not None:
                executor = stack.enter_context(cluster_executor(scheduler))
            elif workers > 1:
                executor = stack.enter_context(local_pool(workers))
            else:
                executor = _Deferred()
        in_flight = workers if scheduler is None else max(workers, 2)
        active: list[_Active] = []
        asked = 0
        try:
            while asked < left or active:
                # trial 0 (the scenario's gains) alone first: its medians scale every cost
                limit = in_flight if "references" in study.user_attrs else 1
                while asked < left and len(active) < limit:
                    asked += 1
                    started = _start(record, spec, executor, work)
                    if started is None:
                        bar.advance(1)
                        _require_references(study)
                    else:
                        active.append(started)
                        if running is not None:
                            running()
                            running = None
                if not active:
                    continue
                if isinstance(executor, _Deferred):
                    executor.run_next()
                # only the runs not taken yet: a finished one would end every wait at once
                futures = [f for a in active for f, i in a.futures.items() if i not in a.rows]
                done, _ = wait(futures, return_when=FIRST_COMPLETED)
                for a in list(active):
                    if _collect(record, spec, a, done):
                        active.remove(a)
                        bar.advance(1)
                        _require_references(study)
        except KeyboardInterrupt:
            raise CampaignInterrupted("interrupted: the finished trials are kept in the study; run "
                                      "the same command with --resume to go on") from None
        except BrokenProcessPool as error:
            raise CampaignInterrupted(f"a worker process died ({error}); the finished trials are "
                                      "kept: --resume runs the interrupted ones again") from error
        finally:
            for a in active:
                for future in a.futures:
                    future.cancel()
    return study


def _require_references(study) -> None:
    """Stop when the scenario's own gains (trial 0) did not finish: nothing scales the costs.

    Raises:
        InvalidParameter: With trial 0's reason and the fix.
    """
    import optuna

    if "references" in study.user_attrs:
        return
    ended = [t for t in study.trials if t.user_attrs.get("defaults")
             and t.state in (optuna.trial.TrialState.PRUNED, optuna.trial.TrialState.FAIL)]
    if ended:
        reason = ended[-1].user_attrs.get("prune_reason", "pruned")
        raise InvalidParameter(
            f"the scenario's own gains (trial 0) did not finish on the training plants: {reason}. "
            "The cost of every trial is relative to them: give the scenario's controller gains "
            "that run at this period (the tuned ranges are factors on them), then tune again")


def _start(record: StudyRecord, spec: TuneSpec, executor: Executor, work) -> _Active | None:
    """Ask for a trial and submit its runs; None when it was pruned before any run."""
    import optuna

    trial = record.study.ask()
    defaults = bool(trial.user_attrs.get("defaults"))
    values = {}
    with warnings.catch_warnings():  # the defaults' values may lie outside a narrowed range
        warnings.simplefilter("ignore", UserWarning)
        for r in spec.space.searched:
            values[r.name] = trial.suggest_float(r.name, r.low, r.high, log=r.log)
    try:
        controller = (spec.space.base if defaults
                      else spec.space.controller(values))
        _check_builds(spec, controller)
    except FxtrbfError as error:
        trial.set_user_attr("prune_reason", f"refused before running: {error}")
        record.ended(record.study.tell(trial, state=optuna.trial.TrialState.PRUNED))
        return None
    record.started(trial)
    scenario = dataclasses.replace(
        spec.training.scenario,
        controllers=tuple(controller if c.name == spec.controller else c
                          for c in spec.training.scenario.controllers))
    campaign = dataclasses.replace(spec.training, scenario=scenario)
    futures = {executor.submit(run_chunk, Chunk(campaign, ((i, v, (spec.controller,)),))): i
               for i, v in work}
    return _Active(trial, defaults, futures)


def _check_builds(spec: TuneSpec, controller) -> None:
    """Build the trial's controller on the nominal model (its own period check runs here)."""
    sc = spec.training.scenario
    nominal, reference = sc.nominal_and_reference()
    controller.build(nominal, sc.dt, operating_points=sc.period_points(reference))


def _collect(record: StudyRecord, spec: TuneSpec, active: _Active, done) -> bool:
    """Take the finished runs of one trial; True when the trial is over (told or pruned)."""
    import optuna

    for future in [f for f in active.futures if f in done and active.futures[f] not in active.rows]:
        try:
            row = future.result()[0]
        except BrokenProcessPool:
            raise
        except Exception as error:  # noqa: BLE001 - a lost worker's task: the trial fails
            _prune(record, active, f"a run raised {type(error).__name__}: {error}",
                   optuna.trial.TrialState.FAIL)
            return True
        active.rows[active.futures[future]] = row
        if row["status"] != "finished":
            _prune(record, active, f"{row['status']} on training sample {row['sample']}: "
                                  f"{row.get('message') or ''}".strip())
            return True
        if row["saturated_fraction"] > spec.max_saturation:
            _prune(record, active, f"saturated {100 * row['saturated_fraction']:.1f} % of the time on "
                                  f"sample {row['sample']} (max_saturation = {spec.max_saturation:g})")
            return True
        if spec.mode == "single" and not active.defaults:
            # report in sample order (0, 1, 2, ...), so that step k of every trial is the same
            # plants whatever order a pool returns them in
            step = active.reported
            while step in active.rows:
                step += 1
            if active.reported < step < len(active.futures):
                active.reported = step
                active.trial.report(
                    _statistic(record.study, spec, [active.rows[i] for i in range(step)])[0],
                    step)
                # below the warm-up the pruner says no; asking it would read every trial
                if step >= WARMUP_STEPS and active.trial.should_prune():
                    _prune(record, active, f"pruned by the median rule after {step} of "
                                          f"{len(active.futures)} samples")
                    return True
    if len(active.rows) < len(active.futures):
        return False
    rows = list(active.rows.values())
    if active.defaults:
        _store_references(record, rows)
    elif spec.max_chattering is not None:
        ratio = _chattering_ratio(record.study, spec, rows)
        if ratio > spec.max_chattering:
            _prune(record, active, f"chatters {ratio:.2f}x the scenario's gains (quantile "
                                  f"{spec.quantile:g} over plants; max_chattering = "
                                  f"{spec.max_chattering:g})")
            return True
    values = _statistic(record.study, spec, rows)
    for name in ("rmse", "tv_rate", "rms_torque", "max_error"):
        active.trial.set_user_attr(f"p{round(100 * spec.quantile)}_{name}",
                                   float(_quantile([r[name] for r in rows], spec.quantile)))
    record.ended(record.study.tell(active.trial, values if spec.mode == "pareto" else values[0]))
    return True


def _prune(record: StudyRecord, active: _Active, reason: str, state=None) -> None:
    import optuna

    for future in active.futures:
        future.cancel()
    active.trial.set_user_attr("prune_reason", reason)
    record.ended(record.study.tell(active.trial, state=state or optuna.trial.TrialState.PRUNED))


def _store_references(record: StudyRecord, rows: list[dict]) -> None:
    """The defaults' medians (the cost's scales) and their TV per plant (the chattering limit)."""
    references = {m: float(np.median([r[m] for r in rows])) for m in ("rmse", "max_error",
                                                                     "rms_torque", "tv_rate")}
    record.set_user_attr("references", references)
    record.set_user_attr("reference_tv", {str(r["sample"]): float(r["tv_rate"]) for r in rows})


def _chattering_ratio(study, spec: TuneSpec, rows: list[dict]) -> float:
    """The ``quantile`` over plants of TV / the defaults' TV on the same plant."""
    reference = study.user_attrs.get("reference_tv") or {}
    ratios = [r["tv_rate"] / reference[str(r["sample"])] for r in rows
              if reference.get(str(r["sample"]), 0.0) > 0]
    return float(_quantile(ratios, spec.quantile)) if ratios else 0.0


def _quantile(values, q: float) -> float:
    """The empirical quantile without interpolation, as in campaign reports."""
    return quantiles(np.asarray(values, dtype=float), (q,))[0]


def _statistic(study, spec: TuneSpec, rows: list[dict]) -> list[float]:
    """The trial's objective(s): the ``quantile`` of the normalised per-sample cost."""
    references = study.user_attrs.get("references") or {}

    def scale(metric: str) -> float:
        value = references.get(metric, 0.0)
        if metric == "rmse" and not value > 0:
            return spec.training.success_rmse
        return value if value > 0 else 1.0

    if spec.mode == "pareto":
        return [float(_quantile([r["rmse"] / scale("rmse") for r in rows], spec.quantile)),
                float(_quantile([r["tv_rate"] / scale("tv_rate") for r in rows], spec.quantile))]
    costs = [sum(w * r[m] / scale(m) for m, w in spec.weights) for r in rows]
    return [float(_quantile(costs, spec.quantile))]


def best_values(study, spec: TuneSpec) -> dict[str, float]:
    """The best trial's searched values (Pareto mode: the front's most accurate trial).

    Raises:
        InvalidParameter: No trial finished (every one was pruned); the message lists reasons.
    """
    import optuna

    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    if not complete:
        reasons = sorted({str(t.user_attrs.get("prune_reason", t.state.name)) for t in study.trials})
        raise InvalidParameter("no trial finished on every training sample; reasons: "
                               + "; ".join(reasons[:5]) + ". Widen the space or shorten dt")
    if spec.mode == "pareto":
        best = min(study.best_trials, key=lambda t: t.values[0])
    else:
        best = study.best_trial
    return {name: float(value) for name, value in best.params.items()}


def trial_value(trial) -> float:
    """A trial's (first) objective, or NaN."""
    values = trial.values
    return float(values[0]) if values else math.nan
