"""The one registry of controllers: kind name -> class, gains type, label, scenario keys.

Scenario files, ``fxtrbf track``, campaigns, tuning and the command line all build controllers
through :func:`build_controller` and list them from :data:`CONTROLLERS`; adding a controller is
one entry here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, cast

from ..errors import InvalidParameter
from ..robot.model import RobotModel
from . import fxtsmc, fxtsmc_rbf, smc
from .base import Controller, OperatingPoints
from .ctc import ComputedTorque, CTCGains
from .fxtsmc import FixedTimeGains, FixedTimeSMC
from .fxtsmc_rbf import FixedTimeSMCRBF
from .sliding.composition import Composition
from .sliding.rbf import RBFParameters
from .sliding_mode import SlidingMode
from .smc import SlidingModeControl, SMCGains

#: FxTSMC-RBF modes: the network replaces the model (``paper``) or learns its error (``residual``).
MODES = ("residual", "paper")


@dataclass(frozen=True)
class ControllerKind:
    """One kind of controller.

    Attributes:
        name: The kind as scenario files and the CLI spell it (``fxtsmc_rbf``).
        cls: The controller class.
        gains: The frozen dataclass of its gains.
        label: A label for reports (``FxTSMC-RBF``).
        adaptive: Whether it has an RBF network (then it takes ``rbf`` and ``mode``).
        composed: Whether it is a composition (:class:`~fxtrbf.control.SlidingMode`):
            its ``gains`` is a :class:`~fxtrbf.control.sliding.Composition` holding every part.
    """

    name: str
    cls: type[Controller]
    gains: type
    label: str
    adaptive: bool = False
    composed: bool = False

    @property
    def scenario_keys(self) -> tuple[str, ...]:
        """The keys of a ``[controllers.NAME]`` table of a scenario file for this kind."""
        if self.composed:
            return ("type", "label", "surface", "reaching", "compensator", "scaling")
        return ("type", "label", "gains") + (("mode", "rbf") if self.adaptive else ())

    def build(
        self,
        model: RobotModel,
        *,
        period: float = 1e-3,
        gains: Any = None,
        rbf: RBFParameters | None = None,
        mode: str = "residual",
        operating_points: OperatingPoints | None = None,
    ) -> Controller:
        """The controller for the nominal ``model`` (default gains where ``gains`` is None).

        ``operating_points`` (reference samples ``(q_d, qd_d, qdd_d)``) is where the period
        check is evaluated (:meth:`Controller.check_period`; default: the neutral pose).
        """
        if gains is not None and not isinstance(gains, self.gains):
            raise InvalidParameter(
                f"{self.name} takes gains of type {self.gains.__name__}, got {type(gains).__name__}"
            )
        if self.composed:
            if rbf is not None:
                raise InvalidParameter(
                    f"{self.name} takes its RBF settings in its compensator: "
                    "Composition(compensator=compensators.RBF(mode, params=RBFParameters(...)))")
            # gains passed the isinstance check against self.gains, Composition for this kind
            # (and from_composition checks it again)
            composition = cast(Composition, gains) if gains is not None else Composition()
            return SlidingMode.from_composition(model, composition, period,
                                                operating_points=operating_points)
        if self.adaptive:
            if mode not in MODES:
                raise InvalidParameter(f"mode must be one of {', '.join(MODES)}, got {mode!r}")
            return FixedTimeSMCRBF(model, gains, rbf, mode, period,  # type: ignore[arg-type]
                                   operating_points=operating_points)
        if rbf is not None:
            raise InvalidParameter(f"{self.name} has no RBF network: rbf settings do not apply")
        return self.cls(model, gains, period,  # type: ignore[call-arg, arg-type]
                        operating_points=operating_points)


#: Every controller fxtrbf has, by kind name (the order reports use).
CONTROLLERS: dict[str, ControllerKind] = {
    kind.name: kind
    for kind in (
        ControllerKind("fxtsmc_rbf", FixedTimeSMCRBF, FixedTimeGains, "FxTSMC-RBF", adaptive=True),
        ControllerKind("fxtsmc", FixedTimeSMC, FixedTimeGains, "FxTSMC"),
        ControllerKind("smc", SlidingModeControl, SMCGains, "SMC"),
        ControllerKind("ctc", ComputedTorque, CTCGains, "CTC"),
        ControllerKind("sliding_mode", SlidingMode, Composition, "Sliding mode", composed=True),
    )
}


#: The named sliding-mode presets as compositions, by kind: ``PRESETS["fxtsmc"](gains)`` is the
#: :class:`~fxtrbf.control.sliding.Composition` that ``FixedTimeSMC(model, gains)`` runs (and
#: ``PRESETS["fxtsmc_rbf"](gains, rbf, mode)``, ``PRESETS["smc"](gains)``), for
#: :meth:`SlidingMode.from_composition <fxtrbf.control.SlidingMode.from_composition>` or a scenario's
#: ``sliding_mode`` table.
PRESETS = {"fxtsmc": fxtsmc.composition, "fxtsmc_rbf": fxtsmc_rbf.composition,
           "smc": smc.composition}


def controller_kind(name: str) -> ControllerKind:
    """The registry entry of ``name``; :class:`InvalidParameter` lists the valid names."""
    try:
        return CONTROLLERS[name]
    except (KeyError, TypeError):
        raise InvalidParameter(
            f"unknown controller {name!r}; choose one of {', '.join(CONTROLLERS)}"
        ) from None


def build_controller(
    kind: str,
    model: RobotModel,
    *,
    period: float = 1e-3,
    gains: Any = None,
    rbf: RBFParameters | None = None,
    mode: str = "residual",
    operating_points: OperatingPoints | None = None,
) -> Controller:
    """A controller of ``kind`` (``fxtsmc_rbf``, ``fxtsmc``, ``smc``, ``ctc``, ``sliding_mode``).

    For ``sliding_mode``, ``gains`` is a :class:`~fxtrbf.control.sliding.Composition` (None: the
    paper's FxTSMC as a composition).

    Default gains (``gains=None``) are accelerations applied through M(q) (``scaling =
    "mass_matrix"``; ``"inertia"`` in the model-free paper mode), so they work on the paper's
    arm and on 6/7-DoF arms alike (docs/controllers/gains.md).
    """
    return controller_kind(kind).build(model, period=period, gains=gains, rbf=rbf, mode=mode,
                                       operating_points=operating_points)
