"""What ``fxtrbf reproduce`` does to be fast (issue 24) gives what the slow ways gave.

Result files deflated at level 1, figures laid out once and drawn in the workers, the HTML replay
built without meshcat's server and its key frames for all frames at once: each checked against
the way it replaced (``np.savez_compressed``, ``savefig`` with its layout engine, one reproduction
in this process, meshcat's server, ``Animation`` and ``umsgpack``). No timings here: see
``benchmarks/reproduce.py``.
"""

import io
import itertools
import sys
import uuid
import zipfile

import numpy as np
import pytest

from fxtrbf import plots
from fxtrbf.analysis import playback
from fxtrbf.app.reproduce import reproduce
from fxtrbf.control import FixedTimeSMC
from fxtrbf.robot.model import RobotModel
from fxtrbf.sim.reference import TwoLinkCircle
from fxtrbf.sim.result import _ARRAYS, Result
from fxtrbf.sim.simulator import simulate


@pytest.fixture(scope="module")
def paper_run():
    robot = RobotModel.load("paper_arm")
    return simulate(robot, FixedTimeSMC(robot), TwoLinkCircle(hold=0.2, duration=2.0),
                    duration=1.0)


# ---------------------------------------------------------------------- result files
def test_a_result_saved_at_level_1_loads_back_equal(paper_run, tmp_path):
    path = paper_run.save(tmp_path / "run")
    loaded = Result.load(path)
    for name in _ARRAYS:
        ours, theirs = getattr(loaded, name), getattr(paper_run, name)
        assert ours.dtype == theirs.dtype and np.array_equal(ours, theirs), name
    assert loaded.metadata == paper_run.metadata
    with np.load(path, allow_pickle=False) as archive:  # an ordinary .npz
        assert sorted(archive.files) == sorted(_ARRAYS)
        np.testing.assert_array_equal(archive["q"], paper_run.q)
    with zipfile.ZipFile(path) as archive:
        assert {info.compress_type for info in archive.infolist()} == {zipfile.ZIP_DEFLATED}
    reference = tmp_path / "numpy.npz"
    np.savez_compressed(reference, **{name: getattr(paper_run, name) for name in _ARRAYS})
    assert path.stat().st_size < 1.05 * reference.stat().st_size  # as small, within 5 %


# ---------------------------------------------------------------------- figures
def test_png_is_the_image_savefig_writes_with_its_layout_engine(paper_run):
    def figure():
        return plots.time_series({"A": paper_run}, "q", 0, title="q1")

    expected = io.BytesIO()
    first = figure()
    first.savefig(expected, format="png", dpi=plots.DPI)  # lays out, then draws again
    plots._pyplot().close(first)
    assert plots.png(figure()) == expected.getvalue()


def test_figures_drawn_by_workers_are_those_drawn_here(tmp_path):
    """Two workers and this process alone write the same files, the same figures byte for byte."""
    def contents(folder):
        return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*")
                if p.is_file() and p.name not in ("manifest.json", ".fxtrbf-output", "summary.md")}

    here = contents(reproduce(tmp_path / "one", duration=0.2, jobs=1, progress=False).out)
    workers = contents(reproduce(tmp_path / "two", duration=0.2, jobs=2, progress=False).out)
    figures = sorted(name for name in here if name.endswith(".png"))
    assert figures == [f"figures/{name}.png" for name in (
        "fig04_mass_variation", "fig05_end_effector_path", "fig06_x_position", "fig07_y_position",
        "fig08_q1", "fig09_q2", "fig10_v1", "fig11_v2", "fig12_torque", "fig13_sliding_surface",
        "fig14_q1_decrease", "fig15_q2_decrease", "fig16_q1_increase", "fig17_q2_increase")]
    assert sorted(here) == sorted(workers) and "replay.html" in here
    # not the replay (meshcat's random object ids) nor the results (their wall time, the zip
    # members' dates): the figures, tables and metrics
    compared = [name for name in here if name.endswith((".png", ".md", ".csv"))]
    assert len(compared) == 14 + 4 + 1 and "metrics.json" in here
    for name in [*compared, "metrics.json"]:
        assert here[name] == workers[name], name



def test_the_runs_the_figures_draw_from_run_first():
    # the Section 5.1 runs, then the last table row (Figs. 14-17), then the other rows: the
    # figures are drawn while the table runs go on, and the work ends on short runs
    from fxtrbf.app.reproduce import _outputs, _requests, _run_order
    from fxtrbf.app.scenario import load_scenario

    scenario = load_scenario("section5")
    requests = _requests(scenario)
    order = _run_order(requests, _outputs(scenario, requests, html=True))
    assert sorted(order) == list(range(len(requests)))
    rows = [requests[i].row for i in order]
    last = scenario.tables.rows[-1].label
    section51 = len(scenario.controllers)
    assert rows[:section51] == [None] * section51
    drawn = len(scenario.tables.controllers) * len(scenario.tables.factors)
    assert rows[section51:section51 + drawn] == [last] * drawn
    assert last not in rows[section51 + drawn:]

# ---------------------------------------------------------------------- the HTML replay
def _meshcat_rotation(matrix):
    from meshcat.transformations import quaternion_from_matrix

    return quaternion_from_matrix(matrix)


def test_quaternions_are_meshcats(paper_run):
    rng = np.random.default_rng(24)
    axes = rng.normal(size=(200, 3))
    angles = rng.uniform(-np.pi, np.pi, 200)
    angles[:4] = [0.0, np.pi, -np.pi, np.pi / 2]  # identity and half turns too
    import pinocchio as pin

    transforms = np.tile(np.eye(4), (200, 1, 1))
    for i, (axis, angle) in enumerate(zip(axes, angles)):
        transforms[i, :3, :3] = pin.exp3(angle * axis / np.linalg.norm(axis))
    transforms[100:, :3, :3] *= rng.uniform(0.5, 2.0, (100, 1, 3))  # mesh scales in the block
    transforms[:, :3, 3] = rng.normal(size=(200, 3))
    ours = playback.quaternions(transforms)
    theirs = np.array([_meshcat_rotation(m) for m in transforms])
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12)
    assert np.all(ours[:, 0] >= 0)
    assert playback.quaternions(transforms[:3].reshape(3, 1, 4, 4)).shape == (3, 1, 4)


@pytest.mark.parametrize("value", [
    0, 1, 127, 128, 255, 256, 65535, 65536, 2**32, -1, -32, -33, -128, -129, -2**15 - 1, -2**31 - 1,
    0.5, -1e300, float("inf"), True, False, None, "", "x" * 31, "x" * 32, "é" * 200, "y" * 70000,
    list(range(15)), list(range(16)), list(range(70000)), {str(i): i for i in range(16)},
    {"nested": [{"a": [1.5, "b", None]}, ()]},
])
def test_packb_is_umsgpacks(value):
    import umsgpack

    assert playback._packb(value) == umsgpack.packb(value)


def test_key_frames_pack_as_meshcats_animation_does():
    import meshcat
    import meshcat.animation
    import umsgpack
    from meshcat.commands import SetAnimation

    rng = np.random.default_rng(7)
    frames = 300  # frame numbers of 1, 2 and 3 bytes
    transforms = np.tile(np.eye(4), (2, frames, 1, 1))
    transforms[..., :3, 3] = rng.normal(size=(2, frames, 3))
    viewer = meshcat.Visualizer(window=playback._PageWindow())
    animation = meshcat.animation.Animation(default_framerate=30.0)
    for frame in range(frames):
        with animation.at_frame(viewer, frame) as target:
            for node, stack in zip(("arm/a", "overlays/b"), transforms):
                target[node].set_transform(stack[frame])
    expected = umsgpack.packb(SetAnimation(animation, play=True, repetitions=1).lower())
    ours = playback._animation(viewer, list(zip(("arm/a", "overlays/b"), transforms)), 30.0)
    assert ours == expected


@pytest.fixture
def fixed_uuids(monkeypatch):
    """meshcat names each object by ``uuid.uuid1()``: count instead, from 0 at each call."""
    import meshcat.geometry

    def restart():
        counter = itertools.count()
        monkeypatch.setattr(meshcat.geometry.uuid, "uuid1", lambda: uuid.UUID(int=next(counter)))

    return restart


def test_the_page_is_the_one_meshcats_server_writes(paper_run, fixed_uuids):
    import meshcat.animation

    robot = playback.robot_of(paper_run)
    fixed_uuids()
    ours = playback._page(paper_run, robot, 30.0, "visual", True)
    fixed_uuids()
    viewer = playback._viewer()
    try:  # the way it was written before: through the server, frame by frame
        scene = playback._Scene(viewer, robot, paper_run, "visual", True)
        indices = playback.frame_indices(paper_run, 30.0)
        scene.show(viewer, paper_run, int(indices[0]))
        animation = meshcat.animation.Animation(default_framerate=30.0)
        for frame, k in enumerate(indices):
            with animation.at_frame(viewer, frame) as target:
                scene.show(target, paper_run, int(k))
        viewer.set_animation(animation, play=True, repetitions=1)
        theirs = viewer.static_html()
    finally:
        playback._close(viewer)
    assert ours == theirs


def test_pinocchios_visualizer_is_imported_without_trimesh_and_nothing_stays_blocked():
    visualizer = playback._meshcat_visualizer()
    from pinocchio.visualize import MeshcatVisualizer

    assert visualizer is MeshcatVisualizer
    assert sys.modules.get("trimesh", "absent") is not None  # imported, or importable later
    with playback._without_unused_trimesh():
        pass
    assert sys.modules.get("trimesh", "absent") is not None
