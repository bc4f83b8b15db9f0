"""Watch a run in meshcat: live in a local viewer, or as a self-contained HTML replay.

Both read a :class:`~fxtrbf.sim.result.Result` only: the robot is rebuilt from the result's metadata
(a robot name or a URDF path), its geometry drawn through ``pinocchio.visualize.MeshcatVisualizer``,
the reference and actual end-effector paths drawn as lines, the target point as a red marker, and
optionally a translucent "ghost" arm at the reference configuration.

The replay is sampled at ``fps`` frames per second of simulated time (30 by default), not at the
control rate: a 25 s run at 1 kHz becomes 750 frames. The replay page is titled and captioned
with the robot, controller, plant and timing of the run, and a clock of simulated time. meshcat
and Pinocchio's visualizer are imported here only.
"""

from __future__ import annotations

import html
import math
import numbers
import re
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FxtrbfError, InvalidParameter, OutputExists, ResultFileError
from ..files import atomic_path
from ..robot.model import RobotModel
from ..sim.result import Result
from . import viewer_server

#: Colours of the overlays (hex RGB).
REFERENCE_COLOUR = 0xD62728
ACTUAL_COLOUR = 0x1F77B4
#: The frame rates playback accepts [frames per simulated second].
MIN_FPS, MAX_FPS = 1.0, 240.0


def robot_of(result: Result) -> RobotModel:
    """Rebuild the nominal robot a result was made with, from its metadata.

    Raises:
        ResultFileError: The metadata names no robot, or its robot cannot be found.
    """
    robot = _rebuilt(result)
    if robot.n != result.n:
        raise ResultFileError(f"the record has {result.n} joints but its robot {robot.name} has "
                              f"{robot.n}: the result file and the robot it names do not match")
    frame = result.metadata.get("ee_frame")
    if frame is not None and frame not in robot.frame_names:
        raise ResultFileError(f"the result names the frame {frame!r}, which its robot {robot.name} "
                              "does not have: the result file and the robot do not match")
    return robot


def _rebuilt(result: Result) -> RobotModel:
    """The robot the metadata names, loaded (not yet compared with the record)."""
    source = result.metadata.get("robot")
    if not isinstance(source, dict):
        raise ResultFileError("the result names no robot (metadata 'robot' is missing)")
    try:
        if source.get("kind") == "name":
            locked = source.get("locked_joints") or None
            return RobotModel.load(source["reference"], locked_joints=locked)
        if source.get("kind") == "urdf":
            return RobotModel.from_urdf(
                source["reference"], package_dirs=source.get("package_dirs", ()),
                gravity=source.get("gravity", (0, 0, -9.81)),
                locked_joints=source.get("locked_joints", ()),
                ee_frame=result.metadata.get("ee_frame"),
            )
    except FxtrbfError as error:
        raise ResultFileError(f"the robot of this result cannot be found: {error}") from error
    raise ResultFileError(
        f"the result's robot was built from {source.get('kind')!r} and cannot be rebuilt; "
        "save runs of robots loaded by name or from a URDF file"
    )


def check_fps(fps: float, option: str = "fps") -> float:
    """``fps`` as a float if it lies in [``MIN_FPS``, ``MAX_FPS``] frames per simulated second.

    A replay holds duration x fps frames: far above a screen's rate they cost memory and time
    for nothing (``--fps 1e7`` would ask for gigabytes).

    Args:
        fps: Frames per simulated second.
        option: The name the message gives the value (``"--fps"`` on the command line).

    Raises:
        InvalidParameter: ``fps`` is not a number in that range.
    """
    if isinstance(fps, bool) or not isinstance(fps, numbers.Real) or not MIN_FPS <= fps <= MAX_FPS:
        raise InvalidParameter(f"{option} must lie in [{MIN_FPS:g}, {MAX_FPS:g}] frames per simulated "
                               f"second, got {fps!r}")
    return float(fps)


def frame_indices(result: Result, fps: float) -> np.ndarray:
    """Indices of the samples shown at ``fps`` frames per simulated second (:func:`check_fps`)."""
    fps = check_fps(fps)
    duration = float(result.t[-1] - result.t[0]) if len(result) > 1 else 0.0
    count = max(1, int(math.floor(duration * fps)) + 1)
    times = result.t[0] + np.arange(count) / fps
    return np.minimum(np.searchsorted(result.t, times), len(result) - 1)


class _Scene:
    """The meshcat scene of one robot: arm, optional ghost, paths and target marker."""

    def __init__(self, viewer, robot: RobotModel, result: Result, geometry: str, ghost: bool):
        import pinocchio as pin
        from pinocchio.visualize import MeshcatVisualizer

        self.viewer = viewer
        self.robot = robot
        visual, collision = robot.visual_and_collision_models()
        shown = visual if geometry == "visual" else collision
        model = robot.pinocchio_model
        self.arm = MeshcatVisualizer(model, shown, shown)
        self.arm.initViewer(viewer=viewer)
        # collision meshes carry no colour (they would draw black): give them a light grey
        colour = None if geometry == "visual" else [0.75, 0.75, 0.8, 1.0]
        self.arm.loadViewerModel(rootNodeName="arm", visual_color=colour)
        _reload_stl_with_normals(self.arm, colour)
        self.ghost = None
        if ghost:
            self.ghost = MeshcatVisualizer(model, shown, shown)
            self.ghost.initViewer(viewer=viewer)
            self.ghost.loadViewerModel(rootNodeName="ghost", visual_color=[0.6, 0.6, 0.6, 0.3])
            _reload_stl_with_normals(self.ghost, [0.6, 0.6, 0.6, 0.3])
        self.geometry_type = pin.GeometryType.VISUAL
        self._draw_paths(result)
        self._set_camera(result)

    def _draw_paths(self, result: Result) -> None:
        import meshcat.geometry as g

        for name, points, colour in (("reference_path", result.ee_reference, REFERENCE_COLOUR),
                                     ("actual_path", result.ee, ACTUAL_COLOUR)):
            stride = max(1, len(points) // 2000)
            line = g.Line(g.PointsGeometry(np.ascontiguousarray(points[::stride].T)),
                          g.LineBasicMaterial(color=colour, linewidth=2))
            self.viewer[f"overlays/{name}"].set_object(line)
        self.viewer["overlays/target"].set_object(
            g.Sphere(0.015), g.MeshLambertMaterial(color=REFERENCE_COLOUR))

    def _set_camera(self, result: Result) -> None:
        # Pinocchio's setCameraPosition fails with meshcat 0.3.2: set it in the scene tree.
        # The camera's "rotated" frame is three.js's y-up: (x, y, z)_viewer = (x, z, -y)_world.
        points = np.vstack([result.ee, result.ee_reference])
        centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
        reach = float(max(np.linalg.norm(points, axis=1).max(), 0.5))
        if np.ptp(points[:, 2]) < 1e-6 and abs(self.robot.gravity_vector[1]) > 0:
            # a planar arm in the x-y plane: from above, tilted a little so that +y is up
            eye = np.array([0.3 * centre[0], -0.4 * reach, 2.6 * reach])
        else:
            eye = np.array([1.8 * reach, 1.2 * reach, 1.2 * reach])
        self.viewer["/Cameras/default"].set_transform(np.eye(4))
        self.viewer["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(eye[0]), float(eye[2]), float(-eye[1])])

    def placements(self, visualizer, q: np.ndarray) -> list[tuple[str, np.ndarray]]:
        """Node names and 4x4 transforms of every geometry of ``visualizer`` at ``q``."""
        import pinocchio as pin

        pin.forwardKinematics(visualizer.model, visualizer.data, q)
        pin.updateGeometryPlacements(visualizer.model, visualizer.data, visualizer.visual_model,
                                     visualizer.visual_data)
        out = []
        for obj in visualizer.visual_model.geometryObjects:
            index = visualizer.visual_model.getGeometryId(obj.name)
            transform = visualizer.visual_data.oMg[index].homogeneous.copy()
            transform[:3, :3] = transform[:3, :3] * np.asarray(obj.meshScale).reshape(1, 3)
            out.append((visualizer.getViewerNodeName(obj, self.geometry_type), transform))
        return out

    def show(self, target, result: Result, k: int) -> None:
        """Place everything at sample ``k`` on ``target`` (the viewer or an animation frame)."""
        for name, transform in self.placements(self.arm, result.q[k]):
            target[name].set_transform(transform)
        if self.ghost is not None:
            for name, transform in self.placements(self.ghost, result.q_d[k]):
                target[name].set_transform(transform)
        marker = np.eye(4)
        marker[:3, 3] = result.ee_reference[k]
        target["overlays/target"].set_transform(marker)


def stl_with_normals(path: str) -> bytes | None:
    """A binary STL file with its face normals computed, or None if it needs no fix.

    Some URDF packages ship STL meshes whose stored normals are all zero (UR5's collision meshes);
    three.js lights them as black. Normals are recomputed from the vertices (right-hand rule).
    ASCII STL files are left alone.
    """
    data = Path(path).read_bytes()
    if len(data) < 84 or data[:5].lower() == b"solid" and b"facet" in data[:512]:
        return None
    count = int(np.frombuffer(data[80:84], dtype="<u4")[0])
    record = np.dtype([("normal", "<f4", 3), ("vertices", "<f4", (3, 3)), ("attribute", "<u2")])
    if len(data) < 84 + count * record.itemsize:
        return None
    faces = np.frombuffer(data[84:84 + count * record.itemsize], dtype=record).copy()
    if np.any(faces["normal"] != 0):
        return None
    v = faces["vertices"].astype(float)
    normals = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    faces["normal"] = np.divide(normals, length, out=np.zeros_like(normals), where=length > 0)
    return data[:84] + faces.tobytes()


def _reload_stl_with_normals(visualizer, colour) -> None:
    """Replace the STL meshes that would render black by copies with normals (same material)."""
    import io

    import meshcat.geometry as g
    import pinocchio as pin

    for obj in visualizer.visual_model.geometryObjects:
        path = str(obj.meshPath)
        if not path.lower().endswith(".stl"):
            continue
        contents = stl_with_normals(path)
        if contents is None:
            continue
        rgba = colour if colour is not None else list(obj.meshColor)
        rgb = [int(255 * float(c)) for c in rgba[:3]]
        material = g.MeshPhongMaterial(color=(rgb[0] << 16) + (rgb[1] << 8) + rgb[2],
                                       transparent=float(rgba[3]) < 1.0, opacity=float(rgba[3]))
        node = visualizer.viewer[visualizer.getViewerNodeName(obj, pin.GeometryType.VISUAL)]
        node.set_object(g.StlMeshGeometry.from_stream(io.BytesIO(contents)), material)


def _viewer(host: str = viewer_server.LOCALHOST):
    """A meshcat viewer on a server of our own (:mod:`.viewer_server`), listening on ``host``."""
    import meshcat
    from meshcat.visualizer import ViewerWindow

    class Window(ViewerWindow):
        """meshcat's window on a server it did not start: one connection, nothing printed."""

        def __init__(self, server: viewer_server.ViewerServer) -> None:
            self.server_proc = server.process  # what _close stops
            self.zmq_url, self.web_url = server.zmq_url, server.web_url
            self.connect_zmq()

    server = viewer_server.start(host)
    try:
        return meshcat.Visualizer(window=Window(server))
    except BaseException:
        viewer_server.stop(server.process)
        raise


def _close(viewer) -> None:
    """Stop the viewer's server process and close its socket (a killed server keeps its port)."""
    window = getattr(viewer, "window", None)
    socket = getattr(window, "zmq_socket", None)
    if socket is not None:
        socket.close(linger=0)
    process = getattr(window, "server_proc", None)
    if process is not None:
        viewer_server.stop(process)


def export_html(
    result: Result,
    path: str | Path,
    *,
    fps: float = 30.0,
    geometry: str | None = None,
    ghost: bool = True,
    overwrite: bool = False,
) -> Path:
    """Write a self-contained HTML replay (meshcat's own viewer inlined, no server needed).

    The page is built first and written under a temporary name, then renamed onto ``path``
    (:func:`fxtrbf.files.atomic_path`): an interrupted export leaves no truncated file.

    Args:
        result: The run to replay.
        path: Output ``.html`` file.
        fps: Frames per simulated second in the replay, in [``MIN_FPS``, ``MAX_FPS``].
        geometry: ``"visual"`` or ``"collision"`` meshes; default: collision for UR arms (their
            visual ``.dae`` meshes draw incompletely in meshcat), visual otherwise.
        ghost: Draw the translucent reference arm too.
        overwrite: Replace an existing file.

    Returns:
        The path written.

    Raises:
        OutputExists: ``path`` exists and ``overwrite`` is false.
    """
    path = Path(path)
    if path.exists() and not overwrite:
        raise OutputExists(f"{path} exists; choose another name or pass overwrite=True (--force)")
    page = replay_html(result, fps=fps, geometry=geometry, ghost=ghost)
    with atomic_path(path) as temporary:
        temporary.write_text(page)
    return path


def replay_html(result: Result, *, fps: float = 30.0, geometry: str | None = None,
                ghost: bool = True) -> str:
    """The self-contained HTML replay page of ``result``, which :func:`export_html` writes.

    Args: as :func:`export_html`.
    """
    import meshcat.animation

    check_fps(fps)
    robot = robot_of(result)
    viewer = _viewer()
    try:
        scene = _Scene(viewer, robot, result, geometry or default_geometry(robot), ghost)
        indices = frame_indices(result, fps)
        scene.show(viewer, result, int(indices[0]))
        animation = meshcat.animation.Animation(default_framerate=fps)
        for frame, k in enumerate(indices):
            with animation.at_frame(viewer, frame) as target:
                scene.show(target, result, int(k))
        viewer.set_animation(animation, play=True, repetitions=1)
        page = viewer.static_html()
    finally:
        _close(viewer)
    title, lines = caption(result, result.metadata.get("robot_name") or robot.name, ghost=ghost)
    return with_caption(page, title, lines, start=float(result.t[0]))


def _seconds(value: float) -> str:
    """A time span for a reader: ``0.001`` is ``"1 ms"``, ``25.0`` is ``"25 s"``."""
    return f"{value * 1e3:.4g} ms" if abs(value) < 1 else f"{value:.4g} s"


def caption(result: Result, robot_name: str, *, ghost: bool = True) -> tuple[str, list[str]]:
    """The page title and the caption lines (plain text) of a replay.

    Args:
        result: The run replayed; its metadata give the controller (``controller_label`` or
            ``controller``), the plant (``plant_description`` or ``plant``) and ``dt`` [s].
        robot_name: The robot's name.
        ghost: Whether the translucent reference arm is drawn (the colour key says so).

    Returns:
        ``(title, lines)``: a one-line title, and the caption: robot and controller, plant,
        duration and control period, colour key, and (if it did) why the run diverged.
    """
    meta = result.metadata
    controller = meta.get("controller_label") or meta.get("controller") or "unknown controller"
    plant = meta.get("plant_description") or meta.get("plant") or "unknown plant"
    dt = float(meta["dt"]) if meta.get("dt") else None
    span = float(result.t[-1] - result.t[0]) + (dt or 0.0) if len(result) else 0.0
    timing = f"{_seconds(span)} run" + (f", control period {_seconds(dt)}" if dt else "")
    title = f"{robot_name}, {controller} on {plant} ({timing}) - fxtrbf replay"
    key = "red: reference path, target; blue: actual path" + ("; grey: reference arm" if ghost else "")
    lines = [f"{robot_name} \u2014 {controller}", f"plant: {plant}", timing, key]
    if meta.get("diverged"):
        lines.append(f"diverged: {meta['diverged']}")
    return title, lines


#: The caption box: top left, over the scene, clicks pass through; meshcat's menu is top right.
_CAPTION_STYLE = (
    "position: absolute; top: 8px; left: 8px; z-index: 10; max-width: 62%; padding: 5px 9px; "
    "background: rgba(255, 255, 255, 0.85); color: #111; font: 12px/1.35 sans-serif; "
    "border-radius: 4px; pointer-events: none;"
)

#: Shows the simulated time of the frame on screen (meshcat's animator time, from ``start``).
_CLOCK_SCRIPT = """<script>
(function () {
  var clock = document.getElementById("fxtrbf-clock");
  function show() {
    if (typeof viewer !== "undefined" && viewer.animator) {
      clock.textContent = "t = " + (%(start)r + viewer.animator.time).toFixed(2) + " s";
    }
    requestAnimationFrame(show);
  }
  show();
})();
</script>"""


def with_caption(page: str, title: str, lines: list[str], *, start: float = 0.0) -> str:
    """A meshcat HTML page with ``title`` as its ``<title>`` and a caption box over the scene.

    Args:
        page: The page meshcat exported.
        title: Plain text of the page title.
        lines: Plain text of the caption lines (HTML-escaped here); the first is set in bold.
        start: Simulated time [s] of the first frame; a last caption line is a clock of the
            simulated time of the frame on screen.

    Returns:
        The captioned page.
    """
    heading = f"<title>{html.escape(title)}</title>"
    page, found = re.subn(r"<title>.*?</title>", lambda _: heading, page, count=1, flags=re.S)
    if not found:
        page = page.replace("<head>", f"<head>{heading}", 1)
    rows = [f"<b>{html.escape(lines[0])}</b>", *map(html.escape, lines[1:])] if lines else []
    rows.append(f'<span id="fxtrbf-clock">t = {start:.2f} s</span>')
    box = (f'<div id="fxtrbf-caption" style="{_CAPTION_STYLE}">' + "<br>".join(rows) + "</div>\n"
           + _CLOCK_SCRIPT % {"start": float(start)})
    end = page.rfind("</body>")
    return page + box if end < 0 else page[:end] + box + page[end:]


def default_geometry(robot: RobotModel) -> str:
    """``"collision"`` for UR arms (see DESIGN notes), else ``"visual"``."""
    source = robot.source.reference.lower()
    return "collision" if source.startswith("ur") else "visual"


def play(
    result: Result,
    *,
    speed: float = 1.0,
    fps: float = 30.0,
    geometry: str | None = None,
    ghost: bool = True,
    loops: int = 1,
    on_url: Callable[[str], None] = print,
    wait_for_browser: float = 0.0,
    viewer: Any = None,
    host: str = viewer_server.LOCALHOST,
) -> None:
    """Play a run in a live meshcat viewer, in real time times ``speed``.

    The viewer's local server is started here, listening on ``host`` only, and stopped when
    playback ends or on Ctrl-C (KeyboardInterrupt propagates after the cleanup); it dies with
    this process whatever ends it (:mod:`fxtrbf.analysis.viewer_server`). Its URL goes to ``on_url`` once
    the scene is loaded, before the playback starts.

    Args:
        result: The run to play.
        speed: Playback speed (2 = twice real time).
        fps: Frames per simulated second, in [``MIN_FPS``, ``MAX_FPS``].
        geometry: ``"visual"`` or ``"collision"``; see :func:`export_html`.
        ghost: Draw the translucent reference arm.
        loops: How many times to play it.
        on_url: Called with the viewer URL.
        wait_for_browser: Seconds to wait after printing the URL, to let a browser connect [s].
        viewer: An existing ``meshcat.Visualizer`` to use instead of a new server (not closed).
        host: Address the new server's page is served on: 127.0.0.1 (this machine only) unless
            you ask for another, e.g. ``"0.0.0.0"`` for every interface (warned about).

    Raises:
        InvalidParameter: ``speed``, ``fps`` or ``host`` is out of range.
        ViewerError: The server cannot listen on ``host``.
    """
    if not (speed > 0 and math.isfinite(speed)):
        raise InvalidParameter(f"speed must be > 0 (1 = real time), got {speed!r}")
    check_fps(fps)
    if isinstance(loops, bool) or not isinstance(loops, (int, np.integer)) or not 1 <= loops <= 10_000:
        raise InvalidParameter(f"loops must be an integer in [1, 10000], got {loops!r}")
    if isinstance(wait_for_browser, bool) or not (isinstance(wait_for_browser, (int, float))
                                                  and 0 <= wait_for_browser <= 86_400):
        raise InvalidParameter(f"wait_for_browser (--wait) must be a number of seconds in "
                               f"[0, 86400], got {wait_for_browser!r}")
    robot = robot_of(result)
    own = viewer is None
    viewer = viewer or _viewer(host)
    try:
        scene = _Scene(viewer, robot, result, geometry or default_geometry(robot), ghost)
        on_url(viewer.url())  # the scene is loaded: a browser that connects now sees it
        time.sleep(wait_for_browser)
        indices = frame_indices(result, fps)
        for _ in range(max(1, loops)):
            start = time.perf_counter()
            for frame, k in enumerate(indices):
                scene.show(viewer, result, int(k))
                delay = start + frame / (fps * speed) - time.perf_counter()
                if delay > 0:
                    time.sleep(delay)
    finally:
        if own:
            _close(viewer)
