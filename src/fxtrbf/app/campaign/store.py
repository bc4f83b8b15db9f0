"""A campaign's SQLite database (``DIR/campaign.sqlite``): its spec, its samples, its runs.

Only the driver writes it, one transaction per finished chunk of work; each run row has the
unique key ``(sample, controller)`` and is inserted with ``INSERT OR IGNORE``, so a chunk that
is delivered twice (a worker that died after finishing, a resumed run) never duplicates a row.
SQLite's journal makes every transaction all-or-nothing: a SIGKILL of the driver at any moment
loses at most the chunks not yet committed and leaves a database that opens.

Tables:
    meta: ``key -> value`` (format, schema, fxtrbf version, fingerprint, the spec's source text).
    samples: ``sample -> parameters`` (JSON: column -> value).
    runs: one row per (sample, controller): status, the metrics of :data:`METRICS`, message.
"""

from __future__ import annotations

import json
import sqlite3
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import CampaignDatabaseError

FORMAT = "fxtrbf-campaign"
#: Bumped whenever the tables or :data:`METRICS` change; an older database is refused.
SCHEMA = 2


@dataclass(frozen=True)
class Metric:
    """A per-run metric: its column, unit and meaning (lower is better for all of them)."""

    name: str
    unit: str
    meaning: str


#: The metrics of every (sample, controller) run, in table order.
METRICS: tuple[Metric, ...] = (
    Metric("rmse", "rad", "RMSE over all joints in the metric window"),
    Metric("mae", "rad", "mean |e| over all joints in the window"),
    Metric("max_error", "rad", "largest |e| of any joint in the window"),
    Metric("iae", "rad s", "integral of |e| over the window, mean over joints"),
    Metric("steady_state_error", "rad", "mean |e| over the last 10 % of the window"),
    Metric("settling_time", "s", "first time after which every |e_i| stays in the band"),
    Metric("rms_torque", "N m", "RMS torque over all joints in the window"),
    Metric("control_effort", "N^2 m^2 s", "integral of tau^2 over the window, sum over joints"),
    Metric("tv_rate", "N m/s", "total variation of the torque per second, mean over joints"),
    Metric("torque_change", "N m/tick", "mean |tau[k] - tau[k-1]|, mean over joints"),
    Metric("saturated_fraction", "-", "fraction of the window with a torque at its limit"),
    Metric("diverged_at", "s", "time of divergence (NULL for a run that finished)"),
    Metric("wall_time", "s", "wall-clock time of the run"),
)
#: Run outcomes: finished (ran to the end), diverged (stopped by the simulator), failed (error).
STATUSES = ("finished", "diverged", "failed")

_SCHEMA_SQL = f"""
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS samples (sample INTEGER PRIMARY KEY, parameters TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS runs (
    sample INTEGER NOT NULL REFERENCES samples(sample),
    controller TEXT NOT NULL,
    status TEXT NOT NULL CHECK (status IN {STATUSES}),
    rmse_joints TEXT,
    {", ".join(f"{m.name} REAL" for m in METRICS)},
    message TEXT,
    PRIMARY KEY (sample, controller)
);
"""


class CampaignStore:
    """An open campaign database.

    Use :meth:`create` for a new campaign and :meth:`open` for an existing one.
    """

    def __init__(self, connection: sqlite3.Connection, path: Path) -> None:
        self._db = connection
        self.path = path

    @classmethod
    def create(cls, path: str | Path, fingerprint: str, source_text: str, columns: Sequence[str],
               samples: np.ndarray, version: str, settings: dict) -> CampaignStore:
        """A new database at ``path`` holding the spec and every sample (one transaction).

        ``fingerprint`` identifies what the runs depend on (a resumed campaign must match it),
        ``source_text`` records the files; ``settings`` (JSON-ready: controllers, labels,
        success bound, ...) is what a report of the database needs besides the runs.
        """
        path = Path(path)
        db = _connect(path)
        meta = {"format": FORMAT, "schema": str(SCHEMA), "fxtrbf": version,
                "fingerprint": fingerprint, "source": source_text,
                "columns": json.dumps(list(columns)), "settings": json.dumps(settings)}
        with db:  # one transaction: the tables, the spec and the samples, or nothing
            for statement in _SCHEMA_SQL.split(";"):
                if statement.strip():
                    db.execute(statement)
            db.executemany("INSERT INTO meta VALUES (?, ?)", meta.items())
            db.executemany("INSERT INTO samples VALUES (?, ?)",
                           ((i, json.dumps(dict(zip(columns, map(float, row)))))
                            for i, row in enumerate(samples)))
        return cls(db, path)

    @classmethod
    def open(cls, path: str | Path) -> CampaignStore:
        """An existing campaign database, checked to be one of ours and of this schema.

        Raises:
            CampaignDatabaseError: The file is not SQLite, is corrupt, or is not a campaign.
        """
        path = Path(path)
        if not path.is_file():
            raise CampaignDatabaseError(f"{path} not found: no campaign to resume there")
        db = _connect(path)
        try:
            check = db.execute("PRAGMA quick_check").fetchone()[0]
            if check != "ok":
                raise CampaignDatabaseError(f"{path} is corrupt ({check}); start again with --force")
            meta = dict(db.execute("SELECT key, value FROM meta").fetchall())
        except sqlite3.DatabaseError as error:
            db.close()
            raise CampaignDatabaseError(
                f"{path} is not a campaign database ({error}); point --out at a campaign "
                "folder, or start again with --force") from error
        if meta.get("format") != FORMAT:
            db.close()
            raise CampaignDatabaseError(f"{path} is an SQLite file but not an fxtrbf campaign")
        columns = {row[1] for row in db.execute("PRAGMA table_info(runs)")}
        expected = {"sample", "controller", "status", "rmse_joints", "message",
                    *(m.name for m in METRICS)}
        if meta.get("schema") != str(SCHEMA) or columns != expected:
            db.close()
            raise CampaignDatabaseError(f"{path} has campaign schema {meta.get('schema')}, this "
                                        f"fxtrbf reads {SCHEMA}: rerun the campaign with --force")
        return cls(db, path)

    def meta(self, key: str) -> str:
        """One value of the ``meta`` table."""
        row = self._db.execute("SELECT value FROM meta WHERE key = ?", (key,)).fetchone()
        if row is None:
            raise CampaignDatabaseError(f"{self.path} has no {key!r} entry: not a complete campaign")
        return row[0]

    @property
    def columns(self) -> list[str]:
        """The sampled quantities, in file order."""
        return json.loads(self.meta("columns"))

    def samples(self) -> tuple[np.ndarray, np.ndarray]:
        """``(ids, values)``: sample ids and their parameters (rows in the order of ``ids``)."""
        columns = self.columns
        rows = self._db.execute("SELECT sample, parameters FROM samples ORDER BY sample").fetchall()
        ids = np.array([r[0] for r in rows], dtype=int)
        values = np.array([[json.loads(r[1])[c] for c in columns] for r in rows], dtype=float)
        return ids, values.reshape(len(ids), len(columns))

    def done(self) -> set[tuple[int, str]]:
        """The (sample, controller) pairs that have a row."""
        return {(int(s), str(c)) for s, c in self._db.execute("SELECT sample, controller FROM runs")}

    def add_runs(self, rows: Iterable[dict]) -> int:
        """Insert run rows in one transaction (rows already there are kept); returns how many were new."""
        names = ["sample", "controller", "status", "rmse_joints", *(m.name for m in METRICS),
                 "message"]
        sql = f"INSERT OR IGNORE INTO runs ({', '.join(names)}) VALUES ({', '.join('?' * len(names))})"
        with self._db:
            before = self._db.total_changes
            self._db.executemany(sql, ([_sql_value(row.get(n)) for n in names] for row in rows))
            return self._db.total_changes - before

    def runs(self) -> list[dict]:
        """Every run row as a dict (``rmse_joints`` decoded), ordered by sample and controller."""
        cursor = self._db.execute("SELECT * FROM runs ORDER BY sample, controller")
        names = [d[0] for d in cursor.description]
        rows = []
        for values in cursor:
            row = dict(zip(names, values))
            row["rmse_joints"] = json.loads(row["rmse_joints"]) if row["rmse_joints"] else None
            for metric in METRICS:  # +-inf are stored as +-1e308 (SQLite has no infinity)
                value = row[metric.name]
                if value is not None and abs(value) >= 1e308:
                    row[metric.name] = float(np.copysign(np.inf, value))
            rows.append(row)
        return rows

    def close(self) -> None:
        """Close the connection."""
        self._db.close()


def _connect(path: Path) -> sqlite3.Connection:
    try:
        db = sqlite3.connect(path, timeout=30.0)
        db.execute("PRAGMA journal_mode=DELETE")  # a rollback journal: one file at rest
        db.execute("PRAGMA synchronous=FULL")
        return db
    except sqlite3.DatabaseError as error:
        raise CampaignDatabaseError(f"{path} is not a campaign database ({error}); point --out "
                                    "at a campaign folder, or start again with --force") from error


def _sql_value(value):
    if isinstance(value, (list, tuple)):
        return json.dumps([float(v) for v in value])
    if isinstance(value, (np.floating, np.integer)):
        value = value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None if np.isnan(value) else (1e308 if value > 0 else -1e308)
    return value
