"""The radial basis function network, eqs. (27)-(34), with the weight update sign corrected.

The input is ``x = [e, e_dot, q_d, qd_d, qdd_d]`` (30), of dimension ``5n``. Each of the ``J``
hidden nodes is a Gaussian (27)

.. math::  \\phi_j(x) = \\exp\\left(-\\frac{\\|z - c_j\\|^2}{2 b_j^2}\\right),
           \\qquad z = (x - x_0) / x_s,

where ``z`` is the input normalised by an offset ``x_0`` and a scale ``x_s`` per component
(``normalise_inputs=True``, the default: lets one layout serve arms of any size); the paper uses
raw inputs, ``x_0 = 0``, ``x_s = 1`` (``normalise_inputs=False``). The output is ``W^T phi(x)``
(28), one value per joint.

The weight update follows the Lyapunov argument (56)-(60): the term
``tr(W~^T F_W^-1 dW~/dt)`` cancels ``s^T W~^T phi`` only if

.. math::  \\dot{\\hat W} = +F_W\\, \\phi(x)\\, s^T D \\; - \\text{leakage},

where ``D`` is the controller's diagonal gain scale (identity in the paper's form). The printed
(34) has the opposite sign, and with it the closed loop diverges (``sign="printed"`` reproduces
that, for the record).

Each equation is one compiled function (:mod:`fxtrbf.jit`): :func:`network_input` (30),
:func:`features` (27), :func:`network_output` (28) and :func:`advance_weights` (the update, one
explicit Euler step over the elapsed time); :class:`RBFNetwork` holds the layout and the
weights and calls them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ...errors import InvalidParameter
from ...jit import jit
from ...validation import check_choice, check_number, real_array

Leakage = Literal["none", "sigma", "e"]
#: ``F_W`` when ``RBFParameters.adaptation_gain`` is None and the sampled loop allows twice it.
DEFAULT_ADAPTATION_GAIN = 400.0
#: Largest number of hidden nodes (a size cap): 10 000 nodes on a 7-joint arm are 350 000 centre
#: entries to evaluate every tick.
MAX_NODES = 10_000
#: Codes of the leakage kinds in the compiled update.
LEAKAGES: dict[str, int] = {"none": 0, "sigma": 1, "e": 2}


@dataclass(frozen=True)
class RBFParameters:
    """Layout and learning settings of the network.

    Attributes:
        nodes: Number of hidden nodes ``J`` (default layout: centres spread evenly on the
            diagonal of the normalised input cube ``[-1, 1]^(5n)``).
        width: Width ``b`` of every node in normalised units per input component; the node
            width of (27) is ``b_j = width * sqrt(5n)``, so phi does not vanish as n grows.
        adaptation_gain: ``F_W`` (a scalar times identity) [see units in the docs], > 0, or
            None (the default): :data:`DEFAULT_ADAPTATION_GAIN` (400), lowered to half the
            largest gain the sampled loop allows where that is less (docs/sensing.md).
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
        normalise_inputs: Normalise the input (30) per component by the joint ranges and the
            scales above (default); ``False`` feeds the raw input, as the paper does (the
            centres and widths are then in raw units: rad, rad/s, rad/s^2).
    """

    nodes: int = 7
    width: float = 1.0
    adaptation_gain: float | None = None
    leakage: Leakage = "none"
    sigma: float = 0.0
    error_scale: float = 0.1
    error_rate_scale: float = 1.0
    velocity_scale: float | None = None
    acceleration_scale: float = 5.0
    centres: tuple[tuple[float, ...], ...] | None = None
    widths: tuple[float, ...] | None = None
    sign: Literal["lyapunov", "printed"] = "lyapunov"
    normalise_inputs: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.normalise_inputs, bool):
            raise InvalidParameter(
                f"RBF normalise_inputs must be true or false, got {self.normalise_inputs!r}")
        if isinstance(self.nodes, bool) or not (isinstance(self.nodes, int)
                                                and 1 <= self.nodes <= MAX_NODES):
            raise InvalidParameter(
                f"RBF nodes must be an integer in [1, {MAX_NODES}], got {self.nodes!r} (each tick "
                "evaluates every node: at 1 kHz a few hundred is the practical limit)")
        optional = ("adaptation_gain", "velocity_scale")  # None: a default
        for name in ("width", "error_scale", "error_rate_scale", "acceleration_scale", *optional):
            value = getattr(self, name)
            if not (value is None and name in optional):  # kept as floats (2**64 included)
                object.__setattr__(self, name, check_number(f"RBF {name}", value, low=0.0,
                                                            low_open=True))
        check_choice("RBF leakage", self.leakage, LEAKAGES)
        object.__setattr__(self, "sigma", check_number("RBF sigma", self.sigma, low=0.0))
        check_choice("RBF sign", self.sign, ("lyapunov", "printed"),
                     meaning="the update sign: corrected, or eq. (34) as printed")
        if self.widths is not None:
            widths = real_array("RBF widths", self.widths, ndim=1, fix="give one positive width "
                                "per node")
            if np.any(widths <= 0):
                raise InvalidParameter(f"RBF widths must be positive numbers, got {self.widths!r}")
        if self.centres is not None:
            centres = real_array("RBF centres", self.centres, ndim=2, fix="give a (nodes x 5n) "
                                 "table, one row per node")
            if len(centres) > MAX_NODES:
                raise InvalidParameter(f"RBF centres must be a finite (nodes x 5n) table of at "
                                       f"most {MAX_NODES} rows, got {len(centres)} rows")


class RBFNetwork:
    """A Gaussian RBF network for ``n`` joints: its layout and its weights ``W`` (J x n).

    Args:
        params: Layout and learning settings.
        lower: Lower joint limits [rad], to centre the ``q_d`` inputs on the joint range.
        upper: Upper joint limits [rad].
        velocity_limit: Joint speed limits [rad/s], for the default ``qd_d`` scale.

    Attributes:
        offset: ``x_0`` of the input normalisation, ``(5n,)``.
        inverse_scale: ``1 / x_s``, ``(5n,)``.
        centres: Node centres in normalised units, ``(J, 5n)``.
        widths: Node widths ``b_j``, ``(J,)``.
        inverse_two_b2: ``1 / (2 b_j^2)``, ``(J,)``.
        rate: Signed adaptation gain: ``+F_W`` (``"lyapunov"``) or ``-F_W`` (``"printed"``).
        leak_kind: Code of the leakage (:data:`LEAKAGES`).
        weights: ``W``, ``(J, n)``, updated in place.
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
        if params.normalise_inputs:
            lower = np.maximum(np.asarray(lower, dtype=float), -math.pi)
            upper = np.minimum(np.asarray(upper, dtype=float), math.pi)
            velocity = params.velocity_scale or float(min(2.0, np.min(velocity_limit)))
            self.offset = np.concatenate([np.zeros(2 * n), 0.5 * (lower + upper), np.zeros(2 * n)])
            scale = np.concatenate([
                np.full(n, params.error_scale),
                np.full(n, params.error_rate_scale),
                np.maximum(0.5 * (upper - lower), 1e-3),
                np.full(n, velocity),
                np.full(n, params.acceleration_scale),
            ])
        else:
            self.offset, scale = np.zeros(dim), np.ones(dim)
        self.inverse_scale = 1.0 / scale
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
        self.centres = np.ascontiguousarray(centres)
        self.widths = widths
        self.inverse_two_b2 = 1.0 / (2.0 * widths**2)
        self.set_adaptation_gain(params.adaptation_gain or DEFAULT_ADAPTATION_GAIN)
        self.leak_kind = LEAKAGES[params.leakage]
        self.weights = np.zeros((len(centres), n))

    @property
    def nodes(self) -> int:
        """Number of hidden nodes."""
        return len(self.centres)

    @property
    def adaptation_gain(self) -> float:
        """``F_W`` in use [see units in the docs]."""
        return abs(self.rate)

    def set_adaptation_gain(self, gain: float) -> None:
        """Use ``F_W = gain`` (> 0), with the sign of ``params.sign``."""
        self.rate = float(gain) * (1.0 if self.params.sign == "lyapunov" else -1.0)

    def reset(self) -> None:
        """Set the weights to zero (W(0) = 0)."""
        self.weights[:] = 0.0

    def features(self, x: np.ndarray) -> np.ndarray:
        """Hidden-layer outputs ``phi(x)`` (27), shape ``(J,)``; ``x`` is the raw input (30)."""
        phi = np.empty(self.nodes)
        features(np.asarray(x, dtype=float), self.offset, self.inverse_scale, self.centres,
                 self.inverse_two_b2, phi)
        return phi

    def features_along(self, xs: np.ndarray) -> np.ndarray:
        """:meth:`features` (27) at each row of ``xs``, in one compiled call.

        Args:
            xs: Raw network inputs (30), one per row, ``(P, 5n)``: ``e`` [rad], ``e_dot``
                [rad/s], ``q_d`` [rad], ``qd_d`` [rad/s], ``qdd_d`` [rad/s^2].

        Returns:
            ``(P, J)``: the hidden-layer outputs of each input (bit for bit those of
            :meth:`features`).

        Raises:
            InvalidParameter: ``xs`` is not a ``(P, 5n)`` array of finite numbers.
        """
        xs = np.asarray(xs, dtype=float)
        width = len(self.offset)
        if xs.ndim != 2 or xs.shape[1] != width or not np.all(np.isfinite(xs)):
            raise InvalidParameter(f"the network's inputs must be finite rows of {width} numbers "
                                   f"(e, e_dot, q_d, qd_d, qdd_d), got shape {xs.shape}")
        out = np.empty((len(xs), self.nodes))
        features_along(np.ascontiguousarray(xs), self.offset, self.inverse_scale, self.centres,
                       self.inverse_two_b2, out)
        return out

    def output(self, phi: np.ndarray) -> np.ndarray:
        """Network output ``W^T phi`` (28), one value per joint [N m]."""
        out = np.empty(self.n)
        network_output(self.weights, np.asarray(phi, dtype=float), out)
        return out

    def update(self, phi: np.ndarray, s: np.ndarray, scale: np.ndarray, dt: float) -> None:
        """Advance the weights over ``dt`` seconds (:func:`advance_weights`).

        Args:
            phi: Hidden-layer outputs at the tick.
            s: Sliding variable at the tick [rad/s].
            scale: The controller's gain scale D per joint (ones in the paper's form).
            dt: Elapsed time [s].
        """
        s = np.asarray(s, dtype=float)
        leak = leak_rate(self.leak_kind, self.params.sigma, math.sqrt(float(s @ s)))
        advance_weights(self.weights, np.asarray(phi, dtype=float), s,
                        np.asarray(scale, dtype=float), self.rate, leak, float(dt))


@jit(inline=True)
def network_input(q, v, q_d, qd_d, qdd_d, x):  # pragma: no cover - compiled
    """The network input (30), ``x = [e, e_dot, q_d, qd_d, qdd_d]``, written into ``x`` (5n)."""
    n = q.shape[0]
    for i in range(n):
        x[i] = q[i] - q_d[i]
        x[n + i] = v[i] - qd_d[i]
        x[2 * n + i] = q_d[i]
        x[3 * n + i] = qd_d[i]
        x[4 * n + i] = qdd_d[i]


@jit(inline=True)
def features(x, offset, inverse_scale, centres, inverse_two_b2, phi):  # pragma: no cover
    """Gaussian features (27), ``phi_j = exp(-||z - c_j||^2 / (2 b_j^2))``, ``z = (x - x_0) / x_s``."""
    for j in range(centres.shape[0]):
        distance2 = 0.0
        for k in range(centres.shape[1]):
            z = (x[k] - offset[k]) * inverse_scale[k] - centres[j, k]
            distance2 += z * z
        phi[j] = math.exp(-distance2 * inverse_two_b2[j])


@jit
def features_along(xs, offset, inverse_scale, centres, inverse_two_b2,
                   out):  # pragma: no cover - compiled
    """:func:`features` (27) of each row of ``xs`` into the same row of ``out``."""
    for p in range(xs.shape[0]):
        features(xs[p], offset, inverse_scale, centres, inverse_two_b2, out[p])


@jit(inline=True)
def network_output(weights, phi, out):  # pragma: no cover - compiled
    """The output (28), ``W^T phi``, one entry per joint, written into ``out``."""
    for i in range(weights.shape[1]):
        total = 0.0
        for j in range(weights.shape[0]):
            total += weights[j, i] * phi[j]
        out[i] = total


@jit
def leak_rate(kind, sigma, s_norm):  # pragma: no cover - compiled
    """The leakage factor of the update: 0, ``sigma`` (sigma-modification) or ``sigma ||s||``."""
    if kind == 1:
        return sigma
    if kind == 2:
        return sigma * s_norm
    return 0.0


@jit(inline=True)
def advance_weights(weights, phi, s, d_scale, rate, leak, dt):  # pragma: no cover - compiled
    """One explicit Euler step of the corrected update (34): ``W += dt (rate phi (D s)^T - leak W)``.

    ``rate`` is ``+F_W`` (the sign the Lyapunov argument needs) or ``-F_W`` (as printed);
    ``d_scale`` is the controller's diagonal gain scale D; ``dt`` the elapsed time [s]. Returns
    the Frobenius norm of the new weights.
    """
    norm2 = 0.0
    for j in range(weights.shape[0]):
        for i in range(weights.shape[1]):
            weights[j, i] += dt * (rate * phi[j] * s[i] * d_scale[i] - leak * weights[j, i])
            norm2 += weights[j, i] * weights[j, i]
    return math.sqrt(norm2)


#: Rows of a network map ``(N_MAP, 5n)``: the input offset, 1/scale, the input (30) itself.
OFFSET, INVERSE_SCALE, INPUT, N_MAP = range(4)


@jit(inline=True)
def network_advance(weights, phi, s, d_scale, rate, leak_kind, sigma, elapsed):  # pragma: no cover
    """The update (34) of a tick; returns the Frobenius norm of the new weights.

    The weights advance over ``elapsed`` [s] with the ``phi`` and ``s`` of the previous tick
    (still in the arrays), the leakage at that ``||s||``; a network of no nodes gives 0.
    """
    if weights.shape[0] == 0:
        return 0.0
    norm2 = 0.0
    for i in range(s.shape[0]):
        norm2 += s[i] * s[i]
    leak = leak_rate(leak_kind, sigma, math.sqrt(norm2))
    return advance_weights(weights, phi, s, d_scale, rate, leak, elapsed)


@jit(inline=True)
def network_estimate(q, v, q_d, qd_d, qdd_d, network_map, centres, inverse_two_b2, weights, phi,
                     estimate):  # pragma: no cover - compiled
    """``W^T phi(x)`` (28) at this tick into ``estimate`` (zeros without nodes).

    ``phi`` (27) and the input row of ``network_map`` (30) are written on the way.
    """
    if centres.shape[0] == 0:
        for i in range(q.shape[0]):
            estimate[i] = 0.0
        return
    x = network_map[INPUT]
    network_input(q, v, q_d, qd_d, qdd_d, x)
    features(x, network_map[OFFSET], network_map[INVERSE_SCALE], centres, inverse_two_b2, phi)
    network_output(weights, phi, estimate)
