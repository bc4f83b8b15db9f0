"""One bad (or valid) input, and how its outcome is classified.

A :class:`Case` is an input to one entry point of fxtrbf and what it must do: raise the library's
own exception of a given class (with a message matching a regex), or, for a valid input, be
accepted. :func:`outcome` runs a case in a fresh working folder and classifies what happened:

``clear``
    the expected fxtrbf exception, with a matching message (the target for bad input);
``other_error``
    an fxtrbf exception of another class, or whose message does not match;
``silent``
    no error at all for a bad input;
``traceback``
    any exception that is not fxtrbf's own (a raw ``ValueError``, ``OverflowError``, ...);
``accepted``
    a valid input, accepted;
``rejected``
    a valid input wrongly refused (any exception).

A fifth class, ``hang``, is given by the runner when a case passes its time limit.

Command-line cases (``argv``) run ``fxtrbf.app.cli.main(argv)`` inside the working folder and
are ``clear`` when the exit status is 2, nothing on stderr looks like a traceback, and stderr is
one line ``fxtrbf: error: ...`` (an error of fxtrbf's) or argparse's usage line followed by one
line ``fxtrbf SUBCOMMAND: error: ...`` (an option argparse refuses: ``usage=True``). Lines
``fxtrbf: warning: ...`` before the error are allowed when they say something about the input
(not numpy's "invalid value encountered", which means a NaN reached the arithmetic).
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

#: The outcome classes, in the order reports use.
OUTCOMES = ("clear", "other_error", "silent", "traceback", "hang", "accepted", "rejected")


@dataclass(frozen=True)
class Case:
    """One input to one entry point.

    Attributes:
        entry: The entry point group (``"urdf"``, ``"scenario"``, ``"cli"``, ...).
        name: A short readable name, unique within the entry point.
        call: Runs the input; receives a fresh, empty working folder (a :class:`Path`).
        raises: The fxtrbf exception class the input must raise; None for a valid input.
        match: A regex the message must match (``re.search``), naming the key or value.
        argv: For command-line cases: the arguments of ``fxtrbf`` (``call`` is then unused).
        usage: A command-line case refused by argparse (usage line, then its error line).
        known: A known failure in a file another engineer owns: why (the test is then a strict
            xfail, so that fixing it makes the test fail until the mark is removed).
    """

    entry: str
    name: str
    call: Callable[[Path], Any] | None
    raises: type[BaseException] | None
    match: str | None = None
    argv: tuple[str, ...] | None = None
    usage: bool = False
    known: str | None = None

    @property
    def id(self) -> str:
        """``entry/name``."""
        return f"{self.entry}/{self.name}"

    @property
    def valid(self) -> bool:
        """Whether the input is valid (must be accepted)."""
        return self.raises is None


def bad(entry: str, name: str, call: Callable[[Path], Any], raises: type[BaseException],
        match: str | None = None, *, known: str | None = None) -> Case:
    """A bad input that must raise ``raises`` (with a message matching ``match``)."""
    return Case(entry, name, call, raises, match, known=known)


def valid(entry: str, name: str, call: Callable[[Path], Any], *, known: str | None = None) -> Case:
    """A valid input that must be accepted."""
    return Case(entry, name, call, None, known=known)


def cli(name: str, argv: Sequence[str], match: str | None = None, *, usage: bool = False,
        ok: bool = False, prepare: Callable[[Path], Any] | None = None,
        known: str | None = None) -> Case:
    """A command line: refused with status 2 and one error line (or accepted, ``ok``).

    ``prepare`` writes what the command line needs into the working folder first.
    """
    from fxtrbf.errors import FxtrbfError

    return Case("cli", name, prepare, None if ok else FxtrbfError, match, argv=tuple(argv),
                usage=usage, known=known)


@dataclass(frozen=True)
class Outcome:
    """What a case did: its class (one of :data:`OUTCOMES`) and a one-line detail."""

    kind: str
    detail: str

    @property
    def passed(self) -> bool:
        """Whether the case did what it must (a clear error, or a valid input accepted)."""
        return self.kind in ("clear", "accepted")


def _line(text: str, width: int = 300) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= width else text[: width - 3] + "..."


def outcome(case: Case, workdir: Path) -> Outcome:
    """Run ``case`` in ``workdir`` (a fresh folder) and classify the result."""
    if case.argv is not None:
        return _cli_outcome(case, workdir)
    from fxtrbf.errors import FxtrbfError

    assert case.call is not None
    try:
        case.call(workdir)
    except FxtrbfError as error:
        message = f"{type(error).__name__}: {error}"
        if case.valid:
            return Outcome("rejected", _line(message))
        if not isinstance(error, case.raises):  # type: ignore[arg-type]
            return Outcome("other_error", _line(f"expected {case.raises.__name__}, got {message}"))
        if case.match is not None and not re.search(case.match, str(error)):
            return Outcome("other_error", _line(f"message does not match {case.match!r}: {message}"))
        return Outcome("clear", _line(message))
    except Exception as error:  # noqa: BLE001 - classifying every failure is the point
        where = traceback.extract_tb(error.__traceback__)[-1]
        message = (f"{type(error).__name__}: {error} "
                   f"(at {Path(where.filename).name}:{where.lineno})")
        return Outcome("rejected" if case.valid else "traceback", _line(message))
    if case.valid:
        return Outcome("accepted", "accepted")
    return Outcome("silent", f"no error (expected {case.raises.__name__})")  # type: ignore[union-attr]


@contextlib.contextmanager
def _inside(folder: Path):
    previous = os.getcwd()
    os.chdir(folder)
    try:
        yield
    finally:
        os.chdir(previous)


def _cli_outcome(case: Case, workdir: Path) -> Outcome:
    from fxtrbf.app.cli import main

    if case.call is not None:
        case.call(workdir)
    stdout, stderr = io.StringIO(), io.StringIO()
    escaped = None
    with _inside(workdir), contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        try:
            status = main(list(case.argv or ()))
        except SystemExit as exit_:
            status = exit_.code if isinstance(exit_.code, int) else 1
        except Exception as error:  # noqa: BLE001
            escaped, status = error, None
    err = stderr.getvalue()
    lines = [line for line in err.splitlines() if line.strip()]
    noise = [line for line in lines if "encountered in" in line]  # numpy's RuntimeWarnings
    if not noise:
        lines = [line for line in lines if not line.startswith("fxtrbf: warning: ")]
    if escaped is not None or "Traceback (most recent call last)" in err:
        what = f"{type(escaped).__name__}: {escaped}" if escaped is not None else lines[-1]
        return Outcome("rejected" if case.valid else "traceback", _line(f"raw exception {what}"))
    if case.valid:
        if status == 0:
            return Outcome("accepted", "status 0")
        return Outcome("rejected", _line(f"status {status}: {' / '.join(lines)}"))
    if status == 0:
        return Outcome("silent", _line(f"status 0 (stdout: {stdout.getvalue()[:120]})"))
    shown = " / ".join(lines)
    if status != 2:
        return Outcome("other_error", _line(f"status {status}, expected 2: {shown}"))
    if case.usage:
        well_formed = (len(lines) >= 2 and lines[0].startswith("usage: fxtrbf")
                       and re.match(r"fxtrbf( [\w-]+)?: error: ", lines[-1]) is not None)
    else:
        well_formed = len(lines) == 1 and re.match(r"fxtrbf( [\w-]+)?: error: ", lines[0]) is not None
    if not well_formed:
        return Outcome("other_error", _line(f"stderr is not one error line: {shown}"))
    if case.match is not None and not re.search(case.match, lines[-1]):
        return Outcome("other_error", _line(f"message does not match {case.match!r}: {lines[-1]}"))
    return Outcome("clear", _line(lines[-1]))
