"""Computed-torque control with a PD loop, on the nominal model.

.. math::  \\tau = \\hat M(q)(\\ddot q_d - K_d \\dot e - K_p e) + \\hat C \\dot q + \\hat G + \\hat F_v \\dot q

The gains are accelerations already, so they transfer between robots without a scale.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..model import RobotModel
from .base import Controller, check_positive_gain, per_joint

Gain = float | tuple[float, ...]


@dataclass(frozen=True)
class CTCGains:
    """PD gains of computed-torque control.

    Attributes:
        kp: Stiffness [1/s^2], > 0.
        kd: Damping [1/s], > 0 (critical damping: ``kd = 2 sqrt(kp)``).
    """

    kp: Gain = 100.0
    kd: Gain = 20.0

    def __post_init__(self) -> None:
        for name in ("kp", "kd"):
            check_positive_gain(name, getattr(self, name))


class ComputedTorque(Controller):
    """Computed-torque PD control. Its ``sliding_variable`` is ``e_dot + (kp/kd) e``."""

    kind = "ctc"

    def __init__(
        self,
        model: RobotModel,
        gains: CTCGains | None = None,
        period: float = 1e-3,
        *,
        saturate: bool = True,
    ) -> None:
        super().__init__(model, period, saturate=saturate)
        self.gains = g = gains or CTCGains()
        self._kp = per_joint("kp", g.kp, model.n)
        self._kd = per_joint("kd", g.kd, model.n)

    def _torque(self, t, q, v, q_d, qd_d, qdd_d):
        e, e_dot = q - q_d, v - qd_d
        self.sliding_variable = e_dot + self._kp / self._kd * e
        return self.model._inverse_dynamics(q, v, qdd_d - self._kd * e_dot - self._kp * e)
