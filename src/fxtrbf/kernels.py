"""Compiled kernels for the hot path of the fixed-time controllers (numba, cached on disk).

:func:`fixed_time_tick` fuses, for one control tick, what :mod:`fxtrbf.surface`,
:meth:`fxtrbf.controllers.FixedTimeSMC.reaching_law` and :class:`fxtrbf.rbf.RBFNetwork` compute
with numpy: the surface (19) and its derivative term (20), the reaching law of (25) with its
boundary layer, the network output (28) and the weight update. Those modules are the readable
statement of the equations; this kernel is the same arithmetic in one loop, without temporary
arrays, and the tests check that both give the same torques and trajectories to 1e-9.

The first call in a fresh environment compiles the kernel (a few seconds); numba caches the
machine code next to this file (or in ``NUMBA_CACHE_DIR``), so later processes load it at once.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

LEAK_NONE, LEAK_SIGMA, LEAK_E = 0, 1, 2


#: Entries of the ``scalars`` argument of :func:`fixed_time_tick`.
(MU, KA, KB, DELTA, V1, V2, BOUNDARY_LAYER, ROBUST_AS_ACCELERATION, RATE, DT, LEAK_KIND,
 SIGMA, N_SCALARS) = range(13)
#: Rows of the ``gains`` argument (one column per joint).
C1, C2, K1, K2, K3, D_SCALE, FRICTION_GAIN, N_GAINS = range(8)
#: Rows of the ``out`` argument.
S_OUT, A_REF_OUT, TORQUE_OUT, ESTIMATE_OUT, N_OUT = range(5)


@njit(cache=True)
def fixed_time_tick(
    q, v, q_d, qd_d, qdd_d, scalars, gains, input_map, centres, inv_two_b2, weights, out, phi
):  # pragma: no cover - compiled; covered through the controllers' tests
    """One tick of FxTSMC(-RBF); writes into ``out`` and updates ``weights`` in place.

    Arguments are packed to keep the call cheap: ``scalars`` (indices ``MU`` ... ``SIGMA``),
    ``gains`` rows ``C1, C2, K1, K2, K3`` (scaled), ``D_SCALE`` (the adaptation scale D) and
    ``FRICTION_GAIN``; ``input_map`` rows = offset and 1/scale of the network input (30).

    Rows of ``out``: ``S_OUT`` (19); ``A_REF_OUT = qdd_d - d`` with ``d`` the known part of
    (20), at which the rigid-body inverse dynamics (RNEA) plus ``friction * v`` is ``-eta``
    (26); ``ESTIMATE_OUT = W^T phi(x)`` (28) before the update; ``TORQUE_OUT = friction * v -
    robust - estimate``, where ``robust`` is the reaching law of (25). So the torque is
    ``rnea(q, v, a_ref) + torque`` with the model, or ``torque`` without it (pass zero
    friction). With ``ROBUST_AS_ACCELERATION`` the reaching law is an acceleration applied
    through M(q): it is subtracted from the reference acceleration instead. A network with
    zero nodes gives ``estimate = 0``. Returns the Frobenius norm of the updated weights.
    """
    n = q.shape[0]
    mu, ka, kb, delta = scalars[MU], scalars[KA], scalars[KB], scalars[DELTA]
    v1, v2, boundary_layer = scalars[V1], scalars[V2], scalars[BOUNDARY_LAYER]
    c1, c2, k1, k2, k3 = gains[C1], gains[C2], gains[K1], gains[K2], gains[K3]
    friction = gains[FRICTION_GAIN]
    s_out, a_ref_out, torque_out, estimate_out = (
        out[S_OUT], out[A_REF_OUT], out[TORQUE_OUT], out[ESTIMATE_OUT])
    log_mu = math.log(mu)
    norm2 = 0.0
    for i in range(n):
        e = q[i] - q_d[i]
        e_dot = v[i] - qd_d[i]
        a = abs(e)
        sign = 1.0 if e > 0.0 else (-1.0 if e < 0.0 else 0.0)
        if a < mu:
            mu_a = mu**a
            f = ka * a ** (2.0 - mu) * sign + kb * mu_a * e
            h = ka * (2.0 - mu) * a ** (1.0 - mu) + kb * (a * log_mu + 1.0) * mu_a
        else:
            f = a ** (1.0 - mu) * sign
            h = (1.0 - mu) * a ** (-mu)
        s = e_dot + c1[i] * f + c2[i] * a**delta * sign
        d = (c1[i] * h + c2[i] * delta * a ** (delta - 1.0)) * e_dot
        s_out[i] = s
        a_ref_out[i] = qdd_d[i] - d
        norm2 += s * s

    norm = math.sqrt(norm2)
    denominator = max(norm, boundary_layer)
    for i in range(n):
        s = s_out[i]
        a = abs(s)
        sign = 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
        if boundary_layer > 0.0 and a < boundary_layer:
            fractional = boundary_layer ** (v2 - 1.0) * s
        else:
            fractional = a**v2 * sign
        unit = s / denominator if denominator > 0.0 else 0.0
        robust = k1[i] * a**v1 * sign + k2[i] * fractional + k3[i] * unit
        if scalars[ROBUST_AS_ACCELERATION] != 0.0:
            a_ref_out[i] -= robust
            torque_out[i] = friction[i] * v[i]
        else:
            torque_out[i] = friction[i] * v[i] - robust

    nodes = centres.shape[0]
    for i in range(n):
        estimate_out[i] = 0.0
    if nodes == 0:
        return 0.0
    dim = centres.shape[1]
    offset, inv_scale = input_map[0], input_map[1]
    rate, dt, sigma, d_scale = scalars[RATE], scalars[DT], scalars[SIGMA], gains[D_SCALE]
    leak_kind = int(scalars[LEAK_KIND])
    for j in range(nodes):
        distance2 = 0.0
        for k in range(dim):
            if k < n:
                raw = q[k] - q_d[k]
            elif k < 2 * n:
                raw = v[k - n] - qd_d[k - n]
            elif k < 3 * n:
                raw = q_d[k - 2 * n]
            elif k < 4 * n:
                raw = qd_d[k - 3 * n]
            else:
                raw = qdd_d[k - 4 * n]
            z = (raw - offset[k]) * inv_scale[k] - centres[j, k]
            distance2 += z * z
        phi[j] = math.exp(-distance2 * inv_two_b2[j])
    for i in range(n):
        total = 0.0
        for j in range(nodes):
            total += weights[j, i] * phi[j]
        estimate_out[i] = total
        torque_out[i] -= total
    leak = 0.0
    if leak_kind == LEAK_SIGMA:
        leak = sigma
    elif leak_kind == LEAK_E:
        leak = sigma * norm
    norm2 = 0.0
    for j in range(nodes):
        for i in range(n):
            weights[j, i] += dt * (rate * phi[j] * s_out[i] * d_scale[i] - leak * weights[j, i])
            norm2 += weights[j, i] * weights[j, i]
    return math.sqrt(norm2)


def warm_up() -> None:
    """Compile (or load from the cache) every kernel on tiny inputs."""
    one = np.zeros(1)
    scalars = np.zeros(N_SCALARS)
    scalars[MU], scalars[DELTA], scalars[V1], scalars[V2] = 0.1, 1.5, 1.5, 0.5
    fixed_time_tick(one, one, one, one, one, scalars, np.ones((N_GAINS, 1)), np.ones((2, 5)),
                    np.zeros((1, 5)), np.ones(1), np.zeros((1, 1)), np.zeros((N_OUT, 1)),
                    np.zeros(1))
    clip_in_place(np.zeros(1), np.ones(1))
    all_finite(np.zeros(1))
    smc_tick(one, one, one, one, one, np.ones((4, 1)), 0.05, True, np.zeros((3, 1)))
    state_error(np.zeros(1), np.zeros(1), np.zeros(1))
    work, x = np.zeros((RK4_ROWS, 1)), np.zeros(1)
    for stage in range(4):
        rk4_point(work, stage, x, 0.1, x)
    rk4_finish(work, x, x, x, x, 0.1)


@njit(cache=True)
def smc_tick(q, v, q_d, qd_d, qdd_d, gains, boundary_layer, through_mass, out):  # pragma: no cover
    """One tick of the conventional SMC (:mod:`fxtrbf.controllers.smc`), written into ``out``.

    ``gains`` rows: lam, kd, k (scaled), friction. ``out`` rows: s = e_dot + lam e; the
    reference acceleration ``qdd_d - lam e_dot`` (minus the robust term when it goes through
    M(q)); ``friction * v`` (minus the robust term when it is a torque). The torque is then
    ``rnea(q, v, out[1]) + out[2]``.
    """
    for i in range(q.shape[0]):
        e = q[i] - q_d[i]
        e_dot = v[i] - qd_d[i]
        s = e_dot + gains[0, i] * e
        ratio = s / boundary_layer
        saturated = 1.0 if ratio > 1.0 else (-1.0 if ratio < -1.0 else ratio)
        robust = gains[1, i] * s + gains[2, i] * saturated
        out[0, i] = s
        a_ref = qdd_d[i] - gains[0, i] * e_dot
        friction = gains[3, i] * v[i]
        if through_mass:
            out[1, i] = a_ref - robust
            out[2, i] = friction
        else:
            out[1, i] = a_ref
            out[2, i] = friction - robust


@njit(cache=True)
def all_finite(x):  # pragma: no cover - compiled
    """Whether every entry of the 1-D array ``x`` is finite."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


@njit(cache=True)
def clip_in_place(tau, limit):  # pragma: no cover - compiled
    """Clip ``tau`` to ``[-limit, limit]`` in place.

    Returns 1 if an entry was clipped, 0 if none was, -1 if an entry is not finite.
    """
    clipped = 0
    for i in range(tau.shape[0]):
        if not math.isfinite(tau[i]):
            return -1
        if tau[i] > limit[i]:
            tau[i] = limit[i]
            clipped = 1
        elif tau[i] < -limit[i]:
            tau[i] = -limit[i]
            clipped = 1
    return clipped


# Rows of the Runge-Kutta work array (shape (RK4_ROWS, n)): the state, the three stage points,
# the torque handed to ABA, the friction coefficients.
(RK4_Q, RK4_V, RK4_Q2, RK4_V2, RK4_Q3, RK4_V3, RK4_Q4, RK4_V4, RK4_TAU, RK4_FRICTION,
 RK4_ROWS) = range(11)


@njit(cache=True)
def rk4_point(work, stage, a_prev, c, tau):  # pragma: no cover
    """Stage ``stage`` (0-3) of RK4, written into ``work``.

    The point ``(q, v) + c (v_prev, a_prev)`` and the torque ``tau - friction * v_stage`` that
    the frictionless ABA needs there; stage 0 is the state itself (only the torque is set).
    """
    n = work.shape[1]
    if stage == 0:
        for i in range(n):
            work[RK4_TAU, i] = tau[i] - work[RK4_FRICTION, i] * work[RK4_V, i]
        return
    qs = RK4_Q2 + 2 * (stage - 1)
    vs = qs + 1
    v_prev_row = RK4_V if stage == 1 else vs - 2
    for i in range(n):
        work[qs, i] = work[RK4_Q, i] + c * work[v_prev_row, i]
        work[vs, i] = work[RK4_V, i] + c * a_prev[i]
        work[RK4_TAU, i] = tau[i] - work[RK4_FRICTION, i] * work[vs, i]


@njit(cache=True)
def rk4_finish(work, a1, a2, a3, a4, h):  # pragma: no cover
    """The RK4 update of the state rows of ``work`` in place, from the four stage slopes."""
    sixth = h / 6.0
    for i in range(work.shape[1]):
        work[RK4_Q, i] += sixth * (work[RK4_V, i] + 2.0 * (work[RK4_V2, i] + work[RK4_V3, i])
                                   + work[RK4_V4, i])
        work[RK4_V, i] += sixth * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i])


@njit(cache=True)
def state_error(q, v, q_target):  # pragma: no cover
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
