"""The paper's closed-form dynamics of the 2-DoF arm, eqs. (5), (6) and (10)-(12).

With ``a1 = m1 r1^2 + m2 L1^2 + m2 r2^2 + I1``, ``a2 = m2 L1 r2``, ``a3 = m2 r2^2``,
``a4 = (m1 r1 + m2 L1) g``, ``a5 = m2 g r2``, ``a6 = I2`` (Section 2):

* :func:`mass_matrix` gives eq. (10) (``convention="paper"``, kinetic energy (1) as printed) or
  the rigid-body M that the URDF describes (``convention="rigid"``: ``+I2`` in M11 and M12).
* :func:`coriolis_matrix_paper` is eq. (11) as printed: its ``C qd`` is right, and it folds the
  viscous friction into C; its entries are not the Christoffel C that Pinocchio returns.
* :func:`coriolis_force` is ``C(q, qd) qd`` without friction (convention-independent).
* :func:`gravity` is eq. (12).
* :func:`torque_eq5_6` is eqs. (5)-(6) as printed; (5) misses a factor 2 in the cross term
  ``-2 a2 qd1 qd2 sin q2`` that (11) has.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InvalidParameter
from .paper_arm import Convention, TwoLinkParameters


def coefficients(p: TwoLinkParameters) -> tuple[float, float, float, float, float, float]:
    """The constants ``a1..a6`` of Section 2."""
    a1 = p.m1 * p.r1**2 + p.m2 * p.l1**2 + p.m2 * p.r2**2 + p.i1
    a2 = p.m2 * p.l1 * p.r2
    a3 = p.m2 * p.r2**2
    a4 = (p.m1 * p.r1 + p.m2 * p.l1) * p.g
    a5 = p.m2 * p.g * p.r2
    a6 = p.i2
    return a1, a2, a3, a4, a5, a6


def mass_matrix(p: TwoLinkParameters, q: np.ndarray, convention: Convention = "paper") -> np.ndarray:
    """Inertia matrix [kg m^2]: eq. (10) (``"paper"``) or the rigid-body one (``"rigid"``)."""
    a1, a2, a3, _, _, a6 = coefficients(p)
    c2 = math.cos(q[1])
    m = np.array([[a1 + 2 * a2 * c2, a3 + a2 * c2], [a3 + a2 * c2, a3 + a6]])
    if convention == "rigid":
        m[0, 0] += p.i2
        m[0, 1] += p.i2
        m[1, 0] += p.i2
    elif convention != "paper":
        raise InvalidParameter(f"convention must be 'rigid' or 'paper', got {convention!r}")
    return m


def coriolis_matrix_paper(p: TwoLinkParameters, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Eq. (11) as printed, viscous friction included [N m s/rad]."""
    _, a2, _, _, _, _ = coefficients(p)
    s2 = math.sin(q[1])
    return np.array(
        [
            [p.fv1 - 2 * a2 * qd[1] * s2, -a2 * qd[1] * s2],
            [a2 * s2 * qd[0], p.fv2],
        ]
    )


def coriolis_force(p: TwoLinkParameters, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
    """Centrifugal and Coriolis torque ``C(q, qd) qd`` [N m], friction excluded."""
    _, a2, _, _, _, _ = coefficients(p)
    s2 = math.sin(q[1])
    return np.array([-a2 * s2 * (2 * qd[0] * qd[1] + qd[1] ** 2), a2 * s2 * qd[0] ** 2])


def gravity(p: TwoLinkParameters, q: np.ndarray) -> np.ndarray:
    """Gravity torque, eq. (12) [N m]."""
    _, _, _, a4, a5, _ = coefficients(p)
    c12 = math.cos(q[0] + q[1])
    return np.array([a4 * math.cos(q[0]) + a5 * c12, a5 * c12])


def torque_eq5_6(p: TwoLinkParameters, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
    """Joint torques of eqs. (5)-(6) exactly as printed [N m] (note (6) writes ``a3 + a6``)."""
    a1, a2, a3, a4, a5, a6 = coefficients(p)
    s2, c2 = math.sin(q[1]), math.cos(q[1])
    c12 = math.cos(q[0] + q[1])
    tau1 = (
        (a1 + 2 * a2 * c2) * qdd[0]
        + (a3 + a2 * c2) * qdd[1]
        - a2 * qd[1] ** 2 * s2
        + (p.fv1 - a2 * qd[1] * s2) * qd[0]
        + a4 * math.cos(q[0])
        + a5 * c12
    )
    tau2 = (a3 + a2 * c2) * qdd[0] + (a3 + a6) * qdd[1] + a2 * s2 * qd[0] ** 2 + p.fv2 * qd[1] + a5 * c12
    return np.array([tau1, tau2])
