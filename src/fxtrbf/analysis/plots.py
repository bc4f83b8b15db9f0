"""Figures of runs (matplotlib, Agg backend), reading only :class:`~fxtrbf.sim.result.Result` objects.

Each function returns a matplotlib ``Figure``; :func:`save` writes it as PNG and closes it
(:func:`png` gives the bytes). Save them so: a title sits at the top of its axes and these two
lift it over a y offset text ("1e-3") it would overlap, which a figure's own ``savefig`` does
not.
Figures use constrained layout (no label overlaps another panel), references are thin black lines
drawn over the actual ones, and deviation panels are scaled to the steady part of the run
(:func:`steady_limits`), a larger start transient clipped. matplotlib is imported here, not at
``import fxtrbf``.
"""

from __future__ import annotations

import io
from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from ..jit import jit
from ..sim.result import Result

#: The reference: a thin black line drawn over the actual ones, so that it is never hidden.
_REFERENCE_STYLE = {"color": "black", "linestyle": "-", "linewidth": 0.9, "zorder": 3,
                    "label": "reference", "gid": "reference"}
_COLOURS = ("tab:blue", "tab:green", "tab:orange", "tab:purple", "tab:brown", "tab:gray")
_MARKERS = ("o", "s", "^", "D", "v", "P")
_UNITS = {"q": "rad", "v": "rad/s", "tau": "N m", "e": "rad", "s": "rad/s", "ee": "m"}
_NAMES = {"q": "angle q_{}", "v": "velocity qd_{}", "tau": "torque tau_{}", "e": "error e_{}",
          "s": "sliding variable s_{}", "ee": "{} position"}
_REFERENCES = {"q": "q_d", "v": "qd_d", "ee": "ee_reference"}

#: Share of a run's time span taken as the start transient when a deviation axis is scaled.
TRANSIENT_FRACTION = 0.1


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def prepare() -> None:
    """Import matplotlib (Agg backend) now, as the first figure of a process would.

    A command that draws in worker processes calls it before they fork, so that they share one
    import instead of paying one each.
    """
    _pyplot()


def _figure(rows: int = 1, cols: int = 1, **options):
    """A new figure and its axes, laid out so that no label or title overlaps another panel.

    Each axes' title sits at its top (``axes.titley = 1``) rather than where matplotlib's
    automatic rule puts it: that rule measures the axes' y tick labels for every title at
    every layout pass and draw (a tenth of a figure's time) only to lift the title over a
    y offset text ("1e-3") it would overlap; :func:`png` lifts the few that do.
    """
    plt = _pyplot()
    with plt.rc_context({"axes.titley": 1.0}):
        return plt.subplots(rows, cols, layout="constrained", **options)


def save(figure, path: str | Path) -> Path:
    """Write ``figure`` as a PNG file and close it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(png(figure))
    return path


#: Resolution of the PNG files [dots per inch].
DPI = 110


def png(figure) -> bytes:
    """``figure`` as the bytes of a PNG file; the figure is closed.

    The figure is laid out once, at the resolution it is written at, then drawn once: the same
    pixels as ``savefig`` with its layout engine on, without the extra pass ``savefig`` makes
    to lay it out (a whole draw into a renderer that paints nothing). Its constrained layout
    already keeps every label inside the figure, so no ``bbox_inches="tight"`` (a third pass).
    A title drawn over its y axis' offset text is lifted above it (:func:`_lift_titles`),
    and the figure laid out and drawn again (up to :data:`LIFTS` times).
    """
    engine = figure.get_layout_engine()
    if engine is not None:
        figure.set_dpi(DPI)
        engine.execute(figure)
        figure.set_layout_engine(None)  # no engine (not "none", a placeholder savefig lays out)
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI)
    for _ in range(LIFTS):
        if not _lift_titles(figure):
            break
        if engine is not None:
            engine.execute(figure)  # room for the lifted titles
        buffer = io.BytesIO()
        figure.savefig(buffer, format="png", dpi=DPI)
    _pyplot().close(figure)
    return buffer.getvalue()


#: Times at most a figure is laid out and drawn again for lifted titles: the room the layout
#: makes for a lifted title shortens its axes, which may bring the title down over the
#: offset text again (by less each time).
LIFTS = 3


def _lift_titles(figure) -> bool:
    """Lift an axes' titles to just above its y offset text where one overlaps it, as drawn last.

    matplotlib's own rule for automatically placed titles: each title of the axes (centre,
    left, right) goes up to the top of the offset text (the title's pad then above it), and
    they stay level. Returns whether any title moved.
    """
    renderer = figure.canvas.get_renderer()
    moved = False
    for ax in figure.axes:
        offset = ax.yaxis.get_offset_text()
        if not (offset.get_visible() and offset.get_text()):
            continue
        titles = [title for title in (ax.title, *(getattr(ax, name, None) for name in (
            "_left_title", "_right_title"))) if title is not None and title.get_text()]
        top = offset.get_window_extent(renderer)
        if any(top.overlaps(title.get_window_extent(renderer)) for title in titles):
            y = ax.transAxes.inverted().transform((0.0, top.ymax))[1]
            for title in titles:
                title.set_y(max(y, title.get_position()[1]))
            moved = True
    return moved


def _thin(count: int, limit: int = 5000) -> slice:
    """Every k-th sample, so that a line has at most ~``limit`` points (5000: invisible at figure size)."""
    return slice(None, None, max(1, count // limit))


def _styles(count: int):
    """Line styles of ``count`` runs: colour, dash pattern and marker all differ."""
    dashes = ("--", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1)), "-")
    every = 0.12  # a marker every 12 % of the axes diagonal, staggered between runs
    return [{"color": _COLOURS[i % len(_COLOURS)], "linestyle": dashes[i % len(dashes)],
             "linewidth": 1.3, "marker": _MARKERS[i % len(_MARKERS)], "markersize": 4.5,
             "markerfacecolor": "none", "markevery": (every * i / count, every)}
            for i in range(count)]


def axis_label(quantity: str, index: int) -> str:
    """The axis label of joint ``index`` (or end-effector axis) of a quantity, with its unit.

    ``axis_label("ee", 0)`` is ``"x position [m]"``, ``axis_label("q", 1)`` ``"angle q_2 [rad]"``.
    """
    axis = "xyz"[index] if quantity == "ee" else index + 1
    return f"{_NAMES[quantity].format(axis)} [{_UNITS[quantity]}]"


def _steady_start(times: np.ndarray, fraction: float) -> float:
    """The time [s] after which a run of sample times ``times`` counts as steady."""
    return float(times[0] + fraction * (times[-1] - times[0]))


def steady_limits(series, *, fraction: float = TRANSIENT_FRACTION,
                  margin: float = 0.15) -> tuple[float, float] | None:
    """Axis limits that show the steady part of signals, whatever their start transient.

    For each signal, the 1st and 99th percentiles of its values after the first ``fraction`` of
    its time span; the limits take in all of them and zero, widened by ``margin`` of their span.

    Args:
        series: ``(times [s], values)`` pairs of 1-D arrays, one per signal.
        fraction: Share of each time span taken as the transient.
        margin: Extra room on each side, as a share of the span.

    Returns:
        ``(low, high)`` in the unit of the values, or None if the steady parts are all zero.
    """
    lows, highs = [0.0], [0.0]
    for times, values in series:
        if len(times) == 0:
            continue
        steady = values[(times >= _steady_start(times, fraction)) & np.isfinite(values)]
        if steady.size:
            low, high = np.percentile(steady, [1, 99])
            lows.append(float(low))
            highs.append(float(high))
    low, high = min(lows), max(highs)
    if not high > low:
        return None
    pad = margin * (high - low)
    return low - pad, high + pad


def _scale_to_steady(ax, series, title: str) -> None:
    """Title ``ax``; if the start transient dwarfs the steady part, scale the y axis to the latter.

    The transient is then clipped, and the title says so (with the time the scale starts from).
    """
    limits = steady_limits(series)
    finite = [values[np.isfinite(values)] for _, values in series]
    if limits is not None and any(
            v.size and (v.min() < limits[0] or v.max() > limits[1]) for v in finite):
        ax.set_ylim(limits[0], limits[1])
        start = max(_steady_start(times, TRANSIENT_FRACTION) for times, _ in series if len(times))
        title = f"{title}; y range from t \u2265 {start:.3g} s, start transient clipped"
    ax.set_title(title, fontsize=9)


def path_deviation(points: np.ndarray, path: np.ndarray) -> np.ndarray:
    """Distance of each point to a polyline: how far off the path, whatever the timing.

    Args:
        points: ``(N, 3)`` positions [m].
        path: ``(M, 3)`` vertices of the polyline [m]; repeated vertices (a hold) are allowed.

    Returns:
        ``(N,)`` distances [m].
    """
    points, path = np.ascontiguousarray(points, float), np.asarray(path, float)
    path = path[np.r_[True, np.any(np.diff(path, axis=0) != 0, axis=1)]]
    if len(path) == 1:
        return np.linalg.norm(points - path[0], axis=1)
    start, step = np.ascontiguousarray(path[:-1]), np.ascontiguousarray(np.diff(path, axis=0))
    out = np.empty(len(points))
    _distances_to_segments(points, start, step, np.einsum("mj,mj->m", step, step), out)
    return out


@jit
def _distances_to_segments(points, start, step, length2, out):  # pragma: no cover - compiled
    """``out_i = min_m |p_i - (start_m + clip(t, 0, 1) step_m)|``, ``t`` the projection."""
    for i in range(points.shape[0]):
        best = np.inf
        for m in range(start.shape[0]):
            o0 = points[i, 0] - start[m, 0]
            o1 = points[i, 1] - start[m, 1]
            o2 = points[i, 2] - start[m, 2]
            along = (o0 * step[m, 0] + o1 * step[m, 1] + o2 * step[m, 2]) / length2[m]
            along = min(max(along, 0.0), 1.0)
            g0 = o0 - along * step[m, 0]
            g1 = o1 - along * step[m, 1]
            g2 = o2 - along * step[m, 2]
            best = min(best, g0 * g0 + g1 * g1 + g2 * g2)
        out[i] = np.sqrt(best)


def _decimated(points: np.ndarray, limit: int) -> np.ndarray:
    """At most ~``limit`` of ``points``, evenly in index, the last one kept."""
    return np.vstack([points[_thin(len(points), limit)], points[-1:]])


def mass_variation(times: np.ndarray, factor: Callable[[float], float], link: str = "link 2"):
    """Fig. 4: the mass change of a link over time, in percent."""
    figure, ax = _figure(figsize=(6, 3.2))
    ax.plot(times, [100.0 * (factor(t) - 1.0) for t in times], color="tab:blue")
    ax.set(xlabel="time [s]", ylabel=f"mass change of {link} [%]", title="Mass variation")
    ax.grid(alpha=0.3)
    return figure


def end_effector_path(results: Mapping[str, Result]):
    """Fig. 5: the end-effector path in the plane of motion, and each run's distance to it.

    At the scale of the path the runs lie on top of each other; the right panel shows how far
    each one is off its reference path [mm] over time, so that they can be told apart.
    """
    figure, (ax, off) = _figure(1, 2, figsize=(11, 4.8), gridspec_kw={"width_ratios": [1, 1.25]})
    first = next(iter(results.values()))
    k = _thin(len(first))
    ax.plot(first.ee_reference[k, 0], first.ee_reference[k, 1], **_REFERENCE_STYLE)
    distances = []
    for (label, result), style in zip(results.items(), _styles(len(results))):
        k = _thin(len(result))
        ax.plot(result.ee[k, 0], result.ee[k, 1], label=label, **style)
        k = _thin(len(result), 2000)
        distance = 1e3 * path_deviation(result.ee[k], _decimated(result.ee_reference, 5000))
        off.plot(result.t[k], distance, label=label, **style)
        distances.append((result.t[k], distance))
    ax.set(xlabel="x [m]", ylabel="y [m]", title="End-effector path")
    ax.set_aspect("equal", adjustable="datalim")
    off.set(xlabel="time [s]", ylabel="distance to the reference path [mm]")
    _scale_to_steady(off, distances, "How far off the path")
    for panel in (ax, off):
        panel.grid(alpha=0.3)
        panel.legend(loc="best", fontsize=8)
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
            reference). Its y axis shows the steady part; a larger start transient is clipped.
    """
    reference = _REFERENCES.get(quantity)
    if reference is not None and (with_error is None or with_error):
        figure, (ax, lower) = _figure(2, 1, figsize=(7, 5.2), sharex=True,
                                      gridspec_kw={"height_ratios": [2, 1]})
    else:
        figure, ax = _figure(figsize=(7, 3.4))
        lower = None
    first = next(iter(results.values()))
    if reference is not None:
        k = _thin(len(first))
        ax.plot(first.t[k], getattr(first, reference)[k, index], **_REFERENCE_STYLE)
    deviations = []
    for (label, result), style in zip(results.items(), _styles(len(results))):
        k = _thin(len(result))
        values = getattr(result, quantity)[:, index]
        ax.plot(result.t[k], values[k], label=label, **style)
        if lower is not None and reference is not None:
            deviation = values - getattr(result, reference)[:, index]
            lower.plot(result.t[k], deviation[k], label=label, **style)
            deviations.append((result.t, deviation))
    ax.set(ylabel=axis_label(quantity, index), title=title)
    ax.legend(loc="best", fontsize=8)
    ax.grid(alpha=0.3)
    if lower is not None:
        lower.set(xlabel="time [s]", ylabel=f"deviation [{_UNITS[quantity]}]")
        _scale_to_steady(lower, deviations, "Deviation from the reference")
        lower.grid(alpha=0.3)
        lower.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
    else:
        ax.set_xlabel("time [s]")
    return figure


def torques(result: Result, *, title: str = "Control signal"):
    """Fig. 12: applied torque of every joint."""
    figure, ax = _figure(figsize=(7, 3.4))
    k = _thin(len(result))
    for j, colour in zip(range(result.n), _COLOURS):
        ax.plot(result.t[k], result.tau[k, j], color=colour, linewidth=1.0, label=f"tau_{j + 1}")
    ax.set(xlabel="time [s]", ylabel="torque [N m]", title=title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    return figure


def sliding_surface(result: Result, *, title: str = "Sliding surface"):
    """Fig. 13: each joint's trajectory in the (e, e_dot) plane, start marked, and s(t)."""
    figure, (phase, history) = _figure(1, 2, figsize=(10, 3.8))
    for j, colour in zip(range(result.n), _COLOURS):
        phase.plot(result.e[:, j], result.e_dot[:, j], color=colour, linewidth=1.0,
                   label=f"joint {j + 1}")
        phase.plot(result.e[0, j], result.e_dot[0, j], "o", markersize=8, markerfacecolor="none",
                   markeredgecolor="red")
        history.plot(result.t, result.s[:, j], color=colour, linewidth=1.0, label=f"s_{j + 1}")
    phase.set(xlabel="e [rad]", ylabel="e_dot [rad/s]", title=f"{title}: phase plane (o = start)")
    phase.ticklabel_format(style="sci", scilimits=(-2, 2))  # errors of 1e-3 rad: short tick labels
    history.set(xlabel="time [s]", ylabel="s [rad/s]", title=f"{title}: s(t)")
    for ax in (phase, history):
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    return figure


def overview(result: Result):
    """A four-panel summary of one run: positions, errors, torques, sliding variables.

    The reference angles are thin black lines drawn over the (wider, coloured) actual ones.
    """
    figure, axes = _figure(2, 2, figsize=(11, 6.5), sharex=True)
    label = result.metadata.get("controller_label", result.metadata.get("controller", "run"))
    for j, colour in zip(range(result.n), _COLOURS * 3):
        axes[0, 0].plot(result.t, result.q[:, j], color=colour, linewidth=2.2, alpha=0.8,
                        label=f"q_{j + 1}")
        axes[0, 0].plot(result.t, result.q_d[:, j],
                        **{**_REFERENCE_STYLE, "label": "reference" if j == 0 else "_nolegend_"})
        axes[0, 1].plot(result.t, result.e[:, j], color=colour, linewidth=1.0, label=f"e_{j + 1}")
        axes[1, 0].plot(result.t, result.tau[:, j], color=colour, linewidth=1.0,
                        label=f"tau_{j + 1}")
        axes[1, 1].plot(result.t, result.s[:, j], color=colour, linewidth=1.0, label=f"s_{j + 1}")
    titles = ("joint angles (black: reference) [rad]", "position error [rad]", "torque [N m]",
              "sliding variable [rad/s]")
    for ax, text in zip(axes.flat, titles):
        ax.set_title(text, fontsize=10)
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=7, ncol=2)
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    figure.suptitle(f"{label} on {result.metadata.get('plant', 'plant')}")
    return figure
