"""The record of a closed-loop run, and its file format (``.npz`` arrays + ``.json`` metadata)."""

from __future__ import annotations

import json
import math
import os
import struct
import zipfile
import zlib
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InvalidParameter, OutputExists, OutputNotWritable, ResultFileError
from ..validation import check_number

#: Version of the result file format; files of another version are refused.
FORMAT_VERSION = 1

#: Width that :meth:`Result.__repr__` keeps to, give or take the shortest cuts [characters].
REPR_WIDTH = 120

_ARRAYS = (
    "t", "q", "v", "q_d", "qd_d", "qdd_d", "tau", "tau_commanded", "s", "weight_norm",
    "ee", "ee_reference", "saturated",
)


@dataclass
class Result:
    """Arrays sampled at the control ticks, ``N`` samples, ``n`` joints.

    Attributes:
        t: Tick times [s], ``(N,)``.
        q: Measured-free joint positions of the plant [rad], ``(N, n)``.
        v: Joint velocities [rad/s], ``(N, n)``.
        q_d: Reference positions [rad], ``(N, n)``.
        qd_d: Reference velocities [rad/s], ``(N, n)``.
        qdd_d: Reference accelerations [rad/s^2], ``(N, n)``.
        tau: Torque applied during each tick, after saturation [N m], ``(N, n)``.
        tau_commanded: Torque the control law asked for, before saturation [N m], ``(N, n)``.
        s: Sliding variable of the controller [rad/s], ``(N, n)``.
        weight_norm: Frobenius norm of the RBF weights (0 without a network), ``(N,)``.
        ee: End-effector position of the plant [m], ``(N, 3)``.
        ee_reference: End-effector position of the nominal model at ``q_d`` [m], ``(N, 3)``.
        saturated: Whether the torque was clipped at that tick, ``(N,)``.
        metadata: JSON-ready description: robot, controller, gains, scenario, timing.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    q_d: np.ndarray
    qd_d: np.ndarray
    qdd_d: np.ndarray
    tau: np.ndarray
    tau_commanded: np.ndarray
    s: np.ndarray
    weight_norm: np.ndarray
    ee: np.ndarray
    ee_reference: np.ndarray
    saturated: np.ndarray
    metadata: dict[str, Any] = field(default_factory=dict)

    @property
    def e(self) -> np.ndarray:
        """Position error ``q - q_d`` [rad]."""
        return self.q - self.q_d

    @property
    def e_dot(self) -> np.ndarray:
        """Velocity error ``v - qd_d`` [rad/s]."""
        return self.v - self.qd_d

    @property
    def dt(self) -> float:
        """Control period [s]."""
        return float(self.metadata.get("dt", self.t[1] - self.t[0] if len(self.t) > 1 else 0.0))

    @property
    def n(self) -> int:
        """Number of joints."""
        return int(self.q.shape[1])

    def __len__(self) -> int:
        return len(self.t)

    def __repr__(self) -> str:
        """One line: controller, robot, plant, size, time span, control period, divergence.

        Replaces the dataclass repr, which prints every array. To keep the line within
        :data:`REPR_WIDTH` characters, long texts from the metadata are cut short, least
        telling first: the divergence reason (down to nothing but ``DIVERGED``), the plant,
        then the controller label and robot name (never below 12 characters).
        """
        meta = self.metadata if isinstance(self.metadata, dict) else {}
        robot = _one_line(meta.get("robot_name"))
        plant = _one_line(meta.get("plant_description") or meta.get("plant"))
        diverged = meta.get("diverged")
        texts = {
            "diverged": _one_line(diverged) if isinstance(diverged, str) else "",
            "plant": plant if plant != robot else "",
            "label": _one_line(meta.get("controller_label") or meta.get("controller")),
            "robot": robot,
        }
        count = len(self.t)
        joints = self.q.shape[1] if np.ndim(self.q) == 2 else 0
        sizes = [f"{count} ticks x {joints} joints"]
        if count:
            sizes.append(f"t={self.t[0]:g}..{self.t[-1]:g} s")
        if self.dt > 0:
            sizes.append(f"dt={self.dt * 1e3:g} ms")

        def render() -> str:
            head = " on ".join(x for x in (texts["label"], texts["robot"]) if x)
            if texts["plant"]:
                head = f"{head} (plant: {texts['plant']})".lstrip()
            parts = ([head] if head else []) + sizes
            if diverged:
                parts.append("DIVERGED" + (f": {texts['diverged']}" if texts["diverged"] else ""))
            return f"Result({', '.join(parts)})"

        text = render()
        for key, floor in (("diverged", 20), ("plant", 20), ("diverged", 0), ("plant", 12),
                           ("label", 12), ("robot", 12)):
            excess = len(text) - REPR_WIDTH
            if excess <= 0:
                break
            if len(texts[key]) > floor:
                texts[key] = _shorten(texts[key], max(len(texts[key]) - excess, floor))
                text = render()
        return text

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path, *, overwrite: bool = False) -> Path:
        """Write ``PATH.npz`` (arrays) and ``PATH.json`` (metadata); returns the ``.npz`` path.

        The metadata is turned into JSON first, so a value JSON cannot hold fails before any
        file is written.

        Raises:
            OutputExists: A file is there already and ``overwrite`` is false.
            InvalidParameter: The metadata holds a value JSON cannot store.
            OutputNotWritable: The folder cannot be created or written.
        """
        npz, meta = result_paths(_check_path(path, OutputNotWritable))
        for target in (npz, meta):
            if target.exists() and not overwrite:
                raise OutputExists(f"{target} exists; choose another name or pass overwrite=True")
        document = {"format": "fxtrbf-result", "version": FORMAT_VERSION, **self.metadata}
        try:
            text = json.dumps(document, indent=2, default=_json_default) + "\n"
        except (TypeError, ValueError) as error:
            raise InvalidParameter(f"the result's metadata cannot be written as JSON ({error}): "
                                   "keep to numbers, strings, lists and dicts") from error
        try:
            npz.parent.mkdir(parents=True, exist_ok=True)
            _write_npz(npz, {name: getattr(self, name) for name in _ARRAYS})
            meta.write_text(text)
        except OSError as error:
            raise OutputNotWritable(f"cannot write the result {npz} ({error}): choose a folder "
                                    "you can write") from error
        return npz

    @classmethod
    def load(cls, path: str | Path) -> Result:
        """Read a result written by :meth:`save` (give either the ``.npz`` or the ``.json``).

        Every array's header is read before its data: a member that declares more than it
        holds, or more than the record bounds, is refused without allocating it. Pickled
        objects are refused; shapes, dtypes and finiteness are checked against each other.

        Raises:
            ResultFileError: A file is missing, truncated, of another format version, not
                UTF-8 JSON, or its arrays do not form a record (the message names the array).
        """
        npz, meta = result_paths(_check_path(path, ResultFileError))
        for target in (npz, meta):
            if not target.is_file():
                raise ResultFileError(
                    f"result file {target} not found (a result is a .npz and a .json of one name, "
                    "written by `fxtrbf run` or Result.save)"
                )
        document = _read_metadata(meta)
        arrays = _read_arrays(npz)
        _check_arrays(npz, arrays)
        metadata = {k: v for k, v in document.items() if k not in ("format", "version")}
        _check_metadata(meta, metadata, arrays["q"].shape[1])
        return cls(**arrays, metadata=metadata)


#: zlib level of the arrays in a ``.npz``: 1 compresses trajectories of floats as well as
#: ``np.savez_compressed``'s 6 (within 1 %) in two thirds of the time.
NPZ_COMPRESSLEVEL = 1


def _write_npz(npz: Path, arrays: dict[str, np.ndarray]) -> None:
    """Write ``arrays`` as the ``.npz`` file ``np.savez_compressed`` would, at ``NPZ_COMPRESSLEVEL``.

    One ``NAME.npy`` member per array (``np.load`` reads it), deflated; no pickles.
    """
    with zipfile.ZipFile(npz, "w", compression=zipfile.ZIP_DEFLATED,
                         compresslevel=NPZ_COMPRESSLEVEL) as archive:
        for name, array in arrays.items():
            with archive.open(f"{name}.npy", "w", force_zip64=True) as member:
                np.lib.format.write_array(member, np.asanyarray(array), allow_pickle=False)


#: Largest ``.json`` metadata file read [bytes].
MAX_METADATA_BYTES = 100_000_000
#: Largest record a result file may hold: samples and joints.
MAX_SAMPLES = 100_000_000
MAX_JOINTS = 1000
#: Arrays of shape ``(N, n)``, ``(N, 3)`` and ``(N,)``.
_JOINT_ARRAYS = ("q", "v", "q_d", "qd_d", "qdd_d", "tau", "tau_commanded", "s")
_POINT_ARRAYS = ("ee", "ee_reference")


def _check_path(path: Any, error: type[Exception]) -> Path:
    if not isinstance(path, (str, os.PathLike)):
        raise error(f"path must be a file path (str or Path), got {path!r}")
    if Path(path).name in ("", ".."):  # "", ".", "/", "..": a folder, not a file's name
        raise error(f"path must name a result file (e.g. results/run.npz), got {str(path)!r}, "
                    "which names no file")
    return Path(path)


def _read_metadata(meta: Path) -> dict[str, Any]:
    """The checked JSON document of a result."""
    if meta.stat().st_size > MAX_METADATA_BYTES:
        raise ResultFileError(f"{meta} is larger than {MAX_METADATA_BYTES / 1e6:g} MB: not the "
                              "metadata of a result")
    try:
        document = json.loads(meta.read_bytes().decode("utf-8"))
    except UnicodeDecodeError as error:
        raise ResultFileError(f"{meta} is not UTF-8 text ({error}); is it a result file?") from error
    except RecursionError as error:
        raise ResultFileError(f"{meta} nests lists or objects too deeply to be read: not the "
                              "metadata of a result") from error
    except json.JSONDecodeError as error:
        raise ResultFileError(f"{meta} is not valid JSON ({error}); is it truncated?") from error
    if not isinstance(document, dict) or document.get("format") != "fxtrbf-result":
        raise ResultFileError(f"{meta} is not an fxtrbf result file")
    if document.get("version") != FORMAT_VERSION:
        raise ResultFileError(
            f"{meta} has format version {document.get('version')!r}; this fxtrbf reads "
            f"version {FORMAT_VERSION}: rerun the scenario to write a new file"
        )
    return document


def _memory_bytes() -> float:
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):  # pragma: no cover - not POSIX
        return math.inf


def _read_arrays(npz: Path) -> dict[str, np.ndarray]:
    """The arrays of a result, each header checked before its data is read."""
    try:
        with zipfile.ZipFile(npz) as archive:
            members = {info.filename: info for info in archive.infolist()}
            total = 0
            for name in _ARRAYS:
                info = members.get(f"{name}.npy")
                if info is None:
                    raise ResultFileError(f"{npz} has no array {name!r}; is it a result file?")
                with archive.open(info) as member:
                    version = np.lib.format.read_magic(member)
                    if version == (1, 0):
                        shape, _, dtype = np.lib.format.read_array_header_1_0(member)
                    elif version == (2, 0):
                        shape, _, dtype = np.lib.format.read_array_header_2_0(member)
                    else:
                        raise ResultFileError(f"{npz}: array {name!r} has .npy version {version}")
                    header = member.tell()
                if dtype.hasobject:
                    raise ResultFileError(f"{npz}: array {name!r} holds pickled Python objects, "
                                          "which a result never does (refused: unpickling can "
                                          "run code)")
                if len(shape) > 2 or any(d > MAX_SAMPLES for d in shape):
                    raise ResultFileError(f"{npz}: array {name!r} declares shape {shape}, beyond "
                                          f"a record (at most {MAX_SAMPLES:.0e} samples)")
                declared = math.prod(shape) * dtype.itemsize
                if declared > info.file_size - header:
                    raise ResultFileError(
                        f"{npz}: array {name!r} declares shape {shape} ({declared:.4g} bytes) but "
                        f"holds {info.file_size - header} bytes: truncated or forged")
                total += declared
            if total > _memory_bytes():
                raise ResultFileError(f"{npz} declares {total / 2**30:.3g} GiB of arrays, more "
                                      "than this machine's memory")
        with np.load(npz, allow_pickle=False) as archive:
            return {name: archive[name] for name in _ARRAYS}
    except ResultFileError:
        raise
    # what zipfile and zlib raise for changed bytes: a bad header or CRC, a corrupt stream,
    # flags that read as an unsupported feature (RuntimeError: "encrypted", "patched data")
    except (zipfile.BadZipFile, zlib.error, struct.error, OSError, EOFError, ValueError, KeyError,
            OverflowError, RuntimeError) as error:
        raise ResultFileError(f"{npz} cannot be read ({error}); is it truncated or "
                              "corrupted? Write it again (fxtrbf run, Result.save)") from error


def _check_arrays(npz: Path, arrays: dict[str, np.ndarray]) -> None:
    """Refuse arrays that do not form one record: shapes, dtypes, finite and increasing times."""
    t = arrays["t"]

    def refuse(name: str, what: str) -> ResultFileError:
        return ResultFileError(f"{npz}: array {name!r} {what}; the file is not a whole result")

    for name, array in arrays.items():
        kind = "b" if name == "saturated" else "fiu"
        if array.dtype.kind not in kind:
            raise refuse(name, f"holds {array.dtype} values, not " + (
                "booleans" if name == "saturated" else "real numbers"))
    if t.ndim != 1:
        raise refuse("t", f"has shape {t.shape}, not (N,)")
    q = arrays["q"]
    if q.ndim != 2 or not 1 <= q.shape[1] <= MAX_JOINTS:
        raise refuse("q", f"has shape {q.shape}, not (N, n) with 1 to {MAX_JOINTS} joints")
    count, joints = len(t), q.shape[1]
    for names, shape in ((_JOINT_ARRAYS, (count, joints)), (_POINT_ARRAYS, (count, 3)),
                         (("weight_norm", "saturated"), (count,))):
        for name in names:
            if arrays[name].shape != shape:
                raise refuse(name, f"has shape {arrays[name].shape}, not {shape} (t has {count} "
                                   f"samples, q has {joints} joints): the arrays disagree")
    for name in ("t", "weight_norm", *_JOINT_ARRAYS):
        if not np.all(np.isfinite(arrays[name])):
            raise refuse(name, "has NaN or inf entries (only the end-effector paths may)")
    if count > 1 and not np.all(np.diff(t) > 0):
        raise refuse("t", "is not increasing")


def _check_metadata(meta: Path, metadata: dict[str, Any], joints: int) -> None:
    """Refuse metadata that readers of a result would trip on: ``dt``, ``joint_names``."""
    if "dt" in metadata:  # null too: Result.dt reads it
        metadata["dt"] = check_number(f"{meta}: dt (the control period)", metadata["dt"],
                                      low=0.0, low_open=True, unit="s", error=ResultFileError)
    names = metadata.get("joint_names")
    if names is not None and not (isinstance(names, list) and len(names) == joints
                                  and all(isinstance(x, str) for x in names)):
        raise ResultFileError(f"{meta}: joint_names must be {joints} names (one per joint of the "
                              f"arrays), got {names!r}")


def _one_line(value: Any) -> str:
    """``value`` as text on one line (runs of white space become one space); ``""`` for None."""
    return " ".join(str(value).split()) if value is not None else ""


def _shorten(text: str, width: int) -> str:
    """``text`` cut to ``width`` characters, ending in ``...`` when cut (``""`` below 4)."""
    if len(text) <= width:
        return text
    return text[: width - 3].rstrip() + "..." if width >= 4 else ""


def result_paths(path: str | Path) -> tuple[Path, Path]:
    """The ``.npz`` and ``.json`` files of a result saved under ``path`` (with or without suffix)."""
    path = Path(path)
    stem = path.with_suffix("") if path.suffix in (".npz", ".json") else path
    # appended, not with_suffix: a name with a dot of its own (gain_1.5) keeps it
    return stem.with_name(stem.name + ".npz"), stem.with_name(stem.name + ".json")


def _json_default(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot write {type(value).__name__} to JSON")


assert set(_ARRAYS) == {f.name for f in fields(Result)} - {"metadata"}
