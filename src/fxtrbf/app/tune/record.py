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
hundred trials, half a core for a tenth of the study. A trial's start and its end are
therefore each written as optuna's own rows (its ORM models, so that values, states and times
are stored as the installed optuna stores them) in one transaction (:class:`_TrialRows`);
where those models are not what this module knows, through optuna's storage API as before.
Either way ``optuna.load_study`` reads the same trials (tested).

A killed driver leaves its trials in flight RUNNING in the file; :meth:`StudyRecord.open`
marks them failed and runs their gains again, as before. The file holds the same trials, with
the same numbers, as the in-memory study.
"""

from __future__ import annotations

import datetime
import json
from typing import Any


class StudyRecord:
    """The driver's in-memory study and its mirror in the SQLite file.

    Args:
        storage: The file's optuna RDB storage.
        study_id: The study's id in it.
        study: A new in-memory study with the sampler and pruner of the run.
    """

    def __init__(self, storage, study_id: int, study) -> None:
        self.storage = storage
        self.study_id = study_id
        self.study = study
        # optuna's rows where its models are those this module knows, else None: its API
        self._rows = _TrialRows.of(storage, study_id)
        # in-memory trial number -> (the file's trial id, the attributes written with it)
        self._twins: dict[int, tuple[int, dict[str, Any]]] = {}

    @classmethod
    def open(cls, storage, name: str, sampler, pruner, directions) -> StudyRecord:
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
        return cls(storage, study_id, study)

    def started(self, trial) -> None:
        """Write ``trial`` (asked and suggested in memory) to the file, RUNNING."""
        import optuna

        start = datetime.datetime.now()
        if self._rows is not None:
            twin = self._rows.start(start, trial.params, trial.distributions, trial.user_attrs)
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
        if self._rows is not None:
            self._rows.end(twin, frozen.state, frozen.values or [],
                           frozen.datetime_complete or datetime.datetime.now(), changed,
                           set(written), frozen.intermediate_values)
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


class _TrialRows:
    """One study's trials in an optuna SQLite file, written one transaction per event.

    The rows are those of optuna's ORM models (``optuna.storages._rdb.models``, the tables of
    the installed optuna, whose storage checked the file's schema on opening it), inserted
    and updated on their tables in a few statements; what a model converts (a state, a value's
    or a report's kind for infinities and NaN, a time: UTC in optuna 5) is converted by the
    model itself. A trial's number is the count of the study's trials before it, as optuna's.
    """

    def __init__(self, engine, study_id: int, models) -> None:
        self.engine = engine
        self.study_id = study_id
        self.models = models

    @classmethod
    def of(cls, storage, study_id: int) -> _TrialRows | None:
        """The rows of ``storage``'s file, or None where optuna's models are not those known."""
        try:
            from optuna.storages._rdb import models

            for name, (columns, uses) in _MODELS.items():
                model = getattr(models, name)
                if not (set(columns) <= set(model.__table__.c.keys())
                        and all(hasattr(model, attribute) for attribute in uses)):
                    return None
        except (ImportError, AttributeError):
            return None
        return cls(storage.engine, study_id, models)

    def start(self, start: datetime.datetime, params: dict[str, Any], distributions: dict,
              user_attrs: dict[str, Any]) -> int:
        """Insert a RUNNING trial with its parameters and attributes; returns its trial id."""
        import optuna
        import sqlalchemy
        from optuna.distributions import distribution_to_json

        m = self.models
        trials = m.TrialModel.__table__
        with self.engine.begin() as connection:
            trial_id = connection.execute(trials.insert().values(
                study_id=self.study_id, number=None, state=optuna.trial.TrialState.RUNNING,
                datetime_start=_stored(m.TrialModel, "datetime_start", start),
            )).inserted_primary_key[0]
            before = connection.execute(  # counted once the insert holds the write lock
                sqlalchemy.select(sqlalchemy.func.count(trials.c.trial_id)).where(
                    trials.c.study_id == self.study_id, trials.c.trial_id < trial_id)).scalar_one()
            connection.execute(trials.update().where(trials.c.trial_id == trial_id)
                               .values(number=before))
            if params:
                connection.execute(m.TrialParamModel.__table__.insert(), [
                    {"trial_id": trial_id, "param_name": name,
                     "param_value": distributions[name].to_internal_repr(value),
                     "distribution_json": distribution_to_json(distributions[name])}
                    for name, value in params.items()])
            if user_attrs:
                connection.execute(m.TrialUserAttributeModel.__table__.insert(), [
                    {"trial_id": trial_id, "key": key, "value_json": json.dumps(value)}
                    for key, value in user_attrs.items()])
        return int(trial_id)

    def end(self, trial_id: int, state, values: list[float], complete: datetime.datetime,
            user_attrs: dict[str, Any], written: set[str], reports: dict[int, float]) -> None:
        """Write a trial's changed attributes, its reports, values and final state.

        ``written``: the attributes its start wrote (updated, where the others are added).
        """
        m = self.models
        attributes = m.TrialUserAttributeModel.__table__
        with self.engine.begin() as connection:
            for key, value in user_attrs.items():
                if key in written:
                    connection.execute(attributes.update().where(
                        attributes.c.trial_id == trial_id, attributes.c.key == key)
                        .values(value_json=json.dumps(value)))
            added = [{"trial_id": trial_id, "key": key, "value_json": json.dumps(value)}
                     for key, value in user_attrs.items() if key not in written]
            if added:
                connection.execute(attributes.insert(), added)
            if reports:
                kinds = m.TrialIntermediateValueModel
                connection.execute(kinds.__table__.insert(), [
                    dict(zip(("trial_id", "step", "intermediate_value",
                              "intermediate_value_type"),
                             (trial_id, step, *kinds.intermediate_value_to_stored_repr(value))))
                    for step, value in reports.items()])
            if values:
                connection.execute(m.TrialValueModel.__table__.insert(), [
                    dict(zip(("trial_id", "objective", "value", "value_type"),
                             (trial_id, objective, *m.TrialValueModel.value_to_stored_repr(value))))
                    for objective, value in enumerate(values)])
            trials = m.TrialModel.__table__
            connection.execute(trials.update().where(trials.c.trial_id == trial_id).values(
                state=state,
                datetime_complete=_stored(m.TrialModel, "datetime_complete", complete)))


def _stored(model, attribute: str, value):
    """What ``model`` (an optuna ORM class) keeps in the column ``attribute`` set to ``value``.

    A time: naive UTC in optuna 5 (local in some earlier optuna).
    """
    row = model()
    setattr(row, attribute, value)
    column = model.__table__.c[attribute]
    return getattr(row, model.__mapper__.get_property_by_column(column).key)


#: The models :class:`_TrialRows` fills: the columns it writes, and what else it uses.
_MODELS = {
    "TrialModel": (("trial_id", "number", "study_id", "state", "datetime_start",
                    "datetime_complete"), ("__mapper__",)),
    "TrialParamModel": (("trial_id", "param_name", "param_value", "distribution_json"), ()),
    "TrialUserAttributeModel": (("trial_id", "key", "value_json"), ()),
    "TrialValueModel": (("trial_id", "objective", "value", "value_type"),
                        ("value_to_stored_repr",)),
    "TrialIntermediateValueModel": (("trial_id", "step", "intermediate_value",
                                     "intermediate_value_type"),
                                    ("intermediate_value_to_stored_repr",)),
}
