"""Scenario files (TOML) to :class:`~fxtrbf.app.scenario.spec.Scenario` values.

A scenario file is read with :func:`load_scenario` and checked key by key (an unknown key, a
wrong type or a value out of range raises :class:`~fxtrbf.errors.InvalidScenario` naming the key
and the file). The packaged files (``fxtrbf/app/scenarios/*.toml``, listed by
:func:`packaged_scenarios`) document every choice the paper leaves open in their comments; copy
one, change a value, run it with ``fxtrbf run``.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path
from typing import Any, cast

from ...control import CONTROLLERS
from ...control.fxtsmc_rbf import Mode
from ...control.gains import SCALINGS, Scaling
from ...control.registry import MODES
from ...control.sliding import COMPENSATORS, REACHING_LAWS, SURFACES, Composition
from ...control.sliding.compensators import RBF
from ...control.sliding.rbf import RBFParameters
from ...errors import FxtrbfError, InvalidScenario
from ...sim.disturbances import Disturbance, SinusoidalDisturbance, StepDisturbance
from ...sim.sensing import MeasurementNoise, SensorModel
from .reader import REQUIRED, TableReader, find_file, packaged_files, read_toml
from .spec import (
    REFERENCE_SPECS,
    CircleSpec,
    ControllerSpec,
    MassRampSpec,
    PayloadSpec,
    PlantSpec,
    QuinticSpec,
    ReferenceSpec,
    RobotSpec,
    Scenario,
    SinusoidSpec,
    TableRowSpec,
    TablesSpec,
)

#: Largest number of control ticks a scenario may ask for (duration / dt): 1e8 ticks is a
#: day of simulated time at 1 kHz and ~10 GB of records.
MAX_TICKS = 100_000_000


def packaged_scenarios() -> list[str]:
    """Names of the scenario files shipped with fxtrbf."""
    return packaged_files("scenarios")


def scenario_path(name_or_path: str | Path) -> Path:
    """A packaged scenario name (``section5``) or a path, as an existing file path."""
    return find_file(name_or_path, "scenarios", "scenario")


def load_scenario(name_or_path: str | Path) -> Scenario:
    """Read and check a scenario file.

    Raises:
        InvalidScenario: The file is missing, not UTF-8 TOML, or has an unknown key, a value
            of the wrong type or out of range; the message names the key and the file.
    """
    path = scenario_path(name_or_path)
    file = str(path)
    _, data = read_toml(path)
    top = TableReader(data, "", file)
    name = file_name_part(top, "name", top.string("name", path.stem))
    description = top.string("description", "")

    run = top.table("run")
    duration = run.number("duration", low=0.0, strict_low=True)
    dt = run.number("dt", 1e-3, low=0.0, strict_low=True, high=0.1)
    if duration / dt > MAX_TICKS:
        raise run.error("duration", f"asks for {duration / dt:.3g} control ticks (duration / dt); "
                                    f"at most {MAX_TICKS:.0e}: shorten the run or lengthen dt")
    substeps = run.integer("substeps", None, low=1, high=1000)  # none given: picked per plant
    window = run.numbers("metric_window", None, length=2)
    if window is not None and not window[1] > window[0]:
        raise run.error("metric_window", f"must be [start, end] with end > start, got {list(window)}")
    error_bound = run.number("error_bound", math.pi, low=0.0, strict_low=True)
    run.done()

    robot = _read_robot(top.table("robot"), path)
    reference = _read_reference(top.table("reference"))
    initial = top.table("initial")
    q_offset = initial.numbers("q_offset", None)
    initial.done()
    plant = _read_plant(top.table("plant"), path)
    disturbances = tuple(_read_disturbance(t) for t in top.tables("disturbance"))
    noise = _read_noise(top.table("noise"))
    sensing = top.dataclass("sensing", SensorModel) if top.has("sensing") else None
    if noise is not None and sensing is not None:
        raise top.error("noise", "give [noise] or [sensing], not both ([sensing] has "
                                 "position_noise and velocity_noise)")
    if sensing is not None:
        try:
            sensing.check_period(dt)
        except FxtrbfError as error:
            raise top.error("sensing", f"{error} (run.dt = {dt:g} s)") from error
    controllers = _read_controllers(top.table("controllers"), top)
    tables = _read_tables(top.table("tables"), [c.name for c in controllers]) \
        if top.has("tables") else None
    top.done()
    return Scenario(
        name=name, description=description, path=file, robot=robot, reference=reference,
        plant=plant, controllers=controllers, duration=duration, dt=dt, substeps=substeps,
        metric_window=(window[0], window[1]) if window else None, error_bound=error_bound,
        q_offset=q_offset, noise=noise, sensing=sensing, disturbances=disturbances, tables=tables,
    )


#: What a name that becomes part of an output file name may hold.
_SAFE_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]*")


def file_name_part(table: TableReader, key: str, value: str) -> str:
    """``value`` if it is safe as part of a file name (no folder, no ``..``), else an error."""
    if not _SAFE_NAME.fullmatch(value) or ".." in value:
        raise table.error(key, f"{value!r} becomes part of output file names: use letters, digits "
                               "and _ . + - only (no / or ..), starting with a letter or digit")
    return value


def _resolve(path: Path, value: str) -> str:
    """A path of the file, relative to the scenario's folder unless absolute."""
    return str(Path(value) if Path(value).is_absolute() else path.parent / value)


def _read_robot(table: TableReader, path: Path) -> RobotSpec:
    if table.has("name"):
        spec = RobotSpec(name=table.string("name"))
    elif table.has("urdf"):
        gravity = table.numbers("gravity", (0.0, 0.0, -9.81), length=3)
        spec = RobotSpec(
            urdf=resource(path, table.file_name("urdf")),
            gravity=(gravity[0], gravity[1], gravity[2]),
            package_dirs=tuple(_resolve(path, p) for p in table.strings("package_dirs", ())),
            locked_joints=table.strings("locked_joints", ()),
            ee_frame=table.string("ee_frame", None),
        )
    else:
        raise table.error("name", "give either robot.name (ur5, panda, paper_arm, ...) or "
                                  "robot.urdf (a path)")
    if table.has("drive_train"):
        spec = dataclasses.replace(spec, drive_train=resource(path, table.file_name("drive_train")))
    table.done()
    return spec


def _read_reference(table: TableReader) -> ReferenceSpec:
    kind = table.string("kind", choices=tuple(REFERENCE_SPECS))
    spec: ReferenceSpec
    if kind == CircleSpec.kind:
        centre = table.numbers("centre", (0.5, 0.5), length=2)
        spec = CircleSpec(
            centre=(centre[0], centre[1]),
            radius=table.number("radius", 0.2, low=0.0, strict_low=True),
            hold=table.number("hold", 5.0, low=0.0),
            duration=table.number("duration", 20.0, low=0.0, strict_low=True),
            start_angle=table.number("start_angle", 0.0),
            elbow=_elbow(table),
        )
    elif kind == SinusoidSpec.kind:
        spec = SinusoidSpec(
            centre=table.numbers("centre", None),
            amplitude=table.numbers("amplitude"),
            frequency=table.numbers("frequency"),
            phase=table.numbers("phase", (0.0,)),
            fade_in=table.number("fade_in", 1.0, low=0.0),
        )
    else:
        spec = QuinticSpec(
            start=table.numbers("start"),
            goal=table.numbers("goal"),
            t0=table.number("t0", 0.0, low=0.0),
            duration=table.number("duration", low=0.0, strict_low=True),
        )
    table.done()
    return spec


def _elbow(table: TableReader) -> int:
    elbow = table.integer("elbow", 1, low=-1, high=1)
    if elbow == 0:
        raise table.error("elbow", "must be 1 (q2 > 0) or -1 (q2 < 0), got 0")
    return elbow


def _read_factor_map(table: TableReader, key: str, *, zero: bool = False) -> dict[str, float]:
    sub = table.table(key)
    values = {link: sub.number(link, low=0.0, strict_low=not zero) for link in list(sub.data)}
    sub.done()
    return values


def resource(path: Path, value: str) -> str:
    """A file named in a scenario, resolved.

    Relative to the scenario's folder unless absolute, or ``PACKAGE:RELATIVE/PATH`` for a file
    an installed package ships (e.g. ``franky_sim:assets/fr3.xml``).
    """
    package, colon, inside = value.partition(":")
    if colon and package.isidentifier() and not Path(value).is_absolute():
        import importlib.util

        found = importlib.util.find_spec(package)
        if found is None or found.origin is None:
            raise InvalidScenario(f"{path}: {value!r} names a file of the package {package!r}, "
                                  f"which is not installed")
        return str(Path(found.origin).parent / inside)
    return _resolve(path, value)


def _read_plant(table: TableReader, path: Path) -> PlantSpec:
    mujoco = None
    if table.has("mujoco"):
        value = table.file_name("mujoco")
        mujoco = "urdf" if value == "urdf" else resource(path, value)
    armature = _read_factor_map(table, "armature_scale", zero=True)
    coulomb = _read_factor_map(table, "coulomb_scale", zero=True)
    mass = _read_factor_map(table, "mass_scale")
    length = _read_factor_map(table, "length_scale")
    payloads = []
    for item in table.tables("payload"):
        com = item.numbers("com", (0.0, 0.0, 0.0), length=3)
        payloads.append(PayloadSpec(item.string("link"), item.number("mass", low=0.0, strict_low=True),
                                    (com[0], com[1], com[2])))
        item.done()
    ramp = None
    if table.has("mass_ramp"):
        r = table.table("mass_ramp")
        ramp = MassRampSpec(
            link=r.string("link"),
            start=r.number("start", low=0.0, strict_low=True),
            end=r.number("end", low=0.0, strict_low=True),
            t0=r.number("t0", low=0.0),
            t1=r.number("t1", low=0.0),
        )
        if not ramp.t1 > ramp.t0:
            raise r.error("t1", f"must be > t0 ({ramp.t0:g}), got {ramp.t1:g}")
        r.done()
    table.done()
    return PlantSpec(mass, length, tuple(payloads), ramp, mujoco=mujoco, armature_scale=armature,
                     coulomb_scale=coulomb)


def _read_disturbance(table: TableReader) -> Disturbance:
    kind = table.string("kind", choices=("sinusoid", "step"))
    disturbance: Disturbance
    if kind == "sinusoid":
        disturbance = SinusoidalDisturbance(table.numbers("amplitude"),
                                            table.number("frequency", 1.0, low=0.0))
    else:
        disturbance = StepDisturbance(table.numbers("torque"), table.number("t0", 0.0, low=0.0))
    table.done()
    return disturbance


def _read_noise(table: TableReader) -> MeasurementNoise | None:
    if not table.data:
        return None
    noise = MeasurementNoise(
        table.number("position_std", 0.0, low=0.0),
        table.number("velocity_std", 0.0, low=0.0),
        table.integer("seed", 0, high=2**63),
    )
    table.done()
    return noise


def load_controllers(path: str | Path) -> tuple[ControllerSpec, ...]:
    """The ``[controllers.NAME]`` tables of a TOML file (a scenario, or ``best_gains.toml``).

    Other tables of the file are not read, so a whole scenario file works too.

    Raises:
        InvalidScenario: The file is missing or invalid, or has no controller table.
    """
    path = Path(path)
    if not path.is_file():
        raise InvalidScenario(f"gains file {path} not found (a TOML file with [controllers.NAME] "
                              "tables, such as a tuning study's best_gains.toml)")
    _, data = read_toml(path)
    top = TableReader(data, "", str(path))
    return _read_controllers(top.table("controllers"), top)


def _read_controllers(table: TableReader, top: TableReader) -> tuple[ControllerSpec, ...]:
    specs = []
    for key in list(table.data):
        file_name_part(table, key, key)
        sub = table.table(key)
        kind = CONTROLLERS[sub.string("type", choices=tuple(CONTROLLERS))]
        label = sub.string("label", key)
        if kind.composed:
            specs.append(ControllerSpec(key, kind.name, label, "residual", _read_composition(sub)))
            sub.done()
            continue
        mode = sub.string("mode", "residual", choices=MODES) if kind.adaptive else "residual"
        gains = sub.dataclass("gains", kind.gains)
        rbf = sub.dataclass("rbf", RBFParameters) if kind.adaptive else None
        sub.done()
        specs.append(ControllerSpec(key, kind.name, label, mode, gains, rbf))
    if not specs:
        raise top.error("controllers", "at least one [controllers.NAME] table is needed")
    table.done()
    return tuple(specs)


def _read_composition(sub: TableReader) -> Composition:
    """The composition of a ``type = "sliding_mode"`` table.

    Its keys: ``surface``, ``reaching``, ``compensator`` (tables, each with a ``type`` and the
    part's gains; an ``rbf`` compensator takes ``mode`` and the keys of ``RBFParameters``) and
    ``scaling`` (docs/compositions.md).
    """
    parts: list[Any] = []  # TableReader.dataclass's objects; Composition checks their types
    for key, table, default in (("surface", SURFACES, "fixed_time"),
                                ("reaching", REACHING_LAWS, "fixed_time"),
                                ("compensator", COMPENSATORS, "nominal")):
        given = sub.has(key)  # an absent part is the Python API's default, with its gains
        part = sub.table(key)
        name = part.string("type", REQUIRED if given else default, choices=tuple(table))
        values = {k: v for k, v in part.data.items() if k not in ("type", "mode")}
        values_reader = TableReader({key: values}, sub.where, sub.file)
        if name == "rbf":
            mode = cast(Mode, part.string("mode", "residual", choices=MODES))  # one of MODES
            parts.append(RBF(mode, values_reader.dataclass(key, RBFParameters)))
        else:
            if part.has("mode"):
                raise part.error("mode", f"applies only with type = \"rbf\", not {name!r}")
            parts.append(values_reader.dataclass(key, table[name]))
    scaling = cast("Scaling | None", sub.string("scaling", None, choices=SCALINGS))  # or absent
    surface, reaching, compensator = parts
    try:
        return Composition(surface, reaching, compensator, scaling=scaling)
    except FxtrbfError as error:
        raise InvalidScenario(f"{sub.file}: {sub.where}: {error}") from error


def _read_tables(table: TableReader, controller_names: list[str]) -> TablesSpec:
    factors = table.numbers("factors", (0.9, 1.1))
    if not factors:
        raise table.error("factors", "needs at least one factor")
    for factor in factors:
        if factor <= 0:
            raise table.error("factors", f"must be > 0, got {factor:g}")
    if len(set(factors)) != len(factors):
        raise table.error("factors", f"must be distinct, got {list(factors)}")
    mass_ramp = table.boolean("mass_ramp", False)
    controllers = table.strings("controllers", tuple(controller_names))
    for name in controllers:
        if name not in controller_names:
            raise table.error("controllers", f"{name!r} is not a [controllers.*] table here; "
                                             f"valid: {', '.join(controller_names)}")
    rows = []
    for item in table.tables("rows"):
        rows.append(TableRowSpec(item.string("label"), item.strings("mass", ()),
                                 item.strings("length", ())))
        item.done()
    table.done()
    return TablesSpec(factors, tuple(rows), controllers, mass_ramp)
