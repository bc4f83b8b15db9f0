"""FxTSMC with an adaptive RBF network (FxTSMC-RBF), eq. (35), in two modes.

.. math::
    \\tau = -D\\left(K_1 E^{v_1}(s) + K_2 E^{v_2}(s) + K_3 \\frac{s}{\\|s\\|}\\right) - \\hat\\eta

* ``mode="paper"``: ``eta_hat = W^T phi(x)`` replaces all of eta (32), model-free, as printed.
  The network must learn gravity too, from W = 0. Its gains are torques (``scaling="none"``)
  or use the constant apparent inertias ``D_i = 1/(M(q_0)^-1)_ii`` (``"inertia"``, the default
  in this mode).
* ``mode="residual"``: ``eta_hat = eta_nominal + W^T phi(x)``; the network learns only what the
  nominal Pinocchio model gets wrong (what a URDF user wants).

The weights follow ``dW/dt = +F_W phi(x) s^T D`` (the sign the Lyapunov proof (56)-(60) needs;
see :mod:`fxtrbf.control.sliding.rbf`), integrated over the real time between ticks (:mod:`.base`).

:class:`FixedTimeSMCRBF` is the preset of :class:`~fxtrbf.control.SlidingMode` with FxTSMC's
surface and law (:func:`fxtrbf.control.fxtsmc.composition`) and the RBF compensator
(:class:`~fxtrbf.control.sliding.compensators.RBF`); the adaptation-gain check is
:meth:`SlidingMode._check_adaptation <fxtrbf.control.SlidingMode>`.
"""

from __future__ import annotations

from typing import Literal

from ..errors import InvalidParameter
from ..robot.model import RobotModel
from . import fxtsmc
from .base import OperatingPoints
from .fxtsmc import FixedTimeGains, FixedTimeSMC
from .gains import check_gains_type
from .sliding.compensators import RBF
from .sliding.composition import Composition
from .sliding.rbf import RBFParameters

Mode = Literal["residual", "paper"]


def composition(gains: FixedTimeGains | None = None, rbf: RBFParameters | None = None,
                mode: Mode = "residual") -> Composition:
    """FxTSMC-RBF as a :class:`~fxtrbf.control.sliding.Composition`.

    FxTSMC's surface and law (:func:`fxtrbf.control.fxtsmc.composition`) with the RBF network
    of ``rbf`` (None: the defaults) in ``mode``. In ``paper`` mode the default gains use
    ``scaling="inertia"`` (the mode is model-free, see :class:`FixedTimeSMCRBF`).
    """
    g = gains if gains is not None else default_gains(mode)
    return fxtsmc.composition(g, RBF(mode, rbf if rbf is not None else RBFParameters()))


def default_gains(mode: Mode) -> FixedTimeGains:
    """The default gains of ``mode``: ``scaling="inertia"`` in the model-free ``paper`` mode."""
    return FixedTimeGains(scaling="inertia" if mode == "paper" else "mass_matrix")


class FixedTimeSMCRBF(FixedTimeSMC):
    """FxTSMC-RBF (35).

    Args:
        model: Nominal model (used for eta in ``residual`` mode, and for limits and D).
        gains: Surface and reaching-law gains (None: the defaults; in ``paper`` mode with
            ``scaling="inertia"``).
        rbf: Network layout and adaptation settings.
        mode: ``"residual"`` (default) or ``"paper"``.
        period: Nominal control period [s].
        saturate: Clip at the effort limits.
        operating_points: Reference samples for the period check (:meth:`check_period`).
    """

    kind = "fxtsmc_rbf"

    def __init__(
        self,
        model: RobotModel,
        gains: FixedTimeGains | None = None,
        rbf: RBFParameters | None = None,
        mode: Mode = "residual",
        period: float = 1e-3,
        *,
        saturate: bool = True,
        operating_points: OperatingPoints | None = None,
    ) -> None:
        if mode not in ("residual", "paper"):
            raise InvalidParameter(f"mode must be 'residual' or 'paper', got {mode!r}")
        if gains is not None:
            gains = check_gains_type(type(self).__name__, gains, FixedTimeGains)
        if rbf is not None and not isinstance(rbf, RBFParameters):
            raise InvalidParameter(f"rbf must be RBFParameters (None: the defaults), got "
                                   f"{type(rbf).__name__}: {rbf!r}")
        if mode == "paper" and gains is not None and gains.scaling == "mass_matrix":
            raise InvalidParameter(
                "mode='paper' is model-free, so scaling='mass_matrix' (which applies the gains "
                "through the model's M(q)) does not apply: use scaling='inertia' or 'none'"
            )
        #: ``"residual"`` or ``"paper"``.
        self.mode: Mode = mode
        self._gains = gains if gains is not None else default_gains(mode)
        self._setup(model, composition(self._gains, rbf, mode), period, saturate=saturate,
                    operating_points=operating_points)

    @property
    def label(self) -> str:
        """``fxtsmc_rbf (residual)`` or ``fxtsmc_rbf (paper)``."""
        return f"{self.kind} ({self.mode})"

    def fingerprint(self) -> dict:
        """What learned weights belong to: the law, the robot's joints and the network layout.

        Weights saved from one controller fit another only if these agree (the gains may
        differ: they change how the weights evolve, not what they mean). The format is
        FxTSMC-RBF's own (``kind``, ``mode``, ...), so saved weights load across versions.
        """
        net = self.network
        assert net is not None
        return {"kind": self.kind, "mode": self.mode, "robot": self.model.name,
                "joint_names": self.model.joint_names, "nodes": net.nodes,
                "normalise_inputs": net.params.normalise_inputs, "layout": self._layout_digest()}
