"""Watch a run in meshcat: live in a local viewer, or as a self-contained HTML replay.

Both read a :class:`~fxtrbf.sim.result.Result` only: the robot is rebuilt from the result's metadata
(a robot name or a URDF path), its geometry drawn through ``pinocchio.visualize.MeshcatVisualizer``,
the reference and actual end-effector paths drawn as lines, the target point as a red marker, and
optionally a translucent "ghost" arm at the reference configuration.

The replay is sampled at ``fps`` frames per second of simulated time (30 by default), not at the
control rate: a 25 s run at 1 kHz becomes 750 frames. The replay page is titled and captioned
with the robot, controller, plant and timing of the run, and a clock of simulated time. It is
written in this process, without a server: :class:`_PageWindow` keeps the scene meshcat's
server would keep and writes the page its ``static_html`` would, and the animation's key frames
are computed for all frames at once (:func:`quaternions`, :func:`_packb`), the same bytes as
meshcat's ``Animation``. meshcat and Pinocchio's visualizer are imported here only.
"""

from __future__ import annotations

import base64
import contextlib
import html
import importlib.util
import math
import numbers
import re
import struct
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, NamedTuple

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
    reference = source.get("reference")
    if source.get("kind") in ("name", "urdf") and not (isinstance(reference, str) and reference):
        raise ResultFileError(f"the result's robot has no reference (metadata robot.reference is "
                              f"{reference!r}, not a robot name or URDF path): the file was "
                              "edited or truncated; write it again with fxtrbf run")
    try:
        if source.get("kind") == "name":
            locked = source.get("locked_joints") or None
            return RobotModel.load(str(reference), locked_joints=locked)
        if source.get("kind") == "urdf":
            return RobotModel.from_urdf(
                str(reference), package_dirs=source.get("package_dirs", ()),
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

        MeshcatVisualizer = _meshcat_visualizer()  # noqa: N806 - a class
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

    def _geometries(self, visualizer) -> list[tuple[str, int, np.ndarray]]:
        """Node name, geometry index and mesh scale ``(1, 3)`` of every geometry drawn."""
        model = visualizer.visual_model
        return [(visualizer.getViewerNodeName(obj, self.geometry_type),
                 model.getGeometryId(obj.name), np.asarray(obj.meshScale, float).reshape(1, 3))
                for obj in model.geometryObjects]

    def placements(self, visualizer, q: np.ndarray) -> list[tuple[str, np.ndarray]]:
        """Node names and 4x4 transforms of every geometry of ``visualizer`` at ``q``.

        The rotation block is scaled column by column by the mesh scale, as meshcat expects.
        """
        import pinocchio as pin

        pin.forwardKinematics(visualizer.model, visualizer.data, q)
        pin.updateGeometryPlacements(visualizer.model, visualizer.data, visualizer.visual_model,
                                     visualizer.visual_data)
        out = []
        for name, index, scale in self._geometries(visualizer):
            transform = visualizer.visual_data.oMg[index].homogeneous.copy()
            transform[:3, :3] = transform[:3, :3] * scale
            out.append((name, transform))
        return out

    def _arms(self, result: Result) -> list[tuple[Any, np.ndarray]]:
        """The visualizers drawn and the joint positions each follows (actual, then reference)."""
        arms = [(self.arm, result.q)]
        if self.ghost is not None:
            arms.append((self.ghost, result.q_d))
        return arms

    def show(self, target, result: Result, k: int) -> None:
        """Place everything at sample ``k`` on ``target`` (the viewer or an animation frame)."""
        for visualizer, q in self._arms(result):
            for name, transform in self.placements(visualizer, q[k]):
                target[name].set_transform(transform)
        marker = np.eye(4)
        marker[:3, 3] = result.ee_reference[k]
        target["overlays/target"].set_transform(marker)

    def tracks(self, result: Result, indices: np.ndarray) -> list[tuple[str, np.ndarray]]:
        """What :meth:`show` places at each sample of ``indices``, node by node.

        Returns:
            ``(node name, transforms)`` in the order :meth:`show` sets them, ``transforms`` of
            shape ``(len(indices), 4, 4)``.
        """
        import pinocchio as pin

        out = []
        for visualizer, q in self._arms(result):
            geometries = self._geometries(visualizer)
            transforms = np.empty((len(geometries), len(indices), 4, 4))
            for frame, k in enumerate(indices):
                pin.forwardKinematics(visualizer.model, visualizer.data, q[k])
                pin.updateGeometryPlacements(visualizer.model, visualizer.data,
                                             visualizer.visual_model, visualizer.visual_data)
                for g, (_, index, _) in enumerate(geometries):
                    transforms[g, frame] = visualizer.visual_data.oMg[index].homogeneous
            for g, (name, _, scale) in enumerate(geometries):
                transforms[g, :, :3, :3] *= scale
                out.append((name, transforms[g]))
        marker = np.broadcast_to(np.eye(4), (len(indices), 4, 4)).copy()
        marker[:, :3, 3] = result.ee_reference[indices]
        out.append(("overlays/target", marker))
        return out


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


@contextlib.contextmanager
def _without_unused_trimesh() -> Iterator[None]:
    """Keep ``import pinocchio.visualize`` from importing trimesh when viser is not installed.

    The package imports every visualizer; Viser's imports trimesh (0.7 s) and then viser, and
    gives up on an ImportError. Without viser it gives up either way: trimesh is refused up
    front (``sys.modules["trimesh"] = None``) for the length of that import only. Nothing is
    changed when trimesh is already imported or viser is installed.
    """
    if "trimesh" in sys.modules or importlib.util.find_spec("viser") is not None:
        yield
        return
    sys.modules["trimesh"] = None  # type: ignore[assignment]
    try:
        yield
    finally:
        if sys.modules.get("trimesh", 0) is None:
            del sys.modules["trimesh"]


def _meshcat_visualizer():
    """Pinocchio's ``MeshcatVisualizer`` class (imported with :func:`_without_unused_trimesh`)."""
    if "pinocchio.visualize" not in sys.modules:
        with _without_unused_trimesh():
            import pinocchio.visualize  # noqa: F401
    from pinocchio.visualize import MeshcatVisualizer

    return MeshcatVisualizer


def quaternions(transforms: np.ndarray) -> np.ndarray:
    """The unit quaternions ``(w, x, y, z)`` meshcat's animations key, of a stack of transforms.

    The same numbers as ``meshcat.transformations.quaternion_from_matrix`` (not its
    ``isprecise`` branch) gives one matrix at a time: the eigenvector of the largest eigenvalue
    of the symmetric matrix ``K`` of the 3x3 block (Bar-Itzhack's method, which tolerates the
    mesh scale in that block), with ``w >= 0``; here for all matrices in one ``eigh`` call.

    Args:
        transforms: ``(..., 4, 4)`` homogeneous transforms.

    Returns:
        ``(..., 4)`` quaternions, scalar first.
    """
    m = np.asarray(transforms, dtype=np.float64)
    m00, m01, m02 = m[..., 0, 0], m[..., 0, 1], m[..., 0, 2]
    m10, m11, m12 = m[..., 1, 0], m[..., 1, 1], m[..., 1, 2]
    m20, m21, m22 = m[..., 2, 0], m[..., 2, 1], m[..., 2, 2]
    k = np.zeros(m.shape[:-2] + (4, 4))  # lower triangle, as meshcat fills it and eigh reads it
    k[..., 0, 0] = m00 - m11 - m22
    k[..., 1, 0], k[..., 1, 1] = m01 + m10, m11 - m00 - m22
    k[..., 2, 0], k[..., 2, 1], k[..., 2, 2] = m02 + m20, m12 + m21, m22 - m00 - m11
    k[..., 3, 0], k[..., 3, 1], k[..., 3, 2] = m21 - m12, m02 - m20, m10 - m01
    k[..., 3, 3] = m00 + m11 + m22
    k /= 3.0
    values, vectors = np.linalg.eigh(k)
    largest = np.argmax(values, axis=-1)[..., None, None]
    q = np.take_along_axis(vectors, largest, axis=-1)[..., 0][..., [3, 0, 1, 2]]
    return np.where(q[..., :1] < 0.0, -q, q)


class _KeyFrames(NamedTuple):
    """The keys of one animation track: frame numbers ``(F,)`` and values ``(F, d)``."""

    frames: np.ndarray
    values: np.ndarray


def _packb(value: Any) -> bytes:
    """MessagePack bytes of ``value``, the same as ``umsgpack.packb`` (which meshcat uses).

    For the types meshcat's commands are made of (dict, list, str, bool, int, float, None), and
    :class:`_KeyFrames`, which stands for the list ``[{"time": frame, "value": [...]}, ...]``
    and is packed for all its keys at once.
    """
    out: list[bytes] = []
    _pack_into(value, out)
    return b"".join(out)


def _pack_length(length: int, fixed: int, marks: bytes, out: list[bytes]) -> None:
    """The header of a MessagePack string (``fixed`` 0xa0), array (0x90) or map (0x80)."""
    if length < (32 if fixed == 0xA0 else 16):
        out.append(bytes([fixed | length]))
    elif fixed == 0xA0 and length < 2**8:
        out.append(b"\xd9" + struct.pack("B", length))
    elif length < 2**16:
        out.append(marks[:1] + struct.pack(">H", length))
    else:
        out.append(marks[1:] + struct.pack(">I", length))


def _pack_int(value: int) -> bytes:
    if 0 <= value < 128 or -32 <= value < 0:
        return struct.pack("b" if value < 0 else "B", value)
    for low, high, mark, code in ((0, 2**8, b"\xcc", "B"), (0, 2**16, b"\xcd", ">H"),
                                  (0, 2**32, b"\xce", ">I"), (0, 2**64, b"\xcf", ">Q"),
                                  (-2**7, 0, b"\xd0", "b"), (-2**15, 0, b"\xd1", ">h"),
                                  (-2**31, 0, b"\xd2", ">i"), (-2**63, 0, b"\xd3", ">q")):
        if low <= value < high:
            return mark + struct.pack(code, value)
    raise ValueError(f"{value} does not fit in 64 bits")


def _pack_into(value: Any, out: list[bytes]) -> None:
    if value is None:
        out.append(b"\xc0")
    elif isinstance(value, bool):
        out.append(b"\xc3" if value else b"\xc2")
    elif isinstance(value, int):
        out.append(_pack_int(value))
    elif isinstance(value, float):
        out.append(b"\xcb" + struct.pack(">d", value))
    elif isinstance(value, str):
        encoded = value.encode("utf-8")
        _pack_length(len(encoded), 0xA0, b"\xda\xdb", out)
        out.append(encoded)
    elif isinstance(value, _KeyFrames):
        _pack_keys(value, out)
    elif isinstance(value, (list, tuple)):
        _pack_length(len(value), 0x90, b"\xdc\xdd", out)
        for item in value:
            _pack_into(item, out)
    elif isinstance(value, dict):
        _pack_length(len(value), 0x80, b"\xde\xdf", out)
        for key, item in value.items():
            _pack_into(key, out)
            _pack_into(item, out)
    else:
        raise TypeError(f"cannot pack {type(value).__name__} as a meshcat command")


def _pack_keys(keys: _KeyFrames, out: list[bytes]) -> None:
    """``[{"time": frame, "value": [v0, v1, ...]}, ...]``, every key at once (numpy)."""
    frames = np.asarray(keys.frames, dtype=np.int64)
    values = np.asarray(keys.values, dtype=np.float64)
    count, width = values.shape
    if count and (np.any(np.diff(frames) <= 0) or frames[0] < 0 or frames[-1] >= 2**32
                  or width >= 16):
        raise ValueError("key frames must be increasing frame numbers in [0, 2^32), "
                         "with fewer than 16 values each")
    _pack_length(count, 0x90, b"\xdc\xdd", out)
    tail = np.frombuffer(b"\xa5value" + bytes([0x90 | width]), np.uint8)
    doubles = np.empty((count, width, 9), np.uint8)
    doubles[:, :, 0] = 0xCB
    doubles[:, :, 1:] = np.ascontiguousarray(values, ">f8").view(np.uint8).reshape(count, width, 8)
    # a frame number packs in 1, 2, 3 or 5 bytes: one block of fixed-size keys per size
    for low, high, mark, dtype in ((0, 128, b"", ">u1"), (128, 2**8, b"\xcc", ">u1"),
                                   (2**8, 2**16, b"\xcd", ">u2"), (2**16, 2**32, b"\xce", ">u4")):
        chosen = (frames >= low) & (frames < high)
        n = int(np.count_nonzero(chosen))
        if not n:
            continue
        head = np.frombuffer(b"\x82\xa4time" + mark, np.uint8)
        number = frames[chosen].astype(dtype).view(np.uint8).reshape(n, -1)
        block = np.concatenate([np.broadcast_to(head, (n, head.size)), number,
                                np.broadcast_to(tail, (n, tail.size)),
                                doubles[chosen].reshape(n, -1)], axis=1)
        out.append(block.tobytes())


#: meshcat's page around the scene (meshcat 0.3.2, ``servers/zmqserver.py``, ``get_scene``).
_PAGE = """
                <!DOCTYPE html>
                <html>
                    <head> <meta charset=utf-8> <title>MeshCat</title> </head>
                    <body>
                        <div id="meshcat-pane">
                        </div>
                        <script>
                            {mainminjs}
                        </script>
                        <script>
                            var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
                            {commands}
                        </script>
                         <style>
                            body {{margin: 0; }}
                            #meshcat-pane {{
                                width: 100vw;
                                height: 100vh;
                                overflow: hidden;
                            }}
                        </style>
                        <script id="embedded-json"></script>
                    </body>
                </html>
            """

#: One drawing command of the page (meshcat 0.3.2, ``servers/zmqserver.py``, ``create_command``).
_COMMAND = """
fetch("data:application/octet-binary;base64,{}")
    .then(res => res.arrayBuffer())
    .then(buffer => viewer.handle_command_bytearray(new Uint8Array(buffer)));
    """


class _PageWindow:
    """A meshcat window with no server behind it, for a self-contained page.

    ``meshcat.Visualizer(window=_PageWindow())`` takes commands as usual; the window keeps the
    scene tree meshcat's server keeps (the last object, transform and animation of each node,
    its properties since its object) and :meth:`get_scene` (what ``Visualizer.static_html``
    calls) writes the page the server writes from it.
    """

    def __init__(self) -> None:
        from meshcat.servers.tree import SceneTree

        self.tree = SceneTree()

    def send(self, command) -> None:
        """Keep a meshcat command (``SetObject``, ``SetTransform``, ...), as the server does."""
        import umsgpack

        data = command.lower()
        self.record(data["type"], data["path"], umsgpack.packb(data))

    def record(self, kind: str, path: str, packed: bytes) -> None:
        """Keep the packed command ``kind`` for the node at ``path``."""
        from meshcat.servers.tree import SceneTree, find_node

        parts = [part for part in path.split("/") if part]
        if kind == "delete":
            if parts:
                find_node(self.tree, parts[:-1]).pop(parts[-1], None)
            else:
                self.tree = SceneTree()
            return
        node = find_node(self.tree, parts)
        if kind == "set_transform":
            node.transform = packed
        elif kind == "set_object":
            node.object, node.properties = packed, []
        elif kind == "set_property":
            node.properties.append(packed)
        elif kind == "set_animation":
            node.animation = packed
        else:
            raise ValueError(f"a static page cannot hold the meshcat command {kind!r}")

    def get_scene(self) -> str:
        """The self-contained page of the scene: meshcat's viewer and every command, inlined."""
        import meshcat
        from meshcat.servers.tree import walk

        commands = []
        for node in walk(self.tree):
            for packed in (node.object, *node.properties, node.transform, node.animation):
                if packed is not None:
                    commands.append(_COMMAND.format(base64.b64encode(packed).decode("utf-8")))
        script = Path(meshcat.__file__).parent / "viewer" / "dist" / "main.min.js"
        return _PAGE.format(mainminjs=script.read_text(), commands="".join(commands))


def _animation(viewer, tracks: list[tuple[str, np.ndarray]], fps: float) -> bytes:
    """The packed ``set_animation`` command meshcat's ``Animation`` would send for ``tracks``.

    Each node's clip has a position and a quaternion track, one key per frame, played once.
    """
    frames = None
    animations = []
    for name, transforms in tracks:
        if frames is None:
            frames = np.arange(len(transforms))
        rotation = quaternions(transforms)[:, [1, 2, 3, 0]]  # three.js: (x, y, z, w)
        animations.append({"path": viewer[name].path.lower(), "clip": {
            "fps": fps, "name": "default", "tracks": [
                {"name": ".position", "type": "vector3",
                 "keys": _KeyFrames(frames, transforms[:, :3, 3])},
                {"name": ".quaternion", "type": "quaternion",
                 "keys": _KeyFrames(frames, rotation)}]}})
    return _packb({"type": "set_animation", "animations": animations,
                   "options": {"play": True, "repetitions": 1}, "path": ""})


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
    fps = check_fps(fps)
    robot = robot_of(result)
    page = _page(result, robot, fps, geometry or default_geometry(robot), ghost)
    title, lines = caption(result, result.metadata.get("robot_name") or robot.name, ghost=ghost)
    return with_caption(page, title, lines, start=float(result.t[0]))


def _page(result: Result, robot: RobotModel, fps: float, geometry: str, ghost: bool) -> str:
    """The static page of the replay (before the caption), as meshcat writes it; no server."""
    import meshcat

    window = _PageWindow()
    viewer = meshcat.Visualizer(window=window)
    scene = _Scene(viewer, robot, result, geometry, ghost)
    indices = frame_indices(result, fps)
    scene.show(viewer, result, int(indices[0]))
    window.record("set_animation", "", _animation(viewer, scene.tracks(result, indices), fps))
    return viewer.static_html()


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
