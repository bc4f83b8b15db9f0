"""FxTSMC with an adaptive RBF network (FxTSMC-RBF), eq. (35), in two modes.

.. math::
    \\tau = -D\\left(K_1 E^{v_1}(s) + K_2 E^{v_2}(s) + K_3 \\frac{s}{\\|s\\|}\\right) - \\hat\\eta

* ``mode="paper"``: ``eta_hat = W^T phi(x)`` replaces all of eta (32), model-free, as printed.
  The network must learn gravity too, from W = 0. Its gains are torques (``scaling="none"``)
  or use the constant scale ``diag M_ii(q_0)`` (``"inertia"``, the default in this mode).
* ``mode="residual"``: ``eta_hat = eta_nominal + W^T phi(x)``; the network learns only what the
  nominal Pinocchio model gets wrong (what a URDF user wants).

The weights follow ``dW/dt = +F_W phi(x) s^T D`` (the sign the Lyapunov proof (56)-(60) needs;
see :mod:`fxtrbf.rbf`), advanced once per control period.
"""

from __future__ import annotations

from typing import Literal

import numpy as np

from ..errors import InvalidParameter
from ..model import RobotModel
from ..rbf import RBFNetwork, RBFParameters
from .fxtsmc import FixedTimeGains, FixedTimeSMC

Mode = Literal["residual", "paper"]


class FixedTimeSMCRBF(FixedTimeSMC):
    """FxTSMC-RBF (35).

    Args:
        model: Nominal model (used for eta in ``residual`` mode, and for limits and D).
        gains: Surface and reaching-law gains.
        rbf: Network layout and adaptation settings.
        mode: ``"residual"`` (default) or ``"paper"``.
        period: Control period [s]; the weights advance by this step at each call.
        saturate: Clip at the effort limits.
        fast: Use the compiled kernel (same results as the numpy path, to 1e-9).
    """

    kind = "fxtsmc_rbf"

    def __init__(
        self,
        model: RobotModel,
        gains: FixedTimeGains | None = None,
        rbf: RBFParameters | None = None,
        mode: Mode = "residual",
        period: float = 1e-3,
        *,
        saturate: bool = True,
        fast: bool = True,
    ) -> None:
        if mode not in ("residual", "paper"):
            raise InvalidParameter(f"mode must be 'residual' or 'paper', got {mode!r}")
        if mode == "paper":
            # model-free: the robust term cannot go through the model's M(q)
            gains = gains or FixedTimeGains(scaling="inertia")
            if gains.scaling == "mass_matrix":
                raise InvalidParameter(
                    "mode='paper' is model-free, so scaling='mass_matrix' (which applies the gains "
                    "through the model's M(q)) does not apply: use scaling='inertia' or 'none'"
                )
        super().__init__(model, gains, period, saturate=saturate, fast=fast)
        self.mode = mode
        self.network = RBFNetwork(
            rbf or RBFParameters(),
            model.lower_position_limit,
            model.upper_position_limit,
            model.velocity_limit,
        )
        self.uses_model = mode == "residual"
        self._phi = np.zeros(self.network.nodes)

    @property
    def estimate(self) -> np.ndarray:
        """The network output ``W^T phi(x)`` of the last tick [N m] (eta_hat, or its residual)."""
        return self._estimate.copy()

    @property
    def weights(self) -> np.ndarray:
        """The network weights W (J x n); a copy."""
        return self.network.weights.copy()

    def reset(self) -> None:
        """Weights back to zero, counters cleared."""
        super().reset()
        self.network.reset()
        self._estimate[:] = 0.0

    def get_state(self) -> dict[str, np.ndarray]:
        """``{"weights": W}``."""
        return {"weights": self.network.weights.copy()}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Restore the weights saved by :meth:`get_state`."""
        weights = np.asarray(state.get("weights"), dtype=float)
        expected = self.network.weights.shape
        if weights.shape != expected or not np.all(np.isfinite(weights)):
            raise InvalidParameter(
                f"weights must be a finite array of shape {expected} (nodes x joints), "
                f"got shape {weights.shape}"
            )
        self.network.weights[:] = weights

    def _equations(self, q, v, q_d, qd_d, qdd_d):
        """The readable numpy path of one tick, eqs. (19), (20), (25), (27)-(30), (35).

        Reads the network at the current weights, then advances them by one period.
        """
        e, e_dot = q - q_d, v - qd_d
        s, d = self.surface.evaluate(e, e_dot)
        phi = self.network.features(np.concatenate((e, e_dot, q_d, qd_d, qdd_d)))  # (30)
        estimate = self.network.output(phi)
        self._estimate[:] = estimate
        self.network.update(phi, s, self.scale, self.period)
        self.weight_norm = float(np.linalg.norm(self.network.weights))
        return s, qdd_d - d, self.reaching_law(s), estimate

    def _kernel_network(self) -> dict:
        return self.network.kernel_arguments()
