"""A gain-tuning study as typed, frozen values, and its reading from TOML.

A tuning file names a campaign (the training distribution: its scenario, what varies, how it
is sampled), the scenario's controller to tune, the cost and its robust statistic, the search
space changes and the budget. Training samples and held-out validation samples are the
campaign's sampler with two other seeds.
"""

from __future__ import annotations

import dataclasses
import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...control.sliding.compensators import RBF
from ...errors import FxtrbfError, InvalidScenario
from ..campaign import CampaignSpec, load_campaign
from ..scenario.load import file_name_part
from ..scenario.reader import TableReader, find_file, packaged_files, read_toml
from .space import SearchSpace

#: optuna samplers a tuning file can name.
SAMPLERS = ("tpe", "cmaes", "random")
#: ``single``: one cost; ``pareto``: accuracy (RMSE) against chattering (TV rate), two objectives.
MODES = ("single", "pareto")
#: The metrics a cost can weigh (campaign metrics, normalised by the default gains' medians).
COST_METRICS = ("rmse", "max_error", "rms_torque", "tv_rate")


@dataclass(frozen=True)
class TuneSpec:
    """A parsed, checked tuning study.

    Attributes:
        name: Study name.
        path: The file it came from.
        training: The campaign of the training samples (its seed: ``training_seed``).
        validation: The same campaign with the held-out samples (``validation_seed``).
        controller: Name of the scenario's controller tuned.
        compare: The scenario's other controllers in the validation campaign.
        space: The search space.
        trials: Number of trials (the defaults are trial 0).
        sampler: ``"tpe"``, ``"cmaes"`` or ``"random"``.
        seed: Seed of the optuna sampler.
        mode: ``"single"`` or ``"pareto"``.
        quantile: Robust statistic over training samples (0.9: the 90th percentile).
        weights: Metric -> weight of the single cost (each metric divided by the default
            gains' median over the training samples).
        max_saturation: A trial with a larger saturated fraction on any sample is pruned.
        max_chattering: A trial whose chattering (TV rate) exceeds this multiple of the
            scenario's gains' on the same plant, at ``quantile`` over the plants, is pruned
            (1.0: no more chattering than the defaults); None: no such limit.
        options: The command-line overrides it was loaded with, for the report.
    """

    name: str
    path: str
    training: CampaignSpec
    validation: CampaignSpec
    controller: str
    compare: tuple[str, ...]
    space: SearchSpace
    trials: int = 100
    sampler: str = "tpe"
    seed: int = 0
    mode: str = "single"
    quantile: float = 0.9
    weights: tuple[tuple[str, float], ...] = (("rmse", 1.0), ("tv_rate", 0.1))
    max_saturation: float = 0.05
    max_chattering: float | None = None
    options: tuple[str, ...] = ()

    @property
    def fingerprint(self) -> str:
        """SHA-256 of what a trial's result depends on (not the budget ``trials``)."""
        content = (self.training.fingerprint, self.controller, self.space, self.sampler, self.seed,
                   self.mode, self.quantile, self.weights, self.max_saturation, self.max_chattering)
        return hashlib.sha256(repr(content).encode()).hexdigest()

    @property
    def tuned_name(self) -> str:
        """The tuned controller's name in the written scenario: ``NAME_tuned``.

        ``NAME_tuned2``, ... when the scenario already has a controller of that name.
        """
        taken = {c.name for c in self.training.scenario.controllers}
        name, count = f"{self.controller}_tuned", 1
        while name in taken:
            count += 1
            name = f"{self.controller}_tuned{count}"
        return name


def _resolved_adaptation_gain(campaign: CampaignSpec, spec) -> float | None:
    """The ``F_W`` the scenario's controller uses at the study's period (its automatic choice).

    None when the controller has no network or its network's ``adaptation_gain`` is given (an
    RBF compensator of a composition counts as a network).
    """
    params = spec.rbf
    compensator = getattr(spec.gains, "compensator", None) if spec.kind == "sliding_mode" else None
    if isinstance(compensator, RBF):
        params = compensator.params
    if params is None or params.adaptation_gain is not None:
        return None
    sc = campaign.scenario
    nominal = sc.build_nominal()
    table = sc.build_reference(nominal).tabulate(np.linspace(0.0, sc.duration, 101))
    return float(spec.build(nominal, sc.dt, operating_points=table).adaptation_gain)


def _read_change(item: TableReader) -> dict:
    """One ``[space.NAME]`` table: the given ones of ``low``, ``high``, ``fixed``, ``log``."""
    change = {key: item.number(key, None) for key in ("low", "high", "fixed")}
    change["log"] = item.boolean("log", None)
    item.done()
    return {key: value for key, value in change.items() if value is not None}


def packaged_studies() -> list[str]:
    """Names of the tuning files shipped with fxtrbf."""
    return packaged_files("studies")


def study_path(name_or_path: str | Path) -> Path:
    """The file of a packaged study name, or the path itself."""
    return find_file(name_or_path, "studies", "study")


def load_study(name_or_path: str | Path, *, trials: int | None = None,
               duration: float | None = None, dt: float | None = None) -> TuneSpec:
    """Read and check a tuning file.

    Args:
        name_or_path: A packaged study name or a ``.toml`` file.
        trials: Override the file's number of trials.
        duration: Override the scenario's run duration [s].
        dt: Override the control period [s].

    Raises:
        InvalidScenario: The file, its campaign or its scenario is invalid; the message names
            the key and the file.
    """
    path = study_path(name_or_path)
    file = str(path)
    _, data = read_toml(path)
    top = TableReader(data, "", file)
    name = file_name_part(top, "name", top.string("name", path.stem))
    campaign_name = top.file_name("campaign")
    local = path.parent / campaign_name
    campaign_file = local if local.is_file() else campaign_name
    training_samples = top.integer("training_samples", 8, low=1, high=10_000)
    validation_samples = top.integer("validation_samples", 32, low=1, high=100_000)
    try:
        base = load_campaign(campaign_file, samples=training_samples, duration=duration, dt=dt)
    except InvalidScenario as error:
        raise top.error("campaign", str(error)) from error
    training_seed = top.integer("training_seed", base.seed + 1, low=0, high=2**32 - 1)
    validation_seed = top.integer("validation_seed", base.seed + 2, low=0, high=2**32 - 1)
    if validation_seed == training_seed:
        raise top.error("validation_seed", "must differ from training_seed (held-out samples)")
    training = dataclasses.replace(base, seed=training_seed, worst=0,
                                   source_text=base.source_text + f"\nseed={training_seed}")
    names = [c.name for c in base.scenario.controllers]
    controller = top.string("controller")
    if controller not in names:
        raise top.error("controller", f"{controller!r} is not a controller of "
                                      f"{base.scenario.path}; valid: {', '.join(names)}")
    compare = top.strings("compare", tuple(c for c in base.controllers if c != controller))
    for other in compare:
        if other not in names or other == controller:
            raise top.error("compare", f"{other!r} must be another controller of "
                                       f"{base.scenario.path}; valid: {', '.join(names)}")
    count = top.integer("trials", 100, low=1, high=100_000)
    if trials is not None:
        if isinstance(trials, bool) or not isinstance(trials, int) or not 1 <= trials <= 100_000:
            raise top.error("trials", f"--trials must be an integer in [1, 100000], got {trials!r}")
        count = trials
    sampler = top.string("sampler", "tpe", choices=SAMPLERS)
    seed = top.integer("seed", 0, low=0, high=2**32 - 1)
    mode = top.string("mode", "single", choices=MODES)
    quantile = top.number("quantile", 0.9, low=0.0, strict_low=True, high=1.0)
    max_saturation = top.number("max_saturation", 0.05, low=0.0, high=1.0)
    max_chattering = top.number("max_chattering", None, low=0.0, strict_low=True)

    cost = top.table("cost")
    weights = tuple((m, cost.number(m, 0.0, low=0.0)) for m in COST_METRICS if cost.has(m))
    cost.done()
    if not weights:
        weights = (("rmse", 1.0), ("tv_rate", 0.1))
    if not any(w > 0 for _, w in weights):
        raise cost.error("rmse", "at least one cost weight must be > 0")

    changes: dict[str, dict] = {}
    space_table = top.table("space")
    for gain in list(space_table.data):
        value = space_table.data[gain]
        if isinstance(value, dict) and value and all(isinstance(v, dict) for v in value.values()):
            # a group: [space.surface.lam] is [space.'surface.lam']
            group = space_table.table(gain)
            items = [(f"{gain}.{key}", group, key) for key in list(group.data)]
        else:
            group, items = None, [(gain, space_table, gain)]
        for gain_name, parent, key in items:  # not `name`: that is the study's
            if gain_name in changes:
                raise parent.error(key, f"{gain_name} is given twice in [space] (as "
                                        f"[space.'{gain_name}'] and as a nested table): keep one")
            changes[gain_name] = _read_change(parent.table(key))
        if group is not None:
            group.done()
    space_table.done()
    spec = base.scenario.controller(controller)
    try:
        automatic = _resolved_adaptation_gain(base, spec)
    except FxtrbfError as error:
        raise top.error("controller", f"{controller!r} does not run at dt = "
                                      f"{base.scenario.dt:g} s: {error}") from error
    try:
        space = SearchSpace.default(spec, changes, automatic_adaptation_gain=automatic)
    except FxtrbfError as error:
        raise space_table.error(next(iter(changes), "space"), str(error)) from error
    if not space.searched:
        raise space_table.error(next(iter(changes), "space"), "every gain is fixed: nothing to tune")
    top.done()

    validation = dataclasses.replace(
        base, samples=validation_samples, seed=validation_seed,
        source_text=base.source_text + f"\nvalidation seed={validation_seed} "
                                       f"samples={validation_samples}")
    return TuneSpec(
        name=name, path=file, training=training, validation=validation, controller=controller,
        compare=tuple(compare), space=space, trials=count, sampler=sampler, seed=seed, mode=mode,
        quantile=quantile, weights=weights, max_saturation=max_saturation,
        max_chattering=max_chattering,
        options=tuple(option for key, value in {"trials": trials, "duration": duration,
                                                 "dt": dt}.items() if value is not None
                      for option in (f"--{key}", repr(value))),
    )
