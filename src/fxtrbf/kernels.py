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


@njit(cache=True)
def fixed_time_tick(
    q, v, q_d, qd_d, qdd_d,
    c1, c2, mu, ka, kb, delta,
    k1, k2, k3, v1, v2, boundary_layer, robust_as_acceleration,
    offset, inv_scale, centres, inv_two_b2, weights, rate, d_scale, dt, leak_kind, sigma,
    friction, s_out, a_ref_out, torque_out, estimate_out, phi,
):  # pragma: no cover - compiled; covered through the controllers' tests
    """One tick of FxTSMC(-RBF); writes into the ``*_out`` buffers and updates ``weights``.

    Outputs: ``s_out`` (19); ``a_ref_out = qdd_d - d`` with ``d`` the known part of (20), at which
    the rigid-body inverse dynamics (RNEA) plus ``friction * v`` is ``-eta`` (26);
    ``estimate_out = W^T phi(x)`` (28) before the update; and ``torque_out = friction * v -
    robust - estimate``, where ``robust`` is the reaching law of (25) with scaled gains. So the
    torque is ``rnea(q, v, a_ref) + torque_out`` with the model, or ``torque_out`` without it
    (pass zero friction). With ``robust_as_acceleration`` the reaching law is an acceleration
    applied through M(q): it is subtracted from ``a_ref_out`` instead of ``torque_out``. A
    network with zero nodes gives ``estimate_out = 0``. Returns the Frobenius norm of the
    updated weights (0 without a network).
    """
    n = q.shape[0]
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
        if robust_as_acceleration:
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
    """Compile (or load from the cache) the kernel on tiny inputs."""
    one = np.zeros(1)
    fixed_time_tick(
        one, one, one, one, one, np.ones(1), np.ones(1), 0.1, 1.0, 1.0, 1.5,
        np.ones(1), np.ones(1), np.ones(1), 1.5, 0.5, 0.05, False,
        np.zeros(5), np.ones(5), np.zeros((1, 5)), np.ones(1), np.zeros((1, 1)), 1.0, np.ones(1),
        1e-3, 0, 0.0, np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1), np.zeros(1),
    )
    clip_in_place(np.zeros(1), np.ones(1))
    state_error(np.zeros(1), np.zeros(1), np.zeros(1))
    work, x = np.zeros((RK4_ROWS, 1)), np.zeros(1)
    for stage in range(4):
        rk4_point(work, stage, x, x, x, 0.1, x)
    rk4_finish(np.zeros(1), np.zeros(1), work, x, x, x, x, 0.1)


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


# Rows of the Runge-Kutta work array (shape (ROWS, n)): the three stage points, the torque
# handed to ABA, the friction coefficients.
Q2, V2, Q3, V3, Q4, V4, TAU_S, FRICTION, RK4_ROWS = 0, 1, 2, 3, 4, 5, 6, 7, 8


@njit(cache=True)
def rk4_point(work, stage, q, v, a_prev, c, tau):  # pragma: no cover
    """Stage ``stage`` (0-3) of RK4, written into ``work``.

    The point ``(q, v) + c (v_prev, a_prev)`` and the torque ``tau - friction * v_stage`` that
    the frictionless ABA needs there. Stage 0 is the start point itself (only the torque is computed).
    """
    n = q.shape[0]
    if stage == 0:
        for i in range(n):
            work[TAU_S, i] = tau[i] - work[FRICTION, i] * v[i]
        return
    qs, vs = 2 * (stage - 1), 2 * (stage - 1) + 1
    for i in range(n):
        v_prev = v[i] if stage == 1 else work[vs - 2, i]
        work[qs, i] = q[i] + c * v_prev
        work[vs, i] = v[i] + c * a_prev[i]
        work[TAU_S, i] = tau[i] - work[FRICTION, i] * work[vs, i]


@njit(cache=True)
def rk4_finish(q, v, work, a1, a2, a3, a4, h):  # pragma: no cover
    """The RK4 update of ``(q, v)`` in place from the four stage slopes."""
    sixth = h / 6.0
    for i in range(q.shape[0]):
        q[i] += sixth * (v[i] + 2.0 * (work[V2, i] + work[V3, i]) + work[V4, i])
        v[i] += sixth * (a1[i] + 2.0 * (a2[i] + a3[i]) + a4[i])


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
