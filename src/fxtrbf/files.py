"""Files written whole or not at all: a temporary name beside the file, then one rename.

A writer interrupted (Ctrl-C, a kill, an exception) leaves either the earlier file or nothing
under the final name, never a truncated file: it wrote to :func:`partial_path` and
:func:`os.replace` renamed that onto the final name in one step (atomic on POSIX within one
file system, which a name beside the target guarantees). The temporary file keeps the final
suffix, so writers that infer the format from it (matplotlib's ``savefig``, ``np.savez``) work
on it unchanged.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path, PurePath

#: The marker of a temporary name: ``.NAME.partial.SUFFIX``.
PARTIAL = ".partial"


def partial_path(path: str | Path) -> Path:
    """The temporary name ``path`` is written under: ``.STEM.partial.SUFFIX`` in its folder."""
    final = Path(path)
    return final.with_name(f".{final.stem}{PARTIAL}{final.suffix}")


def is_partial(name: str | PurePath) -> bool:
    """Whether ``name`` is a temporary file of an interrupted write (a hidden ``*partial*`` name)."""
    base = PurePath(name).name
    return base.startswith(".") and PARTIAL[1:] in base


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path to write ``path`` through.

    The block writes the file at the yielded path; when the block ends without an exception the
    file is renamed onto ``path`` (replacing an earlier one), otherwise it is removed and the
    exception (``KeyboardInterrupt`` included) goes on. The folder of ``path`` is created.

    Example::

        with atomic_path("figure.png") as temporary:
            figure.savefig(temporary)
    """
    final = Path(path)
    final.parent.mkdir(parents=True, exist_ok=True)
    temporary = partial_path(final)
    try:
        yield temporary
        os.replace(temporary, final)
    finally:
        temporary.unlink(missing_ok=True)
