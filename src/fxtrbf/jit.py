"""The one switch between compiled and plain-Python equations.

Every equation of the control laws and the integrator is written once, as a small function of
floats and arrays decorated with :func:`jit`. By default :func:`jit` compiles it with numba
(``njit(cache=True)``: machine code cached on disk, so only the first process in a fresh
environment pays the compile time). Set the environment variable ``FXTRBF_DISABLE_JIT=1`` before
the first import of a controller to run the very same functions as plain Python instead: slow,
but every line can be stepped through in a debugger and every intermediate printed. The tests
run both and check they agree.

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


def jit(function: F) -> F:
    """Compile ``function`` with numba (``nopython``, cached), unless the switch is off."""
    if not ENABLED:
        return function
    from numba import njit

    return njit(cache=True)(function)  # type: ignore[return-value]


def warm_up() -> None:
    """Compile (or load from the cache) every kernel of fxtrbf on tiny inputs.

    Worth calling once before forking worker processes, so that each worker does not compile
    on its own. Without the compiler (``FXTRBF_DISABLE_JIT=1``) it only checks that the
    kernels run.
    """
    from . import integrator
    from .controllers import fxtsmc, saturation, smc

    fxtsmc.warm_up()
    smc.warm_up()
    saturation.warm_up()
    integrator.warm_up()
