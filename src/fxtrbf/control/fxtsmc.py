"""Fixed-time sliding mode control (FxTSMC), eqs. (25)-(26), and the tick it shares with FxTSMC-RBF.

.. math::
    \\tau = -S\\left(K_1 E^{v_1}(s) + K_2 E^{v_2}(s) + K_3 \\frac{s}{\\|s\\|}\\right) - \\eta,
    \\qquad
    \\eta = M(C_1 H \\dot e + C_2 \\delta N \\dot e - \\ddot q_d) - C\\dot q - G - F_v \\dot q

with M, C, G, F_v from the nominal model and ``S`` the gain scale (:mod:`.base`). ``-eta`` is
one RNEA call: the nominal inverse dynamics at ``a_r = qdd_d - C1 H e_dot - C2 delta N e_dot``.
With the exact model the closed loop is ``M s_dot = -S(K1 E^v1 + K2 E^v2 + K3 s/||s||)`` (47).

:func:`fixed_time_tick` composes the equations of :mod:`fxtrbf.control.sliding.surface`,
:mod:`fxtrbf.control.sliding.reaching` and :mod:`fxtrbf.control.sliding.rbf` for one tick; a
network of zero nodes is plain FxTSMC.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InvalidParameter
from ..jit import jit
from ..robot.model import RobotModel
from .base import Controller, OperatingPoints
from .compiled import FIXED_TIME, CompiledLaw
from .gains import Gain, Scaling, check_gains_type, check_positive_gain, check_scaling, gain_scale, per_joint
from .sliding.rbf import N_MAP, network_advance, network_estimate
from .sliding.reaching import Smoothing, check_settings, reaching_law, slope_at_zero, smoothing_code
from .sliding.surface import FixedTimeSurface, check_mu, surface_joint

#: Entries of the ``scalars`` argument of :func:`fixed_time_tick`.
(MU, KA, KB, DELTA, V1, V2, BOUNDARY_LAYER, SMOOTHING, LINEAR_FRACTIONAL, ROBUST_AS_ACCELERATION,
 RATE, LEAK_KIND, SIGMA, N_SCALARS) = range(14)
#: Rows of the ``gains`` argument (one column per joint).
C1, C2, K1, K2, K3, D_SCALE, FRICTION, N_GAINS = range(8)
#: Rows of the ``out`` argument (one column per joint).
S_OUT, A_REF_OUT, TORQUE_OUT, ESTIMATE_OUT, ROBUST_OUT, N_OUT = range(6)


@jit
def fixed_time_tick(
    q, v, q_d, qd_d, qdd_d, elapsed, scalars, gains, network_map, centres, inverse_two_b2,
    weights, phi, out,
):  # pragma: no cover - compiled; covered through the controllers' tests
    """One tick of FxTSMC(-RBF); writes ``out``, updates ``weights`` and ``phi`` in place.

    1. The weights advance over ``elapsed`` [s] by the corrected update (34), with the ``phi``
       and ``s`` of the previous tick (still in ``phi`` and ``out[S_OUT]``).
    2. The surface (19)-(20) per joint: ``s`` and ``a_ref = qdd_d - d`` (rows ``S_OUT``,
       ``A_REF_OUT``).
    3. The reaching law (25) with its boundary layer (row ``ROBUST_OUT``).
    4. The network input (30), features (27) and output ``W^T phi`` (28) (row ``ESTIMATE_OUT``).
    5. ``TORQUE_OUT = friction * v - robust - estimate``, or, with ``ROBUST_AS_ACCELERATION``,
       ``friction * v - estimate`` and ``a_ref -= robust`` (the robust term through M(q)).

    The torque is then ``rnea(q, v, a_ref) + out[TORQUE_OUT]`` with the model (-eta (26) is the
    rigid-body inverse dynamics plus friction), or ``out[TORQUE_OUT]`` without it (the caller
    passes zero friction). Returns the Frobenius norm of the weights used at this tick.
    """
    n = q.shape[0]
    s, a_ref, torque = out[S_OUT], out[A_REF_OUT], out[TORQUE_OUT]
    estimate, robust = out[ESTIMATE_OUT], out[ROBUST_OUT]
    d_scale, friction = gains[D_SCALE], gains[FRICTION]
    weight_norm = network_advance(weights, phi, s, d_scale, scalars[RATE], int(scalars[LEAK_KIND]),
                                  scalars[SIGMA], elapsed)

    mu, ka, kb, delta = scalars[MU], scalars[KA], scalars[KB], scalars[DELTA]
    for i in range(n):
        s[i], d = surface_joint(q[i] - q_d[i], v[i] - qd_d[i], gains[C1, i], gains[C2, i],
                                mu, ka, kb, delta)
        a_ref[i] = qdd_d[i] - d
    reaching_law(s, gains[K1], gains[K2], gains[K3], scalars[V1], scalars[V2],
                 scalars[BOUNDARY_LAYER], int(scalars[SMOOTHING]),
                 scalars[LINEAR_FRACTIONAL] != 0.0, robust)

    network_estimate(q, v, q_d, qd_d, qdd_d, network_map, centres, inverse_two_b2, weights, phi,
                     estimate)
    torque_terms(v, friction, robust, estimate, scalars[ROBUST_AS_ACCELERATION] != 0.0, a_ref,
                 torque)
    return weight_norm


@jit
def torque_terms(v, friction, robust, estimate, through_mass, a_ref, torque):  # pragma: no cover
    """The law's torque terms besides the model's: ``torque = F_v v - robust - estimate``.

    With ``through_mass`` the robust term is an acceleration instead: ``a_ref -= robust`` (it
    reaches the torque through the nominal ``rnea(q, v, a_ref)``, i.e. through M(q)) and
    ``torque = F_v v - estimate``.
    """
    for i in range(v.shape[0]):
        if through_mass:
            a_ref[i] -= robust[i]
            torque[i] = friction[i] * v[i] - estimate[i]
        else:
            torque[i] = friction[i] * v[i] - robust[i] - estimate[i]


def warm_up() -> None:
    """Compile (or load from the cache) :func:`fixed_time_tick` on tiny inputs."""
    one = np.zeros(1)
    scalars = np.zeros(N_SCALARS)
    scalars[[MU, DELTA, V1, V2]] = 0.1, 1.5, 1.5, 0.5
    for nodes in (0, 1):
        fixed_time_tick(one, one, one, one, one, 0.0, scalars, np.ones((N_GAINS, 1)),
                        np.ones((N_MAP, 5)), np.zeros((nodes, 5)), np.ones(nodes),
                        np.zeros((nodes, 1)), np.zeros(nodes), np.zeros((N_OUT, 1)))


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
        if isinstance(self.delta, bool) or not (isinstance(self.delta, (int, float))
                                                and 1.0 < self.delta < math.inf):
            raise InvalidParameter(f"delta must be > 1, got {self.delta!r}")
        check_settings(self.v1, self.v2, self.boundary_layer, self.smoothing,
                       self.linear_fractional)
        check_scaling(self.scaling)
        for name in ("c1", "c2", "k1", "k2", "k3"):
            object.__setattr__(self, name, check_positive_gain(name, getattr(self, name)))


class FixedTimeSMC(Controller):
    """FxTSMC, eqs. (19), (25), (26), with the nominal model's M, C, G and friction.

    Args:
        model: Nominal model.
        gains: Surface and reaching-law gains.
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
        super().__init__(model, period, saturate=saturate)
        self.gains = check_gains_type(type(self).__name__, gains, FixedTimeGains)
        g, n = self.gains, model.n
        self.surface = FixedTimeSurface(
            per_joint("c1", g.c1, n), per_joint("c2", g.c2, n), g.mu, g.delta
        )
        #: The diagonal gain scale D [kg m^2] (:func:`gain_scale`).
        self.scale = gain_scale(model, g.scaling)
        #: Whether the robust term is an acceleration applied through M(q) (``mass_matrix``).
        self.robust_as_acceleration = g.scaling == "mass_matrix"
        torque_scale = np.ones(n) if self.robust_as_acceleration else self.scale
        self._k1 = torque_scale * per_joint("k1", g.k1, n)
        self._k2 = torque_scale * per_joint("k2", g.k2, n)
        self._k3 = torque_scale * per_joint("k3", g.k3, n)
        self._robust_through_mass = self.robust_as_acceleration
        self._out = np.zeros((N_OUT, n))
        self._bind_rows()
        if type(self) is FixedTimeSMC:
            self.check_period(operating_points)

    def _robust_slope(self) -> np.ndarray | None:
        """The slope of (25) at s = 0 (:func:`~fxtrbf.control.sliding.reaching.slope_at_zero`)."""
        g = self.gains
        return slope_at_zero(self._k2, self._k3, g.v2, g.boundary_layer, g.linear_fractional)

    def _bind_rows(self) -> None:
        """Views of the tick's output rows, and the packed arguments (built on first use)."""
        self._s, self._a_ref, self._partial, self._estimate = (
            self._out[S_OUT], self._out[A_REF_OUT], self._out[TORQUE_OUT], self._out[ESTIMATE_OUT])
        self._arguments: tuple | None = None

    def __getstate__(self) -> dict:
        """A pickle keeps the arrays, not the views of them (rebuilt on unpickling)."""
        state = self.__dict__.copy()
        for key in ("_s", "_a_ref", "_partial", "_estimate", "_arguments"):
            del state[key]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind_rows()

    @property
    def uses_model(self) -> bool:
        """Whether the nominal model's eta (26) enters the law (False in the model-free mode)."""
        return True

    def _network(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, float,
                                int, float]:
        """``(network_map, centres, inverse_two_b2, weights, phi, rate, leak_kind, sigma)``."""
        n = self.n
        return (np.zeros((N_MAP, 5 * n)), np.zeros((0, 5 * n)), np.ones(0), np.zeros((0, n)),
                np.zeros(0), 0.0, 0, 0.0)

    def _pack(self) -> tuple:
        g, sf = self.gains, self.surface
        network_map, centres, inverse_two_b2, weights, phi, rate, leak, sigma = self._network()
        scalars = np.zeros(N_SCALARS)
        scalars[[MU, KA, KB, DELTA, V1, V2, BOUNDARY_LAYER, SMOOTHING, LINEAR_FRACTIONAL,
                 ROBUST_AS_ACCELERATION, RATE, LEAK_KIND, SIGMA]] = [
            g.mu, sf.ka, sf.kb, g.delta, g.v1, g.v2, g.boundary_layer,
            smoothing_code(g.smoothing), float(g.linear_fractional),
            float(self.robust_as_acceleration), rate, leak, sigma]
        friction = self.model.friction if self.uses_model else np.zeros(self.n)
        gains = np.vstack([sf.c1, sf.c2, self._k1, self._k2, self._k3, self.scale, friction])
        return (scalars, gains, network_map, centres, inverse_two_b2, weights, phi, self._out)

    def _law(self, q, v, q_d, qd_d, qdd_d, elapsed):
        if self._arguments is None:
            self._arguments = self._pack()
        weight_norm = fixed_time_tick(q, v, q_d, qd_d, qdd_d, elapsed, *self._arguments)
        if self.uses_model:
            tau = self.model.unchecked.rigid_inverse_dynamics(q, v, self._a_ref) + self._partial
            return tau, self._s, weight_norm
        return self._partial.copy(), self._s, weight_norm

    def _state_arrays(self) -> list[np.ndarray]:
        return [self._out]

    def compiled_law(self) -> CompiledLaw | None:
        """:func:`fixed_time_tick` on this controller's own arrays, for the compiled closed loop.

        None for a subclass that brings its own law (the loop then runs it in Python).
        """
        if type(self)._law is not FixedTimeSMC._law:
            return None
        if self._arguments is None:
            self._arguments = self._pack()
        return CompiledLaw(FIXED_TIME, self.uses_model, *self._arguments)
