"""Reading a campaign file (TOML) into a checked :class:`~fxtrbf.app.campaign.spec.CampaignSpec`.

The file names a base scenario and what varies; every key is checked, and an error names the
file, the key and the fix (:class:`~fxtrbf.errors.InvalidScenario`), before any simulation.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pinocchio as pin

from ...errors import FxtrbfError, InvalidScenario
from ...robot.model import RobotModel
from ...sim.sensing import SensorModel
from ..scenario import load_scenario, scenario_path
from ..scenario.load import file_name_part
from ..scenario.reader import TableReader, find_file, packaged_files, read_toml
from .distributions import DISTRIBUTIONS, Distribution
from .spec import PARAMETERS, SAMPLERS, CampaignSpec, Uncertainty

#: At most this many samples unless the file raises ``max_samples`` (a size cap, not a limit).
DEFAULT_MAX_SAMPLES = 100_000
#: Bytes a sampled value takes in memory and in the database (a float and its JSON text).
SAMPLE_BYTES = 48
#: The largest sample table a campaign may ask for, whatever ``max_samples`` says.
MAX_SAMPLE_BYTES = 2 * 2**30


def packaged_campaigns() -> list[str]:
    """Names of the campaign files shipped with fxtrbf."""
    return packaged_files("campaigns")


def campaign_path(name_or_path: str | Path) -> Path:
    """The file of a packaged campaign name, or the path itself."""
    return find_file(name_or_path, "campaigns", "campaign")


def load_campaign(name_or_path: str | Path, *, samples: int | None = None,
                  duration: float | None = None, dt: float | None = None) -> CampaignSpec:
    """Read and check a campaign file.

    Args:
        name_or_path: A packaged campaign name or a ``.toml`` file.
        samples: Override the file's number of samples.
        duration: Override the scenario's run duration [s] (short test campaigns).
        dt: Override the control period [s] (the file's ``dt``, else the scenario's).

    Raises:
        InvalidScenario: The file or its scenario is missing or invalid; the message names the
            key and the file.
    """
    path = campaign_path(name_or_path)
    file = str(path)
    text, data = read_toml(path)
    top = TableReader(data, "", file)
    name = file_name_part(top, "name", top.string("name", path.stem))
    description = top.string("description", "")
    scenario_file = top.file_name("scenario")
    local = path.parent / scenario_file
    try:
        scenario = load_scenario(local if local.is_file() else scenario_file)
        scenario_text = scenario_path(local if local.is_file() else scenario_file).read_text()
    except InvalidScenario as error:
        raise top.error("scenario", str(error)) from error
    names = [c.name for c in scenario.controllers]
    controllers = top.strings("controllers", tuple(names))
    for controller in controllers:
        if controller not in names:
            raise top.error("controllers", f"{controller!r} is not a controller of {scenario.path}; "
                                           f"valid: {', '.join(names)}")
    if not controllers or len(set(controllers)) != len(controllers):
        raise top.error("controllers", f"needs distinct controller names, got {list(controllers)}")
    max_samples = top.integer("max_samples", DEFAULT_MAX_SAMPLES, low=1, high=10**9)
    count = top.integer("samples", 64, low=1, high=max_samples)
    if samples is not None:
        if isinstance(samples, bool) or not isinstance(samples, int) or not 1 <= samples <= max_samples:
            raise top.error("samples", f"--samples must be an integer in [1, {max_samples}] "
                                       f"(raise max_samples in the file for more), got {samples!r}")
        count = samples
    seed = top.integer("seed", 0, low=0, high=2**32 - 1)
    sampler = top.string("sampler", "sobol", choices=SAMPLERS)
    base_plant = top.string("base_plant", "scenario", choices=("scenario", "nominal"))
    chunk = top.integer("chunk", 2, low=1, high=10_000)
    worst = top.integer("worst", 2, low=0, high=100)
    if duration is not None:
        scenario = _with_duration(top, scenario, duration)
    period = top.number("dt", None, low=0.0, strict_low=True, high=0.1)
    if dt is not None:
        if isinstance(dt, bool) or not (isinstance(dt, (int, float)) and 0 < dt <= 0.1):
            raise top.error("dt", f"--dt must be a control period in (0, 0.1] s, got {dt!r}")
        period = float(dt)
    if period is not None:
        scenario = dataclasses.replace(scenario, dt=period)
    if top.has("sensing"):  # the base sensor model of every sample (the scenario's is replaced)
        scenario = dataclasses.replace(scenario, noise=None,
                                       sensing=top.dataclass("sensing", SensorModel))

    nominal = scenario.build_nominal()
    payload = top.table("payload")
    payload_link = payload.string("link", nominal.ee_frame)
    com = payload.numbers("com", (0.0, 0.0, 0.0), length=3)
    payload.done()
    disturbance = top.table("disturbance")
    frequency = disturbance.number("frequency", 1.0, low=0.0)
    disturbance.done()
    success = top.table("success")
    success_rmse = success.number("rmse", 0.01, low=0.0, strict_low=True)
    band = success.number("settling_band", 0.01, low=0.0, strict_low=True)
    success.done()

    uncertainties = []
    for item in top.tables("uncertainty"):
        uncertainties += _read_uncertainty(item, nominal)
        item.done()
    if not uncertainties:
        raise top.error("uncertainty", "at least one [[uncertainty]] table is needed (what varies)")
    columns = [u.column for u in uncertainties]
    size = count * len(columns) * SAMPLE_BYTES
    if size > MAX_SAMPLE_BYTES:
        raise top.error("samples", f"{count} samples x {len(columns)} quantities need about "
                                   f"{size / 2**30:.3g} GiB for the samples alone (at most "
                                   f"{MAX_SAMPLE_BYTES / 2**30:g} GiB): lower samples, or split the "
                                   "campaign into several with other seeds")
    repeated = sorted({c for c in columns if columns.count(c) > 1})
    if repeated:
        raise top.error("uncertainty", f"{repeated[0]} is sampled twice: give each quantity once")
    sampled = {u.parameter for u in uncertainties}
    for needs, what in (("payload_mass", "payload_com_"), ("disturbance_amplitude",
                                                           "disturbance_frequency")):
        if needs not in sampled and any(p.startswith(what) for p in sampled):
            raise top.error("uncertainty", f"{what.rstrip('_')}* is sampled without {needs}, so it "
                                           f"would change nothing: sample {needs} too")
    if any(u.parameter.startswith("payload") for u in uncertainties):
        try:
            nominal.joint_id(payload_link)
        except FxtrbfError as error:
            raise payload.error("link", str(error)) from error
    top.done()
    overrides = {"samples": count, "duration": duration, "dt": dt}
    spec = CampaignSpec(
        name=name, description=description, path=file, scenario=scenario,
        controllers=tuple(controllers), uncertainties=tuple(uncertainties), samples=count,
        seed=seed, sampler=sampler, base_plant=base_plant, payload_link=payload_link,
        payload_com=(com[0], com[1], com[2]), disturbance_frequency=frequency,
        success_rmse=success_rmse, settling_band=band, chunk=chunk, worst=worst,
        joint_names=tuple(nominal.joint_names),
        options=tuple(option for key, value in {"samples": samples, "duration": duration,
                                                 "dt": dt}.items() if value is not None
                      for option in (f"--{key}", repr(value))),
        source_text=f"{text}\n--- scenario ---\n{scenario_text}\n--- overrides ---\n"
                    f"{json.dumps(overrides, sort_keys=True)}",
    )
    _check_extremes(top, spec, nominal)
    return spec


def _check_extremes(top: TableReader, spec: CampaignSpec, nominal: RobotModel) -> None:
    """Build the samples of every column at its lowest, then at its highest value.

    A combination the plant or the sensor model refuses fails here, naming the values, and not
    in every worker.
    """
    for end in (1e-9, 1.0 - 1e-9):
        values = {u.column: float(u.distribution.values(np.array([end]))[0])
                  for u in spec.uncertainties}
        try:
            sc = spec.scenario_for(values, 0)
            sc.plant.build(nominal)
        except FxtrbfError as error:
            shown = ", ".join(f"{k}={v:.3g}" for k, v in values.items())
            raise top.error("uncertainty", f"the sample {shown} is refused: {error}") from error


def _with_duration(top: TableReader, scenario, duration: float):
    if isinstance(duration, bool) or not (isinstance(duration, (int, float))
                                          and math.isfinite(duration) and duration > 0):
        raise top.error("duration", f"--duration must be a number of seconds > 0, got {duration!r}")
    window = scenario.metric_window
    if window is not None and window[0] >= duration:
        window = None  # a run shorter than the window's start: metrics over the whole run
    elif window is not None:
        window = (window[0], min(window[1], duration))
    return dataclasses.replace(scenario, duration=float(duration), metric_window=window)


def _read_uncertainty(item: TableReader, nominal: RobotModel) -> list[Uncertainty]:
    parameter = item.string("parameter", choices=tuple(PARAMETERS))
    kind = PARAMETERS[parameter]
    distribution = _read_distribution(item)
    low, _ = distribution.support
    open_at_zero = distribution.kind == "lognormal" and low <= 0.0  # a log-normal never reaches 0
    if low < kind.minimum or (kind.strict and low <= kind.minimum and not open_at_zero):
        bound = ">" if kind.strict else ">="
        raise item.error("low", f"{parameter} ({kind.meaning}) must be {bound} {kind.minimum:g} "
                                f"[{kind.unit}], but {distribution.describe()} reaches {low:g}: "
                                f"truncate it with low = ...")
    if kind.per is None:
        if item.has("link") or item.has("joint"):
            raise item.error("link" if item.has("link") else "joint",
                             f"{parameter} is one number for the whole arm: remove this key")
        return [Uncertainty(parameter, None, distribution)]
    key = kind.per
    target = item.string(key)
    choices = _moving_links(nominal) if key == "link" else list(nominal.joint_names)
    if target == "*":
        return [Uncertainty(parameter, name, distribution) for name in choices]
    if key == "link":
        try:
            nominal.joint_id(target)
        except FxtrbfError as error:
            raise item.error("link", f"{error} (or \"*\" for every moving link)") from error
    elif target not in choices:
        raise item.error("joint", f"{target!r} is not a joint of {nominal.name}; valid: "
                                  f"{', '.join(choices)} (or \"*\" for every joint)")
    return [Uncertainty(parameter, target, distribution)]


def _read_distribution(item: TableReader) -> Distribution:
    kind = item.string("distribution", choices=DISTRIBUTIONS)
    low = item.number("low", -math.inf)
    high = item.number("high", math.inf)
    values: dict[str, float] = {}
    if kind == "normal":
        values = {"mean": item.number("mean"), "std": item.number("std", low=0.0, strict_low=True)}
    elif kind == "lognormal":
        values = {"median": item.number("median", low=0.0, strict_low=True),
                  "sigma": item.number("sigma", low=0.0, strict_low=True)}
    elif not (item.has("low") and item.has("high")):
        raise item.error("low" if not item.has("low") else "high",
                         "a uniform distribution needs both low and high")
    try:
        return Distribution(kind, low, high, **values)
    except FxtrbfError as error:
        raise item.error("distribution", str(error)) from error


def _moving_links(nominal: RobotModel) -> list[str]:
    """One name per moving body: the first link each joint carries (what ``"*"`` expands to)."""
    model = nominal.pinocchio_model
    names = []
    for joint in range(1, model.njoints):
        bodies = [f.name for f in model.frames
                  if f.type == pin.FrameType.BODY and f.parentJoint == joint]
        names.append(bodies[0] if bodies else str(model.names[joint]))
    return names
