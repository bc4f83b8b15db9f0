"""Classical Runge-Kutta (RK4) of a plant's forward dynamics under a held torque.

With ``f(q, v) = ABA(q, v, tau + d(t) - F_v v)``: ``k1 = (v, f(q, v))``, ``k2`` at
``(q, v) + h/2 k1``, ``k3`` at ``(q, v) + h/2 k2``, ``k4`` at ``(q, v) + h k3``, and
``(q, v) += h/6 (k1 + 2 k2 + 2 k3 + k4)``. :class:`RungeKutta4` owns the state: its ``q`` and
``v`` are rows of one work array, updated in place by small compiled kernels
(:func:`rk4_point`, :func:`rk4_finish`) around Pinocchio's ABA calls.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from ..errors import InvalidParameter
from ..jit import jit
from ..robot.model import RobotModel

Disturbance = Callable[[float], np.ndarray]

# Rows of the work array (shape (ROWS, n)): the state, the three stage points, the torque handed
# to ABA, the friction coefficients.
Q, V, Q2, V2, Q3, V3, Q4, V4, TAU, FRICTION, ROWS = range(11)


@jit(inline=True)
def rk4_point(work, stage, a_prev, c, tau):  # pragma: no cover - compiled
    """Stage ``stage`` (0-3) of RK4, written into ``work``.

    The point ``(q, v) + c (v_prev, a_prev)`` and the torque ``tau - friction * v_stage`` that
    the frictionless ABA needs there; stage 0 is the state itself (only the torque is set).
    """
    n = work.shape[1]
    if stage == 0:
        for i in range(n):
            work[TAU, i] = tau[i] - work[FRICTION, i] * work[V, i]
        return
    qs = Q2 + 2 * (stage - 1)
    vs = qs + 1
    v_prev_row = V if stage == 1 else vs - 2
    for i in range(n):
        work[qs, i] = work[Q, i] + c * work[v_prev_row, i]
        work[vs, i] = work[V, i] + c * a_prev[i]
        work[TAU, i] = tau[i] - work[FRICTION, i] * work[vs, i]


@jit(inline=True)
def rk4_finish(work, a1, a2, a3, a4, h):  # pragma: no cover - compiled
    """The RK4 update of the state rows of ``work`` in place, from the four stage slopes."""
    sixth = h / 6.0
    for i in range(work.shape[1]):
        work[Q, i] += sixth * (work[V, i] + 2.0 * (work[V2, i] + work[V3, i]) + work[V4, i])
        work[V, i] += sixth * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i])


@jit(inline=True)
def state_error(q, v, q_target):  # pragma: no cover - compiled
    """``max |q - q_target|``, or NaN if q or v has a non-finite entry.

    ``not (e <= bound)`` then catches both a large error and a blown-up state.
    """
    worst = 0.0
    for i in range(q.shape[0]):
        if not math.isfinite(v[i]):
            return math.nan
        d = abs(q[i] - q_target[i])
        if not math.isfinite(d):
            return math.nan
        worst = max(worst, d)
    return worst


def warm_up() -> None:
    """Compile (or load from the cache) the kernels of this module."""
    work, x = np.zeros((ROWS, 1)), np.zeros(1)
    for stage in range(4):
        rk4_point(work, stage, x, 0.1, x)
    rk4_finish(work, x, x, x, x, 0.1)
    state_error(x, x, x)


class RungeKutta4:
    """RK4 over one step ``h`` [s] of ``(q, v)`` under a torque held constant.

    Args:
        n: Number of joints.
        h: Step [s].
        q0: Initial positions [rad].
        v0: Initial velocities [rad/s].

    Attributes:
        q: Positions [rad], a view updated in place by :meth:`step`.
        v: Velocities [rad/s], likewise.
    """

    def __init__(self, n: int, h: float, q0: np.ndarray, v0: np.ndarray) -> None:
        self.h = h
        self.work = np.zeros((ROWS, n))
        rows = list(self.work)  # row views, made once
        self.q, self.v = rows[Q], rows[V]
        self.q[:], self.v[:] = q0, v0
        self._points = [(rows[Q2], rows[V2]), (rows[Q3], rows[V3]), (rows[Q4], rows[V4])]
        self._tau = rows[TAU]
        self._friction_of: int | None = None

    def step(self, model: RobotModel, tau: np.ndarray, t: float,
             disturbances: Sequence[Disturbance], h: float | None = None) -> None:
        """Advance ``(q, v)`` by one step from time ``t`` [s] under ``tau`` [N m] plus ``d(t)``.

        ``h`` is the step [s]; default: the integrator's.
        """
        h = self.h if h is None else h
        half = 0.5 * h
        work, tau_s, q, v = self.work, self._tau, self.q, self.v
        dynamics = model.unchecked
        if self._friction_of != id(dynamics):
            work[FRICTION] = dynamics.friction
            self._friction_of = id(dynamics)
        aba, pin_model, pin_data = dynamics.aba_arguments()
        (q2, v2), (q3, v3), (q4, v4) = self._points
        if disturbances:
            start, middle, end = (tau + sum(d(ts) for d in disturbances)
                                  for ts in (t, t + half, t + h))
        else:
            start = middle = end = tau
        rk4_point(work, 0, v, 0.0, start)
        a1 = aba(pin_model, pin_data, q, v, tau_s)
        rk4_point(work, 1, a1, half, middle)
        a2 = aba(pin_model, pin_data, q2, v2, tau_s)
        rk4_point(work, 2, a2, half, middle)
        a3 = aba(pin_model, pin_data, q3, v3, tau_s)
        rk4_point(work, 3, a3, h, end)
        a4 = aba(pin_model, pin_data, q4, v4, tau_s)
        rk4_finish(work, a1, a2, a3, a4, h)


def stiff_substeps(model: RobotModel, q: np.ndarray, period: float) -> int:
    """The fewest RK4 steps per control period that a plant's viscous friction allows.

    Friction alone gives ``M a = -F_v v``, decaying at the eigenvalues of ``M^-1 F_v``; RK4 is
    stable for ``h * rate < 2.78`` (2.5 kept here). A URDF with a large ``damping`` on a light
    wrist (xArm7: 10 N m s/rad on 1e-4 kg m^2; a real FR3's wrist) needs a step much shorter
    than the control period: the plant is integrated with that many substeps.
    """
    friction = model.friction
    if not np.any(friction > 0):
        return 1
    m = model.mass(q)
    rate = float(np.max(np.abs(np.linalg.eigvals(np.linalg.solve(m, np.diag(friction))))))
    return max(1, int(math.ceil(period * rate / 2.5)))


def check_stiffness(model: RobotModel, q: np.ndarray, h: float, substeps: int) -> None:
    """Refuse a plant whose viscous friction is too stiff for explicit RK4 at step ``h`` [s].

    See :func:`stiff_substeps`; ``simulate`` picks the substeps itself unless given.
    """
    needed = stiff_substeps(model, q, h * substeps)
    if needed > substeps:
        raise InvalidParameter(
            f"the plant {model.name} is too stiff for RK4 at a step of {h * 1e3:g} ms: its viscous "
            f"friction needs a step {needed / substeps:.3g}x shorter (URDF damping over a small "
            f"inertia); use substeps >= {needed} (or leave substeps unset: simulate then picks "
            "them), or a plant with less friction (RobotModel.with_friction)"
        )
