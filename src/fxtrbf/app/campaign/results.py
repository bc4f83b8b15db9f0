"""A campaign's results as arrays, read back from its database; CSV (and Parquet) export.

:func:`load_results` opens ``DIR/campaign.sqlite`` of a finished or interrupted campaign and
returns a :class:`CampaignResults`: the sampled parameters and, per controller, each metric as
an array aligned with the samples (NaN where a run is missing).
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .statistics import wilson_interval
from .store import METRICS, CampaignStore

#: The database's file name inside a campaign folder.
DATABASE = "campaign.sqlite"


@dataclass(frozen=True)
class CampaignResults:
    """Everything a report needs, as arrays.

    Attributes:
        name: Campaign name.
        settings: What the campaign file set (controllers and labels, success bound, ...).
        columns: Names of the sampled quantities.
        samples: Sample ids, shape ``(S,)``.
        parameters: Sampled values, shape ``(S, len(columns))``.
        status: Controller -> status per sample (``""`` where the run is missing).
        metrics: Controller -> metric name -> values per sample (NaN where missing).
        rmse_joints: Controller -> RMSE per joint, shape ``(S, n)`` (NaN where missing).
        messages: Controller -> why a run diverged or failed (``""`` otherwise).
    """

    name: str
    settings: dict
    columns: list[str]
    samples: np.ndarray
    parameters: np.ndarray
    status: dict[str, np.ndarray]
    metrics: dict[str, dict[str, np.ndarray]]
    rmse_joints: dict[str, np.ndarray]
    messages: dict[str, np.ndarray]

    @property
    def controllers(self) -> list[str]:
        """The controllers compared, in file order."""
        return list(self.settings["controllers"])

    def label(self, controller: str) -> str:
        """The controller's label in the scenario."""
        return self.settings["labels"].get(controller, controller)

    def complete(self, controller: str) -> np.ndarray:
        """Per sample: whether the run exists."""
        return self.status[controller] != ""

    def effective_rmse(self, controller: str) -> np.ndarray:
        """RMSE per sample, ``inf`` for a run that diverged or failed (and for a missing one)."""
        finished = self.status[controller] == "finished"
        return np.where(finished, self.metrics[controller]["rmse"], np.inf)

    def tracked(self, controller: str) -> np.ndarray:
        """Per sample: finished, with RMSE at most the success bound."""
        return self.effective_rmse(controller) <= self.settings["success_rmse"]

    def success_rate(self, controller: str) -> tuple[float, float, float]:
        """``(rate, low, high)`` of tracked runs among the runs done, with the Wilson 95 % CI."""
        done = self.complete(controller)
        successes, trials = int(np.sum(self.tracked(controller) & done)), int(np.sum(done))
        low, high = wilson_interval(successes, trials)
        return (successes / trials if trials else float("nan")), low, high

    def table(self) -> tuple[list[str], list[list]]:
        """``(header, rows)``, one row per run done (NaN where a value is missing).

        Columns: sample, controller, status, the metrics, RMSE per joint, message, then the
        sampled parameters.
        """
        names = [m.name for m in METRICS]
        joints = next(iter(self.rmse_joints.values())).shape[1] if self.rmse_joints else 0
        header = ["sample", "controller", "status", *names,
                  *(f"rmse_joint{j + 1}" for j in range(joints)), "message", *self.columns]
        rows = []
        for i, sample in enumerate(self.samples):
            for controller in self.controllers:
                if self.complete(controller)[i]:
                    rows.append([int(sample), controller, str(self.status[controller][i]),
                                 *(float(self.metrics[controller][n][i]) for n in names),
                                 *(float(v) for v in self.rmse_joints[controller][i]),
                                 str(self.messages[controller][i]),
                                 *(float(p) for p in self.parameters[i])])
        return header, rows

    def to_csv(self, path: str | Path) -> None:
        """:meth:`table` as CSV (numbers written exactly, an empty field for NaN)."""
        header, rows = self.table()
        with open(path, "w", newline="") as file:
            writer = csv.writer(file)
            writer.writerow(header)
            for row in rows:
                writer.writerow([_csv(v) if isinstance(v, float) else v for v in row])

    def to_parquet(self, path: str | Path) -> bool:
        """:meth:`table` in Parquet; False (nothing written) without pyarrow."""
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError:
            return False
        header, rows = self.table()
        pq.write_table(pa.table({name: [row[j] for row in rows] for j, name in enumerate(header)}),
                       str(path))
        return True


def results_from_store(store: CampaignStore, settings: dict | None = None) -> CampaignResults:
    """The arrays of an open campaign database.

    ``settings`` (controllers, labels, success bound) replaces the stored ones: a resumed
    campaign reports with its current file's settings.
    """
    settings = settings or json.loads(store.meta("settings"))
    ids, parameters = store.samples()
    index = {int(s): i for i, s in enumerate(ids)}
    controllers = settings["controllers"]
    status = {c: np.full(len(ids), "", dtype=object) for c in controllers}
    messages = {c: np.full(len(ids), "", dtype=object) for c in controllers}
    values = {c: {m.name: np.full(len(ids), np.nan) for m in METRICS} for c in controllers}
    rows = store.runs()
    n = max((len(r["rmse_joints"]) for r in rows if r["rmse_joints"]), default=0)
    per_joint = {c: np.full((len(ids), n), np.nan) for c in controllers}
    for row in rows:
        controller = row["controller"]
        if controller not in status:
            continue
        i = index[int(row["sample"])]
        status[controller][i] = row["status"]
        messages[controller][i] = row["message"] or ""
        if row["rmse_joints"]:
            per_joint[controller][i] = row["rmse_joints"]
        for metric in METRICS:
            value = row[metric.name]
            values[controller][metric.name][i] = np.nan if value is None else value
    return CampaignResults(settings.get("name", ""), settings, store.columns, ids,
                           parameters, status, values, per_joint, messages)


def load_results(folder: str | Path) -> CampaignResults:
    """The results of the campaign in ``folder`` (finished or not).

    Raises:
        CampaignDatabaseError: No campaign database there, or not one of ours.
    """
    store = CampaignStore.open(Path(folder) / DATABASE)
    try:
        return results_from_store(store)
    finally:
        store.close()


def _csv(value: float) -> str:
    return "" if np.isnan(value) else repr(float(value))
