"""The search space of a gain-tuning study: which gains vary, over which range, on which scale.

Two kinds of tuned quantities:

- **Magnitudes** (``c1, c2, k1, k2, k3`` of FxTSMC, ``lam, kd, k`` of SMC, ``kp, kd`` of CTC,
  the RBF ``adaptation_gain``) are searched as a *factor* on the scenario's value (log-uniform,
  default ``[0.1, 10]``): a per-joint gain keeps its shape across joints, and the same range
  fits gains in N m (the paper's form) and accelerations alike.
- **Shapes** (exponents ``v1, v2, delta``, threshold ``mu``, ``boundary_layer`` [rad/s], RBF
  ``width`` and leakage ``sigma``) are searched as absolute values over their valid ranges.

A ``sliding_mode`` controller (a :class:`~fxtrbf.control.sliding.Composition`) has the ranges of its
parts (:data:`PART_RANGES`, by part type), named ``PART.GAIN``: ``surface.lam``,
``reaching.k1``, ``compensator.adaptation_gain``; the same two kinds apply (the parts'
magnitudes are factors, their exponents, guards and boundary layers absolute ranges inside the
part's own valid range, so that no sampled point violates a part's checks).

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

from ...control.sliding import Composition
from ...control.sliding.compensators import RBF
from ...control.sliding.rbf import DEFAULT_ADAPTATION_GAIN, RBFParameters
from ...errors import InvalidParameter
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

#: The parts of a composition, in the order of its gain names' prefixes.
ROLES = ("surface", "reaching", "compensator")
_LAYER = ("boundary_layer", 0.005, 5.0, True, False)  # [units of s], valid: >= 0
_GUARD = ("guard", 1e-3, 0.1, True, False)  # [rad], valid: > 0
_GAMMA = ("gamma", 0.1, 0.95, False, False)  # valid: (0, 1)


def _factors(*names: str) -> tuple[tuple[str, float, float, bool, bool], ...]:
    return tuple((name, 0.1, 10.0, True, True) for name in names)


#: Default ranges of a ``sliding_mode`` composition's parts: role -> part type -> (gain, low,
#: high, log, factor). Every absolute range lies inside the part's own valid range (its
#: docstring in :mod:`fxtrbf.control.sliding`); ``smoothing``, ``linear_fractional``, the RBF mode and
#: layout (``nodes``, scales, centres) and the ``scaling`` are choices, not searched.
PART_RANGES: dict[str, dict[str, tuple[tuple[str, float, float, bool, bool], ...]]] = {
    "surface": {
        "linear": _factors("lam"),
        "integral": _factors("lam"),
        "terminal": _factors("beta") + (_GAMMA, _GUARD),
        "nonsingular_terminal": _factors("beta") + (("rho", 1.05, 1.95, False, False),),
        "fast_terminal": _factors("alpha", "beta") + (_GAMMA, _GUARD),
        "fixed_time": _factors("c1", "c2") + (("mu", 0.01, 0.35, True, False),
                                              ("delta", 1.1, 3.0, False, False)),
    },
    "reaching": {
        "constant_rate": _factors("k") + (_LAYER,),
        "exponential": _factors("k", "kd") + (_LAYER,),
        "power_rate": _factors("k") + (("power", 0.1, 0.95, False, False), _LAYER),
        "fixed_time": _factors("k1", "k2", "k3") + (("v1", 1.05, 3.0, False, False),
                                                    ("v2", 0.1, 0.95, False, False), _LAYER),
        "super_twisting": _factors("k1", "k2") + (_LAYER,),
    },
    "compensator": {
        "none": (),
        "nominal": (),
        "rbf": (("width", 0.3, 5.0, True, False), ("adaptation_gain", 0.1, 4.0, True, True),
                ("sigma", 1e-4, 1.0, True, False)),
        "observer": _factors("gain"),
    },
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

        ``rbf.sigma`` (``compensator.sigma``) is searched only when the scenario's network has a
        leakage, ``rbf.width`` only without explicit widths. An automatic ``adaptation_gain``
        (None) is replaced by ``automatic_adaptation_gain``, the value the controller resolves
        on the nominal model at the study's period, so that the factor 1 reproduces the
        scenario's controller exactly. A composition's magnitude that is 0 in the scenario
        (``reaching.kd = 0``) is not searched: a factor on 0 stays 0.

        Raises:
            InvalidParameter: An unknown gain, or a change that leaves an invalid range.
        """
        if base.kind == "sliding_mode":
            base = _resolved_composition(base, automatic_adaptation_gain)
            defaults, refused = _composition_ranges(base)
        else:
            if base.kind not in DEFAULT_RANGES:
                raise InvalidParameter(f"{base.name}: controllers of kind {base.kind!r} have no "
                                       f"default search space; tunable kinds: "
                                       f"{', '.join([*DEFAULT_RANGES, 'sliding_mode'])}")
            defaults = {name: GainRange(name, low, high, log, factor)
                        for name, low, high, log, factor in DEFAULT_RANGES[base.kind]}
            refused = {}
            if base.kind == "fxtsmc_rbf" and base.rbf is None:  # a spec made in Python
                base = dataclasses.replace(base, rbf=RBFParameters())
            if base.rbf is not None and base.rbf.leakage == "none":
                defaults.pop("rbf.sigma", None)
                if base.kind == "fxtsmc_rbf":
                    refused["rbf.sigma"] = ("rbf.sigma is tuned only with a leakage: set "
                                            "rbf.leakage in the scenario's controller")
            if base.rbf is not None and base.rbf.widths is not None:  # explicit widths: no width
                defaults.pop("rbf.width", None)
        for name, change in (changes or {}).items():
            if name not in defaults:
                if name in refused:
                    raise InvalidParameter(refused[name])
                raise InvalidParameter(_unknown_gain(base, name, defaults))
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
            InvalidParameter: The gains' own checks (a composition: its parts' and rules')
                refuse the combination.
        """
        groups: dict[str, dict[str, Any]] = {}
        for r in self.ranges:
            value = r.fixed if r.fixed is not None else values[r.name]
            if r.factor:
                value = _scaled(self._base_value(r.name), value)
            group, _, key = r.name.rpartition(".")
            groups.setdefault(group, {})[key] = value
        spec = self.base
        if spec.kind == "sliding_mode":
            composition = spec.gains
            surface, reaching, compensator = (_replaced(getattr(composition, role),
                                                        groups.get(role, {})) for role in ROLES)
            return dataclasses.replace(spec, name=name or spec.name, gains=Composition(
                surface, reaching, compensator, scaling=composition.scaling))
        new_gains = dataclasses.replace(spec.gains, **groups.get("", {}))
        new_rbf = dataclasses.replace(spec.rbf, **groups.get("rbf", {})) if spec.rbf is not None \
            else None
        return dataclasses.replace(spec, name=name or spec.name, gains=new_gains, rbf=new_rbf)

    def _base_value(self, name: str) -> Any:
        if self.base.kind == "sliding_mode":
            role, _, key = name.partition(".")
            return _part_value(getattr(self.base.gains, role), key)
        if name.startswith("rbf."):
            value = getattr(self.base.rbf or RBFParameters(), name[4:])
            return DEFAULT_ADAPTATION_GAIN if value is None and name == "rbf.adaptation_gain" else value
        return getattr(self.base.gains, name)


def _resolved_composition(base: ControllerSpec, automatic: float | None) -> ControllerSpec:
    """``base`` with its composition made explicit and an automatic ``F_W`` resolved."""
    composition = base.gains if base.gains is not None else Composition()  # a spec made in Python
    if not isinstance(composition, Composition):
        raise InvalidParameter(f"{base.name} (sliding_mode) needs a fxtrbf.control.sliding.Composition as "
                               f"its gains, got {type(composition).__name__}")
    compensator = composition.compensator
    if isinstance(compensator, RBF) and compensator.params.adaptation_gain is None \
            and automatic is not None:
        params = dataclasses.replace(compensator.params, adaptation_gain=float(automatic))
        composition = dataclasses.replace(composition,
                                          compensator=dataclasses.replace(compensator, params=params))
    return dataclasses.replace(base, gains=composition)


def _composition_ranges(base: ControllerSpec) -> tuple[dict[str, GainRange], dict[str, str]]:
    """The default ranges of a composition's parts, and why the gains left out are."""
    defaults: dict[str, GainRange] = {}
    refused: dict[str, str] = {}
    for role in ROLES:
        part = getattr(base.gains, role)
        table = PART_RANGES[role]
        if part.name not in table:  # a part added to fxtrbf.control.sliding without its ranges here
            raise InvalidParameter(f"{base.name}: the {role} {part.name!r} has no default search "
                                   f"ranges; tunable {role} types: {', '.join(table)}")
        for key, low, high, log, factor in table[part.name]:
            name = f"{role}.{key}"
            value = _part_value(part, key)
            if isinstance(part, RBF) and key == "sigma" and part.params.leakage == "none":
                refused[name] = (f"{name} is tuned only with a leakage: set leakage = \"sigma\" or "
                                 f"\"e\" in the scenario's compensator table")
            elif isinstance(part, RBF) and key == "width" and part.params.widths is not None:
                refused[name] = (f"{name} is not tuned with explicit widths: remove widths from "
                                 "the scenario's compensator table to tune one width")
            elif factor and not np.any(np.asarray(value, dtype=float)):
                refused[name] = (f"{name} is 0 in the scenario's controller, and the search "
                                 f"scales it by a factor: give it a value > 0 to tune it")
            else:
                defaults[name] = GainRange(name, low, high, log, factor)
    return defaults, refused


def _unknown_gain(base: ControllerSpec, name: str, defaults: Mapping[str, GainRange]) -> str:
    """The message for a gain the space does not have: the valid names, and a likely fix."""
    kind = base.kind
    if kind == "sliding_mode":
        kind = f"sliding_mode: {base.gains.label}"
    message = (f"{base.name} ({kind}) has no tunable gain {name!r}; valid: "
               f"{', '.join(defaults) or '(none)'}")
    if base.kind == "sliding_mode":
        hints = []
        guesses = [n for n in defaults if n.partition(".")[2] == name.rpartition(".")[2]]
        if guesses:
            hints.append(f"did you mean {guesses[0]!r}?")
        if name.partition(".")[0] not in ROLES:
            hints.append("a composition's gains are named PART.GAIN with PART one of "
                         + ", ".join(ROLES))
        if hints:
            message += " (" + "; ".join(hints) + ")"
    return message


def _part_value(part: Any, key: str) -> Any:
    """A gain of a composition's part (an RBF compensator's: of its network's settings)."""
    if isinstance(part, RBF):
        value = getattr(part.params, key)
        return DEFAULT_ADAPTATION_GAIN if value is None and key == "adaptation_gain" else value
    return getattr(part, key)


def _replaced(part: Any, changes: Mapping[str, Any]) -> Any:
    """``part`` with ``changes`` (its own checks run again)."""
    if not changes:
        return part
    if isinstance(part, RBF):
        return dataclasses.replace(part, params=dataclasses.replace(part.params, **changes))
    return dataclasses.replace(part, **changes)


def _scaled(base: Any, factor: float) -> Any:
    """``factor`` times a gain that is one number or one per joint (a tuple)."""
    if isinstance(base, (tuple, list, np.ndarray)):
        return tuple(float(factor) * float(b) for b in base)
    return float(factor) * float(base)
