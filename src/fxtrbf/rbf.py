"""The radial basis function network, eqs. (27)-(34), with the weight update sign corrected.

The input is ``x = [e, e_dot, q_d, qd_d, qdd_d]`` (30), of dimension ``5n``. Each of the ``J``
hidden nodes is a Gaussian (27)

.. math::  \\phi_j(x) = \\exp\\left(-\\frac{\\|z - c_j\\|^2}{2 b_j^2}\\right),
           \\qquad z = (x - x_0) / x_s,

where ``z`` is the input normalised by an offset ``x_0`` and a scale ``x_s`` per component (the
paper uses raw inputs, i.e. ``x_0 = 0``, ``x_s = 1``; normalising lets one layout serve arms of
any size). The output is ``W^T phi(x)`` (28), one value per joint.

The weight update follows the Lyapunov argument (56)-(60): the term
``tr(W~^T F_W^-1 dW~/dt)`` cancels ``s^T W~^T phi`` only if

.. math::  \\dot{\\hat W} = +F_W\\, \\phi(x)\\, s^T D \\; - \\text{leakage},

where ``D`` is the controller's diagonal gain scale (identity in the paper's form). The printed
(34) has the opposite sign, and with it the closed loop diverges (``sign="printed"`` reproduces
that, for the record).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from .errors import InvalidParameter

Leakage = Literal["none", "sigma", "e"]


@dataclass(frozen=True)
class RBFParameters:
    """Layout and learning settings of the network.

    Attributes:
        nodes: Number of hidden nodes ``J`` (default layout: centres spread evenly on the
            diagonal of the normalised input cube ``[-1, 1]^(5n)``).
        width: Width ``b`` of every node in normalised units per input component; the node
            width of (27) is ``b_j = width * sqrt(5n)``, so phi does not vanish as n grows.
        adaptation_gain: ``F_W`` (a scalar times identity) [see units in the docs], > 0.
        leakage: ``"none"``, ``"sigma"`` (``- sigma W``) or ``"e"`` (``- sigma ||s|| W``).
        sigma: Leakage rate [1/s] (``"sigma"``) or [s/rad] (``"e"``), >= 0.
        error_scale: Normalising scale of ``e`` [rad].
        error_rate_scale: Normalising scale of ``e_dot`` [rad/s].
        velocity_scale: Scale of ``qd_d`` [rad/s]; default: the smaller of 2 and the limits.
        acceleration_scale: Scale of ``qdd_d`` [rad/s^2].
        centres: Explicit centres ``c`` in normalised units, shape ``(J, 5n)``; overrides the
            default layout.
        widths: Explicit widths ``b_j`` (normalised units), shape ``(J,)``, > 0.
        sign: ``"lyapunov"`` (+, correct) or ``"printed"`` (-, eq. (34) as printed; diverges).
    """

    nodes: int = 7
    width: float = 1.0
    adaptation_gain: float = 2000.0
    leakage: Leakage = "none"
    sigma: float = 0.0
    error_scale: float = 0.1
    error_rate_scale: float = 1.0
    velocity_scale: float | None = None
    acceleration_scale: float = 5.0
    centres: tuple[tuple[float, ...], ...] | None = None
    widths: tuple[float, ...] | None = None
    sign: Literal["lyapunov", "printed"] = "lyapunov"

    def __post_init__(self) -> None:
        if not (isinstance(self.nodes, int) and self.nodes >= 1):
            raise InvalidParameter(f"RBF nodes must be an integer >= 1, got {self.nodes!r}")
        _positive("RBF width", self.width)
        _positive("RBF adaptation_gain (F_W)", self.adaptation_gain)
        for name in ("error_scale", "error_rate_scale", "acceleration_scale"):
            _positive(f"RBF {name}", getattr(self, name))
        if self.velocity_scale is not None:
            _positive("RBF velocity_scale", self.velocity_scale)
        if self.leakage not in ("none", "sigma", "e"):
            raise InvalidParameter(f"RBF leakage must be 'none', 'sigma' or 'e', got {self.leakage!r}")
        if not (math.isfinite(self.sigma) and self.sigma >= 0):
            raise InvalidParameter(f"RBF sigma must be >= 0, got {self.sigma!r}")
        if self.sign not in ("lyapunov", "printed"):
            raise InvalidParameter(f"RBF sign must be 'lyapunov' or 'printed', got {self.sign!r}")
        if self.widths is not None:
            widths = np.asarray(self.widths, dtype=float)
            if widths.ndim != 1 or np.any(~np.isfinite(widths)) or np.any(widths <= 0):
                raise InvalidParameter(f"RBF widths must be positive numbers, got {self.widths!r}")


class RBFNetwork:
    """A Gaussian RBF network for ``n`` joints, with its weights ``W`` (J x n).

    Args:
        params: Layout and learning settings.
        lower: Lower joint limits [rad], to centre the ``q_d`` inputs on the joint range.
        upper: Upper joint limits [rad].
        velocity_limit: Joint speed limits [rad/s], for the default ``qd_d`` scale.
    """

    def __init__(
        self,
        params: RBFParameters,
        lower: np.ndarray,
        upper: np.ndarray,
        velocity_limit: np.ndarray,
    ) -> None:
        n = len(lower)
        self.params = params
        self.n = n
        dim = 5 * n
        lower = np.maximum(np.asarray(lower, dtype=float), -math.pi)
        upper = np.minimum(np.asarray(upper, dtype=float), math.pi)
        velocity = params.velocity_scale or float(min(2.0, np.min(velocity_limit)))
        self.offset = np.concatenate([np.zeros(2 * n), 0.5 * (lower + upper), np.zeros(2 * n)])
        self.scale = np.concatenate(
            [
                np.full(n, params.error_scale),
                np.full(n, params.error_rate_scale),
                np.maximum(0.5 * (upper - lower), 1e-3),
                np.full(n, velocity),
                np.full(n, params.acceleration_scale),
            ]
        )
        if params.centres is not None:
            centres = np.asarray(params.centres, dtype=float)
            if centres.ndim != 2 or centres.shape[1] != dim:
                raise InvalidParameter(
                    f"RBF centres must have shape (nodes, 5n) = (J, {dim}) for {n} joints "
                    f"(x = [e, e_dot, q_d, qd_d, qdd_d]), got shape {centres.shape}"
                )
        else:
            line = np.linspace(-1.0, 1.0, params.nodes) if params.nodes > 1 else np.zeros(1)
            centres = np.repeat(line[:, None], dim, axis=1)
        if params.widths is not None:
            widths = np.asarray(params.widths, dtype=float)
            if widths.shape != (len(centres),):
                raise InvalidParameter(
                    f"RBF widths must have one entry per node ({len(centres)}), got {widths.shape}"
                )
        else:
            widths = np.full(len(centres), params.width * math.sqrt(dim))
        self.centres = centres
        self.widths = widths
        self._inv_two_b2 = 1.0 / (2.0 * widths**2)
        self._rate = params.adaptation_gain * (1.0 if params.sign == "lyapunov" else -1.0)
        self.weights = np.zeros((len(centres), n))

    @property
    def nodes(self) -> int:
        """Number of hidden nodes."""
        return len(self.centres)

    def reset(self) -> None:
        """Set the weights to zero (W(0) = 0)."""
        self.weights[:] = 0.0

    def features(self, x: np.ndarray) -> np.ndarray:
        """Hidden-layer outputs ``phi(x)`` (27), shape ``(J,)``; ``x`` is the raw input (30)."""
        z = (x - self.offset) / self.scale
        distance2 = np.sum((z - self.centres) ** 2, axis=1)
        return np.exp(-distance2 * self._inv_two_b2)

    def output(self, phi: np.ndarray) -> np.ndarray:
        """Network output ``W^T phi`` (28), one value per joint."""
        return self.weights.T @ phi

    def kernel_arguments(self) -> dict:
        """The network's arrays for :func:`fxtrbf.kernels.fixed_time_tick` (weights live)."""
        from .kernels import LEAK_E, LEAK_NONE, LEAK_SIGMA

        leak = {"none": LEAK_NONE, "sigma": LEAK_SIGMA, "e": LEAK_E}[self.params.leakage]
        return {"input_map": np.vstack([self.offset, 1.0 / self.scale]), "centres": self.centres,
                "inv_two_b2": self._inv_two_b2, "weights": self.weights, "rate": self._rate,
                "leak": leak, "sigma": self.params.sigma}

    def update(self, phi: np.ndarray, s: np.ndarray, scale: np.ndarray, dt: float) -> None:
        """Advance the weights by one control period (explicit Euler of the update law).

        Args:
            phi: Hidden-layer outputs at this tick.
            s: Sliding variable at this tick [rad/s].
            scale: The controller's gain scale D per joint (ones in the paper's form).
            dt: Control period [s].
        """
        p = self.params
        rate = self._rate * np.outer(phi, s * scale)
        if p.leakage == "sigma":
            rate -= p.sigma * self.weights
        elif p.leakage == "e":
            rate -= p.sigma * math.sqrt(float(s @ s)) * self.weights
        self.weights += dt * rate


def _positive(name: str, value: float) -> None:
    if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
        raise InvalidParameter(f"{name} must be a positive finite number, got {value!r}")
