"""Fixed-time sliding mode control (FxTSMC), eqs. (19), (25)-(26): a preset of SlidingMode.

.. math::
    \\tau = -S\\left(K_1 E^{v_1}(s) + K_2 E^{v_2}(s) + K_3 \\frac{s}{\\|s\\|}\\right) - \\eta,
    \\qquad
    \\eta = M(C_1 H \\dot e + C_2 \\delta N \\dot e - \\ddot q_d) - C\\dot q - G - F_v \\dot q

with M, C, G, F_v from the nominal model and ``S`` the gain scale (:mod:`.base`). ``-eta`` is
one RNEA call: the nominal inverse dynamics at ``a_r = qdd_d - C1 H e_dot - C2 delta N e_dot``.
With the exact model the closed loop is ``M s_dot = -S(K1 E^v1 + K2 E^v2 + K3 s/||s||)`` (47).

:class:`FixedTimeSMC` is :class:`~fxtrbf.control.SlidingMode` with the fixed-time surface (19)
(:class:`~fxtrbf.control.sliding.surfaces.FixedTime`), the fixed-time reaching law (25)
(:class:`~fxtrbf.control.sliding.reaching_laws.FixedTime`) and the nominal model (26), all
built from one :class:`FixedTimeGains` by :func:`composition`; it runs the one compiled
sliding-mode tick (:func:`~fxtrbf.control.sliding_mode.sliding_mode_tick`).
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
from .sliding import compensators, reaching_laws, surfaces
from .sliding.composition import Composition
from .sliding.reaching import Smoothing, check_settings
from .sliding.surface import check_mu
from .sliding_mode import Preset


@dataclass(frozen=True)
class FixedTimeGains:
    """Gains of the surface (19) and the reaching law (25).

    Gains may be one number (every joint) or one per joint. With ``scaling="mass_matrix"`` (the
    default) k1, k2, k3 are accelerations applied through M(q); with ``"inertia"`` they are
    accelerations multiplied by the apparent inertias ``D_i = 1/(M(q_0)^-1)_ii``; with
    ``"none"`` they are torques [N m], the paper's form (see :mod:`fxtrbf.control.base`).

    Attributes:
        c1: Diagonal of C1 [1/s], > 0.
        c2: Diagonal of C2 [1/s], > 0.
        mu: Switching threshold of f (16), in (0, exp(-1)).
        delta: Exponent of E^delta in the surface, > 1.
        k1: Diagonal of K1, > 0.
        k2: Diagonal of K2, > 0.
        k3: Diagonal of K3, > 0 (must exceed the unmodelled torque, ``K3 > ||epsilon||``).
        v1: Exponent of E^v1, > 1.
        v2: Exponent of E^v2, in (0, 1).
        boundary_layer: Width ``phi`` of the boundary layer [rad/s], >= 0 (0: the law as
            printed). The default 1.0 is chosen for realistic sensing (velocity estimated from
            noisy encoders, docs/sensing.md); with clean velocities 0.05 tracks ~4x tighter.
        smoothing: ``"max"`` (``s/max(||s||, phi)``, default) or ``"add"``
            (``s/(||s|| + phi)``); see :mod:`fxtrbf.control.sliding.reaching`.
        linear_fractional: Make ``sig^v2(s_i)`` linear inside ``|s_i| < phi`` (default); with
            ``False`` only ``s/||s||`` is smoothed.
        scaling: ``"mass_matrix"``, ``"inertia"`` or ``"none"``.
    """

    c1: Gain = 5.0
    c2: Gain = 1.0
    mu: float = 0.1
    delta: float = 1.5
    k1: Gain = 20.0
    k2: Gain = 20.0
    k3: Gain = 2.0
    v1: float = 1.5
    v2: float = 0.5
    boundary_layer: float = 1.0
    smoothing: Smoothing = "max"
    linear_fractional: bool = True
    scaling: Scaling = "mass_matrix"

    def __post_init__(self) -> None:
        check_mu(self.mu)
        object.__setattr__(self, "delta", check_number("delta", self.delta, low=1.0,
                                                       low_open=True))
        check_settings(self.v1, self.v2, self.boundary_layer, self.smoothing,
                       self.linear_fractional)
        check_scaling(self.scaling)
        for name in ("c1", "c2", "k1", "k2", "k3"):
            object.__setattr__(self, name, check_positive_gain(name, getattr(self, name)))


def composition(gains: FixedTimeGains | None = None,
                compensator: compensators.Compensator | str = "nominal") -> Composition:
    """FxTSMC as a :class:`~fxtrbf.control.sliding.Composition` (None: the default gains).

    The fixed-time surface (19) with ``c1, c2, mu, delta``, the fixed-time law (25) with
    ``k1, k2, k3, v1, v2`` and its smoothing, ``compensator`` (the nominal model (26) by
    default; :mod:`.fxtsmc_rbf` passes its network), and the gains' scaling.
    """
    g = gains if gains is not None else FixedTimeGains()
    return Composition(
        surfaces.FixedTime(g.c1, g.c2, g.mu, g.delta),
        reaching_laws.FixedTime(g.k1, g.k2, g.k3, g.v1, g.v2, g.boundary_layer, g.smoothing,
                                g.linear_fractional),
        compensator, g.scaling)


class FixedTimeSMC(Preset):
    """FxTSMC, eqs. (19), (25), (26), with the nominal model's M, C, G and friction.

    The preset :func:`composition` of :class:`~fxtrbf.control.SlidingMode`: its ``gains`` are
    the :class:`FixedTimeGains` given, its parts (``surface``, ``reaching``, ``compensator``)
    those they build.

    Args:
        model: Nominal model.
        gains: Surface and reaching-law gains (None: the defaults).
        period: Nominal control period [s].
        saturate: Clip at the effort limits.
        operating_points: Reference samples for the period check (:meth:`check_period`).
    """

    kind = "fxtsmc"

    def __init__(
        self,
        model: RobotModel,
        gains: FixedTimeGains | None = None,
        period: float = 1e-3,
        *,
        saturate: bool = True,
        operating_points: OperatingPoints | None = None,
    ) -> None:
        self._gains = check_gains_type(type(self).__name__, gains,
                                                       FixedTimeGains)
        self._setup(model, composition(self._gains), period, saturate=saturate,
                    operating_points=operating_points)
