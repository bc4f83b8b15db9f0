"""A campaign's report: ``report.md``, figures, CSV export and the worst samples as full results.

Everything here reads :class:`~fxtrbf.app.campaign.results.CampaignResults` and writes through
the campaign's :class:`~fxtrbf.app.output.OutputFolder`; the worst samples are simulated again
(same spec, same sample, so the same run) with their full record, for ``fxtrbf play``.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np

from ..output import OutputFolder
from .evaluate import evaluate
from .results import CampaignResults
from .spec import CampaignSpec
from .statistics import quantiles, win_rate


def write_report(results: CampaignResults, folder: OutputFolder, spec: CampaignSpec,
                 command: str) -> list[Path]:
    """Write the report, figures, exports and worst-sample results; returns the files."""
    files = [_write_exports(results, folder)]
    if _has_parquet(results, folder):
        files.append(folder.path("runs.parquet"))
    files += _write_figures(results, folder)
    worst = _write_worst(results, folder, spec)
    files += [path for _, _, path in worst]
    files.append(folder.write_text("report.md", render(results, spec, worst, command)))
    return files


def _write_exports(results: CampaignResults, folder: OutputFolder) -> Path:
    with folder.atomic("runs.csv") as temporary:
        results.to_csv(temporary)
    return folder.path("runs.csv")


def _has_parquet(results: CampaignResults, folder: OutputFolder) -> bool:
    """Write ``runs.parquet`` when pyarrow is installed (the ``parquet`` extra)."""
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        return False
    with folder.atomic("runs.parquet") as temporary:
        results.to_parquet(temporary)
    return True


def worst_samples(results: CampaignResults, controller: str, count: int) -> list[int]:
    """Indices of the ``count`` samples where ``controller`` did worst (unfinished first)."""
    done = np.flatnonzero(results.complete(controller))
    rmse = results.effective_rmse(controller)[done]
    raw = np.nan_to_num(results.metrics[controller]["rmse"][done], nan=np.inf)
    order = np.lexsort((-raw, -rmse))  # by effective RMSE, then by the partial record's RMSE
    return [int(done[i]) for i in order[:count]]


def _write_worst(results: CampaignResults, folder: OutputFolder,
                 spec: CampaignSpec) -> list[tuple[str, int, Path]]:
    saved = []
    for controller in results.controllers:
        for i in worst_samples(results, controller, spec.worst):
            sample = int(results.samples[i])
            values = dict(zip(results.columns, map(float, results.parameters[i])))
            _, result = evaluate(spec, sample, values, controller, keep_result=True)
            if result is None:  # a run that failed before it started: nothing to replay
                continue
            result.metadata["campaign"] = {"name": spec.name, "sample": sample, "parameters": values}
            path = folder.save_result(result, f"worst/{controller}_sample{sample}")
            saved.append((controller, sample, path))
    return saved


_AXIS_LABELS = {"rmse": "RMSE over all joints [rad]", "rms_torque": "RMS torque [N m]",
                "tv_rate": "torque total variation per second [N m/s]"}


def _write_figures(results: CampaignResults, folder: OutputFolder) -> list[Path]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    controllers = results.controllers
    labels = [results.label(c) for c in controllers]
    files = []

    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
    for ax, name in zip(axes, ("rmse", "rms_torque", "tv_rate")):
        data = []
        for c in controllers:
            finished = results.status[c] == "finished"
            data.append(results.metrics[c][name][finished])
        ax.boxplot([d if d.size else [np.nan] for d in data], showfliers=True)
        ax.set_xticks(range(1, len(labels) + 1), labels, rotation=20, ha="right", fontsize=8)
        ax.set_ylabel(_AXIS_LABELS[name], fontsize=8)
        if all(d.size and np.all(d > 0) for d in data):
            ax.set_yscale("log")
        ax.grid(alpha=0.3)
    axes[0].set_title("finished runs only; unfinished are counted in report.md", fontsize=8)
    fig.suptitle(f"{results.name}: {len(results.samples)} sampled plants")
    fig.tight_layout()
    files.append(folder.save_figure(fig, "figures/metrics_box.png"))

    fig, ax = plt.subplots(figsize=(6.5, 4.2))
    for c, label in zip(controllers, labels):
        rmse = np.sort(results.effective_rmse(c)[results.complete(c)])
        if rmse.size == 0:
            continue
        shown = rmse[np.isfinite(rmse)]
        fraction = np.arange(1, shown.size + 1) / rmse.size
        ax.step(shown, fraction, where="post", label=label)
    bound = results.settings["success_rmse"]
    ax.axvline(bound, color="k", lw=0.8, ls="--", label=f"success bound {bound:g} rad")
    ax.set_xscale("log")
    ax.set_xlabel("RMSE over all joints [rad]")
    ax.set_ylabel("fraction of samples with RMSE <= x")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    ax.set_title("ECDF of RMSE (unfinished runs never reach the curve)", fontsize=9)
    fig.tight_layout()
    files.append(folder.save_figure(fig, "figures/rmse_ecdf.png"))
    return files


_NUMBER = re.compile(r"[-+]?\d+(\.\d+)?([eE][-+]?\d+)?")


def unfinished_section(results: CampaignResults, heading: str = "##") -> list[str]:
    """The report lines on the runs that did not finish, grouped by reason (none: no lines)."""
    unfinished = [(c, group_reasons(results.status[c], results.messages[c]))
                  for c in results.controllers]
    if not any(groups for _, groups in unfinished):
        return []
    lines = ["", f"{heading} Runs that did not finish", "",
             "Grouped by reason (numbers in the messages aside), with the count and one "
             "example; every message is in `runs.csv`.", "",
             "| controller | status | reason | runs | example (sample: message) |",
             "|---|---|---|---|---|"]
    for c, groups in unfinished:
        for state, reason, count, sample, message in groups:
            lines.append(f"| {results.label(c)} | {state} | {_cell(reason)} | {count} | "
                         f"{results.samples[sample]}: {_cell(message)} |")
    return lines


def group_reasons(status: np.ndarray, messages: np.ndarray) -> list[tuple[str, str, int, int, str]]:
    """The runs that did not finish, grouped: ``(status, reason, count, first index, message)``.

    Two messages give the same reason when they differ only in their numbers (times, values,
    sample sizes); groups come most frequent first.
    """
    groups: dict[tuple[str, str], list[int]] = {}
    for i, (state, message) in enumerate(zip(status, messages)):
        if state in ("finished", "", None):  # done, or not run (yet)
            continue
        reason = _NUMBER.sub("#", str(message) or "(no message)")
        groups.setdefault((str(state), reason), []).append(i)
    ordered = sorted(groups.items(), key=lambda item: (-len(item[1]), item[0]))
    return [(state, reason, len(indices), indices[0], str(messages[indices[0]]))
            for (state, reason), indices in ordered]


def _cell(text: str, width: int = 160) -> str:
    """``text`` for a Markdown table cell: one line, no pipe, at most ``width`` characters."""
    text = " ".join(str(text).split()).replace("|", "/")
    return text if len(text) <= width else text[:width - 3] + "..."


def _fmt(value: float) -> str:
    if isinstance(value, float) and math.isnan(value):
        return "-"
    if isinstance(value, float) and math.isinf(value):
        return "inf"
    return f"{value:.3g}"


def render(results: CampaignResults, spec: CampaignSpec,
           worst: list[tuple[str, int, Path]], command: str) -> str:
    """The text of ``report.md``."""
    s = results.settings
    lines = [f"# Campaign `{results.name}`", ""]
    if spec.description:
        lines += [spec.description, ""]
    done = {c: int(np.sum(results.complete(c))) for c in results.controllers}
    lines += [
        f"- Reproduce: `{command}`",
        f"- Scenario `{spec.scenario.name}` ({spec.scenario.duration:g} s at dt = "
        f"{spec.scenario.dt:g} s, metric window {spec.scenario.metric_window or 'whole run'}); "
        f"samples change the {'scenario' if spec.base_plant == 'scenario' else 'exact'} plant.",
        f"- {len(results.samples)} samples ({spec.sampler}, seed {spec.seed}); runs stored per "
        f"controller: " + ", ".join(f"{results.label(c)} {done[c]}" for c in results.controllers),
        f"- A run *tracks* when it finishes with RMSE <= {s['success_rmse']:g} rad; a run that "
        "diverged or failed counts as RMSE = inf (it loses every paired comparison).",
        "", "## What varies", "", "| quantity | unit | distribution |", "|---|---|---|",
    ]
    from .spec import PARAMETERS

    for u in spec.uncertainties:
        lines.append(f"| `{u.column}` | {PARAMETERS[u.parameter].unit} | {u.distribution.describe()} |")

    lines += ["", "## Success and RMSE", "",
              "RMSE quantiles count an unfinished run as inf; the other columns are over the "
              "runs that finished.", "",
              "| controller | tracked | 95 % CI | diverged | failed | RMSE median [rad] | "
              "RMSE p90 [rad] | RMSE worst [rad] | max abs(e) p90 [rad] | RMS torque median [N m] "
              "| TV median [N m/s] | saturated p90 |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in results.controllers:
        rate, low, high = results.success_rate(c)
        status = results.status[c]
        finished = status == "finished"
        median, p90, worst_rmse = quantiles(results.effective_rmse(c)[results.complete(c)])
        m = results.metrics[c]
        lines.append(
            f"| {results.label(c)} | {_pct(rate)} | {_pct(low)}-{_pct(high)} | "
            f"{int(np.sum(status == 'diverged'))} | {int(np.sum(status == 'failed'))} | "
            f"{_fmt(median)} | {_fmt(p90)} | {_fmt(worst_rmse)} | "
            f"{_fmt(quantiles(m['max_error'][finished])[1])} | "
            f"{_fmt(quantiles(m['rms_torque'][finished])[0])} | "
            f"{_fmt(quantiles(m['tv_rate'][finished])[0])} | "
            f"{_fmt(quantiles(m['saturated_fraction'][finished])[1])} |")

    lines += unfinished_section(results)

    lines += ["", "## Paired win rates", "",
              "How often the row's controller has a lower RMSE than the column's on the same "
              "sampled plant (ties count half), with a bootstrap 95 % CI over samples; only "
              "samples where both runs exist.", ""]
    header = [results.label(c) for c in results.controllers]
    lines += ["| row beats column | " + " | ".join(header) + " |",
              "|---" * (len(header) + 1) + "|"]
    for a in results.controllers:
        cells = []
        for b in results.controllers:
            if a == b:
                cells.append("")
                continue
            both = results.complete(a) & results.complete(b)
            rate, low, high = win_rate(results.effective_rmse(a)[both],
                                       results.effective_rmse(b)[both], seed=spec.seed)
            cells.append(f"{_pct(rate)} ({_pct(low)}-{_pct(high)})")
        lines.append(f"| {results.label(a)} | " + " | ".join(cells) + " |")

    if worst:
        lines += ["", "## Worst samples", "",
                  "Each re-run with its full record; replay with `fxtrbf play FILE`.", "",
                  "| controller | sample | status | RMSE [rad] | file |", "|---|---|---|---|---|"]
        index = {int(s): i for i, s in enumerate(results.samples)}
        for controller, sample, path in worst:
            i = index[sample]
            lines.append(f"| {results.label(controller)} | {sample} | "
                         f"{results.status[controller][i]} | "
                         f"{_fmt(float(results.metrics[controller]['rmse'][i]))} | "
                         f"`worst/{path.name}` |")
        shown = sorted({sample for _, sample, _ in worst})
        lines += ["", "Their sampled parameters (all samples: `runs.csv`):", "",
                  "| quantity | " + " | ".join(f"sample {k}" for k in shown) + " |",
                  "|---" * (len(shown) + 1) + "|"]
        for j, column in enumerate(results.columns):
            lines.append(f"| `{column}` | " + " | ".join(
                _fmt(float(results.parameters[index[k], j])) for k in shown) + " |")
    lines += ["", "## Files", "",
              "`campaign.sqlite` (spec, samples, runs), `runs.csv` (one row per run: status, "
              "metrics, parameters), `figures/metrics_box.png`, `figures/rmse_ecdf.png`, "
              "`worst/*.npz`, and `manifest.json` (written last: the campaign finished)."]
    return "\n".join(lines) + "\n"


def _pct(value: float) -> str:
    return "-" if math.isnan(value) else f"{100 * value:.0f} %"
