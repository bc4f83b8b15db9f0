"""FxTSMC with an adaptive RBF network (FxTSMC-RBF), eq. (35), in two modes.

.. math::
    \\tau = -D\\left(K_1 E^{v_1}(s) + K_2 E^{v_2}(s) + K_3 \\frac{s}{\\|s\\|}\\right) - \\hat\\eta

* ``mode="paper"``: ``eta_hat = W^T phi(x)`` replaces all of eta (32), model-free, as printed.
  The network must learn gravity too, from W = 0. Its gains are torques (``scaling="none"``)
  or use the constant apparent inertias ``D_i = 1/(M(q_0)^-1)_ii`` (``"inertia"``, the default
  in this mode).
* ``mode="residual"``: ``eta_hat = eta_nominal + W^T phi(x)``; the network learns only what the
  nominal Pinocchio model gets wrong (what a URDF user wants).

The weights follow ``dW/dt = +F_W phi(x) s^T D`` (the sign the Lyapunov proof (56)-(60) needs;
see :mod:`fxtrbf.control.sliding.rbf`), integrated over the real time between ticks (:mod:`.base`).
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Literal

import numpy as np

from ..errors import InvalidParameter
from ..robot.model import RobotModel
from .base import OperatingPoints, check_fingerprint
from .fxtsmc import FixedTimeGains, FixedTimeSMC
from .gains import check_gains_type
from .sliding.rbf import DEFAULT_ADAPTATION_GAIN, INVERSE_SCALE, N_MAP, OFFSET, RBFNetwork, RBFParameters

Mode = Literal["residual", "paper"]


class FixedTimeSMCRBF(FixedTimeSMC):
    """FxTSMC-RBF (35).

    Args:
        model: Nominal model (used for eta in ``residual`` mode, and for limits and D).
        gains: Surface and reaching-law gains.
        rbf: Network layout and adaptation settings.
        mode: ``"residual"`` (default) or ``"paper"``.
        period: Nominal control period [s].
        saturate: Clip at the effort limits.
        operating_points: Reference samples for the period check (:meth:`check_period`).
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
        operating_points: OperatingPoints | None = None,
    ) -> None:
        if mode not in ("residual", "paper"):
            raise InvalidParameter(f"mode must be 'residual' or 'paper', got {mode!r}")
        gains = check_gains_type(type(self).__name__, gains, FixedTimeGains) if gains is not None \
            else None
        if rbf is not None and not isinstance(rbf, RBFParameters):
            raise InvalidParameter(f"rbf must be RBFParameters (None: the defaults), got "
                                   f"{type(rbf).__name__}: {rbf!r}")
        if mode == "paper":
            # model-free: the robust term cannot go through the model's M(q)
            gains = gains or FixedTimeGains(scaling="inertia")
            if gains.scaling == "mass_matrix":
                raise InvalidParameter(
                    "mode='paper' is model-free, so scaling='mass_matrix' (which applies the gains "
                    "through the model's M(q)) does not apply: use scaling='inertia' or 'none'"
                )
        if rbf is not None and not isinstance(rbf, RBFParameters):
            raise InvalidParameter(f"rbf must be an RBFParameters, got {type(rbf).__name__}")
        super().__init__(model, gains, period, saturate=saturate)
        self.mode: Mode = mode
        self.network = RBFNetwork(
            rbf or RBFParameters(),
            model.lower_position_limit,
            model.upper_position_limit,
            model.velocity_limit,
        )
        self._phi = np.zeros(self.network.nodes)
        self.check_period(operating_points)

    def _check_adaptation(self, points: OperatingPoints, slope: np.ndarray) -> None:
        """Refuse an adaptation gain F_W too large for the sampled loop.

        Near s = 0 and with the features ``phi`` of the reference held, the sliding variable
        and the network's error ``w = W~^T phi`` obey ``s_dot = -A s + M^-1 w``,
        ``w_dot = -F_W ||phi||^2 D s`` (``A`` the linearised robust term, as in
        :meth:`check_period`). Sampled at period ``dt`` (zero-order hold, explicit Euler for the
        weights) this is ``x_(k+1) = T x_k`` with
        ``T = [[I - dt A, dt M^-1], [-dt F_W ||phi||^2 D, I]]``; it is unstable when the
        spectral radius of ``T`` exceeds 1 at an operating point. The message gives the largest
        F_W that passes (bisection). With ``rbf.adaptation_gain = None`` nothing is refused:
        the gain in use becomes :data:`~fxtrbf.control.sliding.rbf.DEFAULT_ADAPTATION_GAIN`, or half the
        largest that passes where twice the default does not.
        """
        automatic = self.network.params.adaptation_gain is None
        rate = 2.0 * DEFAULT_ADAPTATION_GAIN if automatic else self.network.adaptation_gain
        if self._adaptation_radius(points, slope, rate) <= 1.0:
            if automatic:
                self._use_adaptation_gain(DEFAULT_ADAPTATION_GAIN)
            return
        # bisection on a log scale over at most 25 of the points: 0.3 % of the limit is enough
        every = max(1, len(points[0]) // 25)
        few = (points[0][::every], points[1][::every], points[2][::every])
        low, high = rate * 1e-6, rate
        for _ in range(16):
            middle = math.sqrt(low * high)
            low, high = (middle, high) if self._adaptation_radius(few, slope, middle) <= 1.0 \
                else (low, middle)
        if automatic:  # half the limit: margin for what the linearisation does not see
            self._use_adaptation_gain(0.5 * low)
            return
        raise InvalidParameter(
            f"adaptation_gain F_W = {rate:g} is too large for a {self.period * 1e3:g} ms period "
            f"on {self.model.name}: the sampled loop of the sliding variable and the network "
            f"output is unstable along the reference; use adaptation_gain below {low:.3g}, a "
            "shorter period, or a wider boundary layer")

    def _use_adaptation_gain(self, gain: float) -> None:
        self.network.set_adaptation_gain(gain)
        self._arguments = None  # repacked with the new rate at the next tick

    @property
    def adaptation_gain(self) -> float:
        """``F_W`` in use (resolved by the period check when ``rbf.adaptation_gain`` is None)."""
        return self.network.adaptation_gain

    def _adaptation_radius(self, points: OperatingPoints, slope: np.ndarray, rate: float) -> float:
        """The largest spectral radius of the sampled (s, w) loop over the operating points."""
        n, dt, net = self.n, self.period, self.network
        zero = np.zeros(n)
        inverse_mass = np.linalg.inv(np.array([self.model.mass(q) for q in points[0]]))
        phi2 = np.array([float(phi @ phi) for phi in
                         (net.features(np.concatenate((zero, zero, q, qd, qdd)))
                          for q, qd, qdd in zip(*points))])
        a = np.broadcast_to(np.diag(slope), inverse_mass.shape) if self._robust_through_mass \
            else inverse_mass * slope  # M^-1 diag(slope)
        loop = np.zeros((len(phi2), 2 * n, 2 * n))
        loop[:, :n, :n] = np.eye(n) - dt * a
        loop[:, :n, n:] = dt * inverse_mass
        loop[:, n:, :n] = -dt * rate * phi2[:, None, None] * np.diag(self.scale)
        loop[:, n:, n:] = np.eye(n)
        if not np.all(np.isfinite(loop)):  # a gain so large the loop overflows: unstable
            return math.inf
        return float(np.max(np.abs(np.linalg.eigvals(loop))))

    @property
    def uses_model(self) -> bool:
        """Whether the nominal eta (26) enters the law: in ``residual`` mode only."""
        return self.mode == "residual"

    @property
    def label(self) -> str:
        """``fxtsmc_rbf (residual)`` or ``fxtsmc_rbf (paper)``."""
        return f"{self.kind} ({self.mode})"

    @property
    def estimate(self) -> np.ndarray:
        """The network output ``W^T phi(x)`` of the last tick [N m] (eta_hat, or its residual)."""
        return self._estimate.copy()

    @property
    def weights(self) -> np.ndarray:
        """The network weights W (J x n); a copy."""
        return self.network.weights.copy()

    def reset(self) -> None:
        """Weights back to zero, clock and counters cleared."""
        super().reset()
        self.network.reset()
        self._out[:] = 0.0
        self._phi[:] = 0.0

    def fingerprint(self) -> dict:
        """What learned weights belong to: the law, the robot's joints and the network layout.

        Weights saved from one controller fit another only if these agree (the gains may
        differ: they change how the weights evolve, not what they mean).
        """
        net = self.network
        layout = hashlib.sha256()
        for array in (net.centres, net.widths, net.offset, net.inverse_scale):
            layout.update(np.ascontiguousarray(array, dtype=float).tobytes())
        return {"kind": self.kind, "mode": self.mode, "robot": self.model.name,
                "joint_names": self.model.joint_names, "nodes": net.nodes,
                "normalise_inputs": net.params.normalise_inputs, "layout": layout.hexdigest()}

    def get_state(self) -> dict[str, np.ndarray]:
        """``{"weights": W, "fingerprint": <JSON of fingerprint()>}``."""
        return {"weights": self.network.weights.copy(),
                "fingerprint": np.array(json.dumps(self.fingerprint()))}

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Restore the weights saved by :meth:`get_state`; the clock restarts at the next tick.

        Raises:
            InvalidParameter: The state belongs to another law, mode, robot or network layout
                (named in the message), or its weights have the wrong shape or are not finite.
        """
        if not isinstance(state, dict):
            raise InvalidParameter(f"state must be the dict get_state() returns, got "
                                   f"{type(state).__name__}")
        check_fingerprint(state, self.fingerprint(),
                          "load it into a controller of the same mode, joints and RBF layout")
        expected = self.network.weights.shape
        try:
            weights = np.asarray(state.get("weights"), dtype=float)
        except (TypeError, ValueError, OverflowError) as error:
            raise InvalidParameter(f"weights must be a finite array of shape {expected} (nodes x "
                                   f"joints): {error}") from error
        if weights.shape != expected or not np.all(np.isfinite(weights)):
            raise InvalidParameter(
                f"weights must be a finite array of shape {expected} (nodes x joints), "
                f"got shape {weights.shape}"
            )
        self.network.weights[:] = weights
        self._last_time = None

    def _network(self):
        net = self.network
        network_map = np.zeros((N_MAP, 5 * self.n))
        network_map[OFFSET], network_map[INVERSE_SCALE] = net.offset, net.inverse_scale
        return (network_map, net.centres, net.inverse_two_b2, net.weights, self._phi, net.rate,
                net.leak_kind, net.params.sigma)

    def _state_arrays(self) -> list[np.ndarray]:
        return [self._out, self._phi, self.network.weights]
