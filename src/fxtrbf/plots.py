"""Figures of runs (matplotlib, Agg backend), reading only :class:`~fxtrbf.result.Result` objects.

Each function returns a matplotlib ``Figure``; :func:`save` writes it as PNG and closes it.
matplotlib is imported here, not at ``import fxtrbf``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from .result import Result

_REFERENCE_STYLE = {"color": "tab:red", "linestyle": "-", "linewidth": 1.6, "label": "reference"}
_COLOURS = ("tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:brown", "tab:gray")


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save(figure, path: str | Path) -> Path:
    """Write ``figure`` as a PNG file and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=110, bbox_inches="tight")
    _pyplot().close(figure)
    return path


def _thin(count: int) -> slice:
    """Every k-th sample, so that a line has at most ~5000 points (invisible at figure size)."""
    return slice(None, None, max(1, count // 5000))


def _styles(count: int):
    dashes = ("--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1)), "-")
    return [{"color": _COLOURS[i % len(_COLOURS)], "linestyle": dashes[i % len(dashes)],
             "linewidth": 1.3} for i in range(count)]


def mass_variation(times: np.ndarray, factor: Callable[[float], float], link: str = "link 2"):
    """Fig. 4: the mass change of a link over time, in percent."""
    plt = _pyplot()
    figure, ax = plt.subplots(figsize=(6, 3.2))
    ax.plot(times, [100.0 * (factor(t) - 1.0) for t in times], color="tab:blue")
    ax.set(xlabel="time [s]", ylabel=f"mass change of {link} [%]", title="Mass variation")
    ax.grid(alpha=0.3)
    return figure


def end_effector_path(results: Mapping[str, Result]):
    """Fig. 5: the end-effector path in the plane of motion, reference and actual."""
    plt = _pyplot()
    figure, ax = plt.subplots(figsize=(5, 5))
    first = next(iter(results.values()))
    k = _thin(len(first))
    ax.plot(first.ee_reference[k, 0], first.ee_reference[k, 1], **_REFERENCE_STYLE)
    for (label, result), style in zip(results.items(), _styles(len(results))):
        k = _thin(len(result))
        ax.plot(result.ee[k, 0], result.ee[k, 1], label=label, **style)
    ax.set(xlabel="x [m]", ylabel="y [m]", title="End-effector path")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return figure


def time_series(results: Mapping[str, Result], quantity: str, index: int, *, title: str = "",
                with_error: bool | None = None):
    """Figs. 6-12, 14-17: one joint (or axis) against time, with its reference if it has one.

    Args:
        results: Runs to overlay, by label.
        quantity: ``"q"``, ``"v"``, ``"tau"``, ``"e"``, ``"s"`` or ``"ee"`` (end-effector axis).
        index: Joint index (or axis 0/1/2 for ``"ee"``).
        title: Figure title.
        with_error: Add a lower panel with the deviation from the reference, where tracking
            errors are too small to see on the upper one (default: for quantities that have a
            reference).
    """
    plt = _pyplot()
    units = {"q": "rad", "v": "rad/s", "tau": "N m", "e": "rad", "s": "rad/s", "ee": "m"}
    names = {"q": "angle q", "v": "velocity qd", "tau": "torque tau", "e": "error e",
             "s": "sliding variable s", "ee": "position"}
    references = {"q": "q_d", "v": "qd_d", "ee": "ee_reference"}
    reference = references.get(quantity)
    if with_error is None:
        with_error = reference is not None
    if with_error and reference is not None:
        figure, (ax, lower) = plt.subplots(2, 1, figsize=(7, 5.0), sharex=True,
                                           gridspec_kw={"height_ratios": [2, 1]})
    else:
        figure, ax = plt.subplots(figsize=(7, 3.4))
        lower = None
    first = next(iter(results.values()))
    if reference is not None:
        k = _thin(len(first))
        ax.plot(first.t[k], getattr(first, reference)[k, index], **_REFERENCE_STYLE)
    for (label, result), style in zip(results.items(), _styles(len(results))):
        k = _thin(len(result))
        values = getattr(result, quantity)[:, index]
        ax.plot(result.t[k], values[k], label=label, **style)
        if lower is not None and reference is not None:
            deviation = values - getattr(result, reference)[:, index]
            lower.plot(result.t[k], deviation[k], label=label, **style)
    axis = "xyz"[index] if quantity == "ee" else str(index + 1)
    name = f"{names[quantity]}{'' if quantity == 'ee' else '_'}{axis}"
    ax.set(ylabel=f"{name} [{units[quantity]}]", title=title)
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    if lower is not None:
        lower.set(xlabel="time [s]", ylabel=f"deviation [{units[quantity]}]")
        lower.grid(alpha=0.3)
        lower.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
    else:
        ax.set_xlabel("time [s]")
    return figure


def torques(result: Result, *, title: str = "Control signal"):
    """Fig. 12: applied torque of every joint."""
    plt = _pyplot()
    figure, ax = plt.subplots(figsize=(7, 3.4))
    k = _thin(len(result))
    for j, colour in zip(range(result.n), _COLOURS):
        ax.plot(result.t[k], result.tau[k, j], color=colour, linewidth=1.0, label=f"tau_{j + 1}")
    ax.set(xlabel="time [s]", ylabel="torque [N m]", title=title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return figure


def sliding_surface(result: Result, *, title: str = "Sliding surface"):
    """Fig. 13: each joint's trajectory in the (e, e_dot) plane, start marked, and s(t)."""
    plt = _pyplot()
    figure, (phase, history) = plt.subplots(1, 2, figsize=(10, 3.8))
    for j, colour in zip(range(result.n), _COLOURS):
        phase.plot(result.e[:, j], result.e_dot[:, j], color=colour, linewidth=1.0,
                   label=f"joint {j + 1}")
        phase.plot(result.e[0, j], result.e_dot[0, j], "o", markersize=8, markerfacecolor="none",
                   markeredgecolor="red")
        history.plot(result.t, result.s[:, j], color=colour, linewidth=1.0, label=f"s_{j + 1}")
    phase.set(xlabel="e [rad]", ylabel="e_dot [rad/s]", title=f"{title}: phase plane (o = start)")
    history.set(xlabel="time [s]", ylabel="s [rad/s]", title=f"{title}: s(t)")
    for ax in (phase, history):
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    return figure


def overview(result: Result):
    """A four-panel summary of one run: positions, errors, torques, sliding variables."""
    plt = _pyplot()
    figure, axes = plt.subplots(2, 2, figsize=(11, 6.5), sharex=True)
    label = result.metadata.get("controller_label", result.metadata.get("controller", "run"))
    for j, colour in zip(range(result.n), _COLOURS * 3):
        axes[0, 0].plot(result.t, result.q_d[:, j], color="tab:red", linewidth=0.8)
        axes[0, 0].plot(result.t, result.q[:, j], color=colour, linestyle="--", linewidth=1.0,
                        label=f"q_{j + 1}")
        axes[0, 1].plot(result.t, result.e[:, j], color=colour, linewidth=1.0, label=f"e_{j + 1}")
        axes[1, 0].plot(result.t, result.tau[:, j], color=colour, linewidth=1.0,
                        label=f"tau_{j + 1}")
        axes[1, 1].plot(result.t, result.s[:, j], color=colour, linewidth=1.0, label=f"s_{j + 1}")
    titles = ("joint angles (red: reference) [rad]", "position error [rad]", "torque [N m]",
              "sliding variable [rad/s]")
    for ax, text in zip(axes.flat, titles):
        ax.set_title(text, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=7, ncol=2)
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    figure.suptitle(f"{label} on {result.metadata.get('plant', 'plant')}")
    return figure
