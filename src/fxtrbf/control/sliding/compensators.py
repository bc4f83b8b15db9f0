"""Compensators: what the controller knows, or learns, about the arm's dynamics.

Every composition commands (:mod:`fxtrbf.control.base`)

.. math::  \\tau = \\hat\\eta(q, \\dot q, a_r) - S\\,r(s), \\qquad a_r = \\ddot q_d - d

and the compensator chooses ``eta_hat``:

=============================  ====================================================
compensator                    ``eta_hat``
=============================  ====================================================
:class:`ModelFree`             0: ``tau = -S r(s)``, no model at all
:class:`NominalModel`          ``ID_nom(q, v, a_r) + F_v v`` (RNEA of the nominal model)
:class:`RBF` ``mode="paper"``  ``-W^T phi(x)`` (28)-(35): the network replaces the model
:class:`RBF` ``"residual"``    ``ID_nom(q, v, a_r) + F_v v - W^T phi(x)``
:class:`DisturbanceObserver`   ``ID_nom(q, v, a_r - delta_hat) + F_v v``
=============================  ====================================================

The disturbance observer is the nonlinear observer of Chen, Ballance, Gawthrop and O'Reilly
("A nonlinear disturbance observer for robotic manipulators", IEEE TIE 47(4), 2000) written
in the acceleration coordinates of the nominal model: the controller commands the acceleration
``a`` through ``ID_nom``, so the plant moves with ``q_ddot = a + delta``, where ``delta`` lumps
every model error and external torque (``delta = M^-1 (tau_d + (M_nom - M) a + ...)``). With
``L = l I`` and ``p(v) = l v`` (their eq. 9 with ``M`` replaced by the identity of these
coordinates)

.. math::  \\hat\\delta = z + l\\,\\dot q, \\qquad
           \\dot z = -l z - l(l\\,\\dot q + a), \\qquad
           \\dot{\\hat\\delta} = l(\\delta - \\hat\\delta),

a first-order filter of the disturbance with bandwidth ``l`` [1/s] that needs no
acceleration measurement. ``z`` advances over the real elapsed time between ticks by an
explicit Euler step with the previous tick's ``a`` (stable for ``l dt < 2``; ``z(0) = -l
v(0)``, so ``delta_hat`` starts at 0), and ``a_r -= delta_hat`` cancels the estimate. The
observer needs the commanded acceleration, known only when the robust term goes through
M(q): it requires ``scaling="mass_matrix"``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar, Literal

from ...errors import InvalidParameter
from ...jit import jit
from ...validation import finite_real
from .rbf import RBFParameters

#: Codes of the compensators in the compiled tick.
MODEL_FREE, NOMINAL_MODEL, RBF_NETWORK, DISTURBANCE_OBSERVER = range(4)


@jit
def advance_observer(estimate, previous_v, v, commanded, gain, elapsed):  # pragma: no cover
    """One Euler step of the observer over ``elapsed`` [s], per joint; ``previous_v = v`` after.

    ``delta_hat += l ((v - v_prev) - elapsed (a_prev + delta_hat))``, the step of ``z`` with
    ``delta_hat = z + l v``; nothing advances when ``elapsed = 0`` (the first tick, or a repeated
    time).
    """
    for i in range(v.shape[0]):
        if elapsed > 0.0:
            estimate[i] += gain * ((v[i] - previous_v[i]) - elapsed * (commanded[i] + estimate[i]))
        previous_v[i] = v[i]


@dataclass(frozen=True)
class Compensator:
    """Base class of the compensators.

    Attributes:
        name: The compensator as scenario files spell it (``compensator.type``).
        code: Its code in the compiled tick.
        uses_model: Whether the nominal model's inverse dynamics enter the torque.
    """

    name: ClassVar[str] = "compensator"
    code: ClassVar[int] = -1

    @property
    def uses_model(self) -> bool:
        """Whether ``ID_nom`` enters the torque."""
        return True

    @property
    def label(self) -> str:
        """A short name for reports."""
        return self.name


@dataclass(frozen=True)
class ModelFree(Compensator):
    """No model: ``tau = -S r(s)`` (the surface's ``d`` and ``qdd_d`` are not used)."""

    name: ClassVar[str] = "none"
    code: ClassVar[int] = MODEL_FREE

    @property
    def uses_model(self) -> bool:
        """False."""
        return False


@dataclass(frozen=True)
class NominalModel(Compensator):
    """The nominal model's inverse dynamics (26): ``eta_hat = ID_nom(q, v, a_r) + F_v v``."""

    name: ClassVar[str] = "nominal"
    code: ClassVar[int] = NOMINAL_MODEL


@dataclass(frozen=True)
class RBF(Compensator):
    """The paper's adaptive RBF network, eqs. (27)-(35) (:mod:`fxtrbf.control.sliding.rbf`, reused as is).

    Attributes:
        mode: ``"residual"`` (the network learns the nominal model's error) or ``"paper"``
            (it replaces the model, as printed; model-free).
        params: Layout and adaptation settings of the network.
    """

    name: ClassVar[str] = "rbf"
    code: ClassVar[int] = RBF_NETWORK
    mode: Literal["residual", "paper"] = "residual"
    params: RBFParameters = field(default_factory=RBFParameters)

    def __post_init__(self) -> None:
        if self.mode not in ("residual", "paper"):
            raise InvalidParameter(f"RBF compensator mode must be 'residual' or 'paper', got "
                                   f"{self.mode!r}")
        if not isinstance(self.params, RBFParameters):
            raise InvalidParameter(f"RBF compensator params must be RBFParameters, got "
                                   f"{type(self.params).__name__}: {self.params!r}")

    @property
    def uses_model(self) -> bool:
        """In ``residual`` mode only."""
        return self.mode == "residual"

    @property
    def label(self) -> str:
        """``rbf (residual)`` or ``rbf (paper)``."""
        return f"rbf ({self.mode})"


@dataclass(frozen=True)
class DisturbanceObserver(Compensator):
    """The nominal model plus the nonlinear disturbance observer (module docstring).

    Attributes:
        gain: Observer bandwidth ``l`` [1/s], > 0; ``l * period`` must be < 2.
    """

    name: ClassVar[str] = "observer"
    code: ClassVar[int] = DISTURBANCE_OBSERVER
    gain: float = 50.0

    def __post_init__(self) -> None:
        if not finite_real(self.gain) or not self.gain > 0:
            raise InvalidParameter(f"observer gain must be a positive number [1/s], got "
                                   f"{self.gain!r}")


#: Every compensator, by the name scenario files use.
COMPENSATORS: dict[str, type[Compensator]] = {cls.name: cls for cls in (
    ModelFree, NominalModel, RBF, DisturbanceObserver)}
