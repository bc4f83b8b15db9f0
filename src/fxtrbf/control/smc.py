"""Conventional sliding mode control: a linear surface with a boundary layer, on the nominal model.

.. math::
    s = \\dot e + \\Lambda e, \\qquad
    \\tau = \\hat M(\\ddot q_d - \\Lambda \\dot e) + \\hat C \\dot q + \\hat G + \\hat F_v \\dot q
            - D\\left(K_d s + K\\, \\mathrm{sat}(s / \\Phi)\\right)

(Slotine and Li, *Applied Nonlinear Control*, ch. 7), the textbook reference for comparisons.
:class:`SlidingModeControl` is the preset of :class:`~fxtrbf.control.SlidingMode` with the
linear surface, the exponential reaching law ``kd s + k sat(s/Phi)`` and the nominal model,
built from one :class:`SMCGains` by :func:`composition`.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..robot.model import RobotModel
from .base import OperatingPoints
from .gains import (
    Gain,
    Scaling,
    check_gains_type,
    check_number,
    check_positive_gain,
    check_scaling,
)
from .sliding import reaching_laws, surfaces
from .sliding.composition import Composition
from .sliding_mode import Preset


@dataclass(frozen=True)
class SMCGains:
    """Gains of the conventional SMC.

    Attributes:
        lam: Surface slope Lambda [1/s], > 0.
        kd: Linear gain on s, >= 0 (an acceleration gain [1/s] unless ``scaling="none"``).
        k: Switching gain, > 0.
        boundary_layer: Boundary layer width Phi [rad/s], > 0.
        scaling: ``"mass_matrix"`` (default), ``"inertia"`` or ``"none"`` (gains in N m); see
            :mod:`fxtrbf.control.base`.
    """

    lam: Gain = 5.0
    kd: Gain = 20.0
    k: Gain = 2.0
    boundary_layer: float = 0.05
    scaling: Scaling = "mass_matrix"

    def __post_init__(self) -> None:
        object.__setattr__(self, "boundary_layer", check_number(
            "boundary_layer", self.boundary_layer, low=0.0, low_open=True, unit="rad/s"))
        check_scaling(self.scaling)
        object.__setattr__(self, "lam", check_positive_gain("lam", self.lam))
        object.__setattr__(self, "k", check_positive_gain("k", self.k))
        object.__setattr__(self, "kd", check_positive_gain("kd", self.kd, allow_zero=True))


def composition(gains: SMCGains | None = None) -> Composition:
    """The conventional SMC as a :class:`~fxtrbf.control.sliding.Composition`.

    Linear surface (``lam``) + exponential law (``kd s + k sat(s/Phi)``) + nominal model, with
    the gains' scaling (None: the default gains).
    """
    g = gains if gains is not None else SMCGains()
    return Composition(surfaces.Linear(g.lam),
                       reaching_laws.Exponential(g.k, g.kd, g.boundary_layer), "nominal",
                       g.scaling)


class SlidingModeControl(Preset):
    """Conventional SMC with a boundary layer: the preset :func:`composition` of SlidingMode.

    Args:
        model: Nominal model.
        gains: The SMC gains (None: the defaults).
        period: Nominal control period [s].
        saturate: Clip at the effort limits.
        operating_points: Reference samples for the period check (:meth:`check_period`).
    """

    kind = "smc"

    def __init__(
        self,
        model: RobotModel,
        gains: SMCGains | None = None,
        period: float = 1e-3,
        *,
        saturate: bool = True,
        operating_points: OperatingPoints | None = None,
    ) -> None:
        self._gains = check_gains_type(type(self).__name__, gains, SMCGains)
        self._setup(model, composition(self._gains), period, saturate=saturate,
                    operating_points=operating_points)
