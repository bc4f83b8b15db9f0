"""The search space of a gain-tuning study: which gains vary, over which range, on which scale.

Two kinds of tuned quantities:

- **Magnitudes** (``c1, c2, k1, k2, k3`` of FxTSMC, ``lam, kd, k`` of SMC, ``kp, kd`` of CTC,
  the RBF ``adaptation_gain``) are searched as a *factor* on the scenario's value (log-uniform,
  default ``[0.1, 10]``): a per-joint gain keeps its shape across joints, and the same range
  fits gains in N m (the paper's form) and accelerations alike.
- **Shapes** (exponents ``v1, v2, delta``, threshold ``mu``, ``boundary_layer`` [rad/s], RBF
  ``width`` and leakage ``sigma``) are searched as absolute values over their valid ranges.

A tuning file may change any range (``low``, ``high``, ``log``) or fix a gain (``fixed``).
:meth:`SearchSpace.controller` turns a trial's values into the controller spec it runs.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import InvalidParameter
from ...rbf import DEFAULT_ADAPTATION_GAIN, RBFParameters
from ..scenario import ControllerSpec


@dataclass(frozen=True)
class GainRange:
    """One searched quantity.

    Attributes:
        name: Gain name (``k1``, ``rbf.width``, ...).
        low: Smallest value (a factor for magnitudes), > 0 on a log scale.
        high: Largest value, > low.
        log: Search on a log scale.
        factor: The value multiplies the scenario's gain (magnitudes) rather than replacing it.
        fixed: A value that is not searched (None: searched).
    """

    name: str
    low: float
    high: float
    log: bool = True
    factor: bool = False
    fixed: float | None = None

    def __post_init__(self) -> None:
        if not (math.isfinite(self.low) and math.isfinite(self.high) and self.low < self.high):
            raise InvalidParameter(f"range of {self.name} needs finite low < high, got "
                                   f"[{self.low}, {self.high}]")
        if self.log and self.low <= 0:
            raise InvalidParameter(f"range of {self.name} is on a log scale: low must be > 0, got "
                                   f"{self.low} (or set log = false)")


# Default ranges by controller kind. (name, low, high, log, factor)
_FIXED_TIME = (
    ("c1", 0.1, 10.0, True, True), ("c2", 0.1, 10.0, True, True),
    ("k1", 0.1, 10.0, True, True), ("k2", 0.1, 10.0, True, True), ("k3", 0.1, 10.0, True, True),
    ("v1", 1.05, 3.0, False, False), ("v2", 0.1, 0.95, False, False),
    ("delta", 1.1, 3.0, False, False), ("mu", 0.01, 0.35, True, False),
    ("boundary_layer", 0.005, 5.0, True, False),
)
_NETWORK = (
    ("rbf.width", 0.3, 5.0, True, False), ("rbf.adaptation_gain", 0.1, 4.0, True, True),
    ("rbf.sigma", 1e-4, 1.0, True, False),
)
DEFAULT_RANGES: dict[str, tuple[tuple[str, float, float, bool, bool], ...]] = {
    "fxtsmc": _FIXED_TIME,
    "fxtsmc_rbf": _FIXED_TIME + _NETWORK,
    "smc": (("lam", 0.1, 10.0, True, True), ("kd", 0.1, 10.0, True, True),
            ("k", 0.1, 10.0, True, True), ("boundary_layer", 0.005, 5.0, True, False)),
    "ctc": (("kp", 0.1, 10.0, True, True), ("kd", 0.1, 10.0, True, True)),
}


@dataclass(frozen=True)
class SearchSpace:
    """The searched gains of one controller of a scenario.

    Attributes:
        base: The scenario's controller (its gains are the defaults and the factors' base).
        ranges: The quantities, searched or fixed.
    """

    base: ControllerSpec
    ranges: tuple[GainRange, ...]

    @classmethod
    def default(cls, base: ControllerSpec, changes: Mapping[str, Mapping[str, Any]] | None = None,
                *, automatic_adaptation_gain: float | None = None) -> SearchSpace:
        """The default space of ``base``'s kind, with ``changes`` (name -> low/high/log/fixed).

        ``rbf.sigma`` is searched only when the scenario's network has a leakage. An automatic
        ``adaptation_gain`` (None) is replaced by ``automatic_adaptation_gain``, the value the
        controller resolves on the nominal model at the study's period, so that the factor 1
        reproduces the scenario's controller exactly.

        Raises:
            InvalidParameter: An unknown gain, or a change that leaves an invalid range.
        """
        defaults = {name: GainRange(name, low, high, log, factor)
                    for name, low, high, log, factor in DEFAULT_RANGES[base.kind]}
        if base.kind == "fxtsmc_rbf" and base.rbf is None:  # a spec made in Python
            base = dataclasses.replace(base, rbf=RBFParameters())
        if base.rbf is not None and base.rbf.leakage == "none":
            defaults.pop("rbf.sigma", None)
        if base.rbf is not None and base.rbf.widths is not None:  # explicit widths: no width
            defaults.pop("rbf.width", None)
        for name, change in (changes or {}).items():
            if name not in defaults:
                if name == "rbf.sigma" and base.kind == "fxtsmc_rbf":
                    raise InvalidParameter("rbf.sigma is tuned only with a leakage: set rbf.leakage "
                                           "in the scenario's controller")
                raise InvalidParameter(f"{base.name} ({base.kind}) has no tunable gain {name!r}; "
                                       f"valid: {', '.join(defaults)}")
            unknown = set(change) - {"low", "high", "log", "fixed"}
            if unknown:
                raise InvalidParameter(f"space.{name}: unknown key {sorted(unknown)[0]!r}; valid: "
                                       "low, high, log, fixed")
            defaults[name] = dataclasses.replace(defaults[name], **dict(change))
        if base.rbf is not None and base.rbf.adaptation_gain is None \
                and automatic_adaptation_gain is not None:
            base = dataclasses.replace(base, rbf=dataclasses.replace(
                base.rbf, adaptation_gain=float(automatic_adaptation_gain)))
        space = cls(base, tuple(defaults.values()))
        space.controller({r.name: r.low for r in space.ranges})  # every bound builds: or fail now
        space.controller({r.name: r.high for r in space.ranges})
        return space

    @property
    def searched(self) -> tuple[GainRange, ...]:
        """The ranges that are searched (not fixed)."""
        return tuple(r for r in self.ranges if r.fixed is None)

    def defaults(self) -> dict[str, float]:
        """The trial values of the scenario's own gains (factor 1, its shapes).

        Kept even outside a range the file narrowed: trial 0 is the scenario's controller.
        """
        return {r.name: 1.0 if r.factor else float(self._base_value(r.name)) for r in self.searched}

    def controller(self, values: Mapping[str, float], name: str | None = None) -> ControllerSpec:
        """The controller spec of a trial (``values``: searched name -> value).

        Raises:
            InvalidParameter: The gains' own checks refuse the combination.
        """
        gains: dict[str, Any] = {}
        network: dict[str, Any] = {}
        for r in self.ranges:
            value = r.fixed if r.fixed is not None else values[r.name]
            if r.factor:
                value = _scaled(self._base_value(r.name), value)
            key = r.name.removeprefix("rbf.")
            (network if r.name.startswith("rbf.") else gains)[key] = value
        spec = self.base
        new_gains = dataclasses.replace(spec.gains, **gains)
        new_rbf = dataclasses.replace(spec.rbf, **network) if spec.rbf is not None else None
        return dataclasses.replace(spec, name=name or spec.name, gains=new_gains, rbf=new_rbf)

    def _base_value(self, name: str) -> Any:
        if name.startswith("rbf."):
            value = getattr(self.base.rbf or RBFParameters(), name[4:])
            return DEFAULT_ADAPTATION_GAIN if value is None and name == "rbf.adaptation_gain" else value
        return getattr(self.base.gains, name)


def _scaled(base: Any, factor: float) -> Any:
    """``factor`` times a gain that is one number or one per joint (a tuple)."""
    if isinstance(base, (tuple, list, np.ndarray)):
        return tuple(float(factor) * float(b) for b in base)
    return float(factor) * float(base)
