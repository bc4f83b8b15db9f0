"""Conventional sliding mode control: a linear surface with a boundary layer, on the nominal model.

.. math::
    s = \\dot e + \\Lambda e, \\qquad
    \\tau = \\hat M(\\ddot q_d - \\Lambda \\dot e) + \\hat C \\dot q + \\hat G + \\hat F_v \\dot q
            - D\\left(K_d s + K\\, \\mathrm{sat}(s / \\Phi)\\right)

(Slotine and Li, *Applied Nonlinear Control*, ch. 7), the textbook reference for comparisons.
:func:`smc_tick` is the law, compiled (:mod:`fxtrbf.jit`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParameter
from ..jit import jit
from ..robot.model import RobotModel
from .base import Controller, OperatingPoints
from .compiled import SMC, CompiledLaw, compiled_law
from .gains import Gain, Scaling, check_gains_type, check_positive_gain, check_scaling, gain_scale, per_joint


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
        if isinstance(self.boundary_layer, bool) or not (
                isinstance(self.boundary_layer, (int, float))
                and math.isfinite(self.boundary_layer) and self.boundary_layer > 0):
            raise InvalidParameter(f"boundary_layer must be > 0, got {self.boundary_layer!r}")
        check_scaling(self.scaling)
        object.__setattr__(self, "lam", check_positive_gain("lam", self.lam))
        object.__setattr__(self, "k", check_positive_gain("k", self.k))
        object.__setattr__(self, "kd", check_positive_gain("kd", self.kd, allow_zero=True))


@jit
def smc_tick(q, v, q_d, qd_d, qdd_d, gains, boundary_layer, through_mass, out):  # pragma: no cover
    """One tick of the conventional SMC, written into ``out``.

    ``gains`` rows: lam, kd, k (scaled), friction. ``out`` rows: ``s = e_dot + lam e``; the
    reference acceleration ``qdd_d - lam e_dot`` (minus the robust term
    ``kd s + k sat(s / Phi)`` when it goes through M(q)); ``friction * v`` (minus the robust
    term when it is a torque). The torque is then ``rnea(q, v, out[1]) + out[2]``.
    """
    for i in range(q.shape[0]):
        e = q[i] - q_d[i]
        e_dot = v[i] - qd_d[i]
        s = e_dot + gains[0, i] * e
        ratio = s / boundary_layer
        saturated = 1.0 if ratio > 1.0 else (-1.0 if ratio < -1.0 else ratio)
        robust = gains[1, i] * s + gains[2, i] * saturated
        out[0, i] = s
        a_ref = qdd_d[i] - gains[0, i] * e_dot
        friction = gains[3, i] * v[i]
        if through_mass:
            out[1, i] = a_ref - robust
            out[2, i] = friction
        else:
            out[1, i] = a_ref
            out[2, i] = friction - robust


def warm_up() -> None:
    """Compile (or load from the cache) :func:`smc_tick`."""
    one = np.zeros(1)
    smc_tick(one, one, one, one, one, np.ones((4, 1)), 0.05, True, np.zeros((3, 1)))


class SlidingModeControl(Controller):
    """Conventional SMC with a boundary layer (:func:`smc_tick`)."""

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
        super().__init__(model, period, saturate=saturate)
        self.gains = g = check_gains_type(type(self).__name__, gains, SMCGains)
        n = model.n
        lam = per_joint("lam", g.lam, n)
        self._through_mass = g.scaling == "mass_matrix"
        scale = np.ones(n) if self._through_mass else gain_scale(model, g.scaling)
        kd = scale * per_joint("kd", g.kd, n, allow_zero=True)
        k = scale * per_joint("k", g.k, n)
        self._slope = kd + k / g.boundary_layer
        self._robust_through_mass = self._through_mass
        self.check_period(operating_points)
        self._packed = np.vstack([lam, kd, k, model.friction])
        self._out = np.zeros((3, n))

    def _robust_slope(self) -> np.ndarray:
        """``kd + k / Phi`` per joint (scaled)."""
        return self._slope

    def _law(self, q, v, q_d, qd_d, qdd_d, elapsed):
        out = self._out
        smc_tick(q, v, q_d, qd_d, qdd_d, self._packed, float(self.gains.boundary_layer),
                 self._through_mass, out)
        return self.model.unchecked.rigid_inverse_dynamics(q, v, out[1]) + out[2], out[0], 0.0

    def _state_arrays(self) -> list[np.ndarray]:
        return [self._out]

    def compiled_law(self) -> CompiledLaw | None:
        """:func:`smc_tick` for the compiled closed loop (None for a subclass's own law)."""
        if type(self)._law is not SlidingModeControl._law:
            return None
        scalars = np.array([float(self.gains.boundary_layer), float(self._through_mass)])
        return compiled_law(SMC, True, gains=self._packed, out=self._out, scalars=scalars)
