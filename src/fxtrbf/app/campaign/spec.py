"""A campaign as typed, frozen values: what varies, how it is drawn, and what counts as success.

A campaign runs a scenario's controllers on many sampled plants. Each sample is one value per
:class:`Uncertainty` (a column); :meth:`CampaignSpec.scenario_for` turns a sample into the
scenario that one (sample, controller) run simulates: the sampled plant, sensor model and
disturbance. Every controller of a sample sees the same plant (a paired design).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...errors import InvalidParameter
from ...sim.disturbances import SinusoidalDisturbance
from ...sim.sensing import SensorModel
from ..scenario import PayloadSpec, PlantSpec, Scenario
from .distributions import Distribution
from .store import SCHEMA

#: The samplers of :mod:`fxtrbf.app.campaign.sampling`.
SAMPLERS = ("sobol", "latin_hypercube", "random")


@dataclass(frozen=True)
class ParameterKind:
    """A quantity a campaign can vary.

    Attributes:
        name: Its name in campaign files.
        unit: Unit of its values.
        per: ``"link"`` or ``"joint"`` when each link / joint has its own, else None.
        minimum: Smallest valid value.
        strict: Whether the value must be strictly above ``minimum``.
        meaning: One line for docs and errors.
    """

    name: str
    unit: str
    per: str | None
    minimum: float
    strict: bool
    meaning: str


#: Every quantity a campaign file can name in ``[[uncertainty]] parameter = ...``.
PARAMETERS: dict[str, ParameterKind] = {kind.name: kind for kind in (
    ParameterKind("mass_scale", "-", "link", 0.0, True, "factor on a link's mass (and inertia)"),
    ParameterKind("com_scale", "-", "link", 0.0, True,
                  "factor on the distance of a link's centre of mass from its joint"),
    ParameterKind("inertia_scale", "-", "link", 0.0, True,
                  "factor on a link's rotational inertia about its centre of mass"),
    ParameterKind("length_scale", "-", "link", 0.0, True,
                  "factor on a link's length (offsets, COM; inertia by factor^2)"),
    ParameterKind("payload_mass", "kg", None, 0.0, False, "mass of the unknown payload"),
    ParameterKind("payload_com_x", "m", None, -math.inf, False, "payload COM offset along x"),
    ParameterKind("payload_com_y", "m", None, -math.inf, False, "payload COM offset along y"),
    ParameterKind("payload_com_z", "m", None, -math.inf, False, "payload COM offset along z"),
    ParameterKind("friction", "N m s/rad", "joint", 0.0, False,
                  "viscous friction the model does not know, per joint"),
    ParameterKind("armature_scale", "-", "joint", 0.0, False,
                  "factor on a joint's rotor inertia (the MJCF file's, or the model's)"),
    ParameterKind("coulomb_scale", "-", "joint", 0.0, False,
                  "factor on a joint's Coulomb friction (a MuJoCo plant's frictionloss)"),
    ParameterKind("position_noise", "rad", None, 0.0, False, "std of the position noise"),
    ParameterKind("velocity_noise", "rad/s", None, 0.0, False,
                  "std of the measured velocity's noise"),
    ParameterKind("delay", "ticks", None, 0.0, False,
                  "measurement delay (rounded to whole control ticks)"),
    ParameterKind("jitter", "s", None, 0.0, False, "largest deviation of a tick time"),
    ParameterKind("disturbance_amplitude", "N m", "joint", 0.0, False,
                  "amplitude of a sinusoidal torque disturbance, per joint"),
    ParameterKind("disturbance_frequency", "Hz", None, 0.0, False,
                  "frequency of that disturbance"),
)}

#: The per-link factors, named as the fields of :class:`PlantSpec` they multiply.
_PLANT_SCALES = ("mass_scale", "com_scale", "inertia_scale", "length_scale")
#: The per-joint drive-train factors, named as the fields of :class:`PlantSpec` they set.
_DRIVE_TRAIN_SCALES = ("armature_scale", "coulomb_scale")

_SENSING = ("position_noise", "velocity_noise", "delay", "jitter")


@dataclass(frozen=True)
class Uncertainty:
    """One sampled quantity: a parameter (of :data:`PARAMETERS`), its link or joint, its law."""

    parameter: str
    target: str | None
    distribution: Distribution

    @property
    def column(self) -> str:
        """Its name in the database, CSV files and reports: ``mass_scale[link2]``."""
        return f"{self.parameter}[{self.target}]" if self.target else self.parameter


@dataclass(frozen=True)
class CampaignSpec:
    """A parsed, checked campaign (see ``fxtrbf/app/campaigns/ur5_payload_campaign.toml``).

    Attributes:
        name: Campaign name.
        description: One line.
        path: The file it came from ("" when made in Python).
        scenario: The base scenario (robot, reference, controllers' gains, run settings).
        controllers: Names of the scenario's controllers to compare.
        uncertainties: The sampled quantities, one column each (``"*"`` already expanded).
        samples: Number of sampled plants.
        seed: Seed of the sampler and of each sample's sensor noise.
        sampler: ``"sobol"`` (scrambled), ``"latin_hypercube"`` or ``"random"``.
        base_plant: ``"scenario"`` (samples change the scenario's plant) or ``"nominal"``
            (samples change the exact model: the scenario's plant is ignored).
        payload_link: Link or frame carrying the sampled payload.
        payload_com: Payload centre of mass in that frame before the sampled offsets [m].
        disturbance_frequency: Frequency of the sampled disturbance when not sampled [Hz].
        success_rmse: A run *tracks* when it did not diverge and its RMSE over all joints in
            the scenario's metric window is at most this [rad].
        settling_band: Band of the settling-time metric [rad].
        chunk: Samples per unit of work sent to a worker.
        worst: Worst samples per controller re-run and saved as full results.
        joint_names: The nominal robot's joints, in the order of q (per-joint columns).
        options: The command-line overrides this spec was loaded with (``--samples 8``, ...),
            for the report's reproduce command.
        source_text: The file's text and its scenario's, stored in the database as a record.
    """

    name: str
    description: str
    path: str
    scenario: Scenario
    controllers: tuple[str, ...]
    uncertainties: tuple[Uncertainty, ...]
    samples: int = 64
    seed: int = 0
    sampler: str = "sobol"
    base_plant: str = "scenario"
    payload_link: str | None = None
    payload_com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    disturbance_frequency: float = 1.0
    success_rmse: float = 0.01
    settling_band: float = 0.01
    chunk: int = 2
    worst: int = 2
    joint_names: tuple[str, ...] = ()
    options: tuple[str, ...] = ()
    source_text: str = ""

    def __post_init__(self) -> None:
        for name, low in (("samples", 1), ("chunk", 1), ("worst", 0), ("seed", 0)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise InvalidParameter(f"campaign {name} must be an integer >= {low}, got {value!r}")
        if self.sampler not in SAMPLERS:
            raise InvalidParameter(f"campaign sampler must be one of {', '.join(SAMPLERS)}, got "
                                   f"{self.sampler!r}")
        if self.base_plant not in ("scenario", "nominal"):
            raise InvalidParameter(f"campaign base_plant must be 'scenario' or 'nominal', got "
                                   f"{self.base_plant!r}")
        if not self.uncertainties:
            raise InvalidParameter("a campaign needs at least one uncertainty (what varies)")

    @property
    def fingerprint(self) -> str:
        """SHA-256 of everything the stored samples and runs depend on: what a resume must match.

        Comments, file paths and the report's settings (``worst``, ``chunk``, the success bound)
        are not part of it.
        """
        scenario = dataclasses.replace(self.scenario, path="", description="")
        content = (SCHEMA, scenario, self.controllers, self.uncertainties, self.samples,
                   self.seed, self.sampler, self.base_plant, self.payload_link, self.payload_com,
                   self.disturbance_frequency, self.settling_band, self.joint_names)
        return hashlib.sha256(repr(content).encode()).hexdigest()

    @property
    def columns(self) -> list[str]:
        """The sampled quantities' column names, in file order."""
        return [u.column for u in self.uncertainties]

    def scenario_for(self, values: Mapping[str, float], sample: int) -> Scenario:
        """The scenario of one sample: its plant, sensor model and disturbances.

        Args:
            values: Column name -> sampled value.
            sample: The sample's index (it seeds that sample's sensor noise).
        """
        sc = self.scenario
        return dataclasses.replace(
            sc, plant=self._plant(values), noise=None,
            sensing=self._sensing(values, sample),
            disturbances=sc.disturbances + self._disturbances(values),
        )

    def _plant(self, values: Mapping[str, float]) -> PlantSpec:
        base = self.scenario.plant if self.base_plant == "scenario" else PlantSpec()
        scales: dict[str, Any] = {field: dict(getattr(base, field)) for field in _PLANT_SCALES}
        friction = np.array(base.friction or np.zeros(self._joints()), dtype=float)
        payloads = list(base.payloads)
        drive_train: dict[str, Any] = {name: dict(getattr(base, name)) for name in _DRIVE_TRAIN_SCALES}
        payload_mass = values.get("payload_mass")
        for u in self.uncertainties:
            value = values[u.column]
            if u.parameter in _PLANT_SCALES:
                field = scales[u.parameter]
                field[str(u.target)] = field.get(str(u.target), 1.0) * value
            elif u.parameter == "friction":
                friction[self._joint_index(str(u.target))] += value
            elif u.parameter in _DRIVE_TRAIN_SCALES:
                drive_train[u.parameter][str(u.target)] = value
        if payload_mass is not None and payload_mass > 0:
            com = tuple(c + values.get(f"payload_com_{axis}", 0.0)
                        for c, axis in zip(self.payload_com, "xyz"))
            payloads.append(PayloadSpec(str(self.payload_link), payload_mass,
                                        (com[0], com[1], com[2])))
        has_friction = base.friction is not None or any(u.parameter == "friction"
                                                        for u in self.uncertainties)
        return dataclasses.replace(
            base, payloads=tuple(payloads),
            friction=tuple(float(f) for f in friction) if has_friction else None,
            **scales, **drive_train,
        )

    def _sensing(self, values: Mapping[str, float], sample: int) -> SensorModel | None:
        sc = self.scenario
        base = sc.sensing or (sc.noise.sensor_model() if sc.noise else SensorModel())
        changes: dict[str, Any] = {}
        for name in _SENSING:
            if name in values:
                changes[name] = int(round(values[name])) if name == "delay" else float(values[name])
        noisy = base.position_noise > 0 or base.velocity_noise > 0 or base.jitter > 0 \
            or any(changes.get(k, 0) for k in ("position_noise", "velocity_noise", "jitter"))
        if noisy:  # each sample its own noise, the same for every controller of the sample
            changes["seed"] = (self.seed * 1_000_003 + sample) % 2**63
        model = dataclasses.replace(base, **changes)
        return None if model.is_exact else model

    def _disturbances(self, values: Mapping[str, float]) -> tuple[SinusoidalDisturbance, ...]:
        amplitudes = [u for u in self.uncertainties if u.parameter == "disturbance_amplitude"]
        if not amplitudes:
            return ()
        amplitude = np.zeros(self._joints())
        for u in amplitudes:
            amplitude[self._joint_index(str(u.target))] = values[u.column]
        frequency = values.get("disturbance_frequency", self.disturbance_frequency)
        return (SinusoidalDisturbance(tuple(float(a) for a in amplitude), float(frequency)),)

    def _joints(self) -> int:
        return len(self.joint_names)

    def _joint_index(self, joint: str) -> int:
        return self.joint_names.index(joint)
