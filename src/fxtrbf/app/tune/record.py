"""A study's trials on disk: optuna's study in memory, mirrored trial by trial into SQLite.

optuna's RDB storage answers each question of the sampler and the pruner (every trial's
parameters, values and reports) with a round of SQL queries, and commits every suggested value
on its own: about 0.2 s of the driver's CPU per trial at a hundred trials, taken from the
workers on a two-core machine. The driver therefore works on an in-memory study
(:class:`StudyRecord.study`, optuna's ``InMemoryStorage``) and writes to ``study.sqlite``
(optuna's RDB storage, the file ``optuna.load_study`` and optuna-dashboard read) only what
must survive the driver:

- each trial as it starts, RUNNING, with its gains and attributes (one transaction);
- its reports, attributes and final state when it ends (a few);
- the study's attributes (the fingerprint, the defaults' scales).

A killed driver leaves its trials in flight RUNNING in the file; :meth:`StudyRecord.open`
marks them failed and runs their gains again, as before. The file holds the same trials, with
the same numbers, as the in-memory study.
"""

from __future__ import annotations

import datetime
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

        template = optuna.trial.FrozenTrial(
            number=trial.number, state=optuna.trial.TrialState.RUNNING, value=None,
            datetime_start=datetime.datetime.now(), datetime_complete=None, params=trial.params,
            distributions=trial.distributions, user_attrs=trial.user_attrs, system_attrs={},
            intermediate_values={}, trial_id=0)
        twin = self.storage.create_new_trial(self.study_id, template_trial=template)
        self._twins[trial.number] = (twin, dict(template.user_attrs))

    def ended(self, frozen) -> None:
        """Write the end of a trial (the ``FrozenTrial`` that ``study.tell`` returned)."""
        if frozen.number not in self._twins:  # told before it started (refused before any run)
            self.started(frozen)
        twin, written = self._twins.pop(frozen.number)
        storage = self.storage
        for key, value in frozen.user_attrs.items():
            if written.get(key, _MISSING) != value:
                storage.set_trial_user_attr(twin, key, value)
        for step, value in frozen.intermediate_values.items():
            storage.set_trial_intermediate_value(twin, step, value)
        storage.set_trial_state_values(twin, frozen.state, frozen.values)

    def set_user_attr(self, key: str, value: Any) -> None:
        """Set a study attribute in memory and in the file."""
        self.study.set_user_attr(key, value)
        self.storage.set_study_user_attr(self.study_id, key, value)


_MISSING = object()
