"""Computed-torque control with a PD loop, on the nominal model.

.. math::
    \\tau = \\hat M(q)(\\ddot q_d - K_d \\dot e - K_p e)
           + \\hat C \\dot q + \\hat G + \\hat F_v \\dot q

The gains are accelerations already, so they transfer between robots without a scale.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParameter
from ..jit import jit
from ..robot.model import RobotModel
from .base import Controller, OperatingPoints
from .compiled import CTC, CompiledLaw, compiled_law
from .gains import Gain, check_gains_type, check_positive_gain, per_joint


@jit
def ctc_tick(q, v, q_d, qd_d, qdd_d, gains, out):  # pragma: no cover - compiled
    """One tick of computed-torque control, written into ``out``.

    ``gains`` rows: kp, kd, friction. ``out`` rows: ``s = e_dot + (kp/kd) e``; the reference
    acceleration ``qdd_d - kd e_dot - kp e``; ``friction * v``. The torque is then
    ``rnea(q, v, out[1]) + out[2]``.
    """
    for i in range(q.shape[0]):
        e = q[i] - q_d[i]
        e_dot = v[i] - qd_d[i]
        out[0, i] = e_dot + gains[0, i] / gains[1, i] * e
        out[1, i] = qdd_d[i] - gains[1, i] * e_dot - gains[0, i] * e
        out[2, i] = gains[2, i] * v[i]


def warm_up() -> None:
    """Compile (or load from the cache) :func:`ctc_tick`."""
    one = np.zeros(1)
    ctc_tick(one, one, one, one, one, np.ones((3, 1)), np.zeros((3, 1)))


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
            object.__setattr__(self, name, check_positive_gain(name, getattr(self, name)))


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
        operating_points: OperatingPoints | None = None,
    ) -> None:
        super().__init__(model, period, saturate=saturate)
        self.gains = g = check_gains_type(type(self).__name__, gains, CTCGains)
        self._kp = per_joint("kp", g.kp, model.n)
        self._kd = per_joint("kd", g.kd, model.n)
        self.check_period(operating_points)
        self._packed = np.vstack([self._kp, self._kd, model.friction])
        self._out = np.zeros((3, model.n))

    def check_period(self, operating_points: OperatingPoints | None = None) -> None:
        """Refuse a period too long for the PD poles (the same at every configuration)."""
        self._operating_points(operating_points)
        g = self.gains
        # e_ddot = -kd e_dot - kp e: its fastest pole, in units of the inertia-free loop
        rate = float(np.max(self._kd / 2 + np.sqrt(np.maximum(self._kd**2 / 4 - self._kp, 0.0))))
        self.fastest_rate = max(rate, float(np.sqrt(np.max(self._kp))))
        if self.period * self.fastest_rate > 2.0:
            raise InvalidParameter(
                f"control period {self.period * 1e3:g} ms is too long for kp={g.kp}, kd={g.kd}: "
                "a sampled PD loop needs period x (fastest pole) < 2; lower the gains or the period"
            )

    def _law(self, q, v, q_d, qd_d, qdd_d, elapsed):
        out = self._out
        ctc_tick(q, v, q_d, qd_d, qdd_d, self._packed, out)
        return self.model.unchecked.rigid_inverse_dynamics(q, v, out[1]) + out[2], out[0], 0.0

    def _state_arrays(self) -> list[np.ndarray]:
        return [self._out]

    def compiled_law(self) -> CompiledLaw | None:
        """:func:`ctc_tick` for the compiled closed loop (None for a subclass's own law)."""
        if type(self)._law is not ComputedTorque._law:
            return None
        return compiled_law(CTC, True, gains=self._packed, out=self._out)
