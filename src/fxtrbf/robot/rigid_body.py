"""Featherstone's rigid-body algorithms, compiled, over arrays exported from a Pinocchio model.

The compiled closed loop (:mod:`fxtrbf.sim.closed_loop`) cannot call Pinocchio from inside numba, so
it evaluates the dynamics itself, from the numbers Pinocchio holds: :func:`body_arrays` exports,
for each joint ``i`` of a serial arm (revolute or prismatic, one degree of freedom each), its
parent, its placement ``(R_i, p_i)`` in the parent's frame, the inertia of the body it moves
(mass ``m``, first moment ``h = m c`` and rotational inertia ``I_o`` about the joint frame's
origin), its armature, and the gravity. Pinocchio stays the source of truth: the tests check
every function here against ``pinocchio.rnea``, ``crba``, ``aba`` and the frame placements at
random states, to 1e-10 relative, on every arm fxtrbf supports.

**Joint frames with the axis on z.** Each joint frame is turned once, at export, by a rotation
``Q_i`` with ``Q_i e_z = axis_i`` (the identity when the axis already is ``z``): its placement
becomes ``(Q_p^T R_i Q_i, Q_p^T p_i)`` and its body's inertia ``(m, Q_i^T h, Q_i^T I_o Q_i)``.
The dynamics are the same; every joint then moves about or along its own ``z``, so a joint's
rotation is ``R_i Rz(q)`` (two columns mixed, no Rodrigues), its motion axis ``S = e_z`` and its
torque one component of the body force.

**Plain arrays.** A joint's numbers are one row of a float table (:data:`TABLE_COLUMNS` columns)
and one row of an int table (parent, kind); the scratch of one evaluation is one float array,
a row per joint, indexed in two dimensions. The closed loop hands the kernels these arrays, not
the tuples that hold them: with the axes on z, one forward dynamics costs half as much on the
paper's arm and two thirds on UR5 and Panda (``benchmarks/dynamics_kernels.py``). No kernel
allocates, so none touches a reference count (:mod:`fxtrbf.jit` compiles them without numba's
runtime).

The algorithms (R. Featherstone, *Rigid Body Dynamics Algorithms*, Springer 2008, ch. 5-6), with
spatial vectors written as pairs of 3-vectors (angular, linear) in each body's own frame:

* :func:`rnea`, the recursive Newton-Euler algorithm: ``tau = M(q) a + C(q, v) v + G(q)`` (plus
  ``armature * a``), as Pinocchio's ``rnea`` (eq. (7) of the paper without friction);
* :func:`mass_matrix`, the composite rigid-body algorithm: ``M(q)`` (10), armature on the
  diagonal;
* :func:`forward_dynamics`: ``a = M^-1 (tau - rnea(q, v, 0))`` by a Cholesky factorisation,
  the same accelerations as Pinocchio's ``aba``, for the few joints of an arm (n <= ~10) cheaper
  than ABA's extra passes;
* :func:`frame_positions`: the origin of a frame along configurations (the end-effector path).

An arm whose joints are all revolute about parallel axes (the paper's arm) takes the planar
form of RNEA and CRBA instead (:mod:`fxtrbf.robot.planar`, chosen at export by
:func:`body_arrays`): the same numbers, in a fraction of the operations.

``mass_scale`` multiplies each body's whole inertia ``(m, h, I_o)``: a mass change with the
centre of mass kept and the rotational inertia scaled with it, as
:func:`fxtrbf.robot.perturb.scale_link_mass` does (ones for the model as exported).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..errors import ModelError
from ..jit import jit
from .body_columns import (
    ARMATURE,
    CHAIN,
    FIRST_MOMENT,
    INERTIA,
    KIND,
    LINK_COLUMNS,
    MASS,
    PARENT,
    PLACEMENT_ORIGIN,
    PLACEMENT_ROTATION,
    PLANAR,
    PRISMATIC,
    REVOLUTE,
    SPATIAL,
    TABLE_COLUMNS,
)
from .model import RobotModel
from .planar import planar_mass_matrix, planar_rnea, planar_turns

#: Columns of :attr:`Workspace.state`: the joint frame in its parent's at q (rotation, origin),
#: its motion (angular and linear velocity, their derivatives), the body force (force, moment),
#: and the composite inertia of its subtree (mass, first moment, inertia) of the CRBA.
ROTATION, ORIGIN, MOTION, FORCE = 0, 9, 12, 24
COMPOSITE_MASS, COMPOSITE_MOMENT, COMPOSITE_INERTIA = 30, 31, 34
STATE_COLUMNS = 43

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


class UnsupportedModel(ModelError):
    """A model the compiled algorithms do not cover (the simulator then uses Pinocchio)."""


class BodyArrays(NamedTuple):
    """The numbers of a serial arm the compiled algorithms need (one row per joint, base first).

    Attributes:
        table: Placement, inertia and armature, ``(n, TABLE_COLUMNS)`` (columns
            :data:`PLACEMENT_ROTATION` ... :data:`ARMATURE`), in the frames with the axis on z.
        links: Parent (-1 for the base), kind (:data:`REVOLUTE`, :data:`PRISMATIC`) and chain
            (:data:`PLANAR` when every joint is revolute about an axis along the first's, from
            one root, else :data:`SPATIAL`; the same on every row), ``(n, 3)`` ints
            (:mod:`fxtrbf.robot.body_columns`).
        gravity: Gravity in the base frame [m/s^2], ``(3,)``.
        axis_frame: ``Q_i``, the turn of each joint's frame (``Q_i e_z`` is the joint's axis in
            Pinocchio's joint frame), ``(n, 3, 3)``: a point fixed to joint ``i`` at ``x`` in
            Pinocchio's frame is at ``Q_i^T x`` in this one.
    """

    table: np.ndarray
    links: np.ndarray
    gravity: np.ndarray
    axis_frame: np.ndarray


class Workspace(NamedTuple):
    """Scratch arrays of the compiled algorithms for ``n`` joints (:func:`workspace`).

    Attributes:
        state: A row per joint, ``(n, STATE_COLUMNS)`` (columns :data:`ROTATION` ...).
        mass_matrix: ``M(q)``, then its Cholesky factor, ``(n, n)``.
        zeros: Always zero, ``(n,)`` (the accelerations of the bias term).
    """

    state: np.ndarray
    mass_matrix: np.ndarray
    zeros: np.ndarray


def workspace(n: int) -> Workspace:
    """Fresh scratch arrays for an arm of ``n`` joints."""
    return Workspace(np.zeros((n, STATE_COLUMNS)), np.zeros((n, n)), np.zeros(n))


def body_arrays(robot: RobotModel) -> BodyArrays:
    """The arrays of ``robot``'s Pinocchio model that the compiled algorithms read.

    Raises:
        UnsupportedModel: A joint other than revolute or prismatic (one degree of freedom), or
            a gravity with an angular part.
    """
    model = robot.pinocchio_model
    n = model.nv
    if model.nq != n or model.njoints != n + 1:
        raise UnsupportedModel(f"{robot.name}: nq={model.nq}, nv={n}, {model.njoints - 1} joints; "
                               "the compiled algorithms need one coordinate per joint")
    if np.any(np.array(model.gravity.angular) != 0):
        raise UnsupportedModel(f"{robot.name}: gravity has an angular part")
    table, links = np.zeros((n, TABLE_COLUMNS)), np.zeros((n, LINK_COLUMNS), dtype=np.int64)
    turns = np.zeros((n, 3, 3))
    for i in range(n):
        joint = model.joints[i + 1]
        if joint.idx_v != i or joint.nv != 1:
            raise UnsupportedModel(f"{robot.name}: joint {i + 1} is not the {i}-th coordinate")
        kind, axis = _joint_kind(joint)
        parent = model.parents[i + 1] - 1
        links[i] = (parent, kind, SPATIAL)
        turns[i] = _turn_to(axis)
        parent_turn = turns[parent] if parent >= 0 else np.eye(3)
        placement = model.jointPlacements[i + 1]
        row = table[i]
        row[PLACEMENT_ROTATION:PLACEMENT_ORIGIN] = (
            parent_turn.T @ np.array(placement.rotation) @ turns[i]).ravel()
        row[PLACEMENT_ORIGIN:MASS] = parent_turn.T @ np.array(placement.translation)
        body = model.inertias[i + 1]
        mass, c = float(body.mass), np.array(body.lever, dtype=float)
        # about the joint frame's origin: I_c + m (|c|^2 1 - c c^T) (parallel axes)
        inertia = np.array(body.inertia) - mass * (c[:, None] * c)
        inertia.flat[::4] += mass * (c @ c)
        row[MASS] = mass
        row[FIRST_MOMENT:INERTIA] = turns[i].T @ (mass * c)
        row[INERTIA:ARMATURE] = (turns[i].T @ inertia @ turns[i]).ravel()
        row[ARMATURE] = model.armature[i]
    if _is_planar(table, links):
        links[:, CHAIN] = PLANAR
    return BodyArrays(table, links, np.array(model.gravity.linear, dtype=float), turns)


#: How far from a turn about z a placement may be and still count as one (:func:`_is_planar`).
PLANAR_TOLERANCE = 1e-12


def _is_planar(table: np.ndarray, links: np.ndarray) -> bool:
    """Every joint revolute, one root, every later placement a turn about z (axes as the first).

    The first placement may be any rotation (the planar algorithms turn gravity by it); a
    second joint on the base would be placed relative to the base, not to the first joint.
    """
    if np.any(links[:, KIND] != REVOLUTE) or np.any(links[1:, PARENT] < 0):
        return False
    rotations = table[1:, PLACEMENT_ROTATION:PLACEMENT_ORIGIN].reshape(-1, 3, 3)
    off_plane = np.concatenate([rotations[:, 2, :2], rotations[:, :2, 2]], axis=1)
    return bool(np.all(np.abs(off_plane) <= PLANAR_TOLERANCE)
                and np.all(np.abs(rotations[:, 2, 2] - 1.0) <= PLANAR_TOLERANCE))


def _turn_to(axis: np.ndarray) -> np.ndarray:
    """A rotation ``Q`` with ``Q e_z = axis`` (the identity for ``z``; exact for ``x``, ``y``).

    Its columns are ``x = helper x a / |helper x a|``, ``y = a x x`` and ``a``, with the helper
    ``e_x`` (or ``e_y`` when ``a`` is near ``e_x``); in plain floats, as numpy's ``cross``
    costs ~20 us on a 3-vector.
    """
    a0, a1, a2 = (float(c) for c in axis)
    norm = math.sqrt(a0 * a0 + a1 * a1 + a2 * a2)
    a0, a1, a2 = a0 / norm, a1 / norm, a2 / norm
    if a2 == 1.0:
        return np.eye(3)
    if abs(a0) < 0.9:  # e_x x a
        x0, x1, x2 = 0.0, -a2, a1
    else:  # e_y x a
        x0, x1, x2 = a2, 0.0, -a0
    length = math.sqrt(x0 * x0 + x1 * x1 + x2 * x2)
    x0, x1, x2 = x0 / length, x1 / length, x2 / length
    y0, y1, y2 = a1 * x2 - a2 * x1, a2 * x0 - a0 * x2, a0 * x1 - a1 * x0
    return np.array([[x0, y0, a0], [x1, y1, a1], [x2, y2, a2]])


def _joint_kind(joint) -> tuple[int, np.ndarray]:
    name = joint.shortname()
    for prefix, kind in (("JointModelR", REVOLUTE), ("JointModelP", PRISMATIC)):
        if name in (prefix + "X", prefix + "Y", prefix + "Z"):
            return kind, np.array(_AXES[name[-1]])
    if name == "JointModelRevoluteUnaligned":
        return REVOLUTE, np.array(joint.extract().axis, dtype=float)
    if name == "JointModelPrismaticUnaligned":
        return PRISMATIC, np.array(joint.extract().axis, dtype=float)
    raise UnsupportedModel(f"joint kind {name} (the compiled algorithms cover revolute and "
                           "prismatic joints)")


@jit(inline=True)
def joint_transforms(table, links, q, state):  # pragma: no cover - compiled
    """Each joint frame's rotation and origin in its parent's at ``q``, into ``state``.

    Revolute: ``R = R_0 Rz(q)`` (the first two columns of ``R_0`` turned by ``q``), ``p = p_0``;
    prismatic: ``R = R_0``, ``p = p_0 + q R_0 e_z``.
    """
    for i in range(q.shape[0]):
        if links[i, KIND] == REVOLUTE:
            c, s = math.cos(q[i]), math.sin(q[i])
            for r in range(3):
                x = table[i, PLACEMENT_ROTATION + 3 * r]
                y = table[i, PLACEMENT_ROTATION + 3 * r + 1]
                state[i, ROTATION + 3 * r] = c * x + s * y
                state[i, ROTATION + 3 * r + 1] = c * y - s * x
                state[i, ROTATION + 3 * r + 2] = table[i, PLACEMENT_ROTATION + 3 * r + 2]
                state[i, ORIGIN + r] = table[i, PLACEMENT_ORIGIN + r]
        else:
            for r in range(3):
                for col in range(3):
                    state[i, ROTATION + 3 * r + col] = table[i, PLACEMENT_ROTATION + 3 * r + col]
                state[i, ORIGIN + r] = (table[i, PLACEMENT_ORIGIN + r]
                                        + q[i] * table[i, PLACEMENT_ROTATION + 3 * r + 2])


@jit(inline=True)
def _cross(a0, a1, a2, b0, b1, b2):  # pragma: no cover - compiled
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@jit(inline=True)
def _transpose_times(state, i, x0, x1, x2):  # pragma: no cover - compiled
    """``R_i^T x``: a vector of the parent's frame in joint ``i``'s."""
    return (state[i, ROTATION] * x0 + state[i, ROTATION + 3] * x1 + state[i, ROTATION + 6] * x2,
            state[i, ROTATION + 1] * x0 + state[i, ROTATION + 4] * x1
            + state[i, ROTATION + 7] * x2,
            state[i, ROTATION + 2] * x0 + state[i, ROTATION + 5] * x1
            + state[i, ROTATION + 8] * x2)


@jit(inline=True)
def _times(state, i, x0, x1, x2):  # pragma: no cover - compiled
    """``R_i x``: a vector of joint ``i``'s frame in its parent's."""
    return (state[i, ROTATION] * x0 + state[i, ROTATION + 1] * x1 + state[i, ROTATION + 2] * x2,
            state[i, ROTATION + 3] * x0 + state[i, ROTATION + 4] * x1
            + state[i, ROTATION + 5] * x2,
            state[i, ROTATION + 6] * x0 + state[i, ROTATION + 7] * x1
            + state[i, ROTATION + 8] * x2)


@jit(inline=True)
def _inertia_times(table, i, scale, w0, w1, w2, u0, u1, u2):  # pragma: no cover - compiled
    """Body ``i``'s inertia ``scale (m, h, I_o)`` times a motion ``(w, u)``.

    The force ``(m u + w x h, I_o w + h x u)`` (scaled): linear, then the moment about the
    frame's origin.
    """
    h0, h1, h2 = table[i, FIRST_MOMENT], table[i, FIRST_MOMENT + 1], table[i, FIRST_MOMENT + 2]
    t0, t1, t2 = _cross(w0, w1, w2, h0, h1, h2)
    c0, c1, c2 = _cross(h0, h1, h2, u0, u1, u2)
    m = table[i, MASS]
    return (scale * (m * u0 + t0), scale * (m * u1 + t1), scale * (m * u2 + t2),
            scale * (table[i, INERTIA] * w0 + table[i, INERTIA + 1] * w1
                     + table[i, INERTIA + 2] * w2 + c0),
            scale * (table[i, INERTIA + 3] * w0 + table[i, INERTIA + 4] * w1
                     + table[i, INERTIA + 5] * w2 + c1),
            scale * (table[i, INERTIA + 6] * w0 + table[i, INERTIA + 7] * w1
                     + table[i, INERTIA + 8] * w2 + c2))


@jit(inline=True)
def rnea_at(table, links, gravity, mass_scale, v, a, state, tau):  # pragma: no cover - compiled
    """RNEA with the joint transforms already in ``state``; writes ``tau``.

    Forward pass, for each joint ``i`` from the base (``X`` the motion transform from the
    parent, ``S = e_z`` the joint's motion axis): ``v_i = X v_p + S qd_i``,
    ``a_i = X a_p + S qdd_i + v_i x S qd_i``, with ``a_base = -g`` (gravity as an upward
    acceleration of the base); the body force ``f_i = I_i a_i + v_i x* I_i v_i``. Backward
    pass: ``tau_i = S^T f_i + armature_i qdd_i`` and ``f_p += X^* f_i``.
    """
    n = v.shape[0]
    for i in range(n):
        px, py, pz = state[i, ORIGIN], state[i, ORIGIN + 1], state[i, ORIGIN + 2]
        parent = links[i, PARENT]
        if parent < 0:
            w0 = w1 = w2 = u0 = u1 = u2 = dw0 = dw1 = dw2 = 0.0
            du0, du1, du2 = -gravity[0], -gravity[1], -gravity[2]
        else:
            w0, w1, w2 = state[parent, MOTION], state[parent, MOTION + 1], state[parent, MOTION + 2]
            u0, u1, u2 = (state[parent, MOTION + 3], state[parent, MOTION + 4],
                          state[parent, MOTION + 5])
            dw0, dw1, dw2 = (state[parent, MOTION + 6], state[parent, MOTION + 7],
                             state[parent, MOTION + 8])
            du0, du1, du2 = (state[parent, MOTION + 9], state[parent, MOTION + 10],
                             state[parent, MOTION + 11])
        # the parent's motion at this frame's origin: v + w x p, a + dw x p
        c0, c1, c2 = _cross(w0, w1, w2, px, py, pz)
        e0, e1, e2 = _cross(dw0, dw1, dw2, px, py, pz)
        w0, w1, w2 = _transpose_times(state, i, w0, w1, w2)
        u0, u1, u2 = _transpose_times(state, i, u0 + c0, u1 + c1, u2 + c2)
        dw0, dw1, dw2 = _transpose_times(state, i, dw0, dw1, dw2)
        du0, du1, du2 = _transpose_times(state, i, du0 + e0, du1 + e1, du2 + e2)
        qd = v[i]
        if links[i, KIND] == REVOLUTE:  # v_i x (e_z qd): (w1 qd, -w0 qd, 0), (u1 qd, -u0 qd, 0)
            w2 += qd
            dw0 += w1 * qd
            dw1 -= w0 * qd
            dw2 += a[i]
            du0 += u1 * qd
            du1 -= u0 * qd
        else:  # the linear part of v_i x (0, e_z qd): w x e_z qd
            u2 += qd
            du0 += w1 * qd
            du1 -= w0 * qd
            du2 += a[i]
        state[i, MOTION], state[i, MOTION + 1], state[i, MOTION + 2] = w0, w1, w2
        state[i, MOTION + 3], state[i, MOTION + 4], state[i, MOTION + 5] = u0, u1, u2
        state[i, MOTION + 6], state[i, MOTION + 7], state[i, MOTION + 8] = dw0, dw1, dw2
        state[i, MOTION + 9], state[i, MOTION + 10], state[i, MOTION + 11] = du0, du1, du2
        # body force f = I a + v x* (I v)
        scale = mass_scale[i]
        l0, l1, l2, k0, k1, k2 = _inertia_times(table, i, scale, w0, w1, w2, u0, u1, u2)  # I v
        f0, f1, f2, n0, n1, n2 = _inertia_times(table, i, scale, dw0, dw1, dw2, du0, du1, du2)
        # v x* (l, k): linear w x l, angular w x k + u x l
        t0, t1, t2 = _cross(w0, w1, w2, l0, l1, l2)
        r0, r1, r2 = _cross(w0, w1, w2, k0, k1, k2)
        s0, s1, s2 = _cross(u0, u1, u2, l0, l1, l2)
        state[i, FORCE], state[i, FORCE + 1], state[i, FORCE + 2] = f0 + t0, f1 + t1, f2 + t2
        state[i, FORCE + 3] = n0 + r0 + s0
        state[i, FORCE + 4] = n1 + r1 + s1
        state[i, FORCE + 5] = n2 + r2 + s2
    for i in range(n - 1, -1, -1):
        along = FORCE + 5 if links[i, KIND] == REVOLUTE else FORCE + 2
        tau[i] = state[i, along] + table[i, ARMATURE] * a[i]
        parent = links[i, PARENT]
        if parent >= 0:
            g0, g1, g2 = _times(state, i, state[i, FORCE], state[i, FORCE + 1], state[i, FORCE + 2])
            m0, m1, m2 = _times(state, i, state[i, FORCE + 3], state[i, FORCE + 4],
                                state[i, FORCE + 5])
            t0, t1, t2 = _cross(state[i, ORIGIN], state[i, ORIGIN + 1], state[i, ORIGIN + 2],
                                g0, g1, g2)
            state[parent, FORCE] += g0
            state[parent, FORCE + 1] += g1
            state[parent, FORCE + 2] += g2
            state[parent, FORCE + 3] += m0 + t0
            state[parent, FORCE + 4] += m1 + t1
            state[parent, FORCE + 5] += m2 + t2


@jit(inline=True)
def mass_matrix_at(table, links, mass_scale, state, out):  # pragma: no cover - compiled
    """CRBA with the joint transforms in ``state``: ``M(q)`` (10) into ``out`` (both triangles).

    The composite inertia of each subtree is accumulated from the tip (``I^c_p += X^* I^c_i X``);
    then ``M_ii = S_i^T I^c_i S_i + armature_i`` and, carrying ``F = I^c_i S_i`` towards the
    base, ``M_ji = M_ij = S_j^T F``.
    """
    n = state.shape[0]
    for i in range(n):
        for j in range(n):  # a tree's pairs on different branches stay 0
            out[i, j] = 0.0
        scale = mass_scale[i]
        state[i, COMPOSITE_MASS] = scale * table[i, MASS]
        for r in range(3):
            state[i, COMPOSITE_MOMENT + r] = scale * table[i, FIRST_MOMENT + r]
        for r in range(9):
            state[i, COMPOSITE_INERTIA + r] = scale * table[i, INERTIA + r]
    for i in range(n - 1, -1, -1):
        parent = links[i, PARENT]
        if parent >= 0:
            # the subtree's inertia in the parent's frame: h' = R h + m p,
            # I' = R I R^T - [R h]x [p]x - [p]x [R h]x - m [p]x [p]x, with
            # [a]x [b]x = b a^T - (a . b) 1
            p = (state[i, ORIGIN], state[i, ORIGIN + 1], state[i, ORIGIN + 2])
            m = state[i, COMPOSITE_MASS]
            h = _times(state, i, state[i, COMPOSITE_MOMENT], state[i, COMPOSITE_MOMENT + 1],
                       state[i, COMPOSITE_MOMENT + 2])
            state[parent, COMPOSITE_MASS] += m
            for r in range(3):
                state[parent, COMPOSITE_MOMENT + r] += h[r] + m * p[r]
            hp = h[0] * p[0] + h[1] * p[1] + h[2] * p[2]
            pp = p[0] * p[0] + p[1] * p[1] + p[2] * p[2]
            # (R I)_r = row r of R times I; (R I R^T)_rc = (R I)_r . R_c (upper triangle)
            for r in range(3):
                a0 = (state[i, ROTATION + 3 * r] * state[i, COMPOSITE_INERTIA]
                      + state[i, ROTATION + 3 * r + 1] * state[i, COMPOSITE_INERTIA + 3]
                      + state[i, ROTATION + 3 * r + 2] * state[i, COMPOSITE_INERTIA + 6])
                a1 = (state[i, ROTATION + 3 * r] * state[i, COMPOSITE_INERTIA + 1]
                      + state[i, ROTATION + 3 * r + 1] * state[i, COMPOSITE_INERTIA + 4]
                      + state[i, ROTATION + 3 * r + 2] * state[i, COMPOSITE_INERTIA + 7])
                a2 = (state[i, ROTATION + 3 * r] * state[i, COMPOSITE_INERTIA + 2]
                      + state[i, ROTATION + 3 * r + 1] * state[i, COMPOSITE_INERTIA + 5]
                      + state[i, ROTATION + 3 * r + 2] * state[i, COMPOSITE_INERTIA + 8])
                for col in range(r, 3):
                    rotated = (a0 * state[i, ROTATION + 3 * col]
                               + a1 * state[i, ROTATION + 3 * col + 1]
                               + a2 * state[i, ROTATION + 3 * col + 2])
                    delta = 1.0 if r == col else 0.0
                    value = (rotated - (p[r] * h[col] + h[r] * p[col] - 2.0 * hp * delta)
                             - m * (p[r] * p[col] - pp * delta))
                    state[parent, COMPOSITE_INERTIA + 3 * r + col] += value
                    if col != r:
                        state[parent, COMPOSITE_INERTIA + 3 * col + r] += value
    for i in range(n):
        if links[i, KIND] == REVOLUTE:  # F = I^c (e_z, 0): linear e_z x h, angular I^c e_z
            f0, f1, f2 = -state[i, COMPOSITE_MOMENT + 1], state[i, COMPOSITE_MOMENT], 0.0
            n0, n1 = state[i, COMPOSITE_INERTIA + 2], state[i, COMPOSITE_INERTIA + 5]
            n2 = state[i, COMPOSITE_INERTIA + 8]
            out[i, i] = n2 + table[i, ARMATURE]
        else:  # F = I^c (0, e_z): linear m e_z, angular h x e_z
            f0, f1, f2 = 0.0, 0.0, state[i, COMPOSITE_MASS]
            n0, n1, n2 = state[i, COMPOSITE_MOMENT + 1], -state[i, COMPOSITE_MOMENT], 0.0
            out[i, i] = f2 + table[i, ARMATURE]
        j = i
        while links[j, PARENT] >= 0:
            f0, f1, f2 = _times(state, j, f0, f1, f2)
            m0, m1, m2 = _times(state, j, n0, n1, n2)
            t0, t1, t2 = _cross(state[j, ORIGIN], state[j, ORIGIN + 1], state[j, ORIGIN + 2],
                                f0, f1, f2)
            n0, n1, n2 = m0 + t0, m1 + t1, m2 + t2
            j = links[j, PARENT]
            value = n2 if links[j, KIND] == REVOLUTE else f2
            out[j, i] = value
            out[i, j] = value


@jit(inline=True)
def cholesky_solve(matrix, rhs):  # pragma: no cover - compiled
    """Solve ``matrix x = rhs`` in place (``x`` in ``rhs``) by Cholesky.

    ``matrix`` must be symmetric positive definite; its lower triangle is overwritten by the
    factor ``L`` (``M = L L^T``), with ``1 / L_jj`` on the diagonal (one division per column).
    Returns False if it is not positive definite (then ``rhs`` is NaN).
    """
    n = rhs.shape[0]
    for j in range(n):
        d = matrix[j, j]
        for k in range(j):
            d -= matrix[j, k] * matrix[j, k]
        if not d > 0.0:
            for i in range(n):
                rhs[i] = math.nan
            return False
        inverse = 1.0 / math.sqrt(d)
        matrix[j, j] = inverse
        for i in range(j + 1, n):
            x = matrix[i, j]
            for k in range(j):
                x -= matrix[i, k] * matrix[j, k]
            matrix[i, j] = x * inverse
    for i in range(n):
        x = rhs[i]
        for k in range(i):
            x -= matrix[i, k] * rhs[k]
        rhs[i] = x * matrix[i, i]
    for i in range(n - 1, -1, -1):
        x = rhs[i]
        for k in range(i + 1, n):
            x -= matrix[k, i] * rhs[k]
        rhs[i] = x * matrix[i, i]
    return True


@jit
def spatial_inverse_dynamics(table, links, gravity, mass_scale, q, v, a, state,
                             tau):  # pragma: no cover - compiled
    """:func:`inverse_dynamics_of` of an arm that is not planar (the spatial algorithms)."""
    joint_transforms(table, links, q, state)
    rnea_at(table, links, gravity, mass_scale, v, a, state, tau)


@jit(inline=True)
def inverse_dynamics_of(table, links, gravity, mass_scale, q, v, a, state,
                        tau):  # pragma: no cover - compiled
    """:func:`rnea` on the plain arrays of a :class:`BodyArrays` and a :class:`Workspace`.

    Inlined where it is called, and with it a planar arm's RNEA (:mod:`fxtrbf.robot.planar`);
    any other arm's is a call (:func:`spatial_inverse_dynamics`: the spatial algorithms inlined
    at every call site would compile for much longer).
    """
    if links[0, CHAIN] == PLANAR:
        planar_rnea(table, links, gravity, mass_scale, q, v, a, state, tau)
    else:
        spatial_inverse_dynamics(table, links, gravity, mass_scale, q, v, a, state, tau)


@jit(inline=True)
def _accelerations(matrix, tau, bias):  # pragma: no cover - compiled
    """``M a = tau - bias`` solved in place (``a`` in ``bias``); False if M is not positive definite."""
    for i in range(tau.shape[0]):
        bias[i] = tau[i] - bias[i]
    return cholesky_solve(matrix, bias)


@jit(inline=True)
def planar_forward_dynamics(table, links, gravity, mass_scale, q, v, tau, state, matrix, zeros,
                            acceleration):  # pragma: no cover - compiled
    """:func:`forward_dynamics_of` of a planar arm (:mod:`fxtrbf.robot.planar`), inlined.

    Small enough to inline: the closed loop's RK4 step then makes no call with eleven array
    arguments per stage (~0.06 us each on the paper's arm).
    """
    planar_rnea(table, links, gravity, mass_scale, q, v, zeros, state, acceleration)  # the bias
    planar_mass_matrix(table, links, mass_scale, state, matrix)
    return _accelerations(matrix, tau, acceleration)


@jit
def spatial_forward_dynamics(table, links, gravity, mass_scale, q, v, tau, state, matrix, zeros,
                             acceleration):  # pragma: no cover - compiled
    """:func:`forward_dynamics_of` of an arm that is not planar (the spatial algorithms).

    The bias ``rnea(q, v, 0)``, ``M(q)``, and ``M a = tau - bias`` by Cholesky.
    """
    joint_transforms(table, links, q, state)
    rnea_at(table, links, gravity, mass_scale, v, zeros, state, acceleration)  # the bias
    mass_matrix_at(table, links, mass_scale, state, matrix)
    return _accelerations(matrix, tau, acceleration)


@jit(inline=True)
def forward_dynamics_of(table, links, gravity, mass_scale, q, v, tau, state, matrix, zeros,
                        acceleration):  # pragma: no cover - compiled
    """:func:`forward_dynamics` on the plain arrays of a :class:`BodyArrays` and a :class:`Workspace`.

    Inlined where it is called, and with it a planar arm's (:func:`planar_forward_dynamics`);
    any other arm's is a call (:func:`spatial_forward_dynamics`: the spatial algorithms
    inlined made the cold compile of every kernel 49 s instead of 34 s).
    """
    if links[0, CHAIN] == PLANAR:
        return planar_forward_dynamics(table, links, gravity, mass_scale, q, v, tau, state,
                                       matrix, zeros, acceleration)
    return spatial_forward_dynamics(table, links, gravity, mass_scale, q, v, tau, state, matrix,
                                    zeros, acceleration)


@jit
def rnea(bodies, mass_scale, q, v, a, work, tau):  # pragma: no cover - compiled
    """``tau = M(q) a + C(q, v) v + G(q)`` [N m], as ``pinocchio.rnea``; writes ``tau``."""
    inverse_dynamics_of(bodies.table, bodies.links, bodies.gravity, mass_scale, q, v, a,
                        work.state, tau)


@jit
def mass_matrix(bodies, mass_scale, q, work, out):  # pragma: no cover - compiled
    """``M(q)`` (10) [kg m^2] into ``out``, as ``pinocchio.crba`` (both triangles)."""
    if bodies.links[0, CHAIN] == PLANAR:
        planar_turns(bodies.table, q, work.state)
        planar_mass_matrix(bodies.table, bodies.links, mass_scale, work.state, out)
    else:
        joint_transforms(bodies.table, bodies.links, q, work.state)
        mass_matrix_at(bodies.table, bodies.links, mass_scale, work.state, out)


@jit
def forward_dynamics(bodies, mass_scale, q, v, tau, work, acceleration):  # pragma: no cover
    """``a = M(q)^-1 (tau - C(q, v) v - G(q))`` [rad/s^2], as ``pinocchio.aba``.

    Writes ``acceleration``; returns False (and NaN accelerations) if M(q) is not positive
    definite.
    """
    return forward_dynamics_of(bodies.table, bodies.links, bodies.gravity, mass_scale, q, v, tau,
                               work.state, work.mass_matrix, work.zeros, acceleration)


@jit
def frame_positions(table, links, joint, point, qs, state, out):  # pragma: no cover - compiled
    """The base-frame origin [m] of a frame fixed to ``joint`` along ``qs``, into ``out``.

    ``point`` is the frame's origin in that joint's frame (with the axis on z); ``joint = -1``
    is the base.
    """
    for k in range(qs.shape[0]):
        joint_transforms(table, links, qs[k], state)
        x0, x1, x2 = point[0], point[1], point[2]
        j = joint
        while j >= 0:  # carry the point to each parent frame: x' = R x + p
            x0, x1, x2 = _times(state, j, x0, x1, x2)
            x0 += state[j, ORIGIN]
            x1 += state[j, ORIGIN + 1]
            x2 += state[j, ORIGIN + 2]
            j = links[j, PARENT]
        out[k, 0], out[k, 1], out[k, 2] = x0, x1, x2


def frame_path(robot: RobotModel, qs: np.ndarray, frame: str | None = None,
               bodies: BodyArrays | None = None) -> np.ndarray:
    """:meth:`RobotModel.frame_path` compiled: frame origins [m] along ``qs`` ``(N, n)``.

    ``bodies`` is ``body_arrays(robot)`` (or of a model with the same kinematics) when the
    caller has exported it already; else it is exported here.

    Raises:
        UnsupportedModel: As :func:`body_arrays`.
    """
    model = robot.pinocchio_model
    frame_id = robot.frame_id(frame or robot.ee_frame)
    joint = int(model.frames[frame_id].parentJoint) - 1
    bodies = body_arrays(robot) if bodies is None else bodies
    point = np.array(model.frames[frame_id].placement.translation, dtype=float)
    if joint >= 0:
        point = bodies.axis_frame[joint].T @ point
    out = np.empty((len(qs), 3))
    frame_positions(bodies.table, bodies.links, joint, point,
                    np.ascontiguousarray(qs, dtype=float), workspace(robot.n).state, out)
    return out


def warm_up() -> None:
    """Compile (or load from the cache) the kernels of this module on the paper's arm."""
    robot = RobotModel.paper_arm()
    bodies, work = body_arrays(robot), workspace(robot.n)
    x, out = np.zeros(robot.n), np.zeros(robot.n)
    ones = np.ones(robot.n)
    rnea(bodies, ones, x, x, x, work, out)
    mass_matrix(bodies, ones, x, work, np.zeros((robot.n, robot.n)))
    forward_dynamics(bodies, ones, x, x, x, work, out)
    frame_path(robot, np.zeros((1, robot.n)))


__all__ = ["BodyArrays", "UnsupportedModel", "body_arrays", "forward_dynamics", "frame_path",
           "mass_matrix", "rnea", "workspace"]
