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

numba is imported by the first :func:`jit`, i.e. when a module of equations is imported, not by
``import fxtrbf``.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import TypeVar

F = TypeVar("F", bound=Callable)

#: Whether :func:`jit` compiles; read once from ``FXTRBF_DISABLE_JIT`` at import.
ENABLED: bool = os.environ.get("FXTRBF_DISABLE_JIT", "").strip().lower() in ("", "0", "false", "no")


#: The floating-point liberties :func:`jit` allows with ``reassociate=True``: reordering and
#: fused multiply-adds, never the assumption that values are finite (NaN checks stay valid).
REASSOCIATE = frozenset({"contract", "reassoc", "nsz", "arcp"})


def jit(function: F | None = None, *, inline: bool = False, reassociate: bool = False):
    """Compile ``function`` with numba (``nopython``, cached), unless the switch is off.

    ``@jit(inline=True)`` marks a helper that numba inlines into its callers' code before
    optimising, rather than calling it. ``@jit(reassociate=True)`` lets the compiler reorder
    sums and fuse multiply-adds (:data:`REASSOCIATE`): results then differ from the plain-Python
    run in the last bits, which the rigid-body algorithms accept (they are checked against
    Pinocchio to 1e-10 relative, not bit for bit).
    """
    if function is None:
        return lambda f: jit(f, inline=inline, reassociate=reassociate)
    if not ENABLED:
        return function
    from numba import njit

    options: dict = {"cache": True}
    if inline:
        options["inline"] = "always"
    if reassociate:
        options["fastmath"] = set(REASSOCIATE)
    return njit(**options)(function)  # type: ignore[return-value]
