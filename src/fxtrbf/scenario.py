"""Scenario files: a robot, a reference, a plant, controllers and their gains, in TOML.

A scenario file is read with :func:`load_scenario`, checked key by key (an unknown key, a wrong
type or a value out of range raises :class:`~fxtrbf.errors.InvalidScenario` naming the key and the
file), and turned into objects with the ``build_*`` methods of :class:`Scenario`. The packaged
files (``fxtrbf/scenarios/*.toml``, listed by :func:`packaged_scenarios`) document every choice
the paper leaves open in their comments; copy one, change a value, run it with ``fxtrbf run``.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from .controllers import (
    ComputedTorque,
    Controller,
    CTCGains,
    FixedTimeGains,
    FixedTimeSMC,
    FixedTimeSMCRBF,
    SlidingModeControl,
    SMCGains,
)
from .errors import FxtrbfError, InvalidScenario
from .model import RobotModel
from .perturb import LinearRamp, TimeVaryingMass, add_payload, scale_link_length, scale_link_mass
from .rbf import RBFParameters
from .reference import JointSinusoid, QuinticMove, Reference, TwoLinkCircle
from .result import Result
from .simulate import MeasurementNoise, SinusoidalDisturbance, StepDisturbance, simulate

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

CONTROLLER_TYPES = ("fxtsmc_rbf", "fxtsmc", "smc", "ctc")
REFERENCE_KINDS = ("two_link_circle", "joint_sinusoid", "quintic")


# ---------------------------------------------------------------------- reading tables
class _Table:
    """A TOML table being read: typed getters that name the key and file, and a final check."""

    def __init__(self, data: Any, where: str, file: str) -> None:
        if not isinstance(data, dict):
            raise InvalidScenario(f"{file}: [{where}] must be a table, got {type(data).__name__}")
        self.data, self.where, self.file = data, where, file
        self.used: set[str] = set()

    def _name(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def error(self, key: str, message: str) -> InvalidScenario:
        return InvalidScenario(f"{self.file}: {self._name(key)}: {message}")

    def has(self, key: str) -> bool:
        return key in self.data

    def get(self, key: str, default: Any = ...) -> Any:
        self.used.add(key)
        if key not in self.data:
            if default is ...:
                hint = ""
                close = difflib.get_close_matches(key, list(self.data), n=1)
                if close:
                    hint = f"; did you mean this key, not {close[0]!r}?"
                raise self.error(key, f"missing (this key is required){hint}")
            return default
        return self.data[key]

    def number(self, key: str, default: Any = ..., *, low: float | None = None,
               high: float | None = None, strict_low: bool = False) -> float:
        value = self.get(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, f"must be a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise self.error(key, f"must be finite, got {value!r}")
        if low is not None and (value <= low if strict_low else value < low):
            raise self.error(key, f"must be {'>' if strict_low else '>='} {low}, got {value!r}")
        if high is not None and value > high:
            raise self.error(key, f"must be <= {high}, got {value!r}")
        return value

    def integer(self, key: str, default: Any = ..., *, low: int = 0) -> int:
        value = self.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise self.error(key, f"must be an integer >= {low}, got {value!r}")
        return value

    def string(self, key: str, default: Any = ..., *, choices: tuple[str, ...] | None = None) -> str:
        value = self.get(key, default)
        if not isinstance(value, str):
            raise self.error(key, f"must be a string, got {value!r}")
        if choices is not None and value not in choices:
            raise self.error(key, f"must be one of {', '.join(choices)}; got {value!r}")
        return value

    def boolean(self, key: str, default: Any = ...) -> bool:
        value = self.get(key, default)
        if not isinstance(value, bool):
            raise self.error(key, f"must be true or false, got {value!r}")
        return value

    def numbers(self, key: str, default: Any = ..., *, length: int | None = None) -> tuple[float, ...]:
        value = self.get(key, default)
        if value is None:
            return None  # type: ignore[return-value]
        if isinstance(value, (int, float)) and not isinstance(value, bool) and length is None:
            value = [value]
        if not isinstance(value, list) or not all(
            isinstance(x, (int, float)) and not isinstance(x, bool) for x in value
        ):
            raise self.error(key, f"must be a list of numbers, got {value!r}")
        if length is not None and len(value) != length:
            raise self.error(key, f"must have {length} numbers, got {len(value)}")
        return tuple(float(x) for x in value)

    def strings(self, key: str, default: Any = ...) -> tuple[str, ...]:
        value = self.get(key, default)
        if not isinstance(value, list) or not all(isinstance(x, str) for x in value):
            raise self.error(key, f"must be a list of strings, got {value!r}")
        return tuple(value)

    def table(self, key: str, default: Any = ...) -> _Table:
        value = self.get(key, {} if default is ... else default)
        return _Table(value, self._name(key), self.file)

    def tables(self, key: str) -> list[_Table]:
        value = self.get(key, [])
        if not isinstance(value, list):
            raise self.error(key, "must be an array of tables ([[...]])")
        return [_Table(item, f"{self._name(key)}[{i}]", self.file) for i, item in enumerate(value)]

    def done(self) -> None:
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            valid = ", ".join(sorted(self.used)) or "(none)"
            raise self.error(unknown[0], f"unknown key; valid keys here: {valid}")


def _dataclass_from(table: _Table, cls: type, key: str) -> Any:
    """Build a frozen parameter dataclass from a TOML table, with errors naming key and file."""
    sub = table.table(key)
    names = {f.name: f for f in dataclasses.fields(cls)}
    values: dict[str, Any] = {}
    for name, value in sub.data.items():
        if name not in names:
            raise sub.error(name, f"unknown key; valid keys: {', '.join(names)}")
        if isinstance(value, list):
            if value and isinstance(value[0], list):
                value = tuple(tuple(float(x) for x in row) for row in value)
            elif all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in value):
                value = tuple(float(x) for x in value)
            else:
                raise sub.error(name, f"must be a number or a list of numbers, got {value!r}")
        elif isinstance(value, bool) or not isinstance(value, (int, float, str)):
            raise sub.error(name, f"has a wrong type: {value!r}")
        elif isinstance(value, int) and name != "nodes":
            value = float(value)
        values[name] = value
        sub.used.add(name)
    try:
        return cls(**values)
    except (FxtrbfError, TypeError, ValueError) as error:
        raise InvalidScenario(f"{table.file}: {sub.where}: {error}") from error


# ---------------------------------------------------------------------- the scenario
@dataclass(frozen=True)
class ControllerSpec:
    """One controller of a scenario: its type, label and parameter objects."""

    name: str
    type: str
    label: str
    mode: str = "residual"
    gains: Any = None
    rbf: RBFParameters | None = None

    def build(self, nominal: RobotModel, period: float) -> Controller:
        """The controller object for the nominal model."""
        if self.type == "fxtsmc_rbf":
            return FixedTimeSMCRBF(nominal, self.gains, self.rbf, self.mode, period)  # type: ignore[arg-type]
        if self.type == "fxtsmc":
            return FixedTimeSMC(nominal, self.gains, period)
        if self.type == "smc":
            return SlidingModeControl(nominal, self.gains, period)
        return ComputedTorque(nominal, self.gains, period)


@dataclass(frozen=True)
class PlantSpec:
    """How the true plant differs from the nominal model."""

    mass_scale: dict[str, float] = field(default_factory=dict)
    length_scale: dict[str, float] = field(default_factory=dict)
    payloads: tuple[dict[str, Any], ...] = ()
    mass_ramp: dict[str, Any] | None = None

    def with_scales(self, mass: dict[str, float], length: dict[str, float], ramp: bool) -> PlantSpec:
        """A copy with extra mass/length factors (multiplied in) and the ramp kept or dropped."""
        masses = dict(self.mass_scale)
        for link, factor in mass.items():
            masses[link] = masses.get(link, 1.0) * factor
        lengths = dict(self.length_scale)
        for link, factor in length.items():
            lengths[link] = lengths.get(link, 1.0) * factor
        return PlantSpec(masses, lengths, self.payloads, self.mass_ramp if ramp else None)

    def build(self, nominal: RobotModel):
        """The plant: a perturbed (and possibly time-varying) copy of ``nominal``."""
        robot = nominal
        for link, factor in self.mass_scale.items():
            robot = scale_link_mass(robot, link, factor)
        for link, factor in self.length_scale.items():
            robot = scale_link_length(robot, link, factor)
        for payload in self.payloads:
            robot = add_payload(robot, payload["link"], payload["mass"], payload["com"])
        if self.mass_ramp:
            ramp = self.mass_ramp
            return TimeVaryingMass(
                robot, ramp["link"], LinearRamp(ramp["start"], ramp["end"], ramp["t0"], ramp["t1"])
            )
        return robot

    def describe(self) -> str:
        """A short text for reports."""
        parts = [f"m({k}) x{v:g}" for k, v in self.mass_scale.items()]
        parts += [f"l({k}) x{v:g}" for k, v in self.length_scale.items()]
        parts += [f"+{p['mass']:g} kg on {p['link']}" for p in self.payloads]
        if self.mass_ramp:
            r = self.mass_ramp
            parts.append(f"m({r['link']}) ramp x{r['start']:g}->x{r['end']:g} over "
                         f"{r['t0']:g}-{r['t1']:g} s")
        return ", ".join(parts) or "exact model"


@dataclass(frozen=True)
class TableRow:
    """One row of Tables 2-3: which links' masses and lengths change, and the paper's values."""

    label: str
    mass: tuple[str, ...]
    length: tuple[str, ...]
    paper: dict[float, dict[str, tuple[float, float]]]
    marks: dict[float, dict[str, str]]


@dataclass(frozen=True)
class Tables:
    """Tables 2-3 of the paper: factors, rows, and whether the link-2 ramp stays on."""

    factors: tuple[float, ...]
    mass_ramp: bool
    controllers: tuple[str, ...]
    rows: tuple[TableRow, ...]


@dataclass(frozen=True)
class Scenario:
    """A parsed, checked scenario file (see ``fxtrbf/scenarios/section5.toml``)."""

    name: str
    description: str
    path: str
    robot: dict[str, Any]
    reference: dict[str, Any]
    plant: PlantSpec
    controllers: tuple[ControllerSpec, ...]
    duration: float
    dt: float
    substeps: int
    metric_window: tuple[float, float] | None
    error_bound: float
    q_offset: tuple[float, ...] | None
    noise: MeasurementNoise | None
    disturbances: tuple[Callable[[float], np.ndarray], ...]
    tables: Tables | None

    # ------------------------------------------------------------------ builders
    def build_nominal(self) -> RobotModel:
        """The nominal model the controllers use."""
        robot = self.robot
        if "name" in robot:
            return RobotModel.load(robot["name"])
        return RobotModel.from_urdf(
            robot["urdf"], package_dirs=robot.get("package_dirs", ()),
            gravity=robot.get("gravity", (0.0, 0.0, -9.81)),
            locked_joints=robot.get("locked_joints", ()),
            ee_frame=robot.get("ee_frame"),
        )

    def build_reference(self, nominal: RobotModel) -> Reference:
        """The reference, checked against the nominal model's joint count."""
        spec = dict(self.reference)
        kind = spec.pop("kind")
        try:
            if kind == "two_link_circle":
                if nominal.n != 2:
                    raise InvalidScenario(
                        f"{self.path}: reference.kind = 'two_link_circle' needs a 2-joint arm, "
                        f"{nominal.name} has {nominal.n}"
                    )
                l1, l2 = _planar_link_lengths(nominal)
                reference: Reference = TwoLinkCircle(l1, l2, **spec)
            elif kind == "joint_sinusoid":
                centre = spec.pop("centre", None)
                if centre is None:
                    centre = 0.5 * (nominal.lower_position_limit + nominal.upper_position_limit)
                reference = JointSinusoid(centre, **spec)
            else:
                reference = QuinticMove(**spec)
        except FxtrbfError as error:
            if isinstance(error, InvalidScenario):
                raise
            raise InvalidScenario(f"{self.path}: reference: {error}") from error
        if reference.n != nominal.n:
            raise InvalidScenario(
                f"{self.path}: the reference has {reference.n} joints, the robot {nominal.n}"
            )
        return reference

    def controller(self, name: str) -> ControllerSpec:
        """The controller spec called ``name``."""
        for spec in self.controllers:
            if spec.name == name:
                return spec
        valid = ", ".join(c.name for c in self.controllers)
        raise InvalidScenario(f"{self.path}: no controller {name!r}; this file has: {valid}")

    def initial_state(self, reference: Reference, n: int) -> np.ndarray | None:
        """Initial positions: the reference at t = 0 plus ``initial.q_offset``."""
        if self.q_offset is None:
            return None
        if len(self.q_offset) != n:
            raise InvalidScenario(f"{self.path}: initial.q_offset needs {n} numbers")
        return reference.sample(0.0)[0] + np.asarray(self.q_offset)

    def run(
        self,
        controller: str,
        *,
        plant: PlantSpec | None = None,
        duration: float | None = None,
        progress: Callable[[float], None] | None = None,
        record_end_effector: bool = True,
    ) -> Result:
        """Simulate one controller of this scenario (optionally on another plant) and return it.

        ``record_end_effector=False`` skips the end-effector paths (NaN in the result), for runs
        whose only use is a joint-error metric.
        """
        nominal = self.build_nominal()
        reference = self.build_reference(nominal)
        plant_spec = plant or self.plant
        spec = self.controller(controller)
        try:
            true_plant = plant_spec.build(nominal)
        except FxtrbfError as error:
            raise InvalidScenario(f"{self.path}: plant: {error}") from error
        ctrl = spec.build(nominal, self.dt)
        metadata = {
            "scenario": self.name,
            "scenario_file": self.path,
            "controller_name": spec.name,
            "controller_label": spec.label,
            "mode": spec.mode if spec.type == "fxtsmc_rbf" else None,
            "robot": nominal.source.to_dict(),
            "robot_name": nominal.name,
            "joint_names": nominal.joint_names,
            "ee_frame": nominal.ee_frame,
            "plant_description": plant_spec.describe(),
            "metric_window": list(self.metric_window) if self.metric_window else None,
            "gains": _as_dict(spec.gains),
            "rbf": _as_dict(spec.rbf),
        }
        return simulate(
            true_plant,
            ctrl,
            reference,
            duration=duration or self.duration,
            q0=self.initial_state(reference, nominal.n),
            substeps=self.substeps,
            disturbances=self.disturbances,
            noise=self.noise,
            error_bound=self.error_bound,
            progress=progress,
            metadata=metadata,
            record_end_effector=record_end_effector,
        )

    def table_cases(self) -> Iterator[tuple[TableRow, float, PlantSpec]]:
        """Every (row, factor, plant) of Tables 2-3."""
        if self.tables is None:
            return
        for factor in self.tables.factors:
            for row in self.tables.rows:
                plant = self.plant.with_scales(
                    {link: factor for link in row.mass},
                    {link: factor for link in row.length},
                    self.tables.mass_ramp,
                )
                yield row, factor, plant


def _as_dict(params: Any) -> dict[str, Any] | None:
    if params is None:
        return None
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(params).items()}


def _planar_link_lengths(robot: RobotModel) -> tuple[float, float]:
    model = robot.pinocchio_model
    l1 = float(np.linalg.norm(model.jointPlacements[2].translation))
    ee = model.frames[model.getFrameId(robot.ee_frame)]
    l2 = float(np.linalg.norm(ee.placement.translation))
    return l1, l2


# ---------------------------------------------------------------------- loading
def packaged_scenarios() -> list[str]:
    """Names of the scenario files shipped with fxtrbf."""
    folder = resources.files("fxtrbf") / "scenarios"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))


def scenario_path(name_or_path: str | Path) -> Path:
    """A packaged scenario name (``section5``) or a path, as an existing file path."""
    path = Path(name_or_path)
    if path.is_file():
        return path
    packaged = resources.files("fxtrbf") / "scenarios" / f"{name_or_path}.toml"
    if packaged.is_file():
        return Path(str(packaged))
    raise InvalidScenario(
        f"scenario file {name_or_path} not found; give a path to a .toml file or one of the "
        f"packaged scenarios: {', '.join(packaged_scenarios())}"
    )


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Read and check a scenario file.

    Raises:
        InvalidScenario: The file is missing, not TOML, or has an unknown key, a value of the
            wrong type or out of range; the message names the key and the file.
    """
    path = scenario_path(name_or_path)
    file = str(path)
    try:
        data = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as error:
        raise InvalidScenario(f"{file} is not valid TOML: {error}") from error
    top = _Table(data, "", file)
    name = top.string("name", path.stem)
    description = top.string("description", "")

    run = top.table("run")
    duration = run.number("duration", low=0.0, strict_low=True)
    dt = run.number("dt", 1e-3, low=0.0, strict_low=True, high=0.1)
    substeps = run.integer("substeps", 1, low=1)
    numbers = run.numbers("metric_window", None, length=2)
    window = (numbers[0], numbers[1]) if numbers else None
    error_bound = run.number("error_bound", math.pi, low=0.0, strict_low=True)
    run.done()

    robot_table = top.table("robot")
    robot: dict[str, Any] = {}
    if robot_table.has("name"):
        robot["name"] = robot_table.string("name")
    elif robot_table.has("urdf"):
        urdf = Path(robot_table.string("urdf"))
        robot["urdf"] = str(urdf if urdf.is_absolute() else path.parent / urdf)
        robot["gravity"] = robot_table.numbers("gravity", (0.0, 0.0, -9.81), length=3)
        robot["package_dirs"] = tuple(
            str(p if Path(p).is_absolute() else path.parent / p)
            for p in robot_table.strings("package_dirs", [])
        )
        robot["locked_joints"] = robot_table.strings("locked_joints", [])
        robot["ee_frame"] = robot_table.string("ee_frame", None) if robot_table.has("ee_frame") else None
    else:
        raise robot_table.error("name", "give either robot.name or robot.urdf")
    robot_table.done()

    reference = _read_reference(top.table("reference"))
    initial = top.table("initial")
    q_offset = initial.numbers("q_offset", None)
    initial.done()
    plant = _read_plant(top.table("plant"))
    disturbances = tuple(_read_disturbance(t) for t in top.tables("disturbance"))
    noise_table = top.table("noise")
    noise = None
    if noise_table.data:
        noise = MeasurementNoise(
            noise_table.number("position_std", 0.0, low=0.0),
            noise_table.number("velocity_std", 0.0, low=0.0),
            noise_table.integer("seed", 0),
        )
    noise_table.done()

    controllers_table = top.table("controllers")
    controllers = []
    for key in list(controllers_table.data):
        sub = controllers_table.table(key)
        kind = sub.string("type", choices=CONTROLLER_TYPES)
        label = sub.string("label", key)
        mode = sub.string("mode", "residual", choices=("residual", "paper"))
        gains_type = {"fxtsmc_rbf": FixedTimeGains, "fxtsmc": FixedTimeGains,
                      "smc": SMCGains, "ctc": CTCGains}[kind]
        gains = _dataclass_from(sub, gains_type, "gains")
        rbf = _dataclass_from(sub, RBFParameters, "rbf") if kind == "fxtsmc_rbf" else None
        sub.done()
        controllers.append(ControllerSpec(key, kind, label, mode, gains, rbf))
    if not controllers:
        raise top.error("controllers", "at least one [controllers.NAME] table is needed")
    controllers_table.done()

    tables = _read_tables(top.table("tables"), [c.name for c in controllers]) if top.has("tables") else None
    top.done()
    return Scenario(
        name=name, description=description, path=file, robot=robot, reference=reference,
        plant=plant, controllers=tuple(controllers), duration=duration, dt=dt, substeps=substeps,
        metric_window=window, error_bound=error_bound, q_offset=q_offset, noise=noise,
        disturbances=disturbances, tables=tables,
    )


def _read_reference(table: _Table) -> dict[str, Any]:
    kind = table.string("kind", choices=REFERENCE_KINDS)
    spec: dict[str, Any] = {"kind": kind}
    if kind == "two_link_circle":
        spec["centre"] = table.numbers("centre", (0.5, 0.5), length=2)
        spec["radius"] = table.number("radius", 0.2, low=0.0, strict_low=True)
        spec["hold"] = table.number("hold", 5.0, low=0.0)
        spec["duration"] = table.number("duration", 20.0, low=0.0, strict_low=True)
        spec["start_angle"] = table.number("start_angle", 0.0)
        elbow = table.integer("elbow", 1, low=-1)
        if elbow not in (1, -1):
            raise table.error("elbow", f"must be 1 or -1, got {elbow}")
        spec["elbow"] = elbow
    elif kind == "joint_sinusoid":
        spec["centre"] = table.numbers("centre", None)
        spec["amplitude"] = table.numbers("amplitude")
        spec["frequency"] = table.numbers("frequency")
        spec["phase"] = table.numbers("phase", (0.0,))
        spec["fade_in"] = table.number("fade_in", 1.0, low=0.0)
    else:
        spec["start"] = table.numbers("start")
        spec["goal"] = table.numbers("goal")
        spec["t0"] = table.number("t0", 0.0, low=0.0)
        spec["duration"] = table.number("duration", low=0.0, strict_low=True)
    table.done()
    return spec


def _read_factor_map(table: _Table, key: str) -> dict[str, float]:
    sub = table.table(key)
    values = {link: sub.number(link, low=0.0, strict_low=True) for link in list(sub.data)}
    sub.done()
    return values


def _read_plant(table: _Table) -> PlantSpec:
    mass = _read_factor_map(table, "mass_scale")
    length = _read_factor_map(table, "length_scale")
    payloads = []
    for item in table.tables("payload"):
        payloads.append({
            "link": item.string("link"),
            "mass": item.number("mass", low=0.0, strict_low=True),
            "com": item.numbers("com", (0.0, 0.0, 0.0), length=3),
        })
        item.done()
    ramp = None
    if table.has("mass_ramp"):
        r = table.table("mass_ramp")
        ramp = {
            "link": r.string("link"),
            "start": r.number("start", low=0.0, strict_low=True),
            "end": r.number("end", low=0.0, strict_low=True),
            "t0": r.number("t0", low=0.0),
            "t1": r.number("t1", low=0.0),
        }
        if not r.data["t1"] > r.data["t0"]:
            raise r.error("t1", f"must be > t0 ({ramp['t0']}), got {ramp['t1']}")
        r.done()
    table.done()
    return PlantSpec(mass, length, tuple(payloads), ramp)


def _read_disturbance(table: _Table):
    kind = table.string("kind", choices=("sinusoid", "step"))
    if kind == "sinusoid":
        disturbance: Any = SinusoidalDisturbance(table.numbers("amplitude"),
                                                 table.number("frequency", 1.0, low=0.0))
    else:
        disturbance = StepDisturbance(table.numbers("torque"), table.number("t0", 0.0, low=0.0))
    table.done()
    return disturbance


def _pair(values: tuple[float, ...]) -> tuple[float, float]:
    return values[0], values[1]


def _read_tables(table: _Table, controller_names: list[str]) -> Tables:
    factors = table.numbers("factors", (0.9, 1.1))
    for factor in factors:
        if factor <= 0:
            raise table.error("factors", f"must be > 0, got {factor}")
    mass_ramp = table.boolean("mass_ramp", False)
    controllers = table.strings("controllers", controller_names)
    for name in controllers:
        if name not in controller_names:
            raise table.error("controllers", f"{name!r} is not a [controllers.*] table here")
    rows = []
    for item in table.tables("rows"):
        paper: dict[float, dict[str, tuple[float, float]]] = {}
        marks: dict[float, dict[str, str]] = {}
        for key, factor in (("paper_decrease", 0.9), ("paper_increase", 1.1)):
            values = item.table(key)
            paper[factor] = {c: _pair(values.numbers(c, length=2)) for c in list(values.data)}
            values.done()
        for key, factor in (("paper_decrease_marks", 0.9), ("paper_increase_marks", 1.1)):
            note = item.table(key)
            marks[factor] = {c: note.string(c) for c in list(note.data)}
            note.done()
        rows.append(TableRow(item.string("label"), item.strings("mass", []),
                             item.strings("length", []), paper, marks))
        item.done()
    table.done()
    return Tables(factors, mass_ramp, controllers, tuple(rows))
