"""Running a tuning study end to end: check, search, write the gains, validate on held-out plants.

:func:`run_tuning` is ``fxtrbf tune`` in Python. The study is checked (file, space, every bound
of the space builds a controller) before any run; ``out`` is prepared like a campaign's (new,
``resume`` of the same study, or ``force``); the trials run (:mod:`fxtrbf.app.tune.study`);
then the best gains are written as TOML, the held-out campaign runs in ``out/validation``, the
report is written, and ``manifest.json`` last.
"""

from __future__ import annotations

import shlex
import threading
import time
from concurrent.futures import Executor
from pathlib import Path

from ...errors import InvalidParameter
from ..campaign.run import check_run_options, preflight
from ..output import OutputFolder
from ..scenario.reader import as_given
from .output import (
    render,
    run_validation,
    tuned_controller,
    write_figures,
    write_gain_files,
    write_trials,
)
from .spec import TuneSpec, load_study
from .study import STUDY_FILE, best_values, optuna_study, run_study


def run_tuning(
    study_file: str | Path | TuneSpec,
    out: str | Path,
    *,
    trials: int | None = None,
    duration: float | None = None,
    dt: float | None = None,
    workers: int = 1,
    scheduler: str | None = None,
    executor: Executor | None = None,
    resume: bool = False,
    force: bool = False,
    progress: bool = False,
    validate: bool = True,
):
    """Run a tuning study into ``out``; returns ``(study, tuned_controller_spec, validation)``.

    Args:
        study_file: A packaged study name, a tuning file, or a :class:`TuneSpec`.
        out: Output folder.
        trials: Override the file's number of trials.
        duration: Override the scenario's run duration [s].
        dt: Override the control period [s].
        workers: Local worker processes (1: this process).
        scheduler: Dask scheduler address (``tcp://HOST:PORT``).
        executor: Any ``concurrent.futures`` executor.
        resume: Go on with the study in ``out``.
        force: Replace an earlier output in ``out`` whole.
        progress: Progress bar with ETA on stderr.
        validate: Run the held-out validation campaign (False: skip it).

    Raises:
        InvalidScenario: A bad tuning, campaign or scenario file.
        InvalidParameter: Bad options, or no trial finished on every training plant.
        CampaignDatabaseError: ``resume`` on another study's database.
    """
    check_run_options(workers, resume, force)
    if not isinstance(study_file, TuneSpec):
        spec = load_study(study_file, trials=trials, duration=duration, dt=dt)
    elif trials is not None or duration is not None or dt is not None:
        raise InvalidParameter("trials=, duration= and dt= apply to a tuning file; change a "
                               "TuneSpec with dataclasses.replace")
    else:
        spec = study_file
    preflight(spec.training)
    started = time.perf_counter()
    if resume and (Path(out) / STUDY_FILE).exists():
        optuna_study(spec, Path(out) / STUDY_FILE)  # refuses another study's file before any change
    folder = OutputFolder(out, "tune", force=force, resume=resume)
    folder.adopt(STUDY_FILE)
    # matplotlib's import (half a second) for the figures, made while the workers run the
    # trials: started once they are forked (a fork amid an import would copy its locks)
    imports = threading.Thread(target=_import_matplotlib, name="fxtrbf-figure-imports",
                               daemon=True)
    try:
        study = run_study(spec, folder.path(STUDY_FILE), workers=workers, scheduler=scheduler,
                          executor=executor, progress=progress, running=imports.start)
    finally:
        if imports.ident is not None:
            imports.join()
    tuned = tuned_controller(spec, best_values(study, spec))
    write_gain_files(folder, spec, tuned)
    write_trials(folder, study, spec)
    write_figures(folder, study, spec)
    validation = None
    if validate:
        validation = run_validation(folder, spec, tuned, workers=workers, executor=executor,
                                    resume=resume, progress=progress)
    command = shlex.join(["fxtrbf", "tune", as_given(spec.path, "studies"), "--out", str(out),
                          *spec.options])
    folder.write_text("report.md", render(spec, study, tuned, validation, command,
                                          time.perf_counter() - started))
    folder.finish(study=spec.name, trials=len(study.trials))
    return study, tuned, validation


def _import_matplotlib() -> None:
    """Import matplotlib (Agg) as the figures will (:func:`fxtrbf.analysis.plots.prepare`)."""
    from ...analysis import plots

    plots.prepare()
