"""The worker's side of a campaign: run (sample, controller) pairs and measure each run.

A :class:`Chunk` is the unit of work sent to a worker: the campaign spec (plain, picklable
data: the worker rebuilds the models from it) and a few samples with the controllers still to
run on each. :func:`run_chunk` returns one row per run, with the metrics of
:data:`fxtrbf.app.campaign.store.METRICS`; the driver alone writes them to the database.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...analysis import metrics
from ...control.base import TorqueSaturationWarning
from ...errors import FxtrbfError, InvalidParameter, SimulationDiverged
from ...sim.result import Result
from .spec import CampaignSpec


@dataclass(frozen=True)
class Chunk:
    """Work for one worker call: ``(sample, parameters, controllers)`` triples of one campaign."""

    spec: CampaignSpec
    work: tuple[tuple[int, Mapping[str, float], tuple[str, ...]], ...]


def run_chunk(chunk: Chunk) -> list[dict[str, Any]]:
    """Run every (sample, controller) of ``chunk``; one row per run."""
    rows = []
    for sample, values, controllers in chunk.work:
        for controller in controllers:
            rows.append(evaluate(chunk.spec, sample, values, controller)[0])
    return rows


def evaluate(spec: CampaignSpec, sample: int, values: Mapping[str, float], controller: str,
             *, keep_result: bool = False) -> tuple[dict[str, Any], Result | None]:
    """Run one controller on one sampled plant; returns ``(row, result)``.

    The result (with end-effector paths) is returned only with ``keep_result``, for the worst
    samples that the report saves; otherwise it is None and the run skips the paths.
    A run that diverges is a row with status ``"diverged"``; any other error during the run (a
    sampled plant the integrator refuses, say) is a ``"failed"`` row with its message, so that
    one bad plant never stops, or poisons the resume of, a whole campaign.
    """
    nominal, reference = spec.scenario.nominal_and_reference()  # built once per process
    row: dict[str, Any] = {"sample": sample, "controller": controller}
    started = time.perf_counter()
    try:
        scenario = spec.scenario_for(values, sample)
        with warnings.catch_warnings():  # saturation is a metric of the run, not news per run
            warnings.simplefilter("ignore", TorqueSaturationWarning)
            result = scenario.run_on(nominal, reference, controller,
                                     record_end_effector=keep_result)
        status = "finished"
    except SimulationDiverged as error:
        result, status = error.result, "diverged"
    except Exception as error:  # noqa: BLE001 - one sampled plant's failure is a row, not a crash
        what = "" if isinstance(error, FxtrbfError) else f"{type(error).__name__}: "
        row.update(status="failed", message=what + str(error),
                   wall_time=time.perf_counter() - started)
        return row, None
    row["wall_time"] = time.perf_counter() - started
    row["status"] = status
    row.update(run_metrics(result, scenario.metric_window, spec.settling_band))
    if status == "diverged":
        row["diverged_at"] = float(result.t[-1])
        row["message"] = str(result.metadata.get("diverged", ""))
        row["settling_time"] = np.inf
    return row, result if keep_result else None


def run_metrics(result: Result, window: tuple[float, float] | None, band: float) -> dict[str, Any]:
    """The campaign metrics of one run over ``window`` [s] (the whole record if it ends first)."""
    try:
        per_joint = metrics.rmse(result, window)
    except InvalidParameter:  # a diverged run that stopped before the window
        window = None
        per_joint = metrics.rmse(result, window)
    mask = metrics.window_index(result, window)
    e, tau = result.e[mask], result.tau[mask]
    changes = len(e) > 1
    return {
        "rmse_joints": per_joint.tolist(),
        "rmse": float(np.sqrt(np.mean(e**2))),
        "mae": float(np.mean(np.abs(e))),
        "max_error": float(np.max(np.abs(e))),
        "iae": float(np.mean(metrics.iae(result, window))),
        "steady_state_error": float(np.mean(metrics.steady_state_error(result, window))),
        "control_effort": float(np.sum(metrics.control_effort(result, window))),
        "settling_time": metrics.settling_time(result, band),
        "rms_torque": float(np.sqrt(np.mean(tau**2))),
        "tv_rate": float(np.mean(metrics.total_variation_rate(result, window))) if changes else 0.0,
        "torque_change": float(np.mean(metrics.torque_change_per_tick(result, window)))
        if changes else 0.0,
        "saturated_fraction": float(np.mean(result.saturated[mask])),
    }
