"""What a study writes: the best gains as TOML, trials, figures, validation and report.

The best gains are written as a ``[controllers.NAME_tuned]`` table that scenario files (and so
``fxtrbf run`` and ``fxtrbf campaign``) accept unchanged; the held-out validation is a campaign
folder inside the study's.
"""

from __future__ import annotations

import csv
import dataclasses
import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from ...control.sliding import Composition
from ...control.sliding.compensators import RBF
from ...errors import CampaignDatabaseError
from ..campaign import CampaignResults, run_campaign
from ..campaign.report import unfinished_section
from ..campaign.run import check_resumable
from ..campaign.statistics import quantiles, win_rate
from ..output import OutputFolder
from ..scenario import ControllerSpec
from ..scenario.spec import as_dict
from .spec import TuneSpec
from .study import trial_value


def toml_value(value: Any) -> str:
    """A number, string, boolean or list of them as TOML."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        number = float(value)
        if not math.isfinite(number):
            raise ValueError(f"cannot write {number} to TOML")
        return repr(number)
    if isinstance(value, str):
        return '"' + value.replace("\\", "\\\\").replace('"', '\\"') + '"'
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    raise ValueError(f"cannot write {type(value).__name__} to TOML")


def controller_table(spec: ControllerSpec) -> str:
    """``[controllers.NAME]`` with every gain written out (what a scenario file holds).

    A composition (``sliding_mode``) is written as its ``scaling`` and one inline table per
    part (``surface = { type = "integral", lam = ... }``; an RBF compensator with its ``mode``
    and network settings), the format of docs/compositions.md.
    """
    lines = [f"[controllers.{spec.name}]", f"type = {toml_value(spec.kind)}",
             f"label = {toml_value(spec.label)}"]
    if isinstance(spec.gains, Composition):
        lines.append(f"scaling = {toml_value(spec.gains.scaling)}")
        for role in ("surface", "reaching", "compensator"):
            lines.append(f"{role} = " + _inline_table(_part_fields(getattr(spec.gains, role))))
        return "\n".join(lines) + "\n"
    if spec.adaptive:
        lines.append(f"mode = {toml_value(spec.mode)}")
    for key, params in (("gains", spec.gains), ("rbf", spec.rbf)):
        if params is None:
            continue
        fields = {k: v for k, v in (as_dict(params) or {}).items() if v is not None}
        lines.append(f"{key} = " + _inline_table(fields))
    return "\n".join(lines) + "\n"


def _part_fields(part: Any) -> dict[str, Any]:
    """A composition's part as its scenario table: ``type``, then its set fields."""
    fields: dict[str, Any] = {"type": part.name}
    if isinstance(part, RBF):
        fields["mode"] = part.mode
        values = as_dict(part.params) or {}
    else:
        values = {f.name: getattr(part, f.name) for f in dataclasses.fields(part)}
    fields.update({k: v for k, v in values.items() if v is not None})
    return fields


def _inline_table(fields: dict[str, Any]) -> str:
    """``{ key = value, ... }``."""
    return "{ " + ", ".join(f"{k} = {toml_value(v)}" for k, v in fields.items()) + " }"


def tuned_controller(spec: TuneSpec, values: dict[str, float]) -> ControllerSpec:
    """The best gains as a controller spec named ``NAME_tuned``."""
    tuned = spec.space.controller(values, name=spec.tuned_name)
    return dataclasses.replace(tuned, label=f"{tuned.label} (tuned)")


def write_gain_files(folder: OutputFolder, spec: TuneSpec, tuned: ControllerSpec) -> list[Path]:
    """``best_gains.toml`` (the table), ``tuned_scenario.toml`` and ``tuned_campaign.toml``.

    The scenario is the study's with the tuned controller added (a relative ``urdf`` path made
    absolute, since the copy lives elsewhere); the campaign is the training campaign on the
    held-out seed and sample count, comparing the tuned gains with the defaults and ``compare``.
    """
    table = controller_table(tuned)
    scenario = spec.training.scenario
    campaign = spec.validation
    text = Path(scenario.path).read_text()
    if scenario.robot.urdf:
        text = re.sub(r'(?m)^urdf\s*=.*$', f"urdf = {toml_value(str(scenario.robot.urdf))}", text)
    files = [folder.write_text("best_gains.toml",
                               f"# Tuned by `fxtrbf tune {spec.path}`: paste into a scenario's "
                               f"controllers\n{table}")]
    files.append(folder.write_text(
        "tuned_scenario.toml", text.rstrip() + f"\n\n# Added by fxtrbf tune ({spec.name}): the best "
        f"gains of the study, tuned at dt = {scenario.dt:g} s with the sensing of "
        f"{Path(campaign.path).name} (tuned_campaign.toml runs them so)\n" + table))
    controllers = [spec.tuned_name, spec.controller, *spec.compare]
    head = {"scenario": "tuned_scenario.toml", "controllers": controllers,
            "samples": campaign.samples, "seed": campaign.seed, "dt": scenario.dt}
    files.append(folder.write_text("tuned_campaign.toml",
                                   _with_top_keys(Path(campaign.path).read_text(), head)))
    return files


def _with_top_keys(text: str, keys: dict[str, Any]) -> str:
    """A TOML text with top-level ``keys`` set, written first.

    Their old values (one line, or a multi-line array, before the first table) are removed.
    """
    lines = text.splitlines()
    first_table = next((i for i, line in enumerate(lines) if line.lstrip().startswith("[")),
                       len(lines))
    pattern = re.compile(r"^\s*(" + "|".join(map(re.escape, keys)) + r")\s*=")
    head: list[str] = []
    depth = 0
    for line in lines[:first_table]:
        if depth > 0 or pattern.match(line):  # a value to drop, until its brackets close
            depth += _bracket_balance(line)
            continue
        head.append(line)
    new = [f"{key} = {toml_value(value)}" for key, value in keys.items()]
    return "\n".join(new + head + lines[first_table:]) + "\n"


def _bracket_balance(line: str) -> int:
    """Opened minus closed brackets of a TOML line, outside strings and comments."""
    code = re.sub(r'"(?:[^"\\]|\\.)*"|\'[^\']*\'', "", line).split("#")[0]
    return code.count("[") - code.count("]")


def validation_campaign(spec: TuneSpec, tuned: ControllerSpec, path: str = ""):
    """The held-out campaign: tuned gains, the defaults and ``compare``, on the validation seed.

    ``path`` is the written ``tuned_campaign.toml``, which reproduces it.
    """
    campaign = spec.validation
    scenario = dataclasses.replace(campaign.scenario,
                                   controllers=campaign.scenario.controllers + (tuned,))
    options = []
    for key, value in zip(campaign.options[::2], campaign.options[1::2]):
        if key != "--samples":
            options += [key, value]
    return dataclasses.replace(
        campaign, name=f"{spec.name}_validation", scenario=scenario, path=path or campaign.path,
        options=tuple(options),
        controllers=(spec.tuned_name, spec.controller, *spec.compare),
        source_text=campaign.source_text + "\n" + controller_table(tuned))


def write_trials(folder: OutputFolder, study, spec: TuneSpec) -> Path:
    """``trials.csv``: number, state, objective(s), prune reason, p-quantile metrics, gains."""
    names = [r.name for r in spec.space.searched]
    with folder.atomic("trials.csv") as temporary, open(temporary, "w", newline="") as file:
        writer = csv.writer(file)
        metrics = [f"p{round(100 * spec.quantile)}_{m}" for m in ("rmse", "tv_rate", "rms_torque")]
        objectives = ["cost"] if spec.mode == "single" else ["rmse_objective", "tv_objective"]
        writer.writerow(["trial", "state", *objectives, "prune_reason", *metrics, *names])
        for t in study.trials:
            values = t.values or [math.nan] * len(objectives)
            writer.writerow([t.number, t.state.name, *values, t.user_attrs.get("prune_reason", ""),
                             *(t.user_attrs.get(m, "") for m in metrics),
                             *(t.params.get(n, "") for n in names)])
    return folder.path("trials.csv")


#: The history's objective axis is logarithmic when the values span more than this factor.
LOG_SPAN = 10.0


def write_figures(folder: OutputFolder, study, spec: TuneSpec) -> list[Path]:
    """History (objective per trial, best so far), importances, and the Pareto front."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import optuna

    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    files = []
    fig, ax = plt.subplots(figsize=(6.5, 4))
    numbers = [t.number for t in complete]
    values = [trial_value(t) for t in complete]
    ax.plot(numbers, values, "o", ms=3, label="complete trials")
    if values:
        ax.step(numbers, np.minimum.accumulate(values), where="post", label="best so far")
        default = [trial_value(t) for t in complete if t.user_attrs.get("defaults")]
        if default:
            ax.axhline(default[0], color="k", ls="--", lw=0.8, label="scenario's gains")
    pruned = sum(t.state == optuna.trial.TrialState.PRUNED for t in study.trials)
    finite = [v for v in values if math.isfinite(v)]
    if finite and min(finite) > 0 and max(finite) > LOG_SPAN * min(finite):
        ax.set_yscale("log")  # a wide search; a few close values read better on a linear axis
    ax.set_xlabel("trial")
    ax.set_ylabel("objective (normalised cost)" if spec.mode == "single" else "RMSE objective")
    ax.set_title(f"{spec.name}: {len(complete)} complete, {pruned} pruned", fontsize=9)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    files.append(folder.save_figure(fig, "figures/history.png"))

    importances = parameter_importances(study)
    if importances:
        fig, ax = plt.subplots(figsize=(6.5, 0.3 * len(importances) + 1.2))
        names = list(importances)[::-1]
        ax.barh(names, [importances[n] for n in names])
        ax.set_xlabel("importance (PED-ANOVA, sums to 1)")
        fig.tight_layout()
        files.append(folder.save_figure(fig, "figures/importances.png"))

    if spec.mode == "pareto" and complete:
        fig, ax = plt.subplots(figsize=(6, 4.5))
        ax.plot([t.values[0] for t in complete], [t.values[1] for t in complete], "o", ms=3,
                alpha=0.5, label="trials")
        front = sorted(study.best_trials, key=lambda t: t.values[0])
        ax.plot([t.values[0] for t in front], [t.values[1] for t in front], "o-", color="C3",
                label="Pareto front")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("RMSE / defaults' median (quantile over samples)")
        ax.set_ylabel("TV rate / defaults' median")
        ax.legend(fontsize=8)
        ax.grid(alpha=0.3)
        fig.tight_layout()
        files.append(folder.save_figure(fig, "figures/pareto.png"))
    return files


def parameter_importances(study) -> dict[str, float]:
    """The importances optuna finds for the searched gains (empty with too few complete trials)."""
    import optuna

    complete = [t for t in study.trials if t.state == optuna.trial.TrialState.COMPLETE]
    if len(complete) < 4:
        return {}
    try:
        return dict(optuna.importance.get_param_importances(
            study, target=(lambda t: t.values[0]) if len(study.directions) > 1 else None))
    except (RuntimeError, ValueError, ZeroDivisionError):
        return {}


def validation_rows(results: CampaignResults, spec: TuneSpec) -> list[str]:
    """The held-out comparison as Markdown table lines."""
    q = spec.quantile
    lines = [f"| controller | tracked | RMSE median [rad] | RMSE p{round(100 * q)} [rad] | "
             f"TV median [N m/s] | TV p{round(100 * q)} [N m/s] | beats the scenario's gains |",
             "|---|---|---|---|---|---|---|"]
    default = results.effective_rmse(spec.controller)
    for c in results.controllers:
        rate, _, _ = results.success_rate(c)
        rmse = results.effective_rmse(c)
        finished = results.status[c] == "finished"
        tv = results.metrics[c]["tv_rate"][finished]
        median, upper = quantiles(rmse, (0.5, q))
        tv_median, tv_upper = quantiles(tv, (0.5, q))
        if c == spec.controller:
            wins = ""
        else:
            w, lo, hi = win_rate(rmse, default, seed=spec.seed)
            wins = f"{100 * w:.0f} % ({100 * lo:.0f}-{100 * hi:.0f} %)"
        lines.append(f"| {results.label(c)} | {100 * rate:.0f} % | {median:.3g} | {upper:.3g} | "
                     f"{tv_median:.3g} | {tv_upper:.3g} | {wins} |")
    return lines


_REASON_KINDS = (("refused", "refused by the controller's period check"),
                 ("diverged", "diverged on a training plant"), ("failed", "failed on a training plant"),
                 ("saturated", "saturated beyond max_saturation"),
                 ("chatters", "chattered more than max_chattering x the defaults"),
                 ("pruned by the median", "worse than the median of earlier trials"))


def _reason_kind(reason: str) -> str:
    """The kind of a prune reason, for counting (its details are in ``trials.csv``)."""
    return next((kind for start, kind in _REASON_KINDS if reason.startswith(start)),
                reason.split(":")[0])


def render(spec: TuneSpec, study, tuned: ControllerSpec, validation: CampaignResults | None,
           command: str, wall: float) -> str:
    """The text of ``report.md``."""
    import optuna

    states = {s.name: sum(t.state == s for t in study.trials) for s in optuna.trial.TrialState}
    reasons: dict[str, int] = {}
    for t in study.trials:
        if t.state == optuna.trial.TrialState.PRUNED:
            reason = _reason_kind(str(t.user_attrs.get("prune_reason", "")))
            reasons[reason] = reasons.get(reason, 0) + 1
    lines = [
        f"# Tuning study `{spec.name}`", "",
        f"- Reproduce: `{command}`",
        f"- Tuned: `{spec.controller}` of scenario `{spec.training.scenario.name}` "
        f"({spec.training.scenario.duration:g} s at dt = {spec.training.scenario.dt:g} s), on "
        f"{spec.training.samples} training plants of campaign `{spec.training.name}` "
        f"(seed {spec.training.seed}); held out: {spec.validation.samples} plants (seed "
        f"{spec.validation.seed}).",
        f"- Objective: the {round(100 * spec.quantile)}th percentile over the training plants of "
        + ("`" + " + ".join(f"{w:g} {m}/{m}_default" for m, w in spec.weights) + "`"
           if spec.mode == "single" else "RMSE/RMSE_default and TV/TV_default (Pareto front)")
        + " (each metric divided by the scenario's gains' median over the training plants).",
        f"- Sampler: {spec.sampler} (seed {spec.seed}); {len(study.trials)} trials: "
        + ", ".join(f"{n.lower()} {k}" for n, k in states.items() if k)
        + f"; wall time {wall:.0f} s.",
    ]
    if reasons:
        lines.append("- Pruned because: " + "; ".join(f"{k} ({v})" for k, v in sorted(reasons.items())))
    lines += ["", "## Best gains", "", "`best_gains.toml` (paste into a scenario), also in "
              "`tuned_scenario.toml` and compared in `tuned_campaign.toml`:", "", "```toml",
              controller_table(tuned).rstrip(), "```"]
    importances = parameter_importances(study)
    if importances:
        lines += ["", "## Parameter importances", "", "| gain | importance |", "|---|---|"]
        lines += [f"| `{k}` | {v:.2f} |" for k, v in importances.items()]
    if validation is not None:
        lines += ["", f"## Held-out validation ({len(validation.samples)} plants)", "",
                  "Win rates: how often the row's RMSE is lower than the scenario's gains' on "
                  "the same plant, with a bootstrap 95 % CI.", ""]
        lines += validation_rows(validation, spec)
        lines += unfinished_section(validation, heading="###")
    lines += ["", "Files: `study.sqlite` (optuna), `trials.csv`, `figures/history.png`, "
              "`figures/importances.png`" + (", `figures/pareto.png`" if spec.mode == "pareto" else "")
              + ", `validation/` (a campaign folder), `manifest.json` (written last)."]
    return "\n".join(lines) + "\n"


def run_validation(folder: OutputFolder, spec: TuneSpec, tuned: ControllerSpec, *, workers: int,
                   executor, resume: bool, progress: bool) -> CampaignResults:
    """Run the held-out campaign into ``validation/`` (a campaign folder inside this one)."""
    folder.adopt("validation/.fxtrbf-output")
    target = folder.path("validation")
    written = str(folder.path("tuned_campaign.toml"))
    campaign = validation_campaign(spec, tuned, written)
    try:  # the same best gains as a killed run: go on with its validation
        check_resumable(target / "campaign.sqlite", campaign)
        resume = resume and (target / "campaign.sqlite").exists()
    except CampaignDatabaseError:  # other best gains (more trials): validate them afresh
        resume = False
    results = run_campaign(campaign, target, workers=workers, executor=executor, resume=resume,
                           force=not resume and target.exists(), progress=progress)
    for path in sorted(target.rglob("*")):
        if path.is_file():
            folder.adopt(path.relative_to(folder.root).as_posix())
    return results
