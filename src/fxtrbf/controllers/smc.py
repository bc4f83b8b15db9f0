"""Conventional sliding mode control: a linear surface with a boundary layer, on the nominal model.

.. math::
    s = \\dot e + \\Lambda e, \\qquad
    \\tau = \\hat M(\\ddot q_d - \\Lambda \\dot e) + \\hat C \\dot q + \\hat G + \\hat F_v \\dot q
            - D\\left(K_d s + K\\, \\mathrm{sat}(s / \\Phi)\\right)

(Slotine and Li, *Applied Nonlinear Control*, ch. 7), the textbook reference for comparisons.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParameter
from ..kernels import smc_tick
from ..model import RobotModel
from .base import (
    Controller,
    Gain,
    Scaling,
    check_positive_gain,
    check_scaling,
    gain_scale,
    per_joint,
)


@dataclass(frozen=True)
class SMCGains:
    """Gains of the conventional SMC.

    Attributes:
        lam: Surface slope Lambda [1/s], > 0.
        kd: Linear gain on s, >= 0 (an acceleration gain [1/s] unless ``scaling="none"``).
        k: Switching gain, > 0.
        boundary_layer: Boundary layer width Phi [rad/s], > 0.
        scaling: ``"mass_matrix"`` (default), ``"inertia"`` or ``"none"`` (gains in N m); see
            :mod:`fxtrbf.controllers.base`.
    """

    lam: Gain = 5.0
    kd: Gain = 20.0
    k: Gain = 2.0
    boundary_layer: float = 0.05
    scaling: Scaling = "mass_matrix"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.boundary_layer) and self.boundary_layer > 0):
            raise InvalidParameter(f"boundary_layer must be > 0, got {self.boundary_layer!r}")
        check_scaling(self.scaling)
        check_positive_gain("lam", self.lam)
        check_positive_gain("k", self.k)
        check_positive_gain("kd", self.kd, allow_zero=True)


class SlidingModeControl(Controller):
    """Conventional SMC with a boundary layer.

    ``fast=False`` runs the readable numpy statement of the law below instead of the compiled
    kernel; both give the same torques (tested to 1e-9).
    """

    kind = "smc"

    def __init__(
        self,
        model: RobotModel,
        gains: SMCGains | None = None,
        period: float = 1e-3,
        *,
        saturate: bool = True,
        fast: bool = True,
    ) -> None:
        super().__init__(model, period, saturate=saturate)
        self.gains = g = gains or SMCGains()
        self.fast = fast
        n = model.n
        self._lam = per_joint("lam", g.lam, n)
        self._through_mass = g.scaling == "mass_matrix"
        scale = np.ones(n) if self._through_mass else gain_scale(model, g.scaling)
        self._kd = scale * per_joint("kd", g.kd, n, allow_zero=True)
        self._k = scale * per_joint("k", g.k, n)
        self._check_period(self._kd + self._k / g.boundary_layer, g.scaling)
        self._packed = np.vstack([self._lam, self._kd, self._k, model.friction])
        self._out = np.zeros((3, n))

    def _torque(self, t, q, v, q_d, qd_d, qdd_d):
        if self.fast:  # the same arithmetic, compiled (fxtrbf.kernels.smc_tick)
            out = self._out
            smc_tick(q, v, q_d, qd_d, qdd_d, self._packed, self.gains.boundary_layer,
                     self._through_mass, out)
            self.sliding_variable = out[0]
            return self.model._rnea(q, v, out[1]) + out[2]
        e, e_dot = q - q_d, v - qd_d
        s = e_dot + self._lam * e
        self.sliding_variable = s
        saturated = np.clip(s / self.gains.boundary_layer, -1.0, 1.0)
        robust = self._kd * s + self._k * saturated
        a_ref = qdd_d - self._lam * e_dot
        if self._through_mass:
            return self.model._inverse_dynamics(q, v, a_ref - robust)
        return self.model._inverse_dynamics(q, v, a_ref) - robust
