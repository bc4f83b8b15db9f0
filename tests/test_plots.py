"""Figures: labels, layout, visible references and deviation panels, on synthetic results."""

import itertools

import numpy as np
import pytest

from fxtrbf import plots
from fxtrbf.sim.result import Result

CENTRE, RADIUS = np.array([0.5, 0.5]), 0.2


def synthetic(*, steady=1e-4, spike=0.0, radius_error=0.0, duration=10.0, dt=0.01):
    """A two-joint run on a circle: error ``steady * sin(3 t)`` plus a decaying spike at t = 0.

    The end effector runs ``radius_error`` (plus the same error) outside the reference circle.
    """
    t = np.arange(0.0, duration, dt)
    q_d = np.column_stack([np.sin(t), np.cos(t)])
    error = steady * np.sin(3 * t) + spike * np.exp(-t / 0.05)
    q = q_d + error[:, None]
    angle = 2 * np.pi * t / duration
    unit = np.column_stack([np.cos(angle), np.sin(angle)])
    flat = np.zeros((len(t), 1))
    ee_reference = np.hstack([CENTRE + RADIUS * unit, flat])
    ee = np.hstack([CENTRE + (RADIUS + radius_error + error)[:, None] * unit, flat])
    zeros = np.zeros_like(q)
    return Result(
        t=t, q=q, v=zeros, q_d=q_d, qd_d=zeros, qdd_d=zeros, tau=zeros, tau_commanded=zeros,
        s=error[:, None] * np.ones((1, 2)), weight_norm=np.zeros(len(t)), ee=ee,
        ee_reference=ee_reference, saturated=np.zeros(len(t), bool),
        metadata={"dt": dt, "controller_label": "synthetic", "plant": "test plant"},
    )


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plots._pyplot().close("all")


def test_end_effector_axis_labels_read_as_words():
    results = {"run": synthetic()}
    assert plots.time_series(results, "ee", 0).axes[0].get_ylabel() == "x position [m]"
    assert plots.time_series(results, "ee", 1).axes[0].get_ylabel() == "y position [m]"
    assert plots.time_series(results, "q", 1).axes[0].get_ylabel() == "angle q_2 [rad]"


FIGURES = {
    "sliding_surface": lambda runs: plots.sliding_surface(runs["A"], title="FxTSMC-RBF (residual)"),
    "overview": lambda runs: plots.overview(runs["A"]),
    "end_effector_path": plots.end_effector_path,
    "time_series": lambda runs: plots.time_series(runs, "q", 0, title="q1"),
    "torques": lambda runs: plots.torques(runs["A"]),
}


@pytest.mark.parametrize("name", FIGURES)
def test_no_panel_overlaps_another(name):
    """Each panel's full extent (labels, tick labels, title) stays clear of every other panel."""
    runs = {"A": synthetic(spike=-3.7e-3), "B": synthetic(steady=3e-4)}  # as Section 5.1
    figure = FIGURES[name](runs)
    renderer = figure.canvas.get_renderer()
    figure.canvas.draw()
    boxes = [ax.get_tightbbox(renderer) for ax in figure.axes]
    for first, second in itertools.combinations(boxes, 2):
        width = min(first.x1, second.x1) - max(first.x0, second.x0)
        height = min(first.y1, second.y1) - max(first.y0, second.y0)
        assert width <= 0 or height <= 0, f"{name}: panels overlap by {width:.0f} x {height:.0f} px"
    for ax, axis in itertools.product(figure.axes, ("x", "y")):
        ticks = getattr(ax, f"{axis}axis").get_ticklabels()
        labels = [tick.get_window_extent(renderer) for tick in ticks
                  if tick.get_visible() and tick.get_text()]
        for first, second in itertools.combinations(labels, 2):
            assert not first.overlaps(second), f"{name}: {axis} tick labels overlap"


def test_overview_references_are_drawn_on_top_of_the_actual_lines():
    figure = plots.overview(synthetic(spike=0.3))
    panels = 0
    for ax in figure.axes:
        references = [line for line in ax.lines if line.get_gid() == "reference"]
        others = [line for line in ax.lines if line.get_gid() != "reference"]
        if not references:
            continue
        panels += 1
        assert len(references) == 2  # one per joint
        for reference, other in itertools.product(references, others):
            assert reference.get_zorder() > other.get_zorder()
            assert reference.get_linewidth() < other.get_linewidth()
            assert reference.get_color() != other.get_color()
    assert panels >= 1


def _ylim(ax):
    low, high = ax.get_ylim()
    return float(low), float(high)


@pytest.mark.parametrize("quantity", ["q", "ee"])
def test_deviation_axis_is_scaled_to_the_steady_error_not_the_start_transient(quantity):
    steady = 1e-4
    figure = plots.time_series({"run": synthetic(steady=steady, spike=0.5)}, quantity, 0)
    deviation = figure.axes[1]
    low, high = _ylim(deviation)
    assert max(abs(low), abs(high)) < 3 * steady  # the 0.5 spike would give limits of ~0.5
    assert high - low > steady  # and the steady error fills a good part of the panel
    assert "transient" in deviation.get_title()  # the reader is told the start is clipped


def test_deviation_axis_shows_the_steady_range_of_every_run():
    runs = {"small": synthetic(steady=1e-4, spike=0.5), "large": synthetic(steady=1e-3)}
    low, high = _ylim(plots.time_series(runs, "q", 0).axes[1])
    assert low <= -0.95e-3 and high >= 0.95e-3
    assert max(abs(low), abs(high)) < 3e-3


def test_steady_limits_leave_an_error_free_panel_alone():
    assert plots.steady_limits([(np.arange(10.0), np.zeros(10))]) is None


def test_path_deviation_is_the_distance_to_the_reference_polyline():
    angle = np.linspace(0, 2 * np.pi, 2001)
    circle = np.column_stack([np.cos(angle), np.sin(angle), np.zeros_like(angle)])
    held = np.vstack([np.repeat(circle[:1], 50, axis=0), circle])  # a hold repeats the start
    points = np.array([[1.1, 0.0, 0.0], [0.0, -0.97, 0.0], [1.0, 0.0, 0.02], [0.5, 0.0, 0.0]])
    np.testing.assert_allclose(plots.path_deviation(points, held), [0.1, 0.03, 0.02, 0.5],
                               atol=2e-6)  # the chords of 2000 segments are 1.2e-6 inside
    still = plots.path_deviation(points[:1], np.zeros((5, 3)))
    np.testing.assert_allclose(still, [1.1])


def test_end_effector_path_tells_the_controllers_apart():
    runs = {"A": synthetic(radius_error=1e-4, spike=0.02), "B": synthetic(radius_error=3e-4)}
    figure = plots.end_effector_path(runs)
    assert len(figure.axes) == 2
    path, deviation = figure.axes
    lines = {line.get_label(): line for line in deviation.lines}
    assert set(lines) >= {"A", "B"}
    a, b = lines["A"], lines["B"]
    assert a.get_color() != b.get_color() and a.get_marker() != b.get_marker()
    # the panel shows each run's distance to the path, magnified (mm), A and B apart
    assert np.median(a.get_ydata()) == pytest.approx(0.1, abs=0.02)
    assert np.median(b.get_ydata()) == pytest.approx(0.3, abs=0.02)
    low, high = _ylim(deviation)
    assert high < 1.0 and low > -0.1  # not scaled by A's 20 mm start transient
    for ax in (path, deviation):
        texts = {text.get_text() for text in ax.get_legend().get_texts()}
        assert {"A", "B"} <= texts
    path_lines = {line.get_label(): line for line in path.lines}
    assert path_lines["A"].get_marker() != path_lines["B"].get_marker()


@pytest.mark.parametrize("title, loc", [
    ("short", "center"), ("a title long enough to run over the offset text at its left", "center"),
    ("left", "left")])
def test_a_title_is_lifted_over_the_y_offset_text_only_where_it_would_overlap_it(title, loc):
    # titles sit at the top of their axes; one that would overlap the y axis' "1e-4" is
    # lifted above it, as matplotlib's automatic placement does, and laid out again
    figure, ax = plots._figure(figsize=(4, 3))
    ax.plot([0.0, 1.0], [1e-4, 3e-4])
    ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 2))
    ax.set_title(title, fontsize=9, loc=loc)
    if loc != "center":
        ax.set_title("centre", fontsize=9)  # level with the lifted one
    plots.png(figure)  # closes the figure: measure it on a canvas of its own
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    figure.set_dpi(plots.DPI)
    renderer = FigureCanvasAgg(figure).get_renderer()
    offset = ax.yaxis.get_offset_text().get_window_extent(renderer)
    title = ax.title if loc == "center" else ax._left_title
    drawn = title.get_window_extent(renderer)
    overlapped = offset.x1 > drawn.x0  # the title's box reaches over the offset text's column
    assert ax.yaxis.get_offset_text().get_text() and not offset.overlaps(drawn)
    assert (title.get_position()[1] > 1.0) == overlapped
    assert ax.title.get_position()[1] == title.get_position()[1]
    assert drawn.y1 <= figure.bbox.y1  # the layout made room for it
