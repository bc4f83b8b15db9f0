"""Featherstone's rigid-body algorithms, compiled, over arrays exported from a Pinocchio model.

The compiled closed loop (:mod:`fxtrbf.sim.closed_loop`) cannot call Pinocchio from inside numba, so
it evaluates the dynamics itself, from the numbers Pinocchio holds: :func:`body_arrays` exports,
for each joint ``i`` of a serial arm (revolute or prismatic, one degree of freedom each), its
parent, its placement ``(R_i, p_i)`` in the parent's frame, its axis, the inertia of the body it
moves (mass ``m``, first moment ``h = m c`` and rotational inertia ``I_o`` about the joint
frame's origin), its armature, and the gravity. Pinocchio stays the source of truth: the tests
check every function here against ``pinocchio.rnea``, ``crba``, ``aba`` and the frame placements
at random states, to 1e-10 relative, on every arm fxtrbf supports.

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
from .model import RobotModel

#: Joint kinds of :attr:`BodyArrays.kind`.
REVOLUTE, PRISMATIC = 0, 1

_AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


class UnsupportedModel(ModelError):
    """A model the compiled algorithms do not cover (the simulator then uses Pinocchio)."""


class BodyArrays(NamedTuple):
    """The numbers of a serial arm the compiled algorithms need (one row per joint, base first).

    Attributes:
        parent: Index of the parent joint, -1 for the base, ``(n,)``.
        kind: :data:`REVOLUTE` or :data:`PRISMATIC`, ``(n,)``.
        axis: Unit joint axis in the joint's frame, ``(n, 3)``.
        rotation: Rotation of the joint's frame in its parent's at q = 0, ``(n, 3, 3)``.
        translation: Origin of the joint's frame in its parent's [m], ``(n, 3)``.
        mass: Mass of the body the joint moves [kg], ``(n,)``.
        first_moment: ``m c``, its centre of mass ``c`` in the joint frame [kg m], ``(n, 3)``.
        inertia: Rotational inertia about the joint frame's origin [kg m^2], ``(n, 3, 3)``.
        armature: Rotor inertia added on the diagonal of M [kg m^2], ``(n,)``.
        gravity: Gravity in the base frame [m/s^2], ``(3,)``.
    """

    parent: np.ndarray
    kind: np.ndarray
    axis: np.ndarray
    rotation: np.ndarray
    translation: np.ndarray
    mass: np.ndarray
    first_moment: np.ndarray
    inertia: np.ndarray
    armature: np.ndarray
    gravity: np.ndarray


class Workspace(NamedTuple):
    """Scratch arrays of the compiled algorithms for ``n`` joints (:func:`workspace`)."""

    rotation: np.ndarray  # (n, 3, 3) joint frame in its parent's, at q
    translation: np.ndarray  # (n, 3)
    motion: np.ndarray  # (n, 12): angular velocity, linear velocity, their derivatives
    force: np.ndarray  # (n, 6): force, moment about the joint frame's origin
    composite_mass: np.ndarray  # (n,)
    composite_moment: np.ndarray  # (n, 3)
    composite_inertia: np.ndarray  # (n, 3, 3)
    mass_matrix: np.ndarray  # (n, n)
    bias: np.ndarray  # (n,)
    zeros: np.ndarray  # (n,) always zero


def workspace(n: int) -> Workspace:
    """Fresh scratch arrays for an arm of ``n`` joints."""
    return Workspace(np.zeros((n, 3, 3)), np.zeros((n, 3)), np.zeros((n, 12)), np.zeros((n, 6)),
                     np.zeros(n), np.zeros((n, 3)), np.zeros((n, 3, 3)), np.zeros((n, n)),
                     np.zeros(n), np.zeros(n))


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
    arrays = BodyArrays(np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64), np.zeros((n, 3)),
                        np.zeros((n, 3, 3)), np.zeros((n, 3)), np.zeros(n), np.zeros((n, 3)),
                        np.zeros((n, 3, 3)), np.array(model.armature, dtype=float),
                        np.array(model.gravity.linear, dtype=float))
    if np.any(np.array(model.gravity.angular) != 0):
        raise UnsupportedModel(f"{robot.name}: gravity has an angular part")
    for i in range(n):
        joint = model.joints[i + 1]
        if joint.idx_v != i or joint.nv != 1:
            raise UnsupportedModel(f"{robot.name}: joint {i + 1} is not the {i}-th coordinate")
        kind, axis = _joint_kind(joint)
        arrays.kind[i] = kind
        arrays.axis[i] = axis
        arrays.parent[i] = model.parents[i + 1] - 1
        placement = model.jointPlacements[i + 1]
        arrays.rotation[i] = placement.rotation
        arrays.translation[i] = placement.translation
        body = model.inertias[i + 1]
        mass, c = float(body.mass), np.array(body.lever, dtype=float)
        arrays.mass[i] = mass
        arrays.first_moment[i] = mass * c
        # about the joint frame's origin: I_c + m (|c|^2 1 - c c^T) (parallel axes)
        arrays.inertia[i] = np.array(body.inertia) + mass * (c @ c * np.eye(3) - np.outer(c, c))
    return arrays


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


@jit(inline=True, reassociate=True)
def joint_transforms(bodies, q, rotation, translation):  # pragma: no cover - compiled
    """Each joint frame's rotation and origin in its parent's at ``q`` (placement x joint motion).

    Revolute: ``R = R_0 Rot(axis, q)`` (Rodrigues), ``p = p_0``; prismatic: ``R = R_0``,
    ``p = p_0 + R_0 axis q``.
    """
    for i in range(q.shape[0]):
        r0 = bodies.rotation[i]
        ax, ay, az = bodies.axis[i, 0], bodies.axis[i, 1], bodies.axis[i, 2]
        if bodies.kind[i] == REVOLUTE:
            c, s = math.cos(q[i]), math.sin(q[i])
            k = 1.0 - c
            joint = ((c + k * ax * ax, k * ax * ay - s * az, k * ax * az + s * ay),
                     (k * ay * ax + s * az, c + k * ay * ay, k * ay * az - s * ax),
                     (k * az * ax - s * ay, k * az * ay + s * ax, c + k * az * az))
            for r in range(3):
                for col in range(3):
                    rotation[i, r, col] = (r0[r, 0] * joint[0][col] + r0[r, 1] * joint[1][col]
                                           + r0[r, 2] * joint[2][col])
                translation[i, r] = bodies.translation[i, r]
        else:
            for r in range(3):
                for col in range(3):
                    rotation[i, r, col] = r0[r, col]
                translation[i, r] = bodies.translation[i, r] + q[i] * (
                    r0[r, 0] * ax + r0[r, 1] * ay + r0[r, 2] * az)


@jit(inline=True, reassociate=True)
def _cross(a0, a1, a2, b0, b1, b2):  # pragma: no cover - compiled
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@jit(inline=True, reassociate=True)
def _transpose_times(rotation, x0, x1, x2):  # pragma: no cover - compiled
    """``R^T x``: a vector of the parent's frame in the child's."""
    return (rotation[0, 0] * x0 + rotation[1, 0] * x1 + rotation[2, 0] * x2,
            rotation[0, 1] * x0 + rotation[1, 1] * x1 + rotation[2, 1] * x2,
            rotation[0, 2] * x0 + rotation[1, 2] * x1 + rotation[2, 2] * x2)


@jit(inline=True, reassociate=True)
def _times(rotation, x0, x1, x2):  # pragma: no cover - compiled
    """``R x``: a vector of the child's frame in the parent's."""
    return (rotation[0, 0] * x0 + rotation[0, 1] * x1 + rotation[0, 2] * x2,
            rotation[1, 0] * x0 + rotation[1, 1] * x1 + rotation[1, 2] * x2,
            rotation[2, 0] * x0 + rotation[2, 1] * x1 + rotation[2, 2] * x2)


@jit(inline=True, reassociate=True)
def _inertia_times(mass, h0, h1, h2, scale, inertia, w0, w1, w2, u0, u1, u2):  # pragma: no cover
    """A body inertia ``(mass, h, scale I_o)`` times a motion ``(w, u)``.

    The force ``(m u + w x h, scale I_o w + h x u)``: linear, then the moment about the frame's
    origin.
    """
    t0, t1, t2 = _cross(w0, w1, w2, h0, h1, h2)
    c0, c1, c2 = _cross(h0, h1, h2, u0, u1, u2)
    return (mass * u0 + t0, mass * u1 + t1, mass * u2 + t2,
            scale * (inertia[0, 0] * w0 + inertia[0, 1] * w1 + inertia[0, 2] * w2) + c0,
            scale * (inertia[1, 0] * w0 + inertia[1, 1] * w1 + inertia[1, 2] * w2) + c1,
            scale * (inertia[2, 0] * w0 + inertia[2, 1] * w1 + inertia[2, 2] * w2) + c2)


@jit(inline=True, reassociate=True)
def rnea_at(bodies, mass_scale, rotation, translation, v, a, gravity_on, work, tau):  # pragma: no cover
    """RNEA with the joint transforms already in ``rotation``, ``translation``; writes ``tau``.

    Forward pass, for each joint ``i`` from the base (``X`` the motion transform from the
    parent, ``S`` the joint's motion axis): ``v_i = X v_p + S qd_i``,
    ``a_i = X a_p + S qdd_i + v_i x S qd_i``, with ``a_base = -g`` (gravity as an upward
    acceleration of the base when ``gravity_on``); the body force
    ``f_i = I_i a_i + v_i x* I_i v_i``. Backward pass: ``tau_i = S^T f_i + armature_i qdd_i``
    and ``f_p += X^* f_i``.
    """
    n = v.shape[0]
    motion, force = work.motion, work.force
    g = bodies.gravity
    for i in range(n):
        rot = rotation[i]
        px, py, pz = translation[i, 0], translation[i, 1], translation[i, 2]
        parent = bodies.parent[i]
        if parent < 0:
            w0 = w1 = w2 = u0 = u1 = u2 = dw0 = dw1 = dw2 = 0.0
            if gravity_on:
                du0, du1, du2 = -g[0], -g[1], -g[2]
            else:
                du0 = du1 = du2 = 0.0
        else:
            m = motion[parent]
            w0, w1, w2, u0, u1, u2 = m[0], m[1], m[2], m[3], m[4], m[5]
            dw0, dw1, dw2, du0, du1, du2 = m[6], m[7], m[8], m[9], m[10], m[11]
        # the parent's motion at this frame's origin: v + w x p, a + dw x p
        c0, c1, c2 = _cross(w0, w1, w2, px, py, pz)
        e0, e1, e2 = _cross(dw0, dw1, dw2, px, py, pz)
        w0, w1, w2 = _transpose_times(rot, w0, w1, w2)
        u0, u1, u2 = _transpose_times(rot, u0 + c0, u1 + c1, u2 + c2)
        dw0, dw1, dw2 = _transpose_times(rot, dw0, dw1, dw2)
        du0, du1, du2 = _transpose_times(rot, du0 + e0, du1 + e1, du2 + e2)
        ax, ay, az = bodies.axis[i, 0], bodies.axis[i, 1], bodies.axis[i, 2]
        if bodies.kind[i] == REVOLUTE:
            w0 += ax * v[i]
            w1 += ay * v[i]
            w2 += az * v[i]
            # v_i x (S qd): angular w x (a qd), linear u x (a qd)
            x0, x1, x2 = _cross(w0, w1, w2, ax * v[i], ay * v[i], az * v[i])
            y0, y1, y2 = _cross(u0, u1, u2, ax * v[i], ay * v[i], az * v[i])
            dw0 += ax * a[i] + x0
            dw1 += ay * a[i] + x1
            dw2 += az * a[i] + x2
            du0 += y0
            du1 += y1
            du2 += y2
        else:
            u0 += ax * v[i]
            u1 += ay * v[i]
            u2 += az * v[i]
            y0, y1, y2 = _cross(w0, w1, w2, ax * v[i], ay * v[i], az * v[i])
            du0 += ax * a[i] + y0
            du1 += ay * a[i] + y1
            du2 += az * a[i] + y2
        m = motion[i]
        m[0], m[1], m[2], m[3], m[4], m[5] = w0, w1, w2, u0, u1, u2
        m[6], m[7], m[8], m[9], m[10], m[11] = dw0, dw1, dw2, du0, du1, du2
        # body force f = I a + v x* (I v), I = (mass, h, I_o) scaled
        scale = mass_scale[i]
        mass = scale * bodies.mass[i]
        h0, h1, h2 = (scale * bodies.first_moment[i, 0], scale * bodies.first_moment[i, 1],
                      scale * bodies.first_moment[i, 2])
        inertia = bodies.inertia[i]
        l0, l1, l2, k0, k1, k2 = _inertia_times(mass, h0, h1, h2, scale, inertia,
                                                w0, w1, w2, u0, u1, u2)  # momentum I v
        f0, f1, f2, n0, n1, n2 = _inertia_times(mass, h0, h1, h2, scale, inertia,
                                                dw0, dw1, dw2, du0, du1, du2)  # I a
        # v x* (l, k): linear w x l, angular w x k + u x l
        t0, t1, t2 = _cross(w0, w1, w2, l0, l1, l2)
        f0, f1, f2 = f0 + t0, f1 + t1, f2 + t2
        t0, t1, t2 = _cross(w0, w1, w2, k0, k1, k2)
        s0, s1, s2 = _cross(u0, u1, u2, l0, l1, l2)
        f = force[i]
        f[0], f[1], f[2] = f0, f1, f2
        f[3], f[4], f[5] = n0 + t0 + s0, n1 + t1 + s1, n2 + t2 + s2
    for i in range(n - 1, -1, -1):
        f = force[i]
        ax, ay, az = bodies.axis[i, 0], bodies.axis[i, 1], bodies.axis[i, 2]
        if bodies.kind[i] == REVOLUTE:
            tau[i] = ax * f[3] + ay * f[4] + az * f[5] + bodies.armature[i] * a[i]
        else:
            tau[i] = ax * f[0] + ay * f[1] + az * f[2] + bodies.armature[i] * a[i]
        parent = bodies.parent[i]
        if parent >= 0:
            rot = rotation[i]
            g0, g1, g2 = _times(rot, f[0], f[1], f[2])
            m0, m1, m2 = _times(rot, f[3], f[4], f[5])
            t0, t1, t2 = _cross(translation[i, 0], translation[i, 1], translation[i, 2],
                                g0, g1, g2)
            fp = force[parent]
            fp[0] += g0
            fp[1] += g1
            fp[2] += g2
            fp[3] += m0 + t0
            fp[4] += m1 + t1
            fp[5] += m2 + t2


@jit(reassociate=True)
def rnea(bodies, mass_scale, q, v, a, work, tau):  # pragma: no cover - compiled
    """``tau = M(q) a + C(q, v) v + G(q)`` [N m], as ``pinocchio.rnea``; writes ``tau``."""
    joint_transforms(bodies, q, work.rotation, work.translation)
    rnea_at(bodies, mass_scale, work.rotation, work.translation, v, a, True, work, tau)


@jit(inline=True, reassociate=True)
def mass_matrix_at(bodies, mass_scale, rotation, translation, work, out):  # pragma: no cover
    """CRBA with the joint transforms given: ``M(q)`` (10) into ``out`` (both triangles).

    The composite inertia of each subtree is accumulated from the tip (``I^c_p += X^* I^c_i X``);
    then ``M_ii = S_i^T I^c_i S_i + armature_i`` and, carrying ``F = I^c_i S_i`` towards the
    base, ``M_ji = M_ij = S_j^T F``.
    """
    n = rotation.shape[0]
    mass, moment, inertia = work.composite_mass, work.composite_moment, work.composite_inertia
    for i in range(n):
        scale = mass_scale[i]
        mass[i] = scale * bodies.mass[i]
        for r in range(3):
            moment[i, r] = scale * bodies.first_moment[i, r]
            for col in range(3):
                inertia[i, r, col] = scale * bodies.inertia[i, r, col]
    for i in range(n - 1, -1, -1):
        parent = bodies.parent[i]
        if parent >= 0:
            # the subtree's inertia in the parent's frame: h' = R h + m p,
            # I' = R I R^T - [R h]x [p]x - [p]x [R h]x - m [p]x [p]x
            rot = rotation[i]
            px, py, pz = translation[i, 0], translation[i, 1], translation[i, 2]
            m = mass[i]
            h0, h1, h2 = _times(rot, moment[i, 0], moment[i, 1], moment[i, 2])
            mass[parent] += m
            moment[parent, 0] += h0 + m * px
            moment[parent, 1] += h1 + m * py
            moment[parent, 2] += h2 + m * pz
            # [a]x [b]x = b a^T - (a . b) 1
            hp = h0 * px + h1 * py + h2 * pz
            pp = px * px + py * py + pz * pz
            hv, pv = (h0, h1, h2), (px, py, pz)
            child = inertia[i]
            for r in range(3):
                # row r of R I: then (R I R^T)_rc = (R I)_r . R_c
                a0 = rot[r, 0] * child[0, 0] + rot[r, 1] * child[1, 0] + rot[r, 2] * child[2, 0]
                a1 = rot[r, 0] * child[0, 1] + rot[r, 1] * child[1, 1] + rot[r, 2] * child[2, 1]
                a2 = rot[r, 0] * child[0, 2] + rot[r, 1] * child[1, 2] + rot[r, 2] * child[2, 2]
                for col in range(3):
                    rotated = a0 * rot[col, 0] + a1 * rot[col, 1] + a2 * rot[col, 2]
                    delta = 1.0 if r == col else 0.0
                    cross_terms = (pv[r] * hv[col] - hp * delta) + (hv[r] * pv[col] - hp * delta)
                    inertia[parent, r, col] += (rotated - cross_terms
                                                - m * (pv[r] * pv[col] - pp * delta))
    for i in range(n):
        ax, ay, az = bodies.axis[i, 0], bodies.axis[i, 1], bodies.axis[i, 2]
        h0, h1, h2 = moment[i, 0], moment[i, 1], moment[i, 2]
        ic = inertia[i]
        if bodies.kind[i] == REVOLUTE:  # F = I (a, 0): linear a x h, angular I_o a
            f0, f1, f2 = _cross(ax, ay, az, h0, h1, h2)
            n0 = ic[0, 0] * ax + ic[0, 1] * ay + ic[0, 2] * az
            n1 = ic[1, 0] * ax + ic[1, 1] * ay + ic[1, 2] * az
            n2 = ic[2, 0] * ax + ic[2, 1] * ay + ic[2, 2] * az
            out[i, i] = ax * n0 + ay * n1 + az * n2 + bodies.armature[i]
        else:  # F = I (0, a): linear m a, angular h x a
            f0, f1, f2 = mass[i] * ax, mass[i] * ay, mass[i] * az
            n0, n1, n2 = _cross(h0, h1, h2, ax, ay, az)
            out[i, i] = ax * f0 + ay * f1 + az * f2 + bodies.armature[i]
        j = i
        while bodies.parent[j] >= 0:
            rot = rotation[j]
            f0, f1, f2 = _times(rot, f0, f1, f2)
            m0, m1, m2 = _times(rot, n0, n1, n2)
            t0, t1, t2 = _cross(translation[j, 0], translation[j, 1], translation[j, 2],
                                f0, f1, f2)
            n0, n1, n2 = m0 + t0, m1 + t1, m2 + t2
            j = bodies.parent[j]
            bx, by, bz = bodies.axis[j, 0], bodies.axis[j, 1], bodies.axis[j, 2]
            if bodies.kind[j] == REVOLUTE:
                value = bx * n0 + by * n1 + bz * n2
            else:
                value = bx * f0 + by * f1 + bz * f2
            out[j, i] = value
            out[i, j] = value


@jit(reassociate=True)
def mass_matrix(bodies, mass_scale, q, work, out):  # pragma: no cover - compiled
    """``M(q)`` (10) [kg m^2] into ``out``, as ``pinocchio.crba`` (both triangles)."""
    joint_transforms(bodies, q, work.rotation, work.translation)
    mass_matrix_at(bodies, mass_scale, work.rotation, work.translation, work, out)


@jit(inline=True, reassociate=True)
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


@jit(reassociate=True)
def forward_dynamics(bodies, mass_scale, q, v, tau, work, acceleration):  # pragma: no cover
    """``a = M(q)^-1 (tau - C(q, v) v - G(q))`` [rad/s^2], as ``pinocchio.aba``.

    Writes ``acceleration``; returns False (and NaN accelerations) if M(q) is not positive
    definite.
    """
    rotation, translation = work.rotation, work.translation
    joint_transforms(bodies, q, rotation, translation)
    rnea_at(bodies, mass_scale, rotation, translation, v, work.zeros, True, work, work.bias)
    mass_matrix_at(bodies, mass_scale, rotation, translation, work, work.mass_matrix)
    for i in range(q.shape[0]):
        acceleration[i] = tau[i] - work.bias[i]
    return cholesky_solve(work.mass_matrix, acceleration)


@jit(reassociate=True)
def frame_positions(bodies, joint, rotation, translation, qs, work, out):  # pragma: no cover
    """The base-frame origin [m] of a frame fixed to ``joint`` along ``qs``, into ``out``.

    The frame's placement in that joint's frame is ``rotation``, ``translation``; ``joint = -1``
    is the base.
    """
    for k in range(qs.shape[0]):
        joint_transforms(bodies, qs[k], work.rotation, work.translation)
        x0, x1, x2 = translation[0], translation[1], translation[2]
        j = joint
        while j >= 0:  # carry the point to each parent frame: x' = R x + p
            x0, x1, x2 = _times(work.rotation[j], x0, x1, x2)
            x0 += work.translation[j, 0]
            x1 += work.translation[j, 1]
            x2 += work.translation[j, 2]
            j = bodies.parent[j]
        out[k, 0], out[k, 1], out[k, 2] = x0, x1, x2


def frame_path(robot: RobotModel, qs: np.ndarray, frame: str | None = None) -> np.ndarray:
    """:meth:`RobotModel.frame_path` compiled: frame origins [m] along ``qs`` ``(N, n)``.

    Raises:
        UnsupportedModel: As :func:`body_arrays`.
    """
    model = robot.pinocchio_model
    frame_id = robot.frame_id(frame or robot.ee_frame)
    placement = model.frames[frame_id].placement
    bodies = body_arrays(robot)
    out = np.empty((len(qs), 3))
    frame_positions(bodies, int(model.frames[frame_id].parentJoint) - 1,
                    np.array(placement.rotation), np.array(placement.translation),
                    np.ascontiguousarray(qs, dtype=float), workspace(robot.n), out)
    return out


def warm_up() -> None:
    """Compile (or load from the cache) the kernels of this module on a one-joint arm."""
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
