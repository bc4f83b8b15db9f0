"""Scenario files: a robot, a reference, a plant, controllers and their gains, in TOML.

:mod:`.reader` reads TOML tables with checked getters, :mod:`.spec` holds the typed frozen
values and builds library objects from them, :mod:`.load` turns a file into a
:class:`~.spec.Scenario`.
"""

from .load import load_controllers, load_scenario, packaged_scenarios, scenario_path
from .spec import (
    CircleSpec,
    ControllerSpec,
    MassRampSpec,
    PayloadSpec,
    PlantSpec,
    QuinticSpec,
    RobotSpec,
    Scenario,
    SinusoidSpec,
    TableRowSpec,
    TablesSpec,
)

__all__ = [
    "load_controllers",
    "load_scenario",
    "packaged_scenarios",
    "scenario_path",
    "Scenario",
    "RobotSpec",
    "CircleSpec",
    "SinusoidSpec",
    "QuinticSpec",
    "PlantSpec",
    "PayloadSpec",
    "MassRampSpec",
    "ControllerSpec",
    "TableRowSpec",
    "TablesSpec",
]
