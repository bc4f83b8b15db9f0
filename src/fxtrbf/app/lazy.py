"""Package names imported on first use, so that importing a package stays cheap.

``fxtrbf campaign --help`` must not wait 1 s for scipy.stats, optuna and the executors that
only a run needs: a package's ``__init__`` declares its public names with the submodule that
defines each, and :func:`lazy_exports` gives the module ``__getattr__`` and ``__dir__`` that
import a submodule when one of its names is first used (PEP 562), as :mod:`fxtrbf` does.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any


def lazy_exports(package: str, exports: dict[str, str]) -> tuple[Callable[[str], Any],
                                                                 Callable[[], list[str]]]:
    """``(__getattr__, __dir__)`` for ``package``, whose ``exports`` map a name to its submodule.

    Args:
        package: The package's ``__name__``.
        exports: Public name -> relative module name (``".run"``, ``"..executors"``).
    """
    namespace = importlib.import_module(package).__dict__

    def __getattr__(name: str) -> Any:
        module = exports.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module, package), name)
        namespace[name] = value  # later lookups skip this function
        return value

    def __dir__() -> list[str]:
        return sorted(exports)

    return __getattr__, __dir__
