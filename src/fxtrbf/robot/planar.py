"""Featherstone's algorithms in planar vectors, for arms whose joint axes are all parallel.

When every joint of an arm is revolute and every joint axis points along the first one (the
paper's 2-DoF arm, a double pendulum, any "planar" chain), each body moves in a plane normal to
the axes, and the joint torques depend on the in-plane quantities only: per body an angle, an
angular velocity and acceleration about the common axis, a 2-D linear acceleration and force,
and a moment about the axis. R. Featherstone, *Rigid Body Dynamics Algorithms* (Springer 2008),
sec. 2.16 writes such motion with 3-D "planar" spatial vectors; here the same algorithms
(RNEA, CRBA) are written as the classical Newton-Euler equations of a body about its joint's
origin, which need no linear velocity at all:

* the origin of frame ``i`` accelerates (in its parent's frame) by
  ``a_i = a_p + alpha_p x p_i - omega_p^2 p_i``, the base by ``-g`` (gravity as an upward
  acceleration);
* the body's force is ``F = m a_i + alpha x h - omega^2 h`` and its moment about the origin
  ``N = I_o alpha + h x a_i`` (``h = m c`` its first moment, ``I_o`` its inertia about the axis
  through the origin);
* the composite inertia of a subtree, carried to the parent, is ``(m, R h + m p,
  I_o + 2 p . R h + m |p|^2)``.

One forward dynamics of the paper's arm took 0.22 us against the spatial algorithms' 0.30 us
of :mod:`fxtrbf.robot.rigid_body` when they came in (``benchmarks/dynamics_kernels.py
--baseline``, inside a compiled loop; two ``sincos`` of it), and 0.14 us since the kernels are
compiled without reference counting (:mod:`fxtrbf.jit`).
:func:`fxtrbf.robot.rigid_body.body_arrays` marks an arm planar (column
:data:`~fxtrbf.robot.body_columns.CHAIN` of ``links``) when its exported frames allow it, and
the kernels there call the ones here; the tests hold both to Pinocchio's ``rnea``, ``crba``
and ``aba`` to 1e-10.

The frames are the exported ones of :mod:`fxtrbf.robot.rigid_body` (each joint's axis on its
``z``): a planar arm's placements beyond the first are turns about ``z`` (and a shift along it,
which changes nothing in the plane), the first placement may be any rotation: it turns gravity
into the first joint's frame once per call.
"""

from __future__ import annotations

import math

from ..jit import jit
from .body_columns import (
    ARMATURE,
    FIRST_MOMENT,
    INERTIA,
    MASS,
    PARENT,
    PLACEMENT_ORIGIN,
    PLACEMENT_ROTATION,
)

#: Columns of the scratch row of a joint (a row of the spatial algorithms' ``state``): its
#: frame's turn in the parent's at q (cos, sin), its angular velocity and acceleration, its
#: origin's linear acceleration (2-D, own frame), the force and moment through the joint, and
#: the composite inertia of its subtree (mass, first moment, inertia about the axis).
COS, SIN, OMEGA, ALPHA, ACCELERATION, FORCE, MOMENT = 0, 1, 2, 3, 4, 6, 8
COMPOSITE_MASS, COMPOSITE_MOMENT, COMPOSITE_INERTIA = 9, 10, 12


@jit(inline=True)
def planar_turns(table, q, state):  # pragma: no cover - compiled
    """Each frame's turn in its parent's at ``q``: ``Rz(theta_i) Rz(q_i)`` as (cos, sin).

    The first joint's own placement turn is left out: it is folded into gravity instead.
    """
    for i in range(q.shape[0]):
        c, s = math.cos(q[i]), math.sin(q[i])
        if i == 0:
            state[i, COS], state[i, SIN] = c, s
        else:
            a, b = table[i, PLACEMENT_ROTATION], table[i, PLACEMENT_ROTATION + 3]
            state[i, COS], state[i, SIN] = a * c - b * s, b * c + a * s


@jit(inline=True)
def planar_rnea(table, links, gravity, mass_scale, q, v, a, state, tau):  # pragma: no cover
    """RNEA of a planar arm: ``tau = M(q) a + C(q, v) v + G(q)`` (plus ``armature * a``)."""
    n = q.shape[0]
    planar_turns(table, q, state)
    # gravity in the first joint's frame (without its turn q_0): R_0^T (-g), in-plane part
    g0 = -(table[0, PLACEMENT_ROTATION] * gravity[0] + table[0, PLACEMENT_ROTATION + 3] * gravity[1]
           + table[0, PLACEMENT_ROTATION + 6] * gravity[2])
    g1 = -(table[0, PLACEMENT_ROTATION + 1] * gravity[0] + table[0, PLACEMENT_ROTATION + 4] * gravity[1]
           + table[0, PLACEMENT_ROTATION + 7] * gravity[2])
    for i in range(n):
        c, s = state[i, COS], state[i, SIN]
        parent = links[i, PARENT]
        if parent < 0:
            w = dw = 0.0
            x, y = g0, g1
        else:
            w, dw = state[parent, OMEGA], state[parent, ALPHA]
            px, py = table[i, PLACEMENT_ORIGIN], table[i, PLACEMENT_ORIGIN + 1]
            # a_p + alpha_p x p - omega_p^2 p, in the parent's frame
            x = state[parent, ACCELERATION] - dw * py - w * w * px
            y = state[parent, ACCELERATION + 1] + dw * px - w * w * py
        ax, ay = c * x + s * y, c * y - s * x  # R^T (x, y)
        w += v[i]
        dw += a[i]
        state[i, OMEGA], state[i, ALPHA] = w, dw
        state[i, ACCELERATION], state[i, ACCELERATION + 1] = ax, ay
        scale = mass_scale[i]
        m, hx, hy = scale * table[i, MASS], scale * table[i, FIRST_MOMENT], scale * table[i, FIRST_MOMENT + 1]
        state[i, FORCE] = m * ax - dw * hy - w * w * hx
        state[i, FORCE + 1] = m * ay + dw * hx - w * w * hy
        state[i, MOMENT] = scale * table[i, INERTIA + 8] * dw + hx * ay - hy * ax
    for i in range(n - 1, -1, -1):
        tau[i] = state[i, MOMENT] + table[i, ARMATURE] * a[i]
        parent = links[i, PARENT]
        if parent >= 0:
            c, s = state[i, COS], state[i, SIN]
            fx, fy = state[i, FORCE], state[i, FORCE + 1]
            gx, gy = c * fx - s * fy, s * fx + c * fy  # R f
            px, py = table[i, PLACEMENT_ORIGIN], table[i, PLACEMENT_ORIGIN + 1]
            state[parent, FORCE] += gx
            state[parent, FORCE + 1] += gy
            state[parent, MOMENT] += state[i, MOMENT] + px * gy - py * gx


@jit(inline=True)
def planar_mass_matrix(table, links, mass_scale, state, out):  # pragma: no cover - compiled
    """CRBA of a planar arm, the turns already in ``state``: ``M(q)`` (10) into ``out``."""
    n = state.shape[0]
    for i in range(n):
        for j in range(n):  # a tree's pairs on different branches stay 0
            out[i, j] = 0.0
        scale = mass_scale[i]
        state[i, COMPOSITE_MASS] = scale * table[i, MASS]
        state[i, COMPOSITE_MOMENT] = scale * table[i, FIRST_MOMENT]
        state[i, COMPOSITE_MOMENT + 1] = scale * table[i, FIRST_MOMENT + 1]
        state[i, COMPOSITE_INERTIA] = scale * table[i, INERTIA + 8]
    for i in range(n - 1, -1, -1):
        parent = links[i, PARENT]
        if parent >= 0:
            c, s = state[i, COS], state[i, SIN]
            m = state[i, COMPOSITE_MASS]
            hx, hy = state[i, COMPOSITE_MOMENT], state[i, COMPOSITE_MOMENT + 1]
            rx, ry = c * hx - s * hy, s * hx + c * hy  # R h
            px, py = table[i, PLACEMENT_ORIGIN], table[i, PLACEMENT_ORIGIN + 1]
            state[parent, COMPOSITE_MASS] += m
            state[parent, COMPOSITE_MOMENT] += rx + m * px
            state[parent, COMPOSITE_MOMENT + 1] += ry + m * py
            state[parent, COMPOSITE_INERTIA] += (state[i, COMPOSITE_INERTIA]
                                                 + 2.0 * (px * rx + py * ry)
                                                 + m * (px * px + py * py))
    for i in range(n):
        # the force of a unit acceleration of joint i: alpha x h, and the moment I_o
        fx, fy = -state[i, COMPOSITE_MOMENT + 1], state[i, COMPOSITE_MOMENT]
        moment = state[i, COMPOSITE_INERTIA]
        out[i, i] = moment + table[i, ARMATURE]
        j = i
        while links[j, PARENT] >= 0:
            c, s = state[j, COS], state[j, SIN]
            fx, fy = c * fx - s * fy, s * fx + c * fy
            moment += table[j, PLACEMENT_ORIGIN] * fy - table[j, PLACEMENT_ORIGIN + 1] * fx
            j = links[j, PARENT]
            out[j, i] = moment
            out[i, j] = moment
