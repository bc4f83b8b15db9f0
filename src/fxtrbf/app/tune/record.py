"""A study's trials on disk: optuna's study in memory, mirrored trial by trial into SQLite.

optuna's RDB storage answers each question of the sampler and the pruner (every trial's
parameters, values and reports) with a round of SQL queries, and commits every suggested value
on its own: about 0.2 s of the driver's CPU per trial at a hundred trials, taken from the
workers on a two-core machine. The driver therefore works on an in-memory study
(:class:`StudyRecord.study`, optuna's ``InMemoryStorage``) and writes to ``study.sqlite``
(optuna's RDB storage, the file ``optuna.load_study`` and optuna-dashboard read) only what
must survive the driver:

- each trial as it starts, RUNNING, with its gains and attributes (one transaction);
- its reports, attributes, values and final state when it ends (one transaction);
- the study's attributes (the fingerprint, the defaults' scales).

Even through its batch path (``create_new_trial`` with a template) optuna's storage checks and
writes each value with its own ORM queries: ~25 ms of the driver's CPU per trial, ~5 s over a
hundred trials, half a core for a tenth of the study. On a file of the schema this module
knows (:data:`KNOWN_SCHEMAS`, optuna's Alembic revision), a trial's start and its end are
therefore each written as a few SQL statements in one transaction (:class:`_TrialTables`),
the rows optuna itself writes; on any other schema, through optuna's storage API as before.
Either way ``optuna.load_study`` reads the same trials (tested).

A killed driver leaves its trials in flight RUNNING in the file; :meth:`StudyRecord.open`
marks them failed and runs their gains again, as before. The file holds the same trials, with
the same numbers, as the in-memory study.
"""

from __future__ import annotations

import datetime
import json
import math
from typing import Any

#: optuna's schema revisions (``alembic_version`` of the file) whose trial tables
#: :class:`_TrialTables` writes: that of optuna 4.x and 5.x.
KNOWN_SCHEMAS = frozenset({"v3.2.0.a"})


class StudyRecord:
    """The driver's in-memory study and its mirror in the SQLite file.

    Args:
        storage: The file's optuna RDB storage.
        study_id: The study's id in it.
        study: A new in-memory study with the sampler and pruner of the run.
        direct: Write trials as SQL rows (:class:`_TrialTables`) when the file's schema is
            known; False: always through optuna's storage API.
    """

    def __init__(self, storage, study_id: int, study, *, direct: bool = True) -> None:
        self.storage = storage
        self.study_id = study_id
        self.study = study
        self._tables = _TrialTables.of(storage, study_id) if direct else None
        # in-memory trial number -> (the file's trial id, the attributes written with it)
        self._twins: dict[int, tuple[int, dict[str, Any]]] = {}

    @classmethod
    def open(cls, storage, name: str, sampler, pruner, directions, *,
             direct: bool = True) -> StudyRecord:
        """The file's study ``name`` copied into a new in-memory study.

        Trials left RUNNING or WAITING in the file (a killed driver) are failed there and
        their gains queued to run again.
        """
        import optuna

        study = optuna.create_study(storage=optuna.storages.InMemoryStorage(), sampler=sampler,
                                    pruner=pruner, directions=directions)
        study_id = storage.get_study_id_from_name(name)
        for key, value in storage.get_study_user_attrs(study_id).items():
            study.set_user_attr(key, value)
        again = []
        for trial in storage.get_all_trials(study_id, deepcopy=False):
            if not trial.state.is_finished():
                if trial.state == optuna.trial.TrialState.WAITING:  # popped, as ask() would
                    storage.set_trial_state_values(trial._trial_id, optuna.trial.TrialState.RUNNING)
                storage.set_trial_state_values(trial._trial_id, optuna.trial.TrialState.FAIL)
                again.append(trial)
                trial = optuna.trial.create_trial(
                    state=optuna.trial.TrialState.FAIL, params=trial.params,
                    distributions=trial.distributions, user_attrs=trial.user_attrs)
            study.add_trial(trial)
        for trial in again:
            study.enqueue_trial(trial.params, user_attrs=dict(trial.user_attrs))
        return cls(storage, study_id, study, direct=direct)

    def started(self, trial) -> None:
        """Write ``trial`` (asked and suggested in memory) to the file, RUNNING."""
        import optuna

        start = datetime.datetime.now()
        if self._tables is not None:
            twin = self._tables.start(start, trial.params, trial.distributions, trial.user_attrs)
        else:
            template = optuna.trial.FrozenTrial(
                number=trial.number, state=optuna.trial.TrialState.RUNNING, value=None,
                datetime_start=start, datetime_complete=None, params=trial.params,
                distributions=trial.distributions, user_attrs=trial.user_attrs, system_attrs={},
                intermediate_values={}, trial_id=0)
            twin = self.storage.create_new_trial(self.study_id, template_trial=template)
        self._twins[trial.number] = (twin, dict(trial.user_attrs))

    def ended(self, frozen) -> None:
        """Write the end of a trial (the ``FrozenTrial`` that ``study.tell`` returned)."""
        if frozen.number not in self._twins:  # told before it started (refused before any run)
            self.started(frozen)
        twin, written = self._twins.pop(frozen.number)
        changed = {key: value for key, value in frozen.user_attrs.items()
                   if written.get(key, _MISSING) != value}
        if self._tables is not None:
            self._tables.end(twin, frozen.state.name, frozen.values or [],
                             frozen.datetime_complete or datetime.datetime.now(), changed,
                             frozen.intermediate_values)
            return
        storage = self.storage
        for key, value in changed.items():
            storage.set_trial_user_attr(twin, key, value)
        for step, value in frozen.intermediate_values.items():
            storage.set_trial_intermediate_value(twin, step, value)
        storage.set_trial_state_values(twin, frozen.state, frozen.values)

    def set_user_attr(self, key: str, value: Any) -> None:
        """Set a study attribute in memory and in the file."""
        self.study.set_user_attr(key, value)
        self.storage.set_study_user_attr(self.study_id, key, value)


_MISSING = object()


class _TrialTables:
    """One study's trial tables in an optuna SQLite file, written one transaction per event.

    The rows are those optuna's RDB storage writes for the same calls (schema
    :data:`KNOWN_SCHEMAS`): a trial's number is the count of the study's trials before it,
    states are the ``TrialState`` names, parameters their distribution's internal value and
    JSON, attributes JSON, and infinite (or, for reports, NaN) values a NULL with their type.
    """

    _NAMES = ("trials", "trial_params", "trial_values", "trial_intermediate_values",
              "trial_user_attributes")

    def __init__(self, engine, study_id: int, tables: dict) -> None:
        self.engine = engine
        self.study_id = study_id
        self.tables = tables

    @classmethod
    def of(cls, storage, study_id: int) -> _TrialTables | None:
        """The tables of ``storage``'s file, or None when its schema is not a known one."""
        import sqlalchemy

        if storage.get_current_version() not in KNOWN_SCHEMAS:
            return None
        metadata = sqlalchemy.MetaData()
        tables = {name: sqlalchemy.Table(name, metadata, autoload_with=storage.engine)
                  for name in cls._NAMES}
        return cls(storage.engine, study_id, tables)

    def start(self, start: datetime.datetime, params: dict[str, Any], distributions: dict,
              user_attrs: dict[str, Any]) -> int:
        """Insert a RUNNING trial with its parameters and attributes; returns its trial id."""
        import sqlalchemy
        from optuna.distributions import distribution_to_json

        trials = self.tables["trials"]
        with self.engine.begin() as connection:
            number = connection.execute(
                sqlalchemy.select(sqlalchemy.func.count()).select_from(trials)
                .where(trials.c.study_id == self.study_id)).scalar_one()
            trial_id = connection.execute(trials.insert().values(
                number=number, study_id=self.study_id, state="RUNNING",
                datetime_start=start)).inserted_primary_key[0]
            if params:
                connection.execute(self.tables["trial_params"].insert(), [
                    {"trial_id": trial_id, "param_name": name,
                     "param_value": distributions[name].to_internal_repr(value),
                     "distribution_json": distribution_to_json(distributions[name])}
                    for name, value in params.items()])
            self._set_attrs(connection, trial_id, user_attrs)
        return int(trial_id)

    def end(self, trial_id: int, state: str, values: list[float],
            complete: datetime.datetime, user_attrs: dict[str, Any],
            reports: dict[int, float]) -> None:
        """Write a trial's changed attributes, reports, values and final state."""
        from sqlalchemy.dialects.sqlite import insert

        with self.engine.begin() as connection:
            self._set_attrs(connection, trial_id, user_attrs)
            if reports:
                table = self.tables["trial_intermediate_values"]
                statement = insert(table)
                connection.execute(statement.on_conflict_do_update(
                    index_elements=[table.c.trial_id, table.c.step],
                    set_={"intermediate_value": statement.excluded.intermediate_value,
                          "intermediate_value_type": statement.excluded.intermediate_value_type}),
                    [{"trial_id": trial_id, "step": step,
                      **dict(zip(("intermediate_value", "intermediate_value_type"),
                                 _stored(value, report=True)))}
                     for step, value in reports.items()])
            if values:
                connection.execute(self.tables["trial_values"].insert(), [
                    {"trial_id": trial_id, "objective": objective,
                     **dict(zip(("value", "value_type"), _stored(value)))}
                    for objective, value in enumerate(values)])
            trials = self.tables["trials"]
            connection.execute(trials.update().where(trials.c.trial_id == trial_id).values(
                state=state, datetime_complete=complete))

    def _set_attrs(self, connection, trial_id: int, attrs: dict[str, Any]) -> None:
        if not attrs:
            return
        from sqlalchemy.dialects.sqlite import insert

        table = self.tables["trial_user_attributes"]
        statement = insert(table)
        connection.execute(statement.on_conflict_do_update(
            index_elements=[table.c.trial_id, table.c.key],
            set_={"value_json": statement.excluded.value_json}),
            [{"trial_id": trial_id, "key": key, "value_json": json.dumps(value)}
             for key, value in attrs.items()])


def _stored(value: float, *, report: bool = False) -> tuple[float | None, str]:
    """A value as optuna stores it: the number and ``FINITE``, or NULL and its kind."""
    if report and math.isnan(value):
        return None, "NAN"
    if value == math.inf:
        return None, "INF_POS"
    if value == -math.inf:
        return None, "INF_NEG"
    return float(value), "FINITE"
