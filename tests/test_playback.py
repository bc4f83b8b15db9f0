"""meshcat playback: the HTML replay and the live viewer, checked in headless chromium."""

import dataclasses
import re
import shutil
import socket
import subprocess
import tempfile

import numpy as np
import pytest

from fxtrbf.analysis import playback
from fxtrbf.control import FixedTimeSMC
from fxtrbf.errors import OutputExists, ResultFileError
from fxtrbf.robot.model import RobotModel
from fxtrbf.sim.reference import JointSinusoid, TwoLinkCircle
from fxtrbf.sim.result import Result
from fxtrbf.sim.simulator import simulate

CHROMIUM = shutil.which("chromium")
needs_chromium = pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed")
ARM_BLUE = (31, 120, 181)
ARM_ORANGE = (255, 128, 13)


@pytest.fixture(scope="module")
def paper_run():
    robot = RobotModel.load("paper_arm")
    reference = TwoLinkCircle(hold=0.2, duration=2.0)
    return simulate(robot, FixedTimeSMC(robot), reference, duration=2.5)


def screenshot(url, budget_ms, path):
    with tempfile.TemporaryDirectory() as profile:
        subprocess.run(
            [CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
             "--disable-quic", "--no-first-run", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", f"--user-data-dir={profile}",
             f"--virtual-time-budget={budget_ms}", "--window-size=640,480",
             f"--screenshot={path}", url],
            check=True, capture_output=True, timeout=120,
        )
    from matplotlib.image import imread

    return (imread(path)[..., :3] * 255).astype(int)


def colour_mask(image, rgb, tolerance=45):
    return np.abs(image - np.array(rgb)).max(axis=2) < tolerance


def colour_fraction(image, rgb, tolerance=45):
    return float(np.mean(colour_mask(image, rgb, tolerance)))


def arm_moved(first, second):
    """The arm's pixels differ (the caption's clock changes too, so whole images always do)."""
    masks = [colour_mask(image, ARM_BLUE) | colour_mask(image, ARM_ORANGE) for image in (first, second)]
    return np.mean(masks[0] != masks[1]) > 1e-4


def test_frame_sampling_is_at_the_stated_rate(paper_run):
    indices = playback.frame_indices(paper_run, fps=30)
    assert len(indices) == int(np.floor(paper_run.t[-1] * 30)) + 1
    np.testing.assert_allclose(paper_run.t[indices], np.arange(len(indices)) / 30, atol=1e-3)


def test_html_is_self_contained(paper_run, tmp_path):
    path = playback.export_html(paper_run, tmp_path / "replay.html")
    text = path.read_text()
    assert 'src="http' not in text and "src='http" not in text
    assert "<script" in text
    assert path.stat().st_size < 5e6
    with pytest.raises(OutputExists):
        playback.export_html(paper_run, path)


@needs_chromium
def test_html_replay_renders_the_arm_and_it_moves(paper_run, tmp_path):
    path = playback.export_html(paper_run, tmp_path / "replay.html", ghost=False)
    early = screenshot(path.as_uri(), 300, tmp_path / "early.png")
    late = screenshot(path.as_uri(), 2000, tmp_path / "late.png")
    for image in (early, late):
        assert colour_fraction(image, ARM_BLUE) > 1e-4
        assert colour_fraction(image, ARM_ORANGE) > 1e-4
    assert arm_moved(early, late)


def _title(text):
    return re.search(r"<title>(.*?)</title>", text, flags=re.S).group(1)


def test_replay_is_titled_and_captioned_with_robot_controller_plant_and_timing(paper_run, tmp_path):
    text = playback.export_html(paper_run, tmp_path / "replay.html").read_text()
    assert "<title>MeshCat</title>" not in text and text.count("<title>") == 1
    title = _title(text)
    caption = text[text.index('<div id="fxtrbf-caption"'):]
    caption = caption[:caption.index("</div>")]
    for part in ("paper_arm", paper_run.metadata["controller"], paper_run.metadata["plant"],
                 "2.5 s run", "control period 1 ms"):
        assert part in title and part in caption, part
    assert 'id="fxtrbf-clock"' in caption and "position: absolute" in caption


def test_caption_prefers_labels_and_escapes_its_text():
    run = Result(**{name: np.zeros((3, 2)) for name in ("q", "v", "q_d", "qd_d", "qdd_d", "tau",
                                                      "tau_commanded", "s")},
                 t=np.array([0.5, 1.0, 1.5]), weight_norm=np.zeros(3), ee=np.zeros((3, 3)),
                 ee_reference=np.zeros((3, 3)), saturated=np.zeros(3, bool),
                 metadata={"controller": "fxtsmc", "controller_label": "<b>A&B</b>", "dt": 0.5,
                           "plant": "plant", "plant_description": 'm2 "x1.1"'})
    title, lines = playback.caption(run, "arm<1>", ghost=False)
    assert "<b>A&B</b>" in title and "fxtsmc" not in title and 'm2 "x1.1"' in title
    assert "1.5 s run, control period 500 ms" in lines
    assert not any("grey" in line for line in lines)
    page = playback.with_caption("<html><head><title>MeshCat</title></head><body></body></html>",
                                 title, lines, start=0.5)
    assert "<b>A&B</b>" not in page and "arm<1>" not in page and 'm2 "x1.1"' not in page
    assert "&lt;b&gt;A&amp;B&lt;/b&gt;" in _title(page) and "arm&lt;1&gt;" in page
    assert page.index("fxtrbf-caption") < page.index("</body>")
    assert "t = 0.50 s" in page


@needs_chromium
def test_caption_is_visible_and_leaves_the_arm_in_view(paper_run, tmp_path):
    path = playback.export_html(paper_run, tmp_path / "replay.html")
    image = screenshot(path.as_uri(), 1000, tmp_path / "captioned.png")
    box = image[14:24, 14:120]  # inside the caption's first line, top left
    assert np.mean(box.min(axis=2) > 200) > 0.3  # a light box (the sky is darker) ...
    assert np.mean(box.max(axis=2) < 90) > 0.05  # ... with dark text on it
    rows = np.flatnonzero(image[:, 12].min(axis=1) > 200)  # the box's left margin
    assert rows.size and rows.max() < 0.3 * len(image)  # compact, at the top: the arm is in the middle
    assert colour_fraction(image, ARM_BLUE) > 1e-4 and colour_fraction(image, ARM_ORANGE) > 1e-4


def _at(result, k):
    """A one-sample result holding sample k."""
    fields = {f.name: getattr(result, f.name) for f in dataclasses.fields(Result)}
    arrays = {name: value[k:k + 1] for name, value in fields.items() if name != "metadata"}
    return Result(**arrays, metadata=result.metadata)


@needs_chromium
def test_live_viewer_renders_and_moves(paper_run, tmp_path):
    viewer = playback._viewer()
    try:
        url = viewer.url()
        assert url.startswith("http://127.0.0.1:")
        playback.play(_at(paper_run, 200), viewer=viewer, ghost=False, on_url=lambda u: None)
        first = screenshot(url, 1500, tmp_path / "first.png")
        playback.play(_at(paper_run, 1800), viewer=viewer, ghost=False, on_url=lambda u: None)
        second = screenshot(url, 1500, tmp_path / "second.png")
    finally:
        playback._close(viewer)
    for image in (first, second):
        assert colour_fraction(image, ARM_BLUE) > 1e-4
    assert arm_moved(first, second)


def test_a_busy_port_is_handled():
    blocker = socket.socket()
    blocker.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        blocker.bind(("127.0.0.1", 7000))
        blocker.listen(1)
    except OSError:
        pass  # already in use by something else: the point stands
    viewer = playback._viewer()
    try:
        assert ":7000/" not in viewer.url()
    finally:
        playback._close(viewer)
        blocker.close()


def test_a_result_whose_robot_cannot_be_found(paper_run, tmp_path):
    broken = dataclasses.replace(paper_run, metadata={**paper_run.metadata,
                                 "robot": {"kind": "urdf", "reference": str(tmp_path / "x.urdf")}})
    with pytest.raises(ResultFileError, match="cannot be found"):
        playback.export_html(broken, tmp_path / "r.html")
    anonymous = dataclasses.replace(paper_run, metadata={})
    with pytest.raises(ResultFileError, match="names no robot"):
        playback.robot_of(anonymous)


def test_ur5_replay_uses_collision_geometry(tmp_path):
    robot = RobotModel.load("ur5")
    q0 = robot.neutral() + 0.3
    result = simulate(robot, FixedTimeSMC(robot), JointSinusoid(q0, 0.2, 0.5), duration=1.0)
    assert playback.default_geometry(robot) == "collision"
    path = playback.export_html(result, tmp_path / "ur5.html")
    assert path.stat().st_size > 1e5


def test_ctrl_c_ends_live_playback_and_frees_the_server(paper_run, tmp_path):
    """`fxtrbf play` prints its URL, and Ctrl-C (SIGINT) ends it with status 130, server gone."""
    import signal
    import sys
    import time
    import urllib.error
    import urllib.request

    path = paper_run.save(tmp_path / "run")
    process = subprocess.Popen(
        [sys.executable, "-m", "fxtrbf.app.cli", "play", str(path), "--wait", "60"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )
    try:
        line = process.stdout.readline()
        assert "meshcat viewer: http://127.0.0.1:" in line
        url = line.split()[2]
        with urllib.request.urlopen(url, timeout=10) as response:  # the live server answers
            assert response.status == 200
        process.send_signal(signal.SIGINT)
        code = process.wait(timeout=30)
        assert code == 130, process.stderr.read()[-3000:]
    finally:
        if process.poll() is None:
            process.kill()
    time.sleep(0.5)
    with pytest.raises(urllib.error.URLError):
        urllib.request.urlopen(url, timeout=5)


def test_stl_normals_are_recomputed_when_the_file_has_none(tmp_path):
    record = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])
    faces = np.zeros(2, dtype=record)
    faces["vertices"][0] = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]  # normal +z
    faces["vertices"][1] = [[0, 0, 0], [0, 0, 1], [1, 0, 0]]  # normal +y
    path = tmp_path / "zero_normals.stl"
    path.write_bytes(b"\0" * 80 + np.uint32(2).tobytes() + faces.tobytes())
    fixed = np.frombuffer(playback.stl_with_normals(str(path))[84:], dtype=record)
    np.testing.assert_allclose(fixed["normal"], [[0, 0, 1], [0, 1, 0]], atol=1e-7)
    np.testing.assert_array_equal(fixed["vertices"], faces["vertices"])
    path.write_bytes(b"\0" * 80 + np.uint32(2).tobytes() + fixed.tobytes())
    assert playback.stl_with_normals(str(path)) is None  # already has normals: left alone
