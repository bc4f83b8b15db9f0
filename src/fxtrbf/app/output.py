"""An output folder a command owns: checked before any work, written atomically, complete only last.

Every command that writes a folder (``reproduce``, ``run``, ``track``, ``campaign``, ``tune``)
goes through :class:`OutputFolder`:

- **Checked first.** The folder is created (or found empty) and a write is tried before the
  expensive work starts, so an unwritable ``--out`` fails in a second, not after the simulation.
- **Nothing escapes it.** :meth:`OutputFolder.path` refuses absolute names and ``..``.
- **Atomic files.** Each file is written under a temporary name in the same folder and renamed
  into place (:func:`fxtrbf.files.atomic_path`), so a kill leaves either the old file, the new
  one, or a hidden ``.NAME.partial.SUFFIX`` file that no reader takes for a result.
- **A ledger and a manifest.** ``.fxtrbf-output`` lists every file fxtrbf writes there, before
  writing it (it marks the folder as fxtrbf's); ``manifest.json`` (sizes and SHA-256 of every
  file) is written last, by :meth:`OutputFolder.finish`. A folder counts as complete only with
  a manifest that matches its files (:func:`check_complete`).
- **Replaced whole.** ``force`` removes fxtrbf's earlier files (manifest first) before writing, so
  old and new outputs never mix; a folder holding files fxtrbf did not write is never emptied.
  A folder holding only the ledger (a command stopped before it wrote anything) is taken over.
"""

from __future__ import annotations

import contextlib
import datetime
import hashlib
import json
import os
from collections.abc import Iterator
from pathlib import Path, PurePosixPath

from ..errors import IncompleteOutput, OutputExists, OutputNotWritable
from ..files import PARTIAL, atomic_path, is_partial
from ..sim.result import result_paths

#: The file written last: what makes a folder complete.
MANIFEST = "manifest.json"
#: The list of files fxtrbf wrote in the folder (first line: the command).
LEDGER = ".fxtrbf-output"


class OutputFolder:
    """The folder ``path`` for the output of ``command``.

    Args:
        path: The folder (created with its parents if missing).
        command: What writes it (``"reproduce"``, ``"campaign"``, ...), stored in the ledger.
        force: Replace an earlier fxtrbf output there as a whole.
        resume: Keep an earlier, unfinished output of the same command and add to it (campaigns).

    Raises:
        OutputExists: ``path`` is a file, holds an earlier output and neither ``force`` nor
            ``resume`` is given, or holds files fxtrbf did not write.
        OutputNotWritable: The folder cannot be created or written.
    """

    def __init__(self, path: str | Path, command: str, *, force: bool = False,
                 resume: bool = False) -> None:
        self.root = Path(path)
        self.command = command
        if self.root.exists() and not self.root.is_dir():
            raise OutputExists(f"--out {self.root} is a file; name a folder (it is created if missing)")
        try:
            self.root.mkdir(parents=True, exist_ok=True)
        except OSError as error:
            raise OutputNotWritable(f"cannot write to {self.root}: {error.strerror or error}; "
                                    "choose a folder you can write with --out") from error
        self._lock = _lock_folder(self.root)
        entries = _entries(self.root)
        if entries:
            self._take_over(entries, force=force, resume=resume)
        try:
            probe = self.root / f".write-test{PARTIAL}"
            probe.write_bytes(b"")
            probe.unlink()
            if not (self.root / LEDGER).exists():
                (self.root / LEDGER).write_text(f"# {command}\n")
        except OSError as error:
            raise OutputNotWritable(f"cannot write to {self.root}: {error.strerror or error}; "
                                    "choose a folder you can write with --out") from error

    def _take_over(self, entries: list[str], *, force: bool, resume: bool) -> None:
        ledger = _read_ledger(self.root)
        if ledger is None:
            raise OutputExists(
                f"{self.root} holds files fxtrbf did not write ({_some(entries)}); choose an empty "
                "or new folder with --out (fxtrbf never deletes files it did not write)")
        command, written = ledger
        if not written:  # a command stopped before it wrote anything: nothing to keep
            force = True
        if resume and command == self.command:
            (self.root / MANIFEST).unlink(missing_ok=True)
            return
        if not force:
            state = "complete" if (self.root / MANIFEST).exists() else "unfinished"
            hint = (" or --resume to go on with it"
                    if command == self.command and command in ("campaign", "tune") else "")
            raise OutputExists(
                f"{self.root} holds an earlier, {state} fxtrbf {command} output; choose another "
                f"--out, or pass --force to replace it whole{hint}")
        nested = {PurePosixPath(n).parent for n in written if PurePosixPath(n).name == LEDGER}
        foreign = [name for name in entries if name not in written and name != LEDGER
                   and not is_partial(name)
                   and not any(folder in PurePosixPath(name).parents for folder in nested)]
        if foreign:
            raise OutputExists(
                f"{self.root} holds files fxtrbf did not write ({_some(foreign)}); --force replaces "
                "only fxtrbf's own output: move those files or choose another --out")
        (self.root / MANIFEST).unlink(missing_ok=True)
        for name in sorted(entries, key=lambda n: -n.count("/")):
            target = self.root / name
            if target.is_file() or target.is_symlink():
                target.unlink()
        for folder in sorted({p for p in self.root.rglob("*") if p.is_dir()},
                             key=lambda p: -len(p.parts)):
            with contextlib.suppress(OSError):
                folder.rmdir()
        (self.root / LEDGER).write_text(f"# {self.command}\n")

    def path(self, name: str) -> Path:
        """``root / name`` for a relative name inside the folder (no absolute path, no ``..``)."""
        parts = PurePosixPath(name)
        if parts.is_absolute() or ".." in parts.parts or not parts.parts or "\\" in name:
            raise OutputExists(f"refusing to write {name!r}: outputs stay inside {self.root}")
        return self.root.joinpath(*parts.parts)

    @contextlib.contextmanager
    def atomic(self, name: str) -> Iterator[Path]:
        """A temporary path to write ``name`` to; renamed into place when the block ends cleanly.

        The name goes into the ledger first, so that a kill between the rename and the ledger
        cannot leave a file fxtrbf wrote but does not know (and would refuse to replace).
        """
        final = self.path(name)
        self.adopt(name)
        with atomic_path(final) as temporary:
            yield temporary

    def write_text(self, name: str, text: str) -> Path:
        """Write a text file atomically; returns its path."""
        with self.atomic(name) as temporary:
            temporary.write_text(text)
        return self.path(name)

    def write_bytes(self, name: str, data: bytes) -> Path:
        """Write a binary file (a PNG drawn elsewhere) atomically; returns its path."""
        with self.atomic(name) as temporary:
            temporary.write_bytes(data)
        return self.path(name)

    def save_figure(self, figure, name: str, dpi: int = 110) -> Path:
        """Save a matplotlib figure as the PNG ``name`` atomically and close it; returns its path."""
        import matplotlib.pyplot as plt

        with self.atomic(name) as temporary:
            figure.savefig(temporary, dpi=dpi, format="png")
        plt.close(figure)
        return self.path(name)

    def save_result(self, result, stem: str) -> Path:
        """Save a :class:`~fxtrbf.sim.result.Result` as ``stem.npz`` + ``stem.json``; returns the ``.npz``."""
        with self.atomic(f"{stem}.json") as meta, self.atomic(f"{stem}.npz") as npz:
            # Result.save names its pair after a stem and drops anything after a dot in it
            # (result_paths): stage it under a name without one, then move each file on.
            staged_npz, staged_meta = result_paths(npz.with_name(".partial-result"))
            try:
                result.save(staged_npz, overwrite=True)
                os.replace(staged_npz, npz)
                os.replace(staged_meta, meta)
            finally:
                staged_npz.unlink(missing_ok=True)
                staged_meta.unlink(missing_ok=True)
        return self.path(f"{stem}.npz")

    def adopt(self, name: str) -> None:
        """Record in the ledger a file written in place (a database that commits as it goes)."""
        _enter(self.root, name)

    def finish(self, **summary) -> Path:
        """Write ``manifest.json`` (every file with its size and SHA-256): the folder is complete."""
        _, written = _read_ledger(self.root) or ("", set())
        files = []
        for name in sorted(written - {MANIFEST}):
            target = self.root / name
            if target.is_file():
                files.append({"name": name, "size": target.stat().st_size, "sha256": _sha256(target)})
        from ..version import __version__

        document = {
            "format": "fxtrbf-output", "command": self.command, "fxtrbf": __version__,
            "finished": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
            **summary, "files": files,
        }
        written_manifest = self.write_text(MANIFEST, json.dumps(document, indent=2) + "\n")
        _unlock_folder(self._lock)
        return written_manifest


def claim(path: str | Path) -> None:
    """Enter ``path`` in the ledger of the fxtrbf output folder it lies in, if it lies in one.

    ``fxtrbf plot`` and ``fxtrbf play --html`` write beside a result, often into the folder of
    the command that saved it: the file is then fxtrbf's there, and a later ``--force`` removes
    it with the rest (it was drawn from the results it replaces) instead of refusing the folder
    as holding foreign files. The manifest, already written, does not list it.
    """
    target = Path(path).absolute()
    for root in target.parents:
        if _read_ledger(root) is not None:
            _enter(root, target.relative_to(root).as_posix())
            return


#: Folders this process holds locked (resolved path -> descriptor): a second command on one
#: of them in this process (a notebook cell run again) takes the lock over.
_HELD: dict[str, int] = {}


def _lock_folder(root: Path) -> str:
    """Lock the folder against other processes until :meth:`OutputFolder.finish` or exit.

    Raises:
        OutputExists: Another process holds it (two fxtrbf commands into one ``--out``).
    """
    key = str(root.resolve())
    if key in _HELD:
        return key
    try:
        import fcntl
    except ImportError:  # pragma: no cover - not POSIX: no lock
        return key
    handle = os.open(root, os.O_RDONLY)
    try:
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as error:
        os.close(handle)
        raise OutputExists(f"another fxtrbf command is writing {root} now; wait for it to end or "
                           "choose another --out") from error
    _HELD[key] = handle
    return key


def _unlock_folder(key: str) -> None:
    handle = _HELD.pop(key, None)
    if handle is not None:
        os.close(handle)  # closing the descriptor releases the lock


def _forget_locks_in_child() -> None:
    """In a process forked from this one (a local pool's worker): drop its copies of the locks.

    A forked child shares each lock through the descriptor it inherits: a worker left running
    by a killed driver would hold the folder locked, and ``--resume`` would be refused. Closing
    the child's copies (never unlocking, which would free the driver's lock) leaves the lock to
    the driver alone.
    """
    for handle in _HELD.values():
        try:
            os.close(handle)
        except OSError:  # pragma: no cover - already closed
            pass
    _HELD.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_locks_in_child)


def check_complete(path: str | Path) -> dict:
    """The manifest of a finished output folder, after checking every file's size and hash.

    Raises:
        IncompleteOutput: No manifest (the run did not finish), or a file is missing or changed.
    """
    root = Path(path)
    manifest = root / MANIFEST
    if not manifest.is_file():
        raise IncompleteOutput(f"{root} is not a finished fxtrbf output (no {MANIFEST}): its run "
                               "was interrupted or failed; run the command again with --force")
    try:
        document = json.loads(manifest.read_text())
        if document.get("format") != "fxtrbf-output":
            raise ValueError("its format is not fxtrbf-output")
        entries = [(PurePosixPath(e["name"]), e["size"], e["sha256"]) for e in document["files"]]
    except (ValueError, KeyError, TypeError, AttributeError, RecursionError) as error:
        raise IncompleteOutput(f"{manifest} is not an fxtrbf manifest ({error}); run the command "
                               "again with --force") from error
    for name, size, digest in entries:
        if name.is_absolute() or ".." in name.parts:
            raise IncompleteOutput(f"{manifest} lists {name}, outside its folder: not fxtrbf's")
        target = root.joinpath(*name.parts)
        if not target.is_file() or target.stat().st_size != size or _sha256(target) != digest:
            raise IncompleteOutput(f"{target} is missing or changed since {manifest} was written; "
                                   "run the command again with --force")
    return document


def _entries(root: Path) -> list[str]:
    """Every file below ``root``, as POSIX names relative to it ([] if it does not exist)."""
    if not root.is_dir():
        return []
    return sorted(p.relative_to(root).as_posix() for p in root.rglob("*") if not p.is_dir())


def _enter(root: Path, name: str) -> None:
    """Append ``name`` to the ledger of ``root`` unless it is there."""
    ledger = _read_ledger(root)
    if ledger is None or name not in ledger[1]:
        with open(root / LEDGER, "a") as file:
            file.write(name + "\n")


def _read_ledger(root: Path) -> tuple[str, set[str]] | None:
    try:
        lines = (root / LEDGER).read_text().splitlines()
    except (OSError, UnicodeDecodeError):
        return None
    if not lines or not lines[0].startswith("# "):
        return None
    return lines[0][2:], {line for line in lines[1:] if line}


def _sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as file:
        for block in iter(lambda: file.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def _some(names: list[str], count: int = 3) -> str:
    shown = ", ".join(names[:count])
    return shown + (f" and {len(names) - count} more" if len(names) > count else "")
