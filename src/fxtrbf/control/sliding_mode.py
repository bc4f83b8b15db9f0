"""Sliding-mode control: a surface, a reaching law and a compensator, with one compiled tick.

.. math::  \\tau = \\hat\\eta(q, \\dot q, \\ddot q_d - d) - S\\,r(s)

(:mod:`fxtrbf.control.sliding`; ``S`` the gain scaling of :mod:`.base`). This is the library's
one sliding-mode implementation: :class:`SlidingMode` runs any valid
:class:`~fxtrbf.control.sliding.Composition`, and the paper's FxTSMC (:mod:`.fxtsmc`),
FxTSMC-RBF (:mod:`.fxtsmc_rbf`) and the textbook SMC (:mod:`.smc`) are named presets of it:
subclasses that build their composition from their own gains and keep their names, defaults and
saved-state format (:data:`fxtrbf.control.registry.PRESETS`).

:func:`sliding_mode_tick` is the compiled tick. It writes the rows of ``out``: the sliding
variable ``s`` (``S_OUT``), the reference acceleration ``a_ref`` (``A_REF_OUT``) and a torque
term (``TORQUE_OUT``); the torque is ``rnea(q, v, out[A_REF_OUT]) + out[TORQUE_OUT]`` when the
compensator uses the model, else ``out[TORQUE_OUT]``. Integer codes in ``scalars`` choose the
parts; :meth:`SlidingMode._pack` gives the packed arguments, so the compiled closed loop
(:mod:`fxtrbf.sim.closed_loop`) runs every composition with this one kernel.
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any

import numpy as np

from ..errors import InvalidParameter
from ..jit import jit
from ..robot.model import RobotModel
from .base import Controller, OperatingPoints, check_fingerprint
from .compiled import SLIDING_MODE, CompiledLaw
from .gains import Scaling, gain_scale
from .sliding import compensators as comp
from .sliding import reaching_laws as laws
from .sliding import surfaces as surf
from .sliding.composition import Composition
from .sliding.rbf import (
    DEFAULT_ADAPTATION_GAIN,
    INVERSE_SCALE,
    N_MAP,
    OFFSET,
    RBFNetwork,
    network_advance,
    network_estimate,
)

#: Entries of the ``scalars`` argument of :func:`sliding_mode_tick`.
(SURFACE, REACHING, COMPENSATOR, EXPONENT, GUARD, MU, KA, KB, DELTA, V1, V2, BOUNDARY_LAYER,
 SMOOTHING, LINEAR_FRACTIONAL, POWER, ROBUST_AS_ACCELERATION, RATE, LEAK_KIND, SIGMA,
 OBSERVER_GAIN, N_SCALARS) = range(21)
#: Rows of the ``gains`` argument (one column per joint): the surface's two gains, the reaching
#: law's three (scaled), the gain scale D and the friction (zero without the model).
SURFACE_A, SURFACE_B, REACH_A, REACH_B, REACH_C, D_SCALE, FRICTION, N_GAINS = range(8)
#: Rows of the ``out`` argument (one column per joint): ``s``, ``a_ref``, the torque term, the
#: network's ``W^T phi`` [N m], the robust term ``S r(s)``, ``int e dt`` [rad s], the previous
#: tick's ``e`` [rad], super-twisting's ``nu``, the observer's ``delta_hat`` [rad/s^2] and the
#: previous tick's ``v`` [rad/s].
(S_OUT, A_REF_OUT, TORQUE_OUT, ESTIMATE_OUT, ROBUST_OUT, INTEGRAL_OUT, ERROR_OUT, TWIST_OUT,
 DISTURBANCE_OUT, VELOCITY_OUT, N_OUT) = range(11)


@jit(inline=True)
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


@jit(inline=True)
def sliding_mode_tick(
    q, v, q_d, qd_d, qdd_d, elapsed, scalars, gains, network_map, centres, inverse_two_b2,
    weights, phi, out,
):  # pragma: no cover - compiled; covered through the controllers' tests
    """One tick of a composition; writes ``out``, updates ``weights``, ``phi`` and the states.

    1. The states advance over ``elapsed`` [s] with the previous tick's values (explicit
       Euler): the RBF weights (34), ``int e dt``, super-twisting's ``nu``, the observer.
    2. The surface per joint: ``s`` and ``a_ref = qdd_d - d`` (rows ``S_OUT``, ``A_REF_OUT``).
    3. The reaching law (row ``ROBUST_OUT``).
    4. The network input (30), features (27) and output ``W^T phi`` (28) (row ``ESTIMATE_OUT``).
    5. ``TORQUE_OUT = friction * v - robust - estimate``, or, with ``ROBUST_AS_ACCELERATION``,
       ``friction * v - estimate`` and ``a_ref -= robust + delta_hat``.

    Returns the Frobenius norm of the weights used at this tick (0 without a network).
    """
    n = q.shape[0]
    s, a_ref, torque = out[S_OUT], out[A_REF_OUT], out[TORQUE_OUT]
    estimate, robust = out[ESTIMATE_OUT], out[ROBUST_OUT]
    integral, error, twist = out[INTEGRAL_OUT], out[ERROR_OUT], out[TWIST_OUT]
    disturbance, velocity = out[DISTURBANCE_OUT], out[VELOCITY_OUT]
    d_scale, friction = gains[D_SCALE], gains[FRICTION]
    surface_code, reaching_code = int(scalars[SURFACE]), int(scalars[REACHING])
    observer = int(scalars[COMPENSATOR]) == comp.DISTURBANCE_OBSERVER
    boundary_layer = scalars[BOUNDARY_LAYER]
    weight_norm = network_advance(weights, phi, s, d_scale, scalars[RATE], int(scalars[LEAK_KIND]),
                                  scalars[SIGMA], elapsed)
    if surface_code == surf.INTEGRAL:
        for i in range(n):
            integral[i] += elapsed * error[i]
    if reaching_code == laws.SUPER_TWISTING:
        laws.advance_twist(twist, s, gains[REACH_B], boundary_layer, elapsed)
    if observer:
        comp.advance_observer(disturbance, velocity, v, a_ref, scalars[OBSERVER_GAIN], elapsed)

    for i in range(n):
        e = q[i] - q_d[i]
        s[i], d = surf.surface_value(surface_code, e, v[i] - qd_d[i], integral[i],
                                     gains[SURFACE_A, i], gains[SURFACE_B, i], scalars[EXPONENT],
                                     scalars[GUARD], scalars[MU], scalars[KA], scalars[KB],
                                     scalars[DELTA])
        a_ref[i] = qdd_d[i] - d
        error[i] = e
    laws.reaching_value(reaching_code, s, twist, gains[REACH_A], gains[REACH_B], gains[REACH_C],
                        scalars[V1], scalars[V2], boundary_layer, int(scalars[SMOOTHING]),
                        scalars[LINEAR_FRACTIONAL] != 0.0, scalars[POWER], robust)

    network_estimate(q, v, q_d, qd_d, qdd_d, network_map, centres, inverse_two_b2, weights, phi,
                     estimate)
    through_mass = scalars[ROBUST_AS_ACCELERATION] != 0.0
    torque_terms(v, friction, robust, estimate, through_mass, a_ref, torque)
    if observer and through_mass:  # the observer's estimate, an acceleration like the robust term
        for i in range(n):
            a_ref[i] -= disturbance[i]
    return weight_norm


def warm_up() -> None:
    """Compile (or load from the cache) :func:`sliding_mode_tick` for every part, on tiny inputs."""
    one = np.zeros(1)
    for surface in surf.SURFACES:
        for reaching in laws.REACHING_LAWS:
            for compensator, nodes in ((comp.NOMINAL_MODEL, 0), (comp.RBF_NETWORK, 1),
                                       (comp.DISTURBANCE_OBSERVER, 0)):
                scalars = np.zeros(N_SCALARS)
                scalars[[MU, DELTA, V1, V2, EXPONENT, GUARD, POWER, BOUNDARY_LAYER]] = \
                    0.1, 1.5, 1.5, 0.5, 1.5, 0.01, 0.5, 0.05
                scalars[[SURFACE, REACHING, COMPENSATOR]] = (
                    surf.SURFACES[surface].code, laws.REACHING_LAWS[reaching].code, compensator)
                sliding_mode_tick(one, one, one, one, one, 1e-3, scalars, np.ones((N_GAINS, 1)),
                              np.ones((N_MAP, 5)), np.zeros((nodes, 5)), np.ones(nodes),
                              np.zeros((nodes, 1)), np.zeros(nodes), np.zeros((N_OUT, 1)))


class SlidingMode(Controller):
    """A sliding-mode controller composed of parts (:mod:`fxtrbf.control.sliding`).

    Args:
        model: Nominal model.
        surface: A surface object of :mod:`fxtrbf.control.sliding.surfaces` or its name (``linear``,
            ``integral``, ``terminal``, ``nonsingular_terminal``, ``fast_terminal``,
            ``fixed_time``; a name takes the part's default gains).
        reaching: A reaching law of :mod:`fxtrbf.control.sliding.reaching_laws` or its name
            (``constant_rate``, ``exponential``, ``power_rate``, ``fixed_time``,
            ``super_twisting``).
        compensator: A compensator of :mod:`fxtrbf.control.sliding.compensators` or its name
            (``none``, ``nominal``, ``rbf``, ``observer``).
        period: Nominal control period [s].
        scaling: ``"mass_matrix"``, ``"inertia"`` or ``"none"`` (:mod:`.base`); None: the
            default of :class:`~fxtrbf.control.sliding.Composition`.
        saturate: Clip at the effort limits.
        operating_points: Reference samples for the period check (:meth:`check_period`).

    Raises:
        InvalidParameter: An invalid part, combination (rules of :mod:`fxtrbf.control.sliding.composition`)
            or period.
    """

    kind = "sliding_mode"
    #: The packed arguments of :func:`sliding_mode_tick` (built on first use, see :meth:`_pack`).
    _arguments: tuple | None

    def __init__(
        self,
        model: RobotModel,
        surface: Any = "fixed_time",
        reaching: Any = "fixed_time",
        compensator: Any = "nominal",
        period: float = 1e-3,
        *,
        scaling: Scaling | None = None,
        saturate: bool = True,
        operating_points: OperatingPoints | None = None,
    ) -> None:
        self._setup(model, Composition(surface, reaching, compensator, scaling), period,
                    saturate=saturate, operating_points=operating_points)

    def _setup(self, model: RobotModel, composition: Composition, period: float, *,
               saturate: bool, operating_points: OperatingPoints | None) -> None:
        """Build the controller of ``composition`` (what every constructor, presets too, runs)."""
        Controller.__init__(self, model, period, saturate=saturate)
        self.composition = c = composition
        n = model.n
        #: The diagonal gain scale D [kg m^2] (:func:`~.base.gain_scale`).
        self.scale = gain_scale(model, c.scaling)
        #: Whether the robust term is an acceleration applied through M(q) (``mass_matrix``).
        self.robust_as_acceleration = c.scaling == "mass_matrix"
        self._robust_through_mass = self.robust_as_acceleration
        torque_scale = np.ones(n) if self.robust_as_acceleration else self.scale
        self._surface_rows = c.surface.rows(n)
        self._reach = tuple(torque_scale * row for row in c.reaching.rows(n))
        if isinstance(c.compensator, comp.RBF):
            self.network: RBFNetwork | None = RBFNetwork(
                c.compensator.params, model.lower_position_limit, model.upper_position_limit,
                model.velocity_limit)
            self._phi = np.zeros(self.network.nodes)
        else:
            self.network, self._phi = None, np.zeros(0)
        if isinstance(c.compensator, comp.DisturbanceObserver) and \
                c.compensator.gain * self.period >= 2.0:
            raise InvalidParameter(
                f"observer gain {c.compensator.gain:g} 1/s is too large for a "
                f"{self.period * 1e3:g} ms period: its Euler step is unstable once gain x period "
                f">= 2; use a gain below {2.0 / self.period:.3g} 1/s (a tenth of it filters noise)")
        self._out = np.zeros((N_OUT, n))
        self._bind_rows()
        self.check_period(operating_points)

    @classmethod
    def from_composition(cls, model: RobotModel, composition: Composition, period: float = 1e-3,
                         *, saturate: bool = True,
                         operating_points: OperatingPoints | None = None) -> SlidingMode:
        """The controller of a :class:`~fxtrbf.control.sliding.Composition` (what the registry builds)."""
        if not isinstance(composition, Composition):
            raise InvalidParameter(f"sliding_mode takes a fxtrbf.control.sliding.Composition, got "
                                   f"{type(composition).__name__}: {composition!r}")
        return cls(model, composition.surface, composition.reaching, composition.compensator,
                   period, scaling=composition.scaling, saturate=saturate,
                   operating_points=operating_points)

    # ------------------------------------------------------------------ parts
    @property
    def gains(self) -> Composition:
        """The composition: what the registry calls this kind's gains."""
        return self.composition

    @property
    def surface(self) -> surf.Surface:
        """The surface part."""
        return self.composition.surface

    @property
    def reaching(self) -> laws.ReachingLaw:
        """The reaching-law part."""
        return self.composition.reaching

    @property
    def compensator(self) -> comp.Compensator:
        """The compensator part."""
        return self.composition.compensator

    @property
    def uses_model(self) -> bool:
        """Whether the nominal model's inverse dynamics enter the torque."""
        return self.compensator.uses_model

    @property
    def label(self) -> str:
        """``sliding_mode (surface + reaching + compensator)``."""
        return f"{self.kind} ({self.composition.label})"

    @property
    def estimate(self) -> np.ndarray:
        """The network output ``W^T phi`` of the last tick [N m] (zeros without a network)."""
        return self._out[ESTIMATE_OUT].copy()

    @property
    def disturbance_estimate(self) -> np.ndarray:
        """The observer's ``delta_hat`` of the last tick [rad/s^2] (zeros without it)."""
        return self._out[DISTURBANCE_OUT].copy()

    @property
    def weights(self) -> np.ndarray:
        """The network weights W (J x n), a copy; (0 x n) without a network."""
        return self.network.weights.copy() if self.network is not None \
            else np.zeros((0, self.n))

    # ------------------------------------------------------------------ period checks
    def _robust_slope(self) -> np.ndarray | None:
        """The reaching law's slope near ``s = 0`` (scaled) times the surface's input gain bound."""
        slope = self.reaching.slope(*self._reach)
        if slope is None:
            return None
        gain = self.surface.input_gain_bound()
        return slope if gain == 1.0 else gain * slope

    def _mode_rates(self, slope: np.ndarray, masses: np.ndarray) -> np.ndarray:
        """The base rates, and for super-twisting the mode ``sqrt(k2 / phi)`` of its integral."""
        rates = super()._mode_rates(slope, masses)
        if isinstance(self.reaching, laws.SuperTwisting):
            stiffness = self._reach[1] / self.reaching.boundary_layer
            rates = np.concatenate([rates, np.sqrt(super()._mode_rates(stiffness, masses))])
        return rates

    def _check_inputs(self, points: OperatingPoints, masses: np.ndarray) -> tuple:
        """The base's, and the adaptation gain in use (it sets how fast the weights move)."""
        gain = self.adaptation_gain
        return (*super()._check_inputs(points, masses), np.float64(np.nan if gain is None else gain))

    def _check_adaptation(self, points: OperatingPoints, masses: np.ndarray,
                          slope: np.ndarray) -> None:
        """Refuse an RBF adaptation gain F_W too large for the sampled loop (with a network).

        Near s = 0 and with the features ``phi`` of the reference held, the sliding variable
        and the network's error ``w = W~^T phi`` obey ``s_dot = -A s + M^-1 w``,
        ``w_dot = -F_W ||phi||^2 D s`` (``A`` the linearised robust term, as in
        :meth:`check_period`). Sampled at period ``dt`` (zero-order hold, explicit Euler for the
        weights) this is ``x_(k+1) = T x_k`` with
        ``T = [[I - dt A, dt M^-1], [-dt F_W ||phi||^2 D, I]]``; it is unstable when the
        spectral radius of ``T`` exceeds 1 at an operating point. The message gives the largest
        F_W that passes (bisection). With ``rbf.adaptation_gain = None`` nothing is refused:
        the gain in use becomes :data:`~fxtrbf.control.sliding.rbf.DEFAULT_ADAPTATION_GAIN`, or
        half the largest that passes where twice the default does not.
        """
        if self.network is None:
            return
        automatic = self.network.params.adaptation_gain is None
        rate = 2.0 * DEFAULT_ADAPTATION_GAIN if automatic else self.network.adaptation_gain
        if self._adaptation_radius(points, masses, slope, rate) <= 1.0:
            if automatic:
                self._use_adaptation_gain(DEFAULT_ADAPTATION_GAIN)
            return
        # bisection on a log scale over at most 25 of the points: 0.3 % of the limit is enough
        every = max(1, len(points[0]) // 25)
        few = (points[0][::every], points[1][::every], points[2][::every])
        low, high = rate * 1e-6, rate
        for _ in range(16):
            middle = math.sqrt(low * high)
            low, high = (middle, high) \
                if self._adaptation_radius(few, masses[::every], slope, middle) <= 1.0 \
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
        assert self.network is not None
        self.network.set_adaptation_gain(gain)
        self._arguments = None  # repacked with the new rate at the next tick

    def _adaptation_radius(self, points: OperatingPoints, masses: np.ndarray, slope: np.ndarray,
                           rate: float) -> float:
        """The largest spectral radius of the sampled (s, w) loop over the operating points.

        ``masses`` is ``M(q)`` at the points' configurations.
        """
        n, dt, net = self.n, self.period, self.network
        assert net is not None
        inverse_mass = np.linalg.inv(masses)
        # the features at each operating point (e = e_dot = 0), in one call
        phi = net.features_along(np.hstack((np.zeros((len(points[0]), 2 * n)), *points)))
        phi2 = np.array([float(row @ row) for row in phi])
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
    def adaptation_gain(self) -> float | None:
        """``F_W`` in use (resolved by the period check when ``rbf.adaptation_gain`` is None).

        None without a network.
        """
        return None if self.network is None else self.network.adaptation_gain

    # ------------------------------------------------------------------ the tick
    def _bind_rows(self) -> None:
        self._a_ref, self._partial, self._s = (
            self._out[A_REF_OUT], self._out[TORQUE_OUT], self._out[S_OUT])
        self._arguments = None

    def __getstate__(self) -> dict:
        """A pickle keeps the arrays, not the views of them (rebuilt on unpickling)."""
        state = self.__dict__.copy()
        for key in ("_a_ref", "_partial", "_s", "_arguments"):
            del state[key]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind_rows()

    def _pack(self) -> tuple:
        """``(scalars, gains, network_map, centres, inverse_two_b2, weights, phi, out)``."""
        c, n = self.composition, self.n
        settings: dict[str, float] = {"mu": 0.1, "delta": 1.5, "v1": 1.5, "v2": 0.5,
                                      **c.surface.scalars(), **c.reaching.scalars()}
        scalars = np.zeros(N_SCALARS)
        for name, index in (("exponent", EXPONENT), ("guard", GUARD), ("mu", MU), ("ka", KA),
                            ("kb", KB), ("delta", DELTA), ("v1", V1), ("v2", V2),
                            ("smoothing", SMOOTHING), ("linear_fractional", LINEAR_FRACTIONAL),
                            ("power", POWER)):
            scalars[index] = float(settings.get(name, 0.0))
        scalars[[SURFACE, REACHING, COMPENSATOR]] = (c.surface.code, c.reaching.code,
                                                     c.compensator.code)
        scalars[BOUNDARY_LAYER] = float(c.reaching.boundary_layer)
        scalars[ROBUST_AS_ACCELERATION] = float(self.robust_as_acceleration)
        if isinstance(c.compensator, comp.DisturbanceObserver):
            scalars[OBSERVER_GAIN] = float(c.compensator.gain)
        network_map = np.zeros((N_MAP, 5 * n))
        net = self.network
        if net is not None:
            network_map[OFFSET], network_map[INVERSE_SCALE] = net.offset, net.inverse_scale
            scalars[[RATE, LEAK_KIND, SIGMA]] = net.rate, net.leak_kind, net.params.sigma
            centres, inverse_two_b2, weights = net.centres, net.inverse_two_b2, net.weights
        else:
            centres, inverse_two_b2, weights = np.zeros((0, 5 * n)), np.ones(0), np.zeros((0, n))
        friction = self.model.friction if self.uses_model else np.zeros(n)
        gains = np.vstack([*self._surface_rows, *self._reach, self.scale, friction])
        return (scalars, gains, network_map, centres, inverse_two_b2, weights, self._phi,
                self._out)

    def _law(self, q, v, q_d, qd_d, qdd_d, elapsed):
        if self._arguments is None:
            self._arguments = self._pack()
        weight_norm = sliding_mode_tick(q, v, q_d, qd_d, qdd_d, elapsed, *self._arguments)
        if self.uses_model:
            tau = self.model.unchecked.rigid_inverse_dynamics(q, v, self._a_ref) + self._partial
            return tau, self._s, weight_norm
        return self._partial.copy(), self._s, weight_norm

    def compiled_law(self) -> CompiledLaw | None:
        """:func:`sliding_mode_tick` on this controller's own arrays, for the compiled closed loop.

        None for a subclass that brings its own law (the loop then runs it in Python).
        """
        if type(self)._law is not SlidingMode._law:
            return None
        if self._arguments is None:
            self._arguments = self._pack()
        return CompiledLaw(SLIDING_MODE, self.uses_model, *self._arguments)

    def _state_arrays(self) -> list[np.ndarray]:
        arrays = [self._out, self._phi]
        if self.network is not None:
            arrays.append(self.network.weights)
        return arrays

    def reset(self) -> None:
        """States (weights, integral, twist, observer) back to zero, clock and counters cleared."""
        super().reset()
        self._out[:] = 0.0
        self._phi[:] = 0.0
        if self.network is not None:
            self.network.reset()

    # ------------------------------------------------------------------ adaptive state
    def _state_rows(self) -> dict[str, int]:
        rows = {}
        if self.surface.has_integral:
            rows["integral"] = INTEGRAL_OUT
        if self.reaching.has_state:
            rows["twist"] = TWIST_OUT
        if isinstance(self.compensator, comp.DisturbanceObserver):
            rows["disturbance"] = DISTURBANCE_OUT
        return rows

    def fingerprint(self) -> dict:
        """What a saved state belongs to: the parts, the robot's joints, the network layout."""
        found: dict[str, Any] = {
            "kind": self.kind, "surface": self.surface.name, "reaching": self.reaching.name,
            "compensator": self.compensator.label, "robot": self.model.name,
            "joint_names": self.model.joint_names}
        net = self.network
        if net is not None:
            found.update(nodes=net.nodes, normalise_inputs=net.params.normalise_inputs,
                         layout=self._layout_digest())
        return found

    def _layout_digest(self) -> str:
        """SHA-256 of the network's centres, widths and input normalisation (its layout)."""
        assert self.network is not None
        net, layout = self.network, hashlib.sha256()
        for array in (net.centres, net.widths, net.offset, net.inverse_scale):
            layout.update(np.ascontiguousarray(array, dtype=float).tobytes())
        return layout.hexdigest()

    def get_state(self) -> dict[str, np.ndarray]:
        """The states of the parts that have one (empty when none has).

        ``weights`` (RBF), ``integral`` (``int e dt`` [rad s]), ``twist`` (super-twisting's
        ``nu``), ``disturbance`` (the observer's ``delta_hat`` [rad/s^2]), and ``fingerprint``.
        """
        state = {name: self._out[row].copy() for name, row in self._state_rows().items()}
        if self.network is not None:
            state["weights"] = self.network.weights.copy()
        if state:
            state["fingerprint"] = np.array(json.dumps(self.fingerprint()))
        return state

    def set_state(self, state: dict[str, np.ndarray]) -> None:
        """Restore a state of :meth:`get_state`; the clock restarts at the next tick.

        Raises:
            InvalidParameter: The state belongs to another composition, robot or network
                layout (named in the message), lacks or adds a key, or holds arrays of the
                wrong shape or non-finite values.
        """
        if not isinstance(state, dict):
            raise InvalidParameter(f"state must be the dict get_state() returns, got "
                                   f"{type(state).__name__}")
        expected: dict[str, tuple[int, ...]] = {name: (self.n,) for name in self._state_rows()}
        if self.network is not None:
            expected["weights"] = self.network.weights.shape
        if not expected:
            super().set_state(state)
            return
        check_fingerprint(state, self.fingerprint(),
                          "load it into a composition of the same parts, joints and RBF layout")
        keys = set(state) - {"fingerprint"}
        if keys != set(expected):
            raise InvalidParameter(f"state must hold {', '.join(sorted(expected))} (what "
                                   f"get_state() returns for {self.label}), got "
                                   f"{', '.join(sorted(keys)) or 'nothing'}")
        arrays = {}
        for name, shape in expected.items():
            try:
                array = np.asarray(state[name], dtype=float)
            except (TypeError, ValueError, OverflowError) as error:
                raise InvalidParameter(f"state {name} must be a finite array of shape {shape}: "
                                       f"{error}") from error
            if array.shape != shape or not np.all(np.isfinite(array)):
                raise InvalidParameter(f"state {name} must be a finite array of shape {shape}, "
                                       f"got shape {array.shape}")
            arrays[name] = array
        for name, row in self._state_rows().items():
            self._out[row] = arrays[name]
        if self.network is not None:
            self.network.weights[:] = arrays["weights"]
        self._last_time = None

    def __repr__(self) -> str:
        return (f"SlidingMode({self.model.name!r}, {self.composition.label}, "
                f"scaling={self.composition.scaling!r}, period={self.period:g} s)")


class Preset(SlidingMode):
    """A named sliding-mode design: a :class:`SlidingMode` built from its own gains dataclass.

    Subclasses (:class:`~fxtrbf.control.FixedTimeSMC`, :class:`~fxtrbf.control.FixedTimeSMCRBF`,
    :class:`~fxtrbf.control.SlidingModeControl`) set ``kind``, keep the gains they were given in
    ``_gains`` and call :meth:`SlidingMode._setup` with the composition those gains build; the
    composition, parts, tick and states are :class:`SlidingMode`'s.
    """

    _gains: Any

    @property
    def gains(self) -> Any:
        """The gains dataclass this controller was built from (not the composition)."""
        return self._gains

    @property
    def label(self) -> str:
        """The preset's kind (``fxtsmc``, ``smc``)."""
        return self.kind

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.model.name!r}, period={self.period:g} s)"
