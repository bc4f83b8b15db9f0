"""What the corpus modules share: robots built once, URDF and TOML texts with one change."""

from __future__ import annotations

import copy
import datetime
import functools
import json
import math
import string
from collections.abc import Callable
from pathlib import Path
from typing import Any

#: The control period of every case that builds a controller [s].
DT = 1e-3
#: The duration of every case that simulates [s]: a few dozen ticks.
SHORT = 0.05


@functools.cache
def robot(name: str = "paper_arm"):
    """A robot by name, loaded once (cases must not change it: every fxtrbf call copies)."""
    from fxtrbf import RobotModel

    return RobotModel.load(name)


def arm():
    """The paper's 2-joint arm."""
    return robot("paper_arm")


def paper_urdf() -> str:
    """The URDF document of the paper's arm."""
    from fxtrbf.robot.paper_arm import paper_arm_urdf

    return paper_arm_urdf()


def edited(text: str, old: str, new: str, count: int = 1) -> str:
    """``text`` with ``old`` replaced by ``new`` (``count`` times); ``old`` must be there."""
    if old not in text:
        raise AssertionError(f"corpus bug: {old!r} not in the text it edits")
    return text.replace(old, new, count)


def write(folder: Path, name: str, text: str | bytes) -> Path:
    """Write ``text`` to ``folder / name`` and return the path."""
    path = folder / name
    path.parent.mkdir(parents=True, exist_ok=True)
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def hold(n: int = 2):
    """A reference that holds a pose of the paper's arm (or n zeros): cheap and within limits."""
    from fxtrbf.sim.reference import QuinticMove

    pose = [0.3, 0.6] if n == 2 else [0.0] * n
    return QuinticMove(pose, pose, 0.0, 1.0)


# ---------------------------------------------------------------------------------- TOML
def toml(document: dict[str, Any]) -> str:
    """``document`` as TOML text (tables as ``[a.b]``, lists of tables as ``[[a]]``).

    Keys whose value is :data:`DELETE` are left out.
    """
    lines: list[str] = []
    _table(_pruned(document), [], lines)
    return "\n".join(lines) + "\n"


def _pruned(value: Any) -> Any:
    if isinstance(value, dict):
        return {k: _pruned(v) for k, v in value.items() if v is not DELETE}
    if isinstance(value, list):
        return [_pruned(v) for v in value]
    return value


#: The characters of a bare TOML key (ASCII only: any other key is quoted).
_BARE = frozenset(string.ascii_letters + string.digits + "_-")


def _key(key: str) -> str:
    return key if key and all(c in _BARE for c in key) else json.dumps(key, ensure_ascii=False)


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)
    if isinstance(value, (datetime.datetime, datetime.date, datetime.time)):
        return value.isoformat()
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(f"test bug: no TOML for {value!r}")


def _is_tables(value: Any) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, dict) for v in value)


def _table(table: dict[str, Any], path: list[str], lines: list[str]) -> None:
    for key, value in table.items():
        if not isinstance(value, dict) and not _is_tables(value):
            lines.append(f"{_key(key)} = {_value(value)}")
    for key, value in table.items():
        name = ".".join(_key(k) for k in [*path, key])
        if isinstance(value, dict):
            lines.append(f"\n[{name}]")
            _table(value, [*path, key], lines)
        elif _is_tables(value):
            for item in value:
                lines.append(f"\n[[{name}]]")
                _table(item, [*path, key], lines)


#: Marks a key to delete in :func:`changed`.
DELETE = object()


def changed(document: dict[str, Any], **changes: Any) -> dict[str, Any]:
    """A deep copy of ``document`` with dotted keys set (``run__dt=...`` sets ``run.dt``).

    A double underscore separates the levels; a value of :data:`DELETE` removes the key.
    """
    result = copy.deepcopy(document)
    for dotted, value in changes.items():
        *parents, last = dotted.split("__")
        table = result
        for part in parents:
            table = table.setdefault(part, {})
        if value is DELETE:
            table.pop(last, None)
        else:
            table[last] = value
    return result


def file_call(name: str, text: Callable[[Path], str | bytes] | str | bytes,
              reader: Callable[[Path], Any]) -> Callable[[Path], Any]:
    """A case's call: write the file ``name`` (a text, or a function of the folder), read it."""

    def call(folder: Path) -> Any:
        content = text(folder) if callable(text) else text
        return reader(write(folder, name, content))

    return call
