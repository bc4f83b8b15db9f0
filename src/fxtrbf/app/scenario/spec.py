"""A scenario as typed, frozen values: robot, reference, plant, controllers, run settings, tables.

Each spec is what a scenario file says, checked, with a ``build`` method that makes the library
object it describes. :func:`fxtrbf.app.scenario.load_scenario` reads them from TOML; they can
also be made in Python and changed with :func:`dataclasses.replace`.
"""

from __future__ import annotations

import dataclasses
import hashlib
import os
import pickle
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...control import Controller, controller_kind
from ...control.base import OperatingPoints
from ...control.sliding.rbf import RBFParameters
from ...errors import FxtrbfError, InvalidParameter, InvalidScenario
from ...robot.model import RobotModel
from ...robot.perturb import (
    LinearRamp,
    TimeVaryingMass,
    add_friction,
    add_payload,
    scale_link_com,
    scale_link_inertia,
    scale_link_length,
    scale_link_masses,
)
from ...sim.disturbances import Disturbance
from ...sim.reference import JointSinusoid, QuinticMove, Reference, TwoLinkCircle
from ...sim.result import Result
from ...sim.sensing import MeasurementNoise, SensorModel
from ...sim.simulator import Loop, check_disturbances, period_check_points, simulate
from ...validation import finite_real


@dataclass(frozen=True)
class RobotSpec:
    """The nominal robot: a name (:meth:`RobotModel.load`) or a URDF file.

    Attributes:
        name: Robot name, or None for a URDF file.
        urdf: Path of the URDF file (absolute, or resolved against the scenario's folder).
        gravity: Gravity [m/s^2] (URDF files only; named robots carry their own).
        package_dirs: Folders of ``package://`` meshes.
        locked_joints: Joints locked at their neutral position (none given: the gripper
            joints).
        ee_frame: End-effector frame (default: the model's).
        drive_train: An MJCF file whose armature and damping the nominal model takes (the
            drive train a URDF leaves out), or None.
    """

    name: str | None = None
    urdf: str | None = None
    gravity: tuple[float, float, float] = (0.0, 0.0, -9.81)
    package_dirs: tuple[str, ...] = ()
    locked_joints: tuple[str, ...] = ()
    ee_frame: str | None = None
    drive_train: str | None = None

    def build(self) -> RobotModel:
        """The nominal model."""
        if self.name is not None:
            robot = RobotModel.load(self.name)
        else:
            robot = RobotModel.from_urdf(
                str(self.urdf), package_dirs=self.package_dirs, gravity=self.gravity,
                locked_joints=self.locked_joints or None, ee_frame=self.ee_frame,
            )
        if self.drive_train is None:
            return robot
        from ...sim.mujoco_plant import MujocoPlant

        train = MujocoPlant.from_mjcf(self.drive_train, robot).drive_train()
        return robot.with_drive_train(armature=train["armature"], friction=train["damping"])


@dataclass(frozen=True)
class CircleSpec:
    """``two_link_circle``: the paper's end-effector circle for a 2-DoF planar arm [m, s, rad]."""

    centre: tuple[float, float] = (0.5, 0.5)
    radius: float = 0.2
    hold: float = 5.0
    duration: float = 20.0
    start_angle: float = 0.0
    elbow: int = 1
    kind = "two_link_circle"

    def build(self, nominal: RobotModel) -> Reference:
        """The circle for the nominal arm's link lengths."""
        if nominal.n != 2:
            raise InvalidParameter(f"kind = 'two_link_circle' needs a 2-joint arm, "
                                   f"{nominal.name} has {nominal.n}")
        l1, l2 = planar_link_lengths(nominal)
        return TwoLinkCircle(l1, l2, centre=self.centre, radius=self.radius, hold=self.hold,
                             duration=self.duration, start_angle=self.start_angle, elbow=self.elbow)


@dataclass(frozen=True)
class SinusoidSpec:
    """``joint_sinusoid``: ``centre + A sin(2 pi f t + phase)`` per joint, faded in [rad, Hz, s]."""

    amplitude: tuple[float, ...]
    frequency: tuple[float, ...]
    centre: tuple[float, ...] | None = None
    phase: tuple[float, ...] = (0.0,)
    fade_in: float = 1.0
    kind = "joint_sinusoid"

    def build(self, nominal: RobotModel) -> Reference:
        """The sinusoid; ``centre`` defaults to the middle of the joint ranges."""
        centre = self.centre
        if centre is None:
            centre = 0.5 * (nominal.lower_position_limit + nominal.upper_position_limit)
        _check_lengths(nominal, centre=centre, amplitude=self.amplitude,
                       frequency=self.frequency, phase=self.phase)
        return JointSinusoid(centre, self.amplitude, self.frequency, self.phase,
                             fade_in=self.fade_in)


@dataclass(frozen=True)
class QuinticSpec:
    """``quintic``: a rest-to-rest quintic move from ``start`` to ``goal`` [rad, s]."""

    start: tuple[float, ...]
    goal: tuple[float, ...]
    duration: float
    t0: float = 0.0
    kind = "quintic"

    def build(self, nominal: RobotModel) -> Reference:
        """The move."""
        _check_lengths(nominal, start=self.start, goal=self.goal)
        return QuinticMove(self.start, self.goal, self.t0, self.duration)


def _check_lengths(nominal: RobotModel, **values: Any) -> None:
    """Refuse a per-joint list whose length is not the robot's joint count (or 1)."""
    for key, value in values.items():
        count = len(value)
        if count != nominal.n and not (count == 1 and key != "centre" and key not in
                                       ("start", "goal")):
            one = " (or one for all)" if key not in ("centre", "start", "goal") else ""
            raise InvalidParameter(f"reference.{key} has {count} numbers; {nominal.name} has "
                                   f"{nominal.n} joints: give {nominal.n}{one}")


ReferenceSpec = CircleSpec | SinusoidSpec | QuinticSpec
#: Reference kinds of scenario files.
REFERENCE_SPECS: dict[str, type] = {spec.kind: spec for spec in (CircleSpec, SinusoidSpec, QuinticSpec)}


@dataclass(frozen=True)
class PayloadSpec:
    """A point mass only the plant carries: ``mass`` [kg] at ``com`` [m] in frame ``link``."""

    link: str
    mass: float
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class MassRampSpec:
    """A link mass factor rising linearly from ``start`` to ``end`` over ``t0..t1`` [s]."""

    link: str
    start: float
    end: float
    t0: float
    t1: float

    def factor(self) -> LinearRamp:
        """The factor as a function of time."""
        return LinearRamp(self.start, self.end, self.t0, self.t1)


def _per_joint(model: RobotModel, factors: Mapping[str, float], name: str) -> np.ndarray:
    """Joint name -> factor as an array over the model's joints (1 where none is given)."""
    unknown = [joint for joint in factors if joint not in model.joint_names]
    if unknown:
        raise InvalidParameter(f"{name} names {unknown}, not joints of {model.name}: "
                               f"{', '.join(model.joint_names)}")
    return np.array([factors.get(joint, 1.0) for joint in model.joint_names])


#: The nominal models and references :meth:`Scenario.nominal_and_reference` built in this
#: process, by robot, reference and duration; at most :data:`MAX_BUILT`.
_BUILT: dict[str, tuple[RobotModel, Reference]] = {}
MAX_BUILT = 8


def _stamp(path: str) -> tuple[int, int, int]:
    """A file's last change [ns], size and inode: another when it is edited or replaced."""
    status = os.stat(path)
    return status.st_mtime_ns, status.st_size, status.st_ino


#: The perturbed models :meth:`PlantSpec.build` made in this process: digest of the pickled
#: spec (without its ramp) -> (the nominal model it changed, the changed model).
_STATIC_PLANTS: dict[bytes, tuple[RobotModel, RobotModel]] = {}
#: At most this many are kept (the cache is emptied when full).
MAX_STATIC_PLANTS = 64


@dataclass(frozen=True)
class PlantSpec:
    """How the true plant differs from the nominal model.

    Attributes:
        mass_scale: Link name -> mass factor.
        length_scale: Link name -> length factor (offset, centre of mass, inertia by factor^2).
        payloads: Point masses the model ignores.
        mass_ramp: A time-varying mass factor (Section 5.1), or None.
        com_scale: Link name -> factor on the distance of its centre of mass from the joint.
        inertia_scale: Link name -> factor on its rotational inertia about the centre of mass.
        friction: Extra viscous friction per joint [N m s/rad], or None.
        mujoco: The plant is MuJoCo's: ``"urdf"`` (the robot's URDF compiled by MuJoCo) or an
            MJCF file; None: fxtrbf's own plant.
        armature_scale: Joint name -> factor on the plant's armature (the MJCF file's, or the
            nominal model's for fxtrbf's plant).
        coulomb_scale: Joint name -> factor on the MJCF file's Coulomb friction
            (``frictionloss``; a MuJoCo plant only).
    """

    mass_scale: Mapping[str, float] = field(default_factory=dict)
    length_scale: Mapping[str, float] = field(default_factory=dict)
    payloads: tuple[PayloadSpec, ...] = ()
    mass_ramp: MassRampSpec | None = None
    com_scale: Mapping[str, float] = field(default_factory=dict)
    inertia_scale: Mapping[str, float] = field(default_factory=dict)
    friction: tuple[float, ...] | None = None
    mujoco: str | None = None
    armature_scale: Mapping[str, float] = field(default_factory=dict)
    coulomb_scale: Mapping[str, float] = field(default_factory=dict)

    def with_scales(self, mass: Mapping[str, float], length: Mapping[str, float],
                    ramp: bool) -> PlantSpec:
        """A copy with extra mass/length factors (multiplied in) and the ramp kept or dropped."""
        masses = dict(self.mass_scale)
        for link, factor in mass.items():
            masses[link] = masses.get(link, 1.0) * factor
        lengths = dict(self.length_scale)
        for link, factor in length.items():
            lengths[link] = lengths.get(link, 1.0) * factor
        return dataclasses.replace(self, mass_scale=masses, length_scale=lengths,
                                   mass_ramp=self.mass_ramp if ramp else None)

    def build(self, nominal: RobotModel) -> Any:
        """The plant: a perturbed (and possibly time-varying) copy of ``nominal``, or MuJoCo's.

        fxtrbf's own plant is a new copy each call, of a perturbed model this process builds
        once per ``(nominal, spec)`` (:data:`_STATIC_PLANTS`): a study runs every trial on the
        same few training plants, and a table's controllers share each row's plant.
        """
        if self.mujoco is not None:
            return self._mujoco(nominal)
        if self.coulomb_scale:
            raise InvalidParameter("coulomb_scale needs a MuJoCo plant (plant.mujoco): fxtrbf's "
                                   "own plant has viscous friction only")
        # the pickle, not the repr: numpy elides long arrays and rounds to 8 digits
        key = hashlib.blake2b(pickle.dumps(dataclasses.replace(self, mass_ramp=None))).digest()
        built = _STATIC_PLANTS.get(key)
        if built is None or built[0] is not nominal:
            if len(_STATIC_PLANTS) >= MAX_STATIC_PLANTS:
                _STATIC_PLANTS.clear()
            built = _STATIC_PLANTS[key] = (nominal, self._static(nominal))
        robot = built[1]
        if self.mass_ramp is not None:  # it keeps a copy of its own, edited as the mass varies
            return TimeVaryingMass(robot, self.mass_ramp.link, self.mass_ramp.factor())
        return robot.copy() if robot is not nominal else nominal

    def _static(self, nominal: RobotModel) -> RobotModel:
        """``nominal`` with every change but the mass ramp."""
        robot = nominal
        if self.armature_scale:
            factors = _per_joint(nominal, self.armature_scale, "armature_scale")
            robot = robot.with_drive_train(
                armature=np.array(nominal.pinocchio_model.armature) * factors)
        if self.mass_scale:  # every link at once: one copy of the model
            robot = scale_link_masses(robot, self.mass_scale)
        for link, factor in self.length_scale.items():
            robot = scale_link_length(robot, link, factor)
        for link, factor in self.com_scale.items():
            robot = scale_link_com(robot, link, factor)
        for link, factor in self.inertia_scale.items():
            robot = scale_link_inertia(robot, link, factor)
        if self.friction is not None:
            robot = add_friction(robot, self.friction)
        for payload in self.payloads:
            robot = add_payload(robot, payload.link, payload.mass, payload.com)
        return robot

    def _mujoco(self, nominal: RobotModel) -> Any:
        """The MuJoCo plant, its drive train scaled per joint."""
        from ...sim.mujoco_plant import MujocoPlant

        if self.mass_scale or self.length_scale or self.com_scale or self.inertia_scale \
                or self.payloads or self.mass_ramp or self.friction:
            raise InvalidParameter("a MuJoCo plant is its file: mass, length, COM, inertia, "
                                   "payload, friction and ramp changes apply to fxtrbf's own plant; "
                                   "vary armature_scale and coulomb_scale instead")
        def load(**overrides: Any) -> MujocoPlant:
            if self.mujoco == "urdf":
                return MujocoPlant.from_urdf(nominal, **overrides)
            return MujocoPlant.from_mjcf(str(self.mujoco), nominal, **overrides)

        plant = load()
        if not (self.armature_scale or self.coulomb_scale):
            return plant
        train = plant.drive_train()
        return load(
            armature=train["armature"] * _per_joint(nominal, self.armature_scale, "armature_scale"),
            frictionloss=train["frictionloss"] * _per_joint(nominal, self.coulomb_scale,
                                                            "coulomb_scale"))

    def describe(self) -> str:
        """A short text for reports."""
        parts = [f"m({k}) x{v:g}" for k, v in self.mass_scale.items()]
        parts += [f"l({k}) x{v:g}" for k, v in self.length_scale.items()]
        parts += [f"com({k}) x{v:g}" for k, v in self.com_scale.items()]
        parts += [f"I({k}) x{v:g}" for k, v in self.inertia_scale.items()]
        if self.friction is not None:
            parts.append("+f_v [" + ", ".join(f"{f:.3g}" for f in self.friction) + "] N m s/rad")
        parts += [f"+{p.mass:g} kg on {p.link}" for p in self.payloads]
        if self.mujoco is not None:
            parts.append(f"MuJoCo ({'the URDF' if self.mujoco == 'urdf' else self.mujoco})")
        parts += [f"armature({k}) x{v:.3g}" for k, v in self.armature_scale.items()]
        parts += [f"coulomb({k}) x{v:.3g}" for k, v in self.coulomb_scale.items()]
        if self.mass_ramp:
            r = self.mass_ramp
            parts.append(f"m({r.link}) ramp x{r.start:g}->x{r.end:g} over {r.t0:g}-{r.t1:g} s")
        return ", ".join(parts) or "exact model"


@dataclass(frozen=True)
class ControllerSpec:
    """One controller of a scenario: its kind (the registry's name), label and parameters."""

    name: str
    kind: str
    label: str
    mode: str = "residual"
    gains: Any = None
    rbf: RBFParameters | None = None

    @property
    def adaptive(self) -> bool:
        """Whether the kind has an RBF network (and so a mode)."""
        return controller_kind(self.kind).adaptive

    def build(self, nominal: RobotModel, period: float,
              operating_points: OperatingPoints | None = None) -> Controller:
        """The controller object for the nominal model (period checked along the points)."""
        return controller_kind(self.kind).build(nominal, period=period, gains=self.gains,
                                                rbf=self.rbf, mode=self.mode,
                                                operating_points=operating_points)


@dataclass(frozen=True)
class TableRowSpec:
    """One row of the robustness tables: the links whose mass and length the factor scales."""

    label: str
    mass: tuple[str, ...] = ()
    length: tuple[str, ...] = ()


@dataclass(frozen=True)
class TablesSpec:
    """Tables 2-3: factors, rows, controllers compared, and whether the mass ramp stays on."""

    factors: tuple[float, ...]
    rows: tuple[TableRowSpec, ...]
    controllers: tuple[str, ...]
    mass_ramp: bool = False


@dataclass(frozen=True)
class Scenario:
    """A parsed, checked scenario (see ``fxtrbf/app/scenarios/section5.toml``).

    Attributes:
        name: Scenario name.
        description: One line.
        path: The file it came from ("" when made in Python).
        robot: The nominal robot.
        reference: The reference.
        plant: The true plant, relative to the nominal model.
        controllers: The controllers, in file order.
        duration: Simulated time of a run [s].
        dt: Control period [s].
        substeps: RK4 steps per control period (None: as many as the plant's friction needs).
        metric_window: ``(start, end)`` [s] of the metrics, or None for the whole run.
        error_bound: Position error [rad] at which a run is stopped as diverged.
        q_offset: Initial ``q(0) - q_d(0)`` [rad], or None (start on the reference).
        noise: Measurement noise, or None (a shorthand for ``sensing``).
        sensing: What the controller measures (noise, quantisation, velocity estimator,
            delay, jitter), or None for the true state.
        disturbances: Torque disturbances on the plant.
        tables: Tables 2-3, or None.
    """

    name: str
    description: str
    path: str
    robot: RobotSpec
    reference: ReferenceSpec
    plant: PlantSpec
    controllers: tuple[ControllerSpec, ...]
    duration: float
    dt: float = 1e-3
    substeps: int | None = None
    metric_window: tuple[float, float] | None = None
    error_bound: float = np.pi
    q_offset: tuple[float, ...] | None = None
    noise: MeasurementNoise | None = None
    sensing: SensorModel | None = None
    disturbances: tuple[Disturbance, ...] = ()
    tables: TablesSpec | None = None

    def _error(self, message: str) -> InvalidScenario:
        return InvalidScenario(f"{self.path or self.name}: {message}")

    def build_nominal(self) -> RobotModel:
        """The nominal model the controllers use."""
        return self.robot.build()

    def build_reference(self, nominal: RobotModel) -> Reference:
        """The reference, checked against the nominal model's joint count."""
        try:
            reference = self.reference.build(nominal)
        except FxtrbfError as error:
            raise self._error(f"reference: {error}") from error
        if reference.n != nominal.n:
            raise self._error(f"the reference has {reference.n} joints, the robot {nominal.n}")
        return reference

    def controller(self, name: str) -> ControllerSpec:
        """The controller spec called ``name``."""
        for spec in self.controllers:
            if spec.name == name:
                return spec
        valid = ", ".join(c.name for c in self.controllers)
        raise self._error(f"no controller {name!r}; this file has: {valid}")

    def initial_state(self, reference: Reference, n: int) -> np.ndarray | None:
        """Initial positions: the reference at t = 0 plus ``q_offset``."""
        if self.q_offset is None:
            return None
        if len(self.q_offset) != n:
            raise self._error(f"initial.q_offset needs {n} numbers, got {len(self.q_offset)}")
        return reference.sample(0.0)[0] + np.asarray(self.q_offset)

    def run(
        self,
        controller: str,
        *,
        plant: PlantSpec | None = None,
        duration: float | None = None,
        progress: Callable[[float], None] | None = None,
        record_end_effector: bool = True,
        loop: Loop = "auto",
    ) -> Result:
        """Simulate one controller of this scenario (optionally on another plant) and return it.

        ``record_end_effector=False`` skips the end-effector paths (NaN in the result), for runs
        whose only use is a joint-error metric; ``loop`` is :func:`~fxtrbf.simulate`'s (the
        compiled closed loop where it can run).
        """
        nominal, reference = self.nominal_and_reference()
        return self.run_on(nominal, reference, controller, plant=plant, duration=duration,
                           progress=progress, record_end_effector=record_end_effector, loop=loop)

    def nominal_and_reference(self) -> tuple[RobotModel, Reference]:
        """The nominal model and the reference, built once per process (:data:`_BUILT`).

        The runs of a process share them (neither is ever changed: a plant is a copy, a
        controller only reads its model). A URDF or MJCF file counts by its path, its last
        change, its size and its inode, so that a file edited or replaced between two runs is
        read again (files it includes are not followed).
        """
        changed = [_stamp(path) for path in (self.robot.urdf, self.robot.drive_train)
                   if path is not None and os.path.isfile(path)]
        key = repr((self.robot, changed, self.reference, self.duration))
        if key not in _BUILT:
            if len(_BUILT) >= MAX_BUILT:
                _BUILT.clear()
            nominal = self.build_nominal()
            _BUILT[key] = (nominal, self.build_reference(nominal))
        return _BUILT[key]

    def period_points(self, reference: Reference, duration: float | None = None) -> OperatingPoints:
        """The reference samples a run's period check is made along (``simulate``'s own).

        A controller built on them (``operating_points=``) has made the check of the run
        (:func:`fxtrbf.sim.simulator.period_check_points`, with this scenario's sensing).
        """
        return period_check_points(
            reference, self.duration if duration is None else duration, self.dt,
            self.noise.sensor_model() if self.noise is not None else self.sensing)

    def run_on(
        self,
        nominal: RobotModel,
        reference: Reference,
        controller: str,
        *,
        plant: PlantSpec | None = None,
        duration: float | None = None,
        progress: Callable[[float], None] | None = None,
        record_end_effector: bool = True,
        loop: Loop = "auto",
    ) -> Result:
        """:meth:`run` with the nominal model and reference already built (campaigns reuse them)."""
        spec = self.controller(controller)
        if duration is not None and not (finite_real(duration) and duration > 0):
            raise self._error(f"the run's duration must be a finite number of seconds > 0, got "
                              f"{duration!r} (None: the file's run.duration)")
        plant_spec = plant or self.plant
        try:
            true_plant = plant_spec.build(nominal)
        except FxtrbfError as error:
            raise self._error(f"plant: {error}") from error
        duration = self.duration if duration is None else duration
        try:
            # on the points simulate checks the period along: its check then finds it made
            ctrl = spec.build(nominal, self.dt,
                              operating_points=self.period_points(reference, duration))
            check_disturbances(self.disturbances, nominal.n)
        except FxtrbfError as error:
            where = "disturbance" if isinstance(error, InvalidParameter) and "disturbance" in \
                str(error) else f"controllers.{spec.name}"
            raise self._error(f"{where}: {error}") from error
        metadata = {
            "scenario": self.name,
            "scenario_file": self.path,
            "controller_name": spec.name,
            "controller_label": spec.label,
            "plant_description": plant_spec.describe(),
            "metric_window": list(self.metric_window) if self.metric_window else None,
            "gains": as_dict(spec.gains),
            "rbf": as_dict(spec.rbf),
        }
        return simulate(
            true_plant, ctrl, reference,  # type: ignore[arg-type]  # TimeVaryingMass is a Plant
            duration=duration,
            q0=self.initial_state(reference, nominal.n),
            substeps=self.substeps,
            disturbances=self.disturbances,
            noise=self.noise,
            sensing=self.sensing,
            error_bound=self.error_bound,
            progress=progress,
            metadata=metadata,
            record_end_effector=record_end_effector,
            loop=loop,
        )

    def table_cases(self) -> Iterator[tuple[TableRowSpec, float, PlantSpec]]:
        """Every (row, factor, plant) of the tables, factor by factor."""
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


def as_dict(params: Any) -> dict[str, Any] | None:
    """A parameter dataclass as a JSON-ready dict (tuples as lists), or None."""
    if params is None:
        return None
    if hasattr(params, "to_dict"):  # a composition: its parts' names are class attributes
        return params.to_dict()
    return {k: (list(v) if isinstance(v, tuple) else v) for k, v in dataclasses.asdict(params).items()}


def planar_link_lengths(robot: RobotModel) -> tuple[float, float]:
    """``(l1, l2)`` of a 2-DoF planar arm [m]: joint 1 to joint 2, joint 2 to the end effector."""
    model = robot.pinocchio_model
    l1 = float(np.linalg.norm(model.jointPlacements[2].translation))
    ee = model.frames[robot.frame_id(robot.ee_frame)]
    l2 = float(np.linalg.norm(ee.placement.translation))
    return l1, l2
