"""The record of a closed-loop run, and its file format (``.npz`` arrays + ``.json`` metadata)."""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from .errors import OutputExists, ResultFileError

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

        Raises:
            OutputExists: A file is there already and ``overwrite`` is false.
        """
        npz, meta = result_paths(path)
        for target in (npz, meta):
            if target.exists() and not overwrite:
                raise OutputExists(f"{target} exists; choose another name or pass overwrite=True")
        npz.parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(npz, **{name: getattr(self, name) for name in _ARRAYS})
        document = {"format": "fxtrbf-result", "version": FORMAT_VERSION, **self.metadata}
        meta.write_text(json.dumps(document, indent=2, default=_json_default) + "\n")
        return npz

    @classmethod
    def load(cls, path: str | Path) -> Result:
        """Read a result written by :meth:`save` (give either the ``.npz`` or the ``.json``).

        Raises:
            ResultFileError: A file is missing, truncated, or of another format version.
        """
        npz, meta = result_paths(path)
        for target in (npz, meta):
            if not target.is_file():
                raise ResultFileError(
                    f"result file {target} not found (a result is a .npz and a .json of one name, "
                    "written by `fxtrbf run` or Result.save)"
                )
        try:
            document = json.loads(meta.read_text())
        except json.JSONDecodeError as error:
            raise ResultFileError(f"{meta} is not valid JSON ({error}); is it truncated?") from error
        if document.get("format") != "fxtrbf-result":
            raise ResultFileError(f"{meta} is not an fxtrbf result file")
        if document.get("version") != FORMAT_VERSION:
            raise ResultFileError(
                f"{meta} has format version {document.get('version')!r}; this fxtrbf reads "
                f"version {FORMAT_VERSION}: rerun the scenario to write a new file"
            )
        try:
            with np.load(npz, allow_pickle=False) as archive:
                arrays = {name: archive[name] for name in _ARRAYS}
        except (zipfile.BadZipFile, OSError, EOFError, ValueError, KeyError) as error:
            raise ResultFileError(f"{npz} cannot be read ({error}); is it truncated?") from error
        metadata = {k: v for k, v in document.items() if k not in ("format", "version")}
        return cls(**arrays, metadata=metadata)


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
