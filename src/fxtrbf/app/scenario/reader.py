"""Reading TOML tables with typed getters whose errors name the key and the file.

A :class:`TableReader` wraps one table of a parsed TOML document. Each getter takes the key and
an optional default (used as given, unchecked, when the key is absent), checks the value's type
and range, and records the key as used; :meth:`TableReader.done` then refuses every key that no
getter asked for, with the list of valid keys. Nothing here knows what a scenario is.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import sys
from importlib import resources
from pathlib import Path
from typing import Any

from ...errors import FxtrbfError, InvalidParameter, InvalidScenario
from ...validation import real_array

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

#: Marks a required key (no default).
REQUIRED: Any = ...


def packaged_files(folder: str) -> list[str]:
    """Names (without ``.toml``) of the files fxtrbf ships in ``fxtrbf/app/FOLDER``."""
    root = resources.files("fxtrbf") / "app" / folder
    return sorted(p.name[:-5] for p in root.iterdir() if p.name.endswith(".toml"))


def find_file(name_or_path: str | Path, folder: str, what: str) -> Path:
    """An existing file: the path itself, or the packaged ``fxtrbf/app/FOLDER/NAME.toml``.

    Raises:
        InvalidScenario: An empty name, or neither exists; the message lists the packaged names.
    """
    if not str(name_or_path).strip():
        raise InvalidScenario(f"the {what} file name is empty ({str(name_or_path)!r}); give a path "
                              f"to a .toml file or one of the packaged {folder}: "
                              f"{', '.join(packaged_files(folder))}")
    path = Path(name_or_path)
    if path.is_file():
        return path
    packaged = resources.files("fxtrbf") / "app" / folder / f"{name_or_path}.toml"
    if packaged.is_file():
        return Path(str(packaged))
    raise InvalidScenario(f"{what} file {name_or_path} not found; give a path to a .toml file or "
                          f"one of the packaged {folder}: {', '.join(packaged_files(folder))}")


def as_given(path: str | Path, folder: str) -> str:
    """How a command line names ``path``: its packaged name if fxtrbf ships it, else the path.

    A report's "Reproduce" line then reads ``fxtrbf tune section5_tune``, not the path of the
    file inside an installed package.
    """
    packaged = Path(str(resources.files("fxtrbf") / "app" / folder))
    candidate = Path(path)
    try:
        inside = candidate.resolve().parent == packaged.resolve()
    except OSError:
        inside = False
    return candidate.stem if inside and candidate.suffix == ".toml" else str(path)


def read_toml(path: Path) -> tuple[str, dict]:
    """``(text, data)`` of a TOML file.

    Raises:
        InvalidScenario: Unreadable, not UTF-8, not valid TOML, or nested too deeply for the
            parser; the message names the file.
    """
    try:
        text = path.read_text(encoding="utf-8")
        return text, tomllib.loads(text)
    except UnicodeDecodeError as error:
        raise InvalidScenario(f"{path} is not UTF-8 text ({error}); save it as UTF-8") from error
    except tomllib.TOMLDecodeError as error:
        raise InvalidScenario(f"{path} is not valid TOML: {error}") from error
    except RecursionError as error:
        raise InvalidScenario(f"{path} nests arrays or tables too deeply to be read (is it a "
                              "scenario, campaign or study file?)") from error
    except OSError as error:
        raise InvalidScenario(f"{path} cannot be read: {error}") from error


class TableReader:
    """A TOML table being read.

    Args:
        data: The table (a dict).
        where: Its dotted name in the file (``""`` for the top level).
        file: The file name, for messages.
    """

    def __init__(self, data: Any, where: str, file: str) -> None:
        if not isinstance(data, dict):
            raise InvalidScenario(f"{file}: [{where}] must be a table, got {type(data).__name__}")
        self.data, self.where, self.file = data, where, file
        self.used: set[str] = set()

    def name(self, key: str) -> str:
        """The dotted name of ``key`` in the file."""
        return f"{self.where}.{key}" if self.where else key

    def error(self, key: str, message: str) -> InvalidScenario:
        """An :class:`InvalidScenario` about ``key``."""
        return InvalidScenario(f"{self.file}: {self.name(key)}: {message}")

    def has(self, key: str) -> bool:
        """Whether the table holds ``key``."""
        return key in self.data

    def _value(self, key: str, default: Any) -> tuple[Any, bool]:
        """``(value, given)``: the file's value, or the default (``given`` False)."""
        self.used.add(key)
        if key in self.data:
            return self.data[key], True
        if default is REQUIRED:
            hint = ""
            close = difflib.get_close_matches(key, list(self.data), n=1)
            if close:
                hint = f"; did you mean this key, not {close[0]!r}?"
            raise self.error(key, f"missing (this key is required){hint}")
        return default, False

    def number(self, key: str, default: Any = REQUIRED, *, low: float | None = None,
               high: float | None = None, strict_low: bool = False) -> float:
        """A finite number in ``[low, high]`` (``(low, high]`` with ``strict_low``)."""
        value, given = self._value(key, default)
        if not given:
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, f"must be a number, got {value!r}")
        value = _float(value)
        if not math.isfinite(value):
            raise self.error(key, f"must be finite, got {value!r}")
        if low is not None and (value <= low if strict_low else value < low):
            raise self.error(key, f"must be {'>' if strict_low else '>='} {low:g}, got {value!r}")
        if high is not None and value > high:
            raise self.error(key, f"must be <= {high:g}, got {value!r}")
        return value

    def integer(self, key: str, default: Any = REQUIRED, *, low: int = 0,
                high: int | None = None) -> int:
        """An integer in ``[low, high]``."""
        value, given = self._value(key, default)
        if not given:
            return value
        if isinstance(value, bool) or not isinstance(value, int) or value < low or (
                high is not None and value > high):
            bound = f">= {low}" + (f" and <= {high}" if high is not None else "")
            raise self.error(key, f"must be an integer {bound}, got {value!r}")
        return value

    def string(self, key: str, default: Any = REQUIRED, *,
               choices: tuple[str, ...] | None = None) -> str:
        """A string, one of ``choices`` if given."""
        value, given = self._value(key, default)
        if not given:
            return value
        if not isinstance(value, str):
            raise self.error(key, f"must be a string, got {value!r}")
        if choices is not None and value not in choices:
            raise self.error(key, f"must be one of {', '.join(choices)}; got {value!r}")
        return value

    def file_name(self, key: str, default: Any = REQUIRED) -> str:
        """A file name: a string that is not empty (the caller resolves it)."""
        value = self.string(key, default)
        if isinstance(value, str) and not value.strip():
            raise self.error(key, f"is an empty file name ({value!r}); give the path of the file "
                                  "(relative to this file's folder, absolute, or PACKAGE:PATH)")
        return value

    def boolean(self, key: str, default: Any = REQUIRED) -> bool:
        """``true`` or ``false``."""
        value, given = self._value(key, default)
        if given and not isinstance(value, bool):
            raise self.error(key, f"must be true or false, got {value!r}")
        return value

    def numbers(self, key: str, default: Any = REQUIRED, *,
                length: int | None = None) -> tuple[float, ...]:
        """A list of finite numbers (a single number counts as a list of one unless ``length``)."""
        value, given = self._value(key, default)
        if not given:
            return value
        if isinstance(value, (int, float)) and not isinstance(value, bool) and length is None:
            value = [value]
        if not isinstance(value, list) or not all(
            isinstance(x, (int, float)) and not isinstance(x, bool) for x in value
        ):
            raise self.error(key, f"must be a list of numbers, got {value!r}")
        if not all(math.isfinite(_float(x)) for x in value):
            raise self.error(key, f"must hold finite numbers, got {value!r}")
        if length is not None and len(value) != length:
            raise self.error(key, f"must have {length} numbers, got {len(value)}")
        return tuple(float(x) for x in value)

    def strings(self, key: str, default: Any = REQUIRED) -> tuple[str, ...]:
        """A list of strings."""
        value, given = self._value(key, default)
        if not given:
            return tuple(value)
        if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
            raise self.error(key, f"must be a list of strings, got {value!r}")
        return tuple(value)

    def table(self, key: str) -> TableReader:
        """A sub-table (an empty one when the key is absent)."""
        value, _ = self._value(key, {})
        return TableReader(value, self.name(key), self.file)

    def tables(self, key: str) -> list[TableReader]:
        """An array of tables (``[[key]]``)."""
        value, _ = self._value(key, [])
        if not isinstance(value, list):
            raise self.error(key, "must be an array of tables ([[...]])")
        return [TableReader(item, f"{self.name(key)}[{i}]", self.file) for i, item in enumerate(value)]

    def done(self) -> None:
        """Refuse any key no getter asked for."""
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            valid = ", ".join(sorted(self.used)) or "(none)"
            raise self.error(unknown[0], f"unknown key; valid keys here: {valid}")

    def dataclass(self, key: str, cls: type) -> Any:
        """A frozen parameter dataclass from the sub-table ``key``: one TOML key per field.

        Lists of numbers become tuples (lists of lists, tuples of tuples); the dataclass checks
        its own ranges, and its errors come back as :class:`InvalidScenario` naming the table.
        """
        sub = self.table(key)
        fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
        values: dict[str, Any] = {}
        for name, value in sub.data.items():
            if name not in fields:
                raise sub.error(name, f"unknown key; valid keys: {', '.join(fields)}")
            if isinstance(value, list):
                value = _number_lists(sub, name, value)
            elif isinstance(value, dict):
                raise sub.error(name, f"must be a number, a string or a list, got a table {value!r}")
            elif isinstance(value, int) and not isinstance(value, bool) and fields[name].type not in (
                    "int", int):
                value = _number(sub, name, value)
            values[name] = value
            sub.used.add(name)
        try:
            return cls(**values)
        except (FxtrbfError, TypeError, ValueError) as error:
            raise InvalidScenario(f"{self.file}: {sub.where}: {error}") from error


def _number_lists(table: TableReader, key: str, value: list) -> tuple:
    """A list of numbers, or a table of rows of numbers, as tuples of floats."""
    try:
        array = real_array(key, value, fix="write a list of numbers, or a list of rows of as "
                                           "many numbers each")
    except InvalidParameter as error:
        raise table.error(key, f"must be a finite number or a list of them: {error}") from error
    if array.ndim > 2:
        raise table.error(key, f"must be a finite number or a list of them (or rows of them), got "
                               f"{array.ndim} levels of lists: {value!r}")
    return tuple(tuple(row) for row in array.tolist()) if array.ndim == 2 else tuple(array.tolist())


def _number(table: TableReader, key: str, x: Any) -> float:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(_float(x)):
        raise table.error(key, f"must be a finite number or a list of them, got {x!r}")
    return float(x)


def _float(x: int | float) -> float:
    """``float(x)``, or inf for an integer too large for a float (TOML integers are unbounded)."""
    try:
        return float(x)
    except OverflowError:
        return math.inf
