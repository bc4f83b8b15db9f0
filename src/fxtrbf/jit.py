"""The one switch between compiled and plain-Python equations.

Every equation of the control laws and the integrator is written once, as a small function of
floats and arrays decorated with :func:`jit`. By default :func:`jit` compiles it with numba
(``njit(cache=True)``: machine code cached on disk, so only the first process in a fresh
environment pays the compile time). Set the environment variable ``FXTRBF_DISABLE_JIT=1`` before
the first import of a controller to run the very same functions as plain Python instead: slow,
but every line can be stepped through in a debugger and every intermediate printed. The tests
run both and check they agree. :func:`fxtrbf.sim.kernels.warm_up` compiles every kernel at once.

Compiled functions call each other freely (the tick of a controller composes the surface, the
reaching law and the network); with the switch off they are ordinary Python calls.

**No reference counting.** Every kernel works in arrays its caller allocated (the workspaces,
the records) and allocates none itself, so :func:`jit` compiles without numba's runtime
(``_nrt=False``). With it, each row view (``work[Q]``, ``out[S_OUT]``) and each array passed on
to a kernel that is not inlined cost a call and an atomic increment, and its decrement: 43 % of
the samples of a Section 5.1 tick under ``perf``; without them a tick takes 1.5-1.6x less
(2.23 to 1.47 us for FxTSMC-RBF, ``benchmarks/section51_ticks.py``). A kernel that allocates
fails to compile (numba has no ``np.empty`` and the like without its runtime), and so does one
that returns an array ("Only accept returning of array passed into the function as
argument"): give it an output argument.

numba is imported by the first :func:`jit`, i.e. when a module of equations is imported, not by
``import fxtrbf``.
"""

from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable)

#: Whether :func:`jit` compiles; read once from ``FXTRBF_DISABLE_JIT`` at import.
ENABLED: bool = os.environ.get("FXTRBF_DISABLE_JIT", "").strip().lower() in ("", "0", "false", "no")


def jit(function: F | None = None, *, inline: bool = False):
    """Compile ``function`` with numba (``nopython``, cached), unless the switch is off.

    ``@jit(inline=True)`` marks a helper that numba inlines into its callers' code before
    optimising, rather than calling it. Kernels compile without numba's reference-counting
    runtime (``_nrt=False``, see the module's docstring): they must not allocate.

    No kernel is compiled with ``fastmath``: with its reassociation, the code numba compiles in
    a process and the code it loads from its cache gave results that differ in the last bit (so
    a campaign's numbers depended on which worker had compiled), and it bought no speed here
    (``benchmarks/dynamics_kernels.py``).
    """
    if function is None:
        return lambda f: jit(f, inline=inline)
    if not ENABLED:
        return function
    from numba import njit

    options: dict = {"cache": True, "_nrt": False}  # no kernel allocates: no reference counts
    if inline:
        options["inline"] = "always"
    kernel = njit(**options)(function)
    _stamp_with_every_kernel_module(kernel)
    return kernel  # type: ignore[return-value]


def kernel_sources_digest() -> str:
    """A digest of the text of every module a compiled function can reach (all but ``app/``).

    numba keys a kernel's disk cache on the text of its own file only, yet a kernel inlines or
    calls kernels of other files (the closed loop the dynamics, the dynamics the planar
    algorithms) and compiles in the constants of others (the column numbers of
    :mod:`fxtrbf.robot.body_columns`): after an edit or an upgrade that left its own file
    alone it would load stale machine code. :func:`jit` adds this digest to every kernel's key.
    The application layer (``app/``) is left out: no kernel can import it
    (``tests/test_architecture.py``), and an edit there keeps the kernels cached.
    """
    global _DIGEST
    if _DIGEST is None:
        digest = hashlib.blake2b(digest_size=16)
        package = Path(__file__).parent
        for path in sorted(package.rglob("*.py")):
            relative = path.relative_to(package)
            if relative.parts[0] != "app":
                digest.update(str(relative).encode() + b"\0" + path.read_bytes() + b"\0")
        _DIGEST = digest.hexdigest()
    return _DIGEST


_DIGEST: str | None = None


def _stamp_with_every_kernel_module(kernel: Any) -> None:
    """Key ``kernel``'s disk cache on :func:`kernel_sources_digest` too (numba's own stamp kept)."""
    try:
        cache_file = kernel._cache._cache_file
        cache_file._source_stamp = (cache_file._source_stamp, kernel_sources_digest())
    except AttributeError:  # numba's internals moved: its own key only, as before
        pass


def cached(kernel: Any) -> bool:
    """Whether ``kernel`` (a :func:`jit` function) runs without compiling first.

    True when it was compiled in this process, when numba's disk cache holds machine code for
    its current source, or when the compiler is off; False on a fresh install, before any run
    compiled it. Where numba's cache cannot be read, True (the caller then compiles, as always).
    """
    if not ENABLED or getattr(kernel, "signatures", None):
        return True
    try:
        return bool(kernel._cache._cache_file._load_index())
    except Exception:  # noqa: BLE001 - numba's internals moved: behave as if cached
        return True


#: Set to ``0`` to never compile in the background (a compiled loop then waits for its kernels).
BACKGROUND_VARIABLE = "FXTRBF_BACKGROUND_COMPILE"
_background: subprocess.Popen | None = None


def compile_in_background() -> bool:
    """Compile every kernel in a separate, low-priority process, for the runs that come next.

    At most one such process per machine and cache folder at a time (a lock file beside the
    cache), none with ``FXTRBF_BACKGROUND_COMPILE=0``. It outlives this process: a first
    command that ends early still leaves a warm cache. Returns whether one was started.
    """
    global _background
    if not ENABLED or os.environ.get(BACKGROUND_VARIABLE, "1").strip() in ("0", "false", "no"):
        return False
    if _background is not None and _background.poll() is None:
        return False
    lock = _compile_lock()
    try:
        holder = int(lock.read_text().strip() or 0) if lock.exists() else 0
    except (OSError, ValueError):
        holder = 0
    if holder and _alive(holder):
        return False
    try:
        _background = subprocess.Popen(
            [sys.executable, "-m", "fxtrbf.sim.kernels", "--lock", str(lock)],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            start_new_session=True)
    except OSError:
        return False
    try:
        lock.write_text(str(_background.pid))
    except OSError:
        pass
    return True


def _compile_lock() -> Path:
    """The lock file of the background compile: per cache folder (NUMBA_CACHE_DIR or the package)."""
    where = os.environ.get("NUMBA_CACHE_DIR") or str(Path(__file__).resolve().parent)
    key = abs(hash(where)) % 10**12
    return Path(tempfile.gettempdir()) / f"fxtrbf-compile-{key}.lock"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except OSError:
        return False
    return True
