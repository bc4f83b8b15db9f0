"""Fixed-time sliding mode control (FxTSMC), eqs. (25)-(26).

.. math::
    \\tau = -D\\left(K_1 E^{v_1}(s) + K_2 E^{v_2}(s) + K_3 \\frac{s}{\\|s\\|}\\right) - \\eta,
    \\qquad
    \\eta = M(C_1 H \\dot e + C_2 \\delta N \\dot e - \\ddot q_d) - C\\dot q - G - F_v \\dot q

with M, C, G, F_v from the nominal model. ``-eta`` is one RNEA call: the nominal inverse dynamics
at ``a_r = qdd_d - C1 H e_dot - C2 delta N e_dot``. With the exact model the closed loop is
``M s_dot = -D(K1 E^v1 + K2 E^v2 + K3 s/||s||)`` (47).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import kernels
from ..errors import InvalidParameter
from ..model import RobotModel
from ..surface import FixedTimeSurface, check_mu
from .base import (
    Controller,
    Gain,
    Scaling,
    check_positive_gain,
    check_scaling,
    gain_scale,
    per_joint,
    unit_direction,
)


@dataclass(frozen=True)
class FixedTimeGains:
    """Gains of the surface (19) and the reaching law (25).

    Gains may be one number (every joint) or one per joint. With ``scaling="mass_matrix"`` (the
    default) k1, k2, k3 are accelerations applied through M(q); with ``"inertia"`` they are
    accelerations multiplied by ``M_ii(q_0)``; with ``"none"`` they are torques [N m], the
    paper's form (see :mod:`fxtrbf.controllers.base`).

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
        boundary_layer: Width of the boundary layer of ``s/||s||`` [rad/s], >= 0 (0: exact).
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
    boundary_layer: float = 0.05
    scaling: Scaling = "mass_matrix"

    def __post_init__(self) -> None:
        check_mu(self.mu)
        if not (isinstance(self.delta, (int, float)) and self.delta > 1):
            raise InvalidParameter(f"delta must be > 1, got {self.delta!r}")
        if not (isinstance(self.v1, (int, float)) and self.v1 > 1):
            raise InvalidParameter(f"v1 must be > 1, got {self.v1!r}")
        if not (isinstance(self.v2, (int, float)) and 0 < self.v2 < 1):
            raise InvalidParameter(f"v2 must lie in (0, 1), got {self.v2!r}")
        if not (math.isfinite(self.boundary_layer) and self.boundary_layer >= 0):
            raise InvalidParameter(f"boundary_layer must be >= 0, got {self.boundary_layer!r}")
        check_scaling(self.scaling)
        for name in ("c1", "c2", "k1", "k2", "k3"):
            check_positive_gain(name, getattr(self, name))


class FixedTimeSMC(Controller):
    """FxTSMC, eqs. (19), (25), (26), with the nominal model's M, C, G and friction.

    Args:
        model: Nominal model.
        gains: Surface and reaching-law gains.
        period: Control period [s].
        saturate: Clip at the effort limits.
        fast: Use the compiled kernel (:mod:`fxtrbf.kernels`) for the arithmetic of a tick; the
            numpy path (``fast=False``) states the same equations readably and gives the same
            torques to 1e-9.
    """

    kind = "fxtsmc"

    def __init__(
        self,
        model: RobotModel,
        gains: FixedTimeGains | None = None,
        period: float = 1e-3,
        *,
        saturate: bool = True,
        fast: bool = True,
    ) -> None:
        super().__init__(model, period, saturate=saturate)
        self.gains = gains or FixedTimeGains()
        g, n = self.gains, model.n
        self.surface = FixedTimeSurface(
            per_joint("c1", g.c1, n), per_joint("c2", g.c2, n), g.mu, g.delta
        )
        self.scale = gain_scale(model, g.scaling)
        #: Whether the robust term is an acceleration applied through M(q) (``mass_matrix``).
        self.robust_as_acceleration = g.scaling == "mass_matrix"
        torque_scale = np.ones(n) if self.robust_as_acceleration else self.scale
        self._k1 = torque_scale * per_joint("k1", g.k1, n)
        self._k2 = torque_scale * per_joint("k2", g.k2, n)
        self._k3 = torque_scale * per_joint("k3", g.k3, n)
        #: Whether the nominal model's eta (26) enters the law (False in the model-free mode).
        self.uses_model = True
        self.fast = fast
        self._out = np.zeros((kernels.N_OUT, n))  # the kernel's outputs; rows are views below
        self._s, self._a_ref, self._partial, self._estimate = self._out
        self._phi = np.zeros(0)  # RBF features (none without a network)
        self._arguments: tuple | None = None  # the kernel's arguments, built on first use
        phi = g.boundary_layer
        if phi > 0:
            self._check_period(self._k2 * phi ** (g.v2 - 1.0) + self._k3 / phi, g.scaling)

    def reaching_law(self, s: np.ndarray) -> np.ndarray:
        """``K1 E^v1(s) + K2 E^v2(s) + K3 s/||s||``, the robust part of (25), scaled gains.

        A torque [N m] (``scaling`` ``none``/``inertia``) or an acceleration [rad/s^2]
        (``mass_matrix``, applied through M(q) by the caller).

        With a boundary layer ``phi > 0`` the two terms of infinite slope at s = 0 are made
        linear near it, continuously: ``sig^v2(s_i) -> phi^(v2-1) s_i`` for ``|s_i| < phi`` and
        ``s/||s|| -> s/phi`` for ``||s|| < phi``. A 1 kHz loop then has no period-2 limit
        cycle (``|s| ~ (dt k2 / 2)^2`` with ``phi = 0``, the law as printed).
        """
        g = self.gains
        a = np.abs(s)
        sign = np.sign(s)
        phi = g.boundary_layer
        fractional = a**g.v2 * sign
        if phi > 0:
            fractional = np.where(a < phi, phi ** (g.v2 - 1.0) * s, fractional)
        return (
            self._k1 * a**g.v1 * sign
            + self._k2 * fractional
            + self._k3 * unit_direction(s, phi)
        )

    def _equations(self, q, v, q_d, qd_d, qdd_d):
        """The readable numpy path: ``(s, a_ref, robust, estimate)`` of one tick."""
        s, d = self.surface.evaluate(q - q_d, v - qd_d)
        return s, qdd_d - d, self.reaching_law(s), np.zeros(self.n)

    def _combine(self, q, v, a_ref, robust, estimate) -> np.ndarray:
        """The torque of (25)/(35) from the parts of a tick (the readable path)."""
        if self.robust_as_acceleration:
            # -eta - M r = nominal inverse dynamics at qdd_d - d - r: one RNEA call
            return self.model._inverse_dynamics(q, v, a_ref - robust) - estimate
        tau = -robust - estimate
        if self.uses_model:
            # -eta (26): the nominal inverse dynamics, friction included, at qdd_d - d
            tau += self.model._inverse_dynamics(q, v, a_ref)
        return tau

    def _kernel_network(self) -> dict:
        """Network arguments of the kernel: none for plain FxTSMC."""
        n = self.n
        return {"input_map": np.vstack([np.zeros(5 * n), np.ones(5 * n)]),
                "centres": np.zeros((0, 5 * n)), "inv_two_b2": np.ones(0),
                "weights": np.zeros((0, n)), "rate": 0.0, "leak": 0, "sigma": 0.0}

    def _kernel_arguments(self) -> tuple:
        """The packed arguments of :func:`fixed_time_tick` after the five state vectors."""
        g, sf, net = self.gains, self.surface, self._kernel_network()
        scalars = np.zeros(kernels.N_SCALARS)
        scalars[[kernels.MU, kernels.KA, kernels.KB, kernels.DELTA, kernels.V1, kernels.V2,
                 kernels.BOUNDARY_LAYER, kernels.ROBUST_AS_ACCELERATION, kernels.RATE,
                 kernels.DT, kernels.LEAK_KIND, kernels.SIGMA]] = [
            g.mu, sf.ka, sf.kb, g.delta, g.v1, g.v2, g.boundary_layer,
            float(self.robust_as_acceleration), net["rate"], self.period, net["leak"],
            net["sigma"]]
        friction = self.model.friction if self.uses_model else np.zeros(self.n)
        gains = np.vstack([sf.c1, sf.c2, self._k1, self._k2, self._k3, self.scale, friction])
        return (scalars, gains, net["input_map"], net["centres"], net["inv_two_b2"],
                net["weights"], self._out, self._phi)

    def _torque(self, t, q, v, q_d, qd_d, qdd_d):
        if self.fast:
            if self._arguments is None:
                self._arguments = self._kernel_arguments()
            self.weight_norm = kernels.fixed_time_tick(q, v, q_d, qd_d, qdd_d, *self._arguments)
            self.sliding_variable = self._s
            if self.uses_model:
                return self.model._rnea(q, v, self._a_ref) + self._partial
            return self._partial.copy()
        s, a_ref, robust, estimate = self._equations(q, v, q_d, qd_d, qdd_d)
        self.sliding_variable = s
        return self._combine(q, v, a_ref, robust, estimate)
