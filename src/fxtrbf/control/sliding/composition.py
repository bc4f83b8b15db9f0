"""A sliding-mode design as three parts and a gain scaling, with the rules that make it valid.

.. math::  \\tau = \\hat\\eta(q, \\dot q, \\ddot q_d - d) - S\\,r(s)

``s`` and ``d`` from the surface (:mod:`.surfaces`), ``r`` from the reaching law
(:mod:`.reaching_laws`), ``eta_hat`` from the compensator (:mod:`.compensators`), ``S`` from
the scaling (:mod:`fxtrbf.control.base`). A :class:`Composition` is what scenario files
and :func:`fxtrbf.build_controller` take for ``type = "sliding_mode"``;
:class:`fxtrbf.control.SlidingMode` runs it.

Rules (each refused with :class:`~fxtrbf.errors.InvalidParameter` naming the fix):

1. Super-twisting needs a surface with ``ds/de_dot = 1`` everywhere (relative degree one
   with a constant input gain): its integral term cancels a disturbance of ``s_dot`` only if
   the control enters ``s_dot`` with a gain that does not vanish. The nonsingular terminal
   surface (``g = (rho/beta)|e_dot|^(rho-1)``, 0 at ``e_dot = 0``) is refused with it.
2. A model-free compensator (``none``, ``rbf`` in ``paper`` mode) cannot use
   ``scaling="mass_matrix"``, which applies the robust term through the model's M(q); its
   default is ``"inertia"`` (the model's constant apparent inertias, as FxTSMC-RBF's paper mode).
3. The disturbance observer needs ``scaling="mass_matrix"``: it compares the measured motion
   with the commanded acceleration, which only that scaling makes known.
4. Each part checks its own ranges (terminal exponents in (0, 1) with a guard > 0, the
   nonsingular ratio in (1, 2), ``0 < mu < exp(-1)``, ...); the controller checks what needs
   the period (the sampled loop, the RBF adaptation gain, ``observer gain x period < 2``).
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, TypeVar

from ...errors import InvalidParameter
from ..gains import SCALINGS, Scaling, check_scaling
from .compensators import COMPENSATORS, Compensator, DisturbanceObserver
from .reaching_laws import REACHING_LAWS, ReachingLaw
from .surfaces import SURFACES, Surface

#: A part type: a surface, a reaching law or a compensator.
Part = TypeVar("Part", Surface, ReachingLaw, Compensator)


def _part(what: str, value: Part | str, base: type[Part], table: dict[str, type[Part]]) -> Part:
    """A part object from an object or a name (the part's default gains)."""
    if isinstance(value, base):
        return value
    if isinstance(value, str) and value in table:
        return table[value]()
    names = ", ".join(table)
    if isinstance(value, str):
        raise InvalidParameter(f"unknown {what} {value!r}; choose one of {names}")
    raise InvalidParameter(f"{what} must be one of {names} or a {base.__name__} object from "
                           f"fxtrbf.control.sliding, got {type(value).__name__}: {value!r}")


@dataclass(frozen=True, init=False)
class Composition:
    """A surface, a reaching law, a compensator and a gain scaling, checked together.

    Args:
        surface: A :class:`~fxtrbf.control.sliding.surfaces.Surface` or its name (default gains).
        reaching: A :class:`~fxtrbf.control.sliding.reaching_laws.ReachingLaw` or its name.
        compensator: A :class:`~fxtrbf.control.sliding.compensators.Compensator` or its name.
        scaling: ``"mass_matrix"``, ``"inertia"`` or ``"none"``; None (default):
            ``"mass_matrix"`` with a model, ``"inertia"`` without.

    A name is resolved to its part object and a None scaling to the default, so the attributes
    always hold the parts and the scaling in use.
    """

    surface: Surface
    reaching: ReachingLaw
    compensator: Compensator
    scaling: Scaling

    def __init__(self, surface: Surface | str = "fixed_time",
                 reaching: ReachingLaw | str = "fixed_time",
                 compensator: Compensator | str = "nominal",
                 scaling: Scaling | None = None) -> None:
        surface = _part("surface", surface, Surface, SURFACES)
        reaching = _part("reaching law", reaching, ReachingLaw, REACHING_LAWS)
        compensator = _part("compensator", compensator, Compensator, COMPENSATORS)
        if scaling is None:
            scaling = "mass_matrix" if compensator.uses_model else "inertia"
        if not isinstance(scaling, str) or scaling not in SCALINGS:
            check_scaling(scaling)  # raises with the valid names
        # Frozen: each attribute is set once, here, as a generated __init__ would.
        object.__setattr__(self, "surface", surface)
        object.__setattr__(self, "reaching", reaching)
        object.__setattr__(self, "compensator", compensator)
        object.__setattr__(self, "scaling", scaling)
        if reaching.needs_unit_input_gain and not surface.unit_input_gain:
            valid = ", ".join(name for name, cls in SURFACES.items() if cls.unit_input_gain)
            raise InvalidParameter(
                f"the {reaching.name} law needs a surface of relative degree one with "
                f"ds/de_dot = 1 everywhere, and the {surface.name} surface's input gain vanishes "
                f"at e_dot = 0: use one of {valid} with it, or the exponential, power_rate or "
                f"constant_rate law with the {surface.name} surface")
        if not compensator.uses_model and scaling == "mass_matrix":
            raise InvalidParameter(
                f"the {compensator.label} compensator is model-free, so scaling='mass_matrix' "
                "(which applies the gains through the model's M(q)) does not apply: use "
                "scaling='inertia' or 'none'")
        if isinstance(compensator, DisturbanceObserver) and scaling != "mass_matrix":
            raise InvalidParameter(
                f"the disturbance observer needs scaling='mass_matrix' (it compares the motion "
                f"with the commanded acceleration, known only when the robust term goes through "
                f"M(q)); got scaling={scaling!r}")

    @property
    def label(self) -> str:
        """``surface + reaching + compensator``, e.g. ``linear + super_twisting + nominal``."""
        return f"{self.surface.name} + {self.reaching.name} + {self.compensator.label}"

    def to_dict(self) -> dict[str, Any]:
        """Each part as ``{"type": name, gains...}``, and the scaling (JSON-ready)."""
        def part(obj: Any) -> dict[str, Any]:
            out: dict[str, Any] = {"type": obj.name}
            for f in fields(obj):
                value = getattr(obj, f.name)
                if hasattr(value, "__dataclass_fields__"):
                    value = {g.name: getattr(value, g.name) for g in fields(value)}
                out[f.name] = list(value) if isinstance(value, tuple) else value
            return out
        return {"surface": part(self.surface), "reaching": part(self.reaching),
                "compensator": part(self.compensator), "scaling": self.scaling}
