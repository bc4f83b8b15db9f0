"""Property-based fuzzing of every reader and entry point of fxtrbf (issue 26), with hypothesis.

The property, for every input drawn: a valid input runs; anything else raises one of fxtrbf's
own errors (an :class:`~fxtrbf.errors.FxtrbfError`) whose message names the offending key,
field, option or file; on the command line, status 2 and one line ``fxtrbf: error: ...`` (or
argparse's usage error), no traceback. Nothing hangs (hypothesis' ``deadline`` and a SIGALRM per
example), nothing raw escapes (no TypeError, ValueError, OverflowError, ... that is not an
FxtrbfError), and a command line writes nothing outside its fresh working folder.

The inputs start from valid ones (the paper's URDF and two small trees, the packaged scenario,
campaign and study files, a saved result, the real subcommands and options) and are mutated:
keys dropped or added, values replaced by values of other types, NaN, inf, huge, negative and
empty values, nested tables, truncated or corrupted bytes.

Budget: by default a short deterministic run (``derandomize``, a few dozen examples per test,
well under a minute in all). ``FXTRBF_FUZZ_EXAMPLES=N`` runs N random examples per test:

    FXTRBF_FUZZ_EXAMPLES=2000 python -m pytest -p no:cacheprovider tests/test_fuzz.py

An input hypothesis finds failing becomes a permanent case of ``tests/bad_inputs/fuzz_found.py``
(a strict xfail with ``known=`` while it fails); the input classes that fail today are left out
of the strategies below, each with a comment naming its case, so that this file passes.
"""

from __future__ import annotations

import contextlib
import copy
import datetime
import io
import json
import math
import os
import re
import resource
import shutil
import signal
import string
import sys
import tempfile
import traceback
import warnings
import xml.etree.ElementTree as ET
from decimal import Decimal
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, note, settings
from hypothesis import strategies as st

from fxtrbf.errors import FxtrbfError, InvalidState, SimulationDiverged
from tests.bad_inputs.common import toml

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]
PACKAGED = ROOT / "src" / "fxtrbf" / "app"

try:  # hypothesis keeps caches in ./.hypothesis: keep them out of the repository
    from hypothesis.configuration import set_hypothesis_home_dir
except ImportError:  # pragma: no cover - an older hypothesis
    pass
else:
    set_hypothesis_home_dir(Path(tempfile.gettempdir()) / "fxtrbf-hypothesis")

# ------------------------------------------------------------------------------ the budget
#: Examples per test for a long run (0: the short default budget).
LONG = int(os.environ.get("FXTRBF_FUZZ_EXAMPLES") or 0)
#: Seconds an example may run before it counts as a hang.
ALARM = 10
#: Address space an example may add to the process [bytes] (a runaway allocation fails fast).
MEMORY_HEADROOM = 4 * 2**30


def fuzz(examples: int, deadline_ms: int = 3000):
    """Hypothesis settings: ``examples`` (or FXTRBF_FUZZ_EXAMPLES), deterministic by default."""
    return settings(
        max_examples=LONG or examples,
        deadline=deadline_ms,
        derandomize=not LONG,
        database=None,  # no .hypothesis folder in the repository
        print_blob=True,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much,
                               HealthCheck.data_too_large, HealthCheck.function_scoped_fixture,
                               HealthCheck.large_base_example],
    )


# --------------------------------------------------------------------- running one example
class Hang(BaseException):
    """An example ran past :data:`ALARM` (not an Exception: library code must not catch it)."""


@contextlib.contextmanager
def bounded(seconds: int = ALARM):
    """A SIGALRM after ``seconds`` and an address-space cap, for one example."""

    def on_alarm(signum, frame):
        raise Hang(f"still running after {seconds} s")

    previous = signal.signal(signal.SIGALRM, on_alarm)
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/statm") as statm:
        used = int(statm.read().split()[0]) * resource.getpagesize()
    cap = used + MEMORY_HEADROOM if hard == resource.RLIM_INFINITY else min(used + MEMORY_HEADROOM,
                                                                           hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


def where(error: BaseException) -> str:
    """``file:line`` of the frame that raised ``error``, and of the last fxtrbf frame."""
    frames = traceback.extract_tb(error.__traceback__)
    ours = [f for f in frames if "fxtrbf" in f.filename]
    last = frames[-1] if frames else None
    text = f"{Path(last.filename).name}:{last.lineno}" if last else "?"
    if ours and ours[-1] is not last:
        text += f" (from {Path(ours[-1].filename).name}:{ours[-1].lineno})"
    return text


def attempt(call, *args, **kwargs) -> tuple[Any, FxtrbfError | None]:
    """``(value, None)`` or ``(None, error)`` for an FxtrbfError; fails on anything else."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # saturation, reference adjustments: not the point
        try:
            with bounded():
                return call(*args, **kwargs), None
        except FxtrbfError as error:
            return None, error
        except Hang as hang:
            raise AssertionError(f"hang: {hang}") from None
        except Exception as error:  # noqa: BLE001 - a raw exception is what this file looks for
            raise AssertionError(f"raw {type(error).__name__} escaped: {error!s:.400} "
                                 f"(at {where(error)})") from error


def _mentions(text: str, name: str) -> bool:
    """Whether ``text`` names ``name`` (as a word when it is one or two characters long)."""
    name = str(name).strip().lower()
    if not name:
        return False
    text = text.lower()
    if len(name) <= 2:
        return re.search(rf"(?<![\w]){re.escape(name)}(?![\w])", text) is not None
    return name in text


def assert_names(error: BaseException, names, what: str = "") -> None:
    """The message of ``error`` names one of ``names`` (the key, field, option or file)."""
    names = [str(n) for n in names if str(n).strip()]
    names += [part for n in names for part in n.split("_") if len(part) >= 4]  # ee_frame: frame
    message = str(error)
    assert any(_mentions(message, n) for n in names), (
        f"{type(error).__name__} names none of {sorted(set(names))[:12]}{what}: {message:.400}")


# ---------------------------------------------------------------- junk values of every kind
NAN, INF = math.nan, math.inf
SPECIAL_FLOATS = (NAN, INF, -INF, -1.0, 0.0, -0.0, 1e308, -1e308, 1e-308, 5e-324, 1e300, 1e12, 1e13)
HUGE_INTS = (10**400, -(10**400), 2**63, 2**64, -(2**63) - 1, 10**20)
OTHER_TYPES = (None, True, False, "", "1", "1.0", "nan", "x", "link2", 1j, complex(NAN, 0), b"1",
               [], [[]], [1.0], [[1.0, 2.0]], [1.0, "2"], [NAN, 1.0], (1.0, 2.0, 3.0), {}, {"a": 1.0},
               {1.0}, Fraction(1, 3), Decimal("1.5"), np.float32(1.5), np.int64(3), np.float64(NAN),
               np.bool_(True), np.array([1.0, 2.0]), np.array([]), np.array([[1.0]]),
               np.array(["a", "b"]), np.array([1 + 1j, 2]), np.array([True, False]),
               np.array([1.0, NAN]), np.array(2.0), object())

junk = st.one_of(
    st.sampled_from(SPECIAL_FLOATS),
    st.sampled_from(HUGE_INTS),
    st.sampled_from(OTHER_TYPES),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
    st.text(max_size=4),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4),
)


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _as_float(x: Any) -> float:
    try:
        return float(x)
    except OverflowError:
        return INF if x > 0 else -INF


def number_is_bad(x: Any, low: float, high: float, *, low_open: bool = True,
                  high_open: bool = False) -> bool | None:
    """True if ``x`` is certainly refused as a number in the range; None when it may be taken.

    Numpy scalars, fractions and decimals may or may not be taken (None); every other type,
    NaN, inf, an integer too large for a float and a number outside the range is refused.
    """
    if not _is_number(x):
        if isinstance(x, (np.floating, np.integer, Fraction, Decimal)):
            return None
        return True
    value = _as_float(x)
    if not math.isfinite(value):
        return True
    inside = (low < value if low_open else low <= value) and (value < high if high_open
                                                                else value <= high)
    return None if inside else True


def _huge_int(value: Any) -> bool:
    """Whether ``value`` is (or holds) an integer too large for a float (``10**400``)."""
    if isinstance(value, (list, tuple)):
        return any(_huge_int(x) for x in value)
    return isinstance(value, int) and not isinstance(value, bool) and not math.isfinite(
        _as_float(value))


def gain_is_bad(x: Any, *, allow_zero: bool = False, joints: int = 2) -> bool | None:
    """A diagonal gain: a number or one per joint, each in (0, 1e12] ([0, 1e12] with zero)."""
    if isinstance(x, (list, tuple)) or (isinstance(x, np.ndarray) and x.ndim == 1):
        if len(x) not in (1, joints):
            return True
        if isinstance(x, np.ndarray) and x.dtype.kind not in "iuf":
            return True
        verdicts = [gain_is_bad(v, allow_zero=allow_zero) for v in x]
        if any(isinstance(v, (list, tuple, np.ndarray)) for v in x):
            return True
        return True if any(verdicts) else None
    if isinstance(x, np.ndarray):
        return None if x.ndim == 0 else True
    return number_is_bad(x, 0.0, 1e12, low_open=not allow_zero)


def choice_is_bad(x: Any, choices) -> bool | None:
    return None if isinstance(x, str) and x in choices else True


def bool_is_bad(x: Any) -> bool | None:
    return None if isinstance(x, (bool, np.bool_)) else True


# ============================================================================ URDF documents
def _paper_urdf() -> str:
    from fxtrbf.robot.paper_arm import paper_arm_urdf

    return paper_arm_urdf()


def _base_urdfs() -> dict[str, str]:
    from tests.bad_inputs.urdf import CHAIN

    # (a tree is refused by from_urdf_string and needs base/tip: a mutation may still make one)
    return {"paper": _paper_urdf(), "chain": CHAIN}


BASE_URDFS = _base_urdfs()
URDF_VALUES = ("nan", "inf", "-inf", "-1", "0", "1e400", "1e-400", "", " ", "x", "1 2", "1 2 3 4",
               "0 0 0", "0 0 1", "1 0 0", "0x10", "1,2,3", "nan 0 0", "1e308 1e308 1e308", "-0",
               "+5", "1e12", "1e300", "revolute", "continuous", "prismatic", "fixed", "floating",
               "planar", "link1", "link2", "joint1", "base_link", "ee_link", "&amp;", "'", '"',
               "\u0663", "true", "1.5.2")
URDF_TAGS = ("link", "joint", "inertial", "mass", "inertia", "origin", "axis", "limit", "dynamics",
             "parent", "child", "mimic", "visual", "geometry", "sphere", "mesh", "robot",
             "transmission", "gazebo", "calibration", "safety_controller", "bogus")
urdf_values = st.one_of(st.sampled_from(URDF_VALUES),
                        st.floats(allow_nan=True, allow_infinity=True).map(repr),
                        st.text(alphabet=string.ascii_letters + string.digits + " .-+e", max_size=12))


@st.composite
def urdf_documents(draw):
    """``(text, names)``: a valid URDF with one to three changes, and the names they touch.

    ``names`` is empty for changes of the text itself (truncation, inserted bytes), whose error
    has nothing to name but the document.
    """
    base = draw(st.sampled_from(sorted(BASE_URDFS)))
    root = ET.fromstring(BASE_URDFS[base])
    names: set[str] = set()
    textual: list[tuple[str, int, str]] = []

    def touch(element: ET.Element) -> None:
        names.add(element.tag)
        for node in element.iter():
            names.add(node.tag)
            names.update(node.attrib)
            names.update(v for k, v in node.attrib.items() if k in ("name", "link", "joint"))

    def parents() -> dict[ET.Element, ET.Element]:
        return {child: parent for parent in root.iter() for child in parent}

    for _ in range(draw(st.integers(1, 3))):
        elements = list(root.iter())
        element = draw(st.sampled_from(elements))
        up = parents()
        op = draw(st.sampled_from(("attr", "attr", "attr", "drop_attr", "add_attr", "drop",
                                   "duplicate", "rename", "text", "move", "truncate", "insert")))
        for ancestor in (element, up.get(element), up.get(up.get(element))):
            if ancestor is not None and ancestor.get("name"):
                names.add(ancestor.get("name"))
        if op == "attr" and element.attrib:
            key = draw(st.sampled_from(sorted(element.attrib)))
            element.set(key, draw(urdf_values))
            names.update((key, element.get(key)))
        elif op == "drop_attr" and element.attrib:
            key = draw(st.sampled_from(sorted(element.attrib)))
            del element.attrib[key]
            names.add(key)
        elif op == "add_attr":
            key = draw(st.sampled_from(("name", "type", "value", "xyz", "rpy", "lower", "upper",
                                        "effort", "velocity", "damping", "friction", "link",
                                        "joint", "multiplier", "filename", "bogus")))
            element.set(key, draw(urdf_values))
            names.update((key, element.get(key)))
        elif op == "drop" and element in up:
            touch(element)
            up[element].remove(element)
        elif op == "duplicate" and element in up:
            touch(element)
            up[element].append(copy.deepcopy(element))
        elif op == "rename":
            touch(element)
            element.tag = draw(st.sampled_from(URDF_TAGS))
            names.add(element.tag)
        elif op == "text":
            touch(element)
            element.text = draw(urdf_values)
        elif op == "move" and element in up:
            touch(element)
            target = draw(st.sampled_from(elements))
            if target not in list(element.iter()):  # never into its own subtree
                up[element].remove(element)
                target.append(element)
                touch(target)
        elif op in ("truncate", "insert"):
            textual.append((op, draw(st.integers(0, 10**6)), draw(st.sampled_from(
                ("<", ">", "&", "&bogus;", "]]>", "<!DOCTYPE r>", "<!ENTITY e 'x'>", "\x00",
                 "<link name=\"l1\"/>", "</robot>", "<?xml version='1.0'?>", "\ufeff", "\u00e9",
                 "<robot name='x'>")))))
    text = '<?xml version="1.0"?>\n' + ET.tostring(root, encoding="unicode")
    for op, position, piece in textual:
        at = position % (len(text) + 1)
        text = text[:at] if op == "truncate" else text[:at] + piece + text[at:]
        names.clear()  # the document itself is broken: nothing particular to name
    return text, sorted(names)


def _use_model(robot) -> None:
    """What every loaded model must do: mass, gravity and bias at the neutral pose, finite."""
    q = robot.neutral()
    for value in (robot.mass(q), robot.gravity(q), robot.bias(q, np.zeros(robot.n))):
        assert np.all(np.isfinite(value)), f"{robot.name}: a model query returned NaN or inf"


@fuzz(40)
@given(urdf_documents())
def test_urdf_string(document):
    """``RobotModel.from_urdf_string``: a model that answers queries, or a ModelError-like error."""
    from fxtrbf import RobotModel

    text, names = document
    note(text)
    robot, error = attempt(RobotModel.from_urdf_string, text)
    if error is None:
        _, error = attempt(_use_model, robot)
    if error is not None and names:
        assert_names(error, names)


gravities = st.one_of(
    st.tuples(*[st.floats(-20, 20)] * 3),
    st.lists(junk, min_size=0, max_size=4),
    junk,
)


def _gravity_is_bad(gravity: Any) -> bool | None:
    if isinstance(gravity, (str, bytes, dict, set)) or not hasattr(gravity, "__len__"):
        return True
    try:
        items = list(gravity)
    except TypeError:
        return True
    if len(items) != 3:
        return True
    verdicts = [number_is_bad(v, -1000.0, 1000.0, low_open=False) for v in items]
    return True if any(verdicts) else None


@fuzz(30)
@given(document=urdf_documents(), encoding=st.sampled_from(("utf-8", "utf-8", "latin-1", "utf-16")),
       gravity=gravities)
def test_urdf_file(tmp_path_factory, document, encoding, gravity):
    """``RobotModel.from_urdf`` on a file: the same documents, some not UTF-8, and any gravity."""
    from fxtrbf import RobotModel

    text, names = document
    folder = tmp_path_factory.mktemp("urdf")
    path = folder / "arm.urdf"
    path.write_bytes(text.encode(encoding, errors="replace"))
    robot, error = attempt(RobotModel.from_urdf, path, gravity=gravity)
    if error is None:
        assert not _gravity_is_bad(gravity), f"gravity {gravity!r} accepted"
        _, error = attempt(_use_model, robot)
    if error is not None and "gravity" not in str(error).lower() and encoding == "utf-8" and names:
        assert_names(error, [*names, "arm.urdf"])
    shutil.rmtree(folder, ignore_errors=True)


# ============================================================================== TOML files
def _packaged(folder: str) -> dict[str, dict]:
    return {p.stem: tomllib.loads(p.read_text()) for p in sorted((PACKAGED / folder).glob("*.toml"))}


SCENARIOS = _packaged("scenarios")
CAMPAIGNS = _packaged("campaigns")
STUDIES = _packaged("studies")


def _all_keys(*groups: dict[str, dict]) -> list[str]:
    keys: set[str] = set()

    def walk(value: Any) -> None:
        if isinstance(value, dict):
            keys.update(value)
            for v in value.values():
                walk(v)
        elif isinstance(value, list):
            for v in value:
                walk(v)

    for group in groups:
        walk(group)
    return sorted(keys)


KNOWN_KEYS = _all_keys(SCENARIOS, CAMPAIGNS, STUDIES)
toml_keys = st.one_of(
    st.sampled_from(KNOWN_KEYS),
    st.text(alphabet=string.ascii_lowercase + string.digits + "_-", min_size=1, max_size=10),
    st.sampled_from(("", " ", "a.b", "\u00e9t\u00e9", "Name", "NAME", "__class__", "1")),
)
toml_strings = st.one_of(
    st.sampled_from(("", " ", "x", "paper_arm", "ur5", "panda", "link1", "link2", "*", "ctc", "smc",
                     "fxtsmc", "fxtsmc_rbf", "residual", "paper", "none", "max", "add", "nan",
                     "inf", "1.0", "sobol", "random", "tpe", "normal", "uniform", "mass_scale",
                     "friction", "section5", "scenario", "../escape", "/tmp/x", "a/b", "con",
                     "mujoco", "model", "quintic", "two_link_circle", "joint_sinusoid",
                     "x" * 300)),
    st.text(alphabet=string.ascii_letters + string.digits + "_-. /*", max_size=12),
)
toml_scalars = st.one_of(
    st.sampled_from(SPECIAL_FLOATS),
    st.sampled_from((10**400, -(10**400), 2**63, 2**64, -1, 0, 1, 2, 7, 10**8, 10**12)),
    st.integers(-(2**64), 2**64),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    toml_strings,
    st.sampled_from((datetime.date(2025, 1, 1), datetime.datetime(2025, 1, 1, 12, 0),
                     datetime.time(12, 30))),
)
toml_values = st.recursive(
    toml_scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=4),
                            st.dictionaries(toml_keys, inner, max_size=3)),
    max_leaves=8,
)


def _nodes(value: Any, path: tuple = ()):
    """Every ``(path, value)`` below ``value`` (dict keys and list indices)."""
    yield path, value
    if isinstance(value, dict):
        for key, item in value.items():
            yield from _nodes(item, (*path, key))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            yield from _nodes(item, (*path, index))


def _get(document: Any, path: tuple) -> Any:
    for part in path:
        document = document[part]
    return document


@st.composite
def mutated(draw, documents: dict[str, dict], *, often: str | None = None):
    """``(name, document, touched)``: a packaged file with one to three mutations.

    ``touched`` holds the keys (and string values) the mutations touched, which the error of a
    refused document should name. ``often`` is drawn three times as often as the others (a
    file that is quick to load).
    """
    name = draw(st.sampled_from(sorted(documents) + [often] * 3 if often else sorted(documents)))
    document = copy.deepcopy(documents[name])
    touched: set[str] = set()
    for _ in range(draw(st.integers(1, 3))):
        nodes = list(_nodes(document))
        path, value = draw(st.sampled_from(nodes))
        op = draw(st.sampled_from(("drop", "add", "replace", "replace", "number", "nest", "empty")))
        if op == "add":
            if not isinstance(value, dict):
                continue
            key, new = draw(toml_keys), draw(toml_values)
            value[key] = new
            touched.add(key)
            continue
        if not path:
            continue
        parent, last = _get(document, path[:-1]), path[-1]
        if op == "drop":
            new = None
        elif op == "replace":
            new = draw(toml_values)
        elif op == "number":
            new = draw(st.one_of(st.sampled_from(SPECIAL_FLOATS), st.sampled_from(HUGE_INTS),
                                 st.sampled_from((-1, 0, -5.0, 1e-9, 1e9))))
        elif op == "nest":
            new = draw(st.sampled_from(({"a": {"b": 1}}, {}, [{}], [{"a": 1}], [[1.0, 2.0]],
                                        {"x": [1, {"y": 2}]}, [[[[]]]])))
        else:
            new = draw(st.sampled_from(("", [], {}, [""], [[]])))
        if op == "drop":
            del parent[last]
        else:
            parent[last] = new
            if isinstance(new, str) and new.strip():
                touched.add(new)
        touched.update(str(p) for p in path if isinstance(p, str))
    return name, document, sorted(touched)


def _write_document(folder: Path, file_name: str, document: dict) -> Path:
    text = toml(document)
    try:
        parsed = tomllib.loads(text)
    except tomllib.TOMLDecodeError:
        parsed = None
    # a document this writer cannot express (a key or string TOML refuses) is not a test
    assume(parsed is not None and toml(parsed) == text)
    path = folder / file_name
    path.write_text(text, encoding="utf-8")
    return path


def _check_file_error(error: FxtrbfError, touched: list[str], file_name: str) -> None:
    """A refused file: the message names a touched key (or value), or failing that the file."""
    assert_names(error, [*touched, file_name], f" nor the file {file_name}")


# --- scenarios
#: The longest run of a mutated scenario: the control period and substeps that keep it short.
MIN_RUN_DT, MAX_RUN_SUBSTEPS = 1e-4, 50


def _run_scenario(scenario) -> None:
    if scenario.dt < MIN_RUN_DT or (scenario.substeps or 1) > MAX_RUN_SUBSTEPS:
        return  # valid but long (up to 1e8 ticks): not what this test is about
    try:
        scenario.run(scenario.controllers[0].name, duration=0.02)
    except SimulationDiverged:
        pass  # a run that diverges is a result, not an error of the input


@fuzz(30, deadline_ms=8000)
@given(mutated(SCENARIOS))
def test_scenario_file(tmp_path_factory, case):
    """``load_scenario`` on a mutated packaged scenario, then a 20 ms run of its first controller."""
    from fxtrbf.app.scenario import load_scenario

    name, document, touched = case
    folder = tmp_path_factory.mktemp("scenario")
    path = _write_document(folder, f"fz_{name}.toml", document)
    note(path.read_text())
    scenario, error = attempt(load_scenario, path)
    if error is None:
        _, error = attempt(_run_scenario, scenario)
    if error is not None:
        _check_file_error(error, touched, path.name)
    shutil.rmtree(folder, ignore_errors=True)


def _check_loader(tmp_path_factory, kind: str, load, case) -> None:
    """``load`` on a mutated packaged file: it loads, or refuses naming a touched key or the file."""
    name, document, touched = case
    folder = tmp_path_factory.mktemp(kind)
    path = _write_document(folder, f"fz_{name}.toml", document)
    note(path.read_text())
    _, error = attempt(load, path)
    if error is not None:
        _check_file_error(error, touched, path.name)
    shutil.rmtree(folder, ignore_errors=True)


# --- campaigns
@fuzz(25, deadline_ms=8000)
@given(mutated(CAMPAIGNS, often="section5_campaign"))
def test_campaign_file(tmp_path_factory, case):
    """``load_campaign`` on a mutated packaged campaign (its scenario the packaged one)."""
    from fxtrbf.app.campaign import load_campaign

    _check_loader(tmp_path_factory, "campaign", load_campaign, case)


# --- studies
@fuzz(25, deadline_ms=8000)
@given(mutated(STUDIES, often="section5_tune"))
def test_study_file(tmp_path_factory, case):
    """``load_study`` on a mutated packaged study (its campaign the packaged one)."""
    from fxtrbf.app.tune.spec import load_study

    _check_loader(tmp_path_factory, "study", load_study, case)


# ============================================================================= result files
def _saved_result(folder: Path) -> Path:
    from tests.bad_inputs.result_files import _saved

    return _saved(folder)


ARRAY_NAMES = ("t", "q", "v", "q_d", "qd_d", "qdd_d", "tau", "tau_commanded", "s", "weight_norm",
               "ee", "ee_reference", "saturated")


@st.composite
def array_edits(draw):
    """A function that changes the arrays of a result, and the names it touches."""
    name = draw(st.sampled_from(ARRAY_NAMES))
    op = draw(st.sampled_from(("drop", "nan", "inf", "dtype", "shape", "rows", "transpose",
                               "scalar", "empty", "object", "strings", "huge", "reverse", "extra",
                               "complex", "bool", "3d")))

    def edit(arrays: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        a = arrays[name]
        if op == "drop":
            del arrays[name]
        elif op in ("nan", "inf", "huge") and a.size and a.dtype.kind == "f":
            a = a.copy()
            a.flat[draw(st.integers(0, a.size - 1))] = {"nan": NAN, "inf": INF, "huge": 1e308}[op]
            arrays[name] = a
        elif op == "dtype":
            arrays[name] = a.astype(draw(st.sampled_from(("float32", "int8", "uint64", "float16",
                                                          "int64", ">f8", "<U3", "S2", "bool"))))
        elif op == "shape":
            arrays[name] = a.reshape(-1)
        elif op == "rows":
            arrays[name] = a[: draw(st.integers(0, max(len(a) - 1, 0)))]
        elif op == "transpose":
            arrays[name] = a.T.copy()
        elif op == "scalar":
            arrays[name] = np.array(draw(st.sampled_from((1.0, NAN, 0, -1))))
        elif op == "empty":
            arrays[name] = np.zeros((0,) + a.shape[1:], a.dtype)
        elif op == "object":
            arrays[name] = np.array([None, 1.0], dtype=object)
        elif op == "strings":
            arrays[name] = np.array(["a"] * len(a))
        elif op == "reverse":
            arrays[name] = a[::-1].copy()
        elif op == "extra":
            arrays[draw(st.sampled_from(("extra", "t2", "metadata")))] = np.zeros(3)
        elif op == "complex":
            arrays[name] = a.astype(complex)
        elif op == "bool":
            arrays[name] = a.astype(bool)
        elif op == "3d":
            arrays[name] = a.reshape(a.shape + (1,))
        return arrays

    return edit, name, op


json_values = st.one_of(
    st.none(), st.booleans(), st.integers(-(2**70), 2**70), st.sampled_from(HUGE_INTS),
    st.floats(allow_nan=False, allow_infinity=False), st.sampled_from((NAN, INF, -INF)),
    st.text(max_size=8), st.sampled_from(("paper_arm", "ur5", "nope", "urdf", "name",
                                          "../run", "/nonexistent/x.urdf", "joint1", "ee_link")),
    st.lists(st.integers(-3, 3), max_size=4), st.lists(st.text(max_size=3), max_size=3),
    st.dictionaries(st.text(max_size=6), st.integers(), max_size=3),
)
META_KEYS = ("format", "version", "robot", "robot_name", "joint_names", "ee_frame", "dt",
             "substeps", "duration", "wall_time", "controller", "controller_label", "mode",
             "adaptation_gain", "plant", "saturated_ticks", "sensing", "diverged", "gains",
             "scenario", "plant_description", "loop")
ROBOT_KEYS = ("kind", "reference", "package_dirs", "locked_joints", "gravity", "base", "tip")


@st.composite
def json_edits(draw):
    """A function that changes the metadata document of a result, and the keys it touches."""
    edits = []
    for _ in range(draw(st.integers(1, 3))):
        inner = draw(st.booleans())
        key = draw(st.sampled_from(ROBOT_KEYS if inner else META_KEYS))
        op = draw(st.sampled_from(("drop", "replace", "replace")))
        value = draw(json_values)
        edits.append((inner, key, op, value))

    def edit(document: dict) -> dict:
        for inner, key, op, value in edits:
            table = document.get("robot") if inner else document
            if not isinstance(table, dict):
                continue
            if op == "drop":
                table.pop(key, None)
            else:
                table[key] = value
        return document

    return edit, [key for _, key, _, _ in edits] + ["robot" for inner, *_ in edits if inner]


def _use_result(result) -> None:
    """What readers of a loaded result do: repr, metrics, rebuild the robot, the caption."""
    from fxtrbf.analysis import metrics, playback

    repr(result)
    metrics.summary(result)
    robot = playback.robot_of(result)
    playback.caption(result, result.metadata.get("robot_name") or robot.name)


@fuzz(35, deadline_ms=5000)
@given(where_=st.sampled_from(("npz", "json", "both", "bytes")), arrays=array_edits(),
       meta=json_edits(), corruption=st.tuples(st.integers(0, 10**6), st.integers(0, 255),
                                                st.booleans()))
def test_result_file(tmp_path_factory, where_, arrays, meta, corruption):
    """``Result.load`` on a saved result whose arrays, metadata or bytes are changed."""
    from fxtrbf.sim.result import Result

    folder = tmp_path_factory.mktemp("result")
    npz = _saved_result(folder)
    meta_path = npz.with_suffix(".json")
    touched = ["run.npz", "run.json"]
    if where_ in ("npz", "both"):
        edit, name, op = arrays
        with np.load(npz) as archive:
            data = {k: archive[k] for k in archive.files}
        np.savez(npz, **edit(data))
        touched.append(name)
        note(f"array {name}: {op}")
    if where_ in ("json", "both"):
        edit, keys = meta
        document = edit(json.loads(meta_path.read_text()))
        meta_path.write_text(json.dumps(document))
        touched += keys
        note(f"metadata: {json.dumps(document)[:600]}")
    if where_ == "bytes":
        position, byte, truncate = corruption
        raw = bytearray(npz.read_bytes())
        at = position % len(raw)
        raw = raw[:at] if truncate else raw[:at] + bytes([byte]) + raw[at + 1:]
        npz.write_bytes(bytes(raw))
        note(f"npz bytes: {'truncated at' if truncate else 'byte changed at'} {at}")
    result, error = attempt(Result.load, npz)
    if error is None:  # loaded: what plot and play do with it must work, or say which key
        _, error = attempt(_use_result, result)
    if error is not None:
        assert_names(error, touched)
    shutil.rmtree(folder, ignore_errors=True)


# ============================================================================ command lines
NUMBERS_BAD = ("nan", "inf", "-inf", "-1", "x", "", "1e400x")
OUT_NAMES = ("res", "out_dir", "a_file", "sub/dir", "run.npz", "", ".", "x y")
RESULTS = ("run.npz", "run.json", "run", "broken.npz", "broken.json", "none.npz", "scenario.toml",
           "a_file", "", ".", "..")
FILES = ("scenario.toml", "bad_scenario.toml", "study.toml", "campaign.toml", "nowhere.toml",
         "arm.urdf", "a_file", "tiny_tables.toml")


def _opt(flag: str, good=(), bad=(), *, nargs: int = 1):
    """An option: ``(flag, values that may run, values certainly refused, nargs)``."""
    return flag, tuple(good), tuple(bad), nargs


SHARED_TRACK = (
    _opt("--gravity", ("0", "-9.81", "0.0"), ("nan", "x", "1e4", "inf"), nargs=3),
    _opt("--base", ("base_link", "link1", "world")),
    _opt("--tip", ("ee_link", "link2", "nope")),
)
TRACK_OPTIONS = (
    *SHARED_TRACK,
    _opt("--controller", ("ctc", "smc", "fxtsmc", "fxtsmc_rbf"), ("pid", "CTC", "")),
    _opt("--mode", ("residual", "paper"), ("hybrid", "")),
    _opt("--gains", ("scenario.toml", "tiny_tables.toml", "bad_scenario.toml"),
         ("nowhere.toml", "a_file", "arm.urdf")),
    _opt("--reference", ("sinusoid", "quintic", "circle"), ("line", "")),
    _opt("--amplitude", ("0.1", "0.3"), ("0", *NUMBERS_BAD)),
    _opt("--frequency", ("0.2", "1"), ("0", *NUMBERS_BAD)),
    _opt("--radius", ("0.1", "0.05"), ("0", *NUMBERS_BAD)),
    _opt("--payload", ("0.5", "1", "0"), ("nan", "inf", "-1", "x")),
    _opt("--payload-fraction", ("0.25", "0.1"), ("nan", "inf", "-1", "x")),
    _opt("--payload-link", ("link2", "ee_link", "link1", "nope")),  # used with --payload only
    _opt("--payload-com", ("0", "0.05", "-0.1", "nan", "inf"), ("x",), nargs=3),
    _opt("--mass-scale", ("link2=1.1", "link1=0.9"), ("nope=1.1", "link2=", "=1", "link2=nan",
                                                      "link2=0", "link2=x", "link2")),
    _opt("--length-scale", ("link2=1.1", "link1=0.9"), ("nope=1.1", "link2=inf", "link2=-1")),
    _opt("--plant", ("model",), ("bullet", "mujoco:nowhere.xml", "")),
    _opt("--nominal-drive-train", ("plant", "none"), ("x",)),
    _opt("--dt", ("0.001", "0.002", "0.005"), ("0", "-1", "nan", "inf", "1e-300", "x")),
    _opt("--substeps", ("1", "2", "10"), ("0", "-1", "1.5", "x", "100000000")),
    _opt("--position-noise", ("0", "0.001"), ("-1", "nan", "inf", "x")),
    _opt("--velocity-noise", ("0", "0.01"), ("-1", "nan", "inf", "x")),
    _opt("--counts", ("0", "4096", "1"), ("-1", "x", "1.5")),
    _opt("--velocity", ("measured", "difference", "low_pass", "levant"), ("kalman",)),
    _opt("--cutoff", ("100", "10"), ("0", "-1", "nan", "inf")),
    _opt("--lipschitz", ("50", "5"), ("0", "-1", "nan", "inf")),
    _opt("--delay", ("0", "1", "3"), ("-1", "x", "10001")),
    _opt("--jitter", ("0", "0.0001"), ("-1", "nan", "inf", "0.01")),
    _opt("--seed", ("0", "1", "42"), ("-1", "x")),
    _opt("--out", OUT_NAMES),
    _opt("--force", nargs=0),
)
RUN_OPTIONS = (
    _opt("--controller", ("ctc", "smc"), ("pid", "")),
    _opt("--out", OUT_NAMES),
    _opt("--force", nargs=0),
)
INFO_OPTIONS = SHARED_TRACK
DRIVE_OPTIONS = (
    _opt("--out", OUT_NAMES),
    _opt("--force", nargs=0),
    _opt("--controller", ("fxtsmc_rbf", "fxtsmc", "smc", "ctc"), ("pid",)),
    _opt("--gains", ("scenario.toml",), ("nowhere.toml",)),
    _opt("--reference", ("sinusoid", "quintic"), ("circle", "")),
    _opt("--amplitude", ("0.1", "0.3"), ("0", *NUMBERS_BAD)),
    _opt("--frequency", ("0.2",), ("0", *NUMBERS_BAD)),
    _opt("--no-hand", nargs=0),
    _opt("--known-load", ("0", "1"), ("x",)),
    _opt("--drive-train", ("fr3", "none"), ("x",)),
    _opt("--connect-timeout", ("1", "10"), ("x",)),
    _opt("--plant", ("model",), ("bullet",)),
    _opt("--adds-gravity", nargs=0),
    _opt("--payload", ("0", "0.5"), ("x",)),
    _opt("--torque-rate", ("1000", "500"), ("x",)),
)
PLOT_OPTIONS = (
    _opt("--out", ("run.png", "x.png", "sub/x.png", "x.pdf", "x.txt", "x", "a_file")),
    _opt("--force", nargs=0),
)
PLAY_OPTIONS = (
    _opt("--speed", ("1", "2"), ("x",)),
    _opt("--fps", ("30", "10", "1", "240"), ("0", "241", "1e7", "nan", "-1", "x")),
    _opt("--geometry", ("visual", "collision"), ("mesh",)),
    _opt("--no-ghost", nargs=0),
    _opt("--loops", ("1", "2"), ("x",)),
    _opt("--wait", ("0", "3"), ("x",)),
    _opt("--host", (), ("127.0.0.1", "0.0.0.0", "nowhere")),
    _opt("--force", nargs=0),
)
CAMPAIGN_OPTIONS = (
    _opt("--out", OUT_NAMES),
    _opt("--samples", ("1", "2"), ("x",)),
    _opt("--duration", ("0.05",), ("x",)),
    _opt("--dt", ("0.001",), ("x",)),
    _opt("--workers", ("1", "0", "-1"), ("x",)),
    _opt("--scheduler", ("nowhere", "tcp://127.0.0.1:1")),
    _opt("--resume", nargs=0),
    _opt("--force", nargs=0),
    _opt("--quiet", nargs=0),
    _opt("--print", nargs=0),
)
TUNE_OPTIONS = (*CAMPAIGN_OPTIONS[:1], _opt("--trials", ("1",), ("x",)), *CAMPAIGN_OPTIONS[2:],
                _opt("--no-validation", nargs=0))
REPRODUCE_OPTIONS = (
    _opt("--out", OUT_NAMES),
    _opt("--scenario", ("section5", "tiny_tables.toml"), ("nope", "bad_scenario.toml")),
    _opt("--jobs", ("1", "0", "-1"), ("x",)),
    _opt("--force", nargs=0),
    _opt("--no-html", nargs=0),
    _opt("--quiet", nargs=0),
)

#: Every subcommand: (words, positional values, options, suffix that keeps the work short).
#: ``campaign``, ``tune``, ``reproduce`` and ``drive franka`` always end with a value that makes
#: them refuse; ``play`` always with ``--html``; run, track and drive with ``--duration 0.05``.
COMMANDS = {
    "info": (("info",), ("paper_arm", "arm.urdf", "negative_mass.urdf", "ur5", "nope",
                         "scenario.toml", "a_file", ""), INFO_OPTIONS, ()),
    "track": (("track",), ("paper_arm", "arm.urdf", "negative_mass.urdf", "nope", "a_file",
                           "scenario.toml"), TRACK_OPTIONS, ("--duration", "0.05")),
    "run": (("run",), ("scenario.toml", "bad_scenario.toml", "section5", "nope", "campaign.toml",
                       "tiny_tables.toml", "arm.urdf", ""), RUN_OPTIONS, ("--duration", "0.05")),
    "drive sim": (("drive", "sim"), ("paper_arm", "arm.urdf", "nope", "negative_mass.urdf"),
                  DRIVE_OPTIONS, ("--duration", "0.05")),
    "drive franka": (("drive", "franka"), ("127.0.0.2", "nowhere"), DRIVE_OPTIONS,
                     ("--adds-gravity", "--duration", "0.05")),
    "plot": (("plot",), RESULTS, PLOT_OPTIONS, ()),
    "play": (("play",), RESULTS, PLAY_OPTIONS, ()),
    "scenarios": (("scenarios",), ("section5", "nope", "fr3_mujoco", ""), (), ()),
    "campaign": (("campaign",), ("campaign.toml", "section5_campaign", "nope", "scenario.toml"),
                 CAMPAIGN_OPTIONS, ("--samples", "0")),
    "tune": (("tune",), ("study.toml", "section5_tune", "nope", "campaign.toml"), TUNE_OPTIONS,
             ("--trials", "0")),
    "reproduce": (("reproduce",), (), REPRODUCE_OPTIONS, ("--jobs", "1", "--duration", "-1")),
}
#: The subcommands drawn, the ones with most options more often.
COMMAND_DRAWS = sorted(COMMANDS) + ["track"] * 4 + ["run", "drive sim", "info", "play"]
ALL_FLAGS = sorted({flag for _, _, options, _ in COMMANDS.values() for flag, *_ in options}
                   | {"--duration", "--help", "--version", "--html", "-h"})
#: Junk tokens: never a number a long run could use (see the suffixes above), never a path
#: out of the working folder.
junk_tokens = st.one_of(
    st.sampled_from(ALL_FLAGS),
    st.sampled_from(("-", "-x", "--nope", "--out=", "--duration=", "=", "-1", "0", "nan", "--",
                     "fly", "Run", "\u00e9", "a=b", "--force=1", "-vv")),
    st.text(alphabet=string.ascii_letters + "_-=:", min_size=1, max_size=8),
)


@st.composite
def command_lines(draw):
    """``(argv, bad)``: a subcommand with options and junk; ``bad`` if it must be refused."""
    if draw(st.integers(0, 19)) == 0:  # no subcommand, an unknown one, or only junk
        return draw(st.lists(junk_tokens, max_size=3)), False
    command = draw(st.sampled_from(COMMAND_DRAWS))
    words, positionals, options, suffix = COMMANDS[command]
    units: list[tuple[str, ...]] = []
    verdict: dict[str, bool] = {}
    if command.startswith("drive") and draw(st.integers(0, 5)):
        units.append(("--out", draw(st.sampled_from(OUT_NAMES[:3]))))
    for flag, good, bad, nargs in draw(st.lists(st.sampled_from(options), max_size=5)
                                       if options else st.just([])):
        if nargs == 0:
            units.append((flag,))
            continue
        is_bad = bool(bad) and draw(st.integers(0, 3)) == 0
        pool = bad if is_bad else (good or bad)
        values = tuple(draw(st.sampled_from(pool)) for _ in range(nargs))
        units.append((flag, *values))
        # repeated options: the last one counts, except those that append
        appends = flag in ("--mass-scale", "--length-scale") or (command, flag) == ("run",
                                                                                   "--controller")
        verdict[flag] = (verdict.get(flag, False) or is_bad) if appends else is_bad
    junk = draw(st.lists(junk_tokens, max_size=2)) if draw(st.integers(0, 2)) == 0 else []
    units += [(token,) for token in junk]
    shuffle = draw(st.integers(0, 4)) == 0  # the positional among the options, now and then
    if positionals and draw(st.integers(0, 9)):
        positional = (draw(st.sampled_from(positionals)),)
        units = [*units, positional] if shuffle else [positional, *units]
    if shuffle or junk:
        units = draw(st.permutations(units))
    if command == "play":  # never the live viewer
        suffix = ("--html", draw(st.sampled_from(("replay.html", "a_file", "sub/r.html", "r"))))
    argv = [*words, *[token for unit in units for token in unit], *suffix]
    # a help, version or print request, a listing or a live-only option makes "bad" unclear
    certain = not junk and command in ("info", "track", "run", "drive sim", "plot") and \
        not any(t in argv for t in ("-h", "--help", "--version", "--print"))
    return argv, certain and any(verdict.values())


@pytest.fixture(scope="module")
def cli_root(tmp_path_factory):
    """The folder every command line's working folder is made in (watched for stray files)."""
    return tmp_path_factory.mktemp("cli")


def _listing(folder: Path) -> set[str]:
    return {p.name for p in folder.iterdir()}


def _run_cli(argv: list[str], workdir: Path) -> tuple[int | None, str, str, BaseException | None]:
    from fxtrbf.app.cli import main

    stdout, stderr = io.StringIO(), io.StringIO()
    previous = os.getcwd()
    escaped: BaseException | None = None
    status: int | None = None
    with warnings.catch_warnings():
        os.chdir(workdir)
        try:
            with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr), bounded():
                try:
                    status = main(list(argv))
                except SystemExit as exit_:
                    status = exit_.code if isinstance(exit_.code, int) else (
                        0 if exit_.code is None else 1)
        except Hang as hang:
            raise AssertionError(f"hang: {argv} {hang}") from None
        except Exception as error:  # noqa: BLE001
            escaped = error
        finally:
            os.chdir(previous)
    return status, stdout.getvalue(), stderr.getvalue(), escaped


ERROR_LINE = re.compile(r"fxtrbf( [\w-]+)?: error: ")


def check_command_line(argv: list[str], bad: bool, root: Path) -> None:
    """Run ``argv`` in a fresh folder under ``root``; assert the command line's property."""
    from tests.bad_inputs.cli import _files

    workdir = Path(tempfile.mkdtemp(dir=root))
    _files(workdir)
    before_root, before_repo = _listing(root), _listing(ROOT)
    status, out, err, escaped = _run_cli(argv, workdir)
    stray = (_listing(root) - before_root) | {f"<repo>/{n}" for n in _listing(ROOT) - before_repo
                                              if n not in ("__pycache__", ".hypothesis")}
    shutil.rmtree(workdir, ignore_errors=True)
    assert escaped is None, (f"{argv}: raw {type(escaped).__name__} escaped main: {escaped!s:.300} "
                             f"(at {where(escaped)})")
    assert "Traceback (most recent call last)" not in err, f"{argv}: a traceback on stderr:\n{err}"
    assert not stray, f"{argv}: wrote outside its working folder: {sorted(stray)}"
    lines = [line for line in err.splitlines() if line.strip()]
    assert not any("encountered in" in line for line in lines), f"{argv}: numpy warnings: {lines}"
    lines = [line for line in lines if not line.startswith("fxtrbf: warning: ")]
    assert status in (0, 1, 2), f"{argv}: exit status {status}: {lines}"
    event(f"{argv[0] if argv else '-'}: status {status}" + (
        " (usage)" if lines and lines[0].startswith("usage: fxtrbf") else ""))
    if status == 0:
        assert not bad, f"{argv}: a bad option accepted (status 0)"
        return
    if status == 1:  # a diverged run or a stopped drive: saved, named, status 1
        assert lines and ("diverged" in lines[-1] or "stopped early" in lines[-1]), \
            f"{argv}: status 1 without a diverged run: {lines}"
        return
    if lines and lines[0].startswith("usage: fxtrbf"):
        assert ERROR_LINE.match(lines[-1]), f"{argv}: a usage error without its error line: {lines}"
        return
    assert len(lines) == 1 and ERROR_LINE.match(lines[0]), f"{argv}: not one error line: {lines}"
    message = ERROR_LINE.sub("", lines[0], count=1)
    words = argv[2:] if argv[:1] == ["drive"] else argv[1:]
    names = set()
    for token in words:
        bare = token.lstrip("-")
        names.update({token, repr(token), bare, bare.replace("-", "_"), *bare.split("="),
                      Path(bare).stem})  # a result is named by its .npz or .json
    names = {n for n in names if n and n not in ("0", "-1", "1")}
    if "required" in message:  # a missing option: it names the option it needs
        names |= set(ALL_FLAGS)
    assert_names(Exception(message), names, f" of {argv}")


@fuzz(30, deadline_ms=15000)
@given(command_lines())
def test_command_line(cli_root, line):
    """``fxtrbf.app.cli.main(argv)``: status 0, or status 2 with one error line naming an argument."""
    argv, bad = line
    event(f"drawn: {' '.join(argv[:2]) if argv[:1] == ['drive'] else argv[:1]}")
    note(f"argv: {argv}")
    check_command_line(argv, bad, cli_root)


# ============================================================================ per-tick inputs
TICK_ARGUMENTS = ("q", "v", "q_d", "qd_d", "qdd_d")
moderate = st.floats(-10, 10)


@st.composite
def tick_vectors(draw, n: int = 2):
    """``(value, verdict)``: a tick vector of any kind; verdict "good", "bad" or "unsure"."""
    kind = draw(st.sampled_from(("list", "tuple", "array", "int_array", "float32", "bad_length",
                                 "bad_entry", "bad_array", "scalar", "junk", "large", "beyond",
                                 "object", "2d")))
    values = draw(st.lists(moderate, min_size=n, max_size=n))
    if kind == "list":
        return values, "good"
    if kind == "tuple":
        return tuple(values), "good"
    if kind == "array":
        return np.array(values), "good"
    if kind == "int_array":
        return np.array(values).astype(int), "good"
    if kind == "float32":
        return np.array(values, dtype=np.float32), "good"
    if kind == "bad_length":
        return draw(st.lists(moderate, max_size=5).filter(lambda x: len(x) != n)), "bad"
    if kind == "bad_entry":
        index = draw(st.integers(0, n - 1))
        values[index] = draw(st.sampled_from((NAN, INF, -INF, "1", None, True, 1j, 10**400, [1.0],
                                              np.nan, b"x", np.bool_(False))))
        return values, "bad"
    if kind == "bad_array":
        return draw(st.sampled_from((np.array([NAN, 0.0]), np.array([0.0, INF]),
                                     np.array(["0", "0"]), np.array([True, False]),
                                     np.array([1j, 0]), np.zeros(3), np.zeros((2, 2)),
                                     np.zeros(0), np.array(1.0)))), "bad"
    if kind == "scalar":
        return draw(st.sampled_from((0.0, 1, NAN, np.float64(0.0)))), "bad"
    if kind == "junk":
        return draw(st.sampled_from((None, "", "0 0", "q", {}, {"q": 1.0}, {0.0, 1.0}, b"\x00",
                                     object(), range(2), iter([0.0, 0.0])))), "unsure"
    if kind == "large":  # within the physical limits: a torque or InvalidState
        return [draw(st.floats(-1e4, 1e4)) for _ in range(n)], "unsure"
    if kind == "beyond":
        return [draw(st.sampled_from((1e8, -1e8, 1e300, 1.7e308)))] + values[1:], "bad"
    if kind == "object":
        return np.array(values, dtype=object), "unsure"
    return np.array([values]), "bad"


tick_times = st.one_of(
    st.floats(0, 100).map(lambda t: (t, "good")),
    st.sampled_from((NAN, INF, -INF, "0", None, True, 1j, 10**400, [0.0], np.array([0.0]))).map(
        lambda t: (t, "bad")),
    st.sampled_from((-1.0, 1e300, np.float32(0.5), 2**63, Fraction(1, 2), Decimal("0.1"))).map(
        lambda t: (t, "unsure")),
)
CONTROLLER_KINDS = ("fxtsmc_rbf", "fxtsmc", "smc", "ctc")


def _controller(kind: str):
    from fxtrbf import ComputedTorque, FixedTimeSMC, FixedTimeSMCRBF, RobotModel, SlidingModeControl

    robot = RobotModel.load("paper_arm")
    return {"fxtsmc_rbf": FixedTimeSMCRBF, "fxtsmc": FixedTimeSMC, "smc": SlidingModeControl,
            "ctc": ComputedTorque}[kind](robot)


@fuzz(40)
@given(kind=st.sampled_from(CONTROLLER_KINDS), method=st.sampled_from(("update", "preview", "call")),
       ticks=st.lists(st.tuples(tick_times, *[tick_vectors()] * 5), min_size=1, max_size=3))
def test_controller_tick(kind, method, ticks):
    """``controller.update(t, q, v, q_d, qd_d, qdd_d)`` (and preview, call) with any inputs."""
    controller = _controller(kind)
    last_time = None
    for (t, t_verdict), *vectors in ticks:
        arguments = [t, *[value for value, _ in vectors]]
        verdicts = [t_verdict, *[verdict for _, verdict in vectors]]
        if t_verdict == "good" and last_time is not None and t < last_time:
            verdicts[0] = "bad" if method != "preview" else "unsure"
        call = {"update": controller.update, "preview": controller.preview,
                "call": controller}[method]
        output, error = attempt(call, *arguments)
        bad = [name for name, verdict in zip(("t", *TICK_ARGUMENTS), verdicts) if verdict == "bad"]
        if error is None:
            assert not bad, f"{kind}.{method}: bad {bad} accepted: {arguments!r}"
            torque = output if method == "call" else output.torque
            assert np.all(np.isfinite(torque)), f"{kind}.{method}: a non-finite torque {torque}"
            if method != "preview":
                last_time = float(t)
            continue
        assert isinstance(error, InvalidState), f"{type(error).__name__}: {error}"
        if all(v == "good" for v in verdicts):
            raise AssertionError(f"{kind}.{method}: valid inputs refused: {error}")
        suspects = [name for name, verdict in zip(("t", *TICK_ARGUMENTS), verdicts)
                    if verdict != "good"]
        assert_names(error, suspects + (["time", "backward"] if "t" in suspects else []) +
                     (["torque"] if all(v != "bad" for v in verdicts) else []))
        return


# ============================================================================== gains & co.
def _fields(draw, specs: dict[str, tuple[Any, Any]], excluded=()) -> tuple[dict, list[str], bool]:
    """Draw some fields: ``(kwargs, bad field names, every value drawn from the good pool)``."""
    chosen = draw(st.lists(st.sampled_from(sorted(specs)), unique=True, max_size=len(specs)))
    kwargs, bad, all_good = {}, [], True
    for name in chosen:
        good, judge = specs[name]
        if draw(st.booleans()):
            kwargs[name] = draw(good)
            continue
        value = draw(junk)
        if any(name == field and check(value) for field, check in excluded):
            continue
        kwargs[name] = value
        all_good = False
        if judge(value):
            bad.append(name)
    return kwargs, bad, all_good


#: Gains that make a valid controller of the paper's arm at 1 kHz (with boundary layers >= 0.1).
positive_gain = st.one_of(st.floats(0.5, 20), st.integers(1, 20),
                          st.lists(st.floats(0.5, 20), min_size=2, max_size=2))
FIXED_TIME_FIELDS = {
    **{name: (positive_gain, gain_is_bad) for name in ("c1", "c2", "k1", "k2", "k3")},
    "mu": (st.floats(0.01, 0.35), lambda x: number_is_bad(x, 0.0, math.exp(-1), high_open=True)),
    "delta": (st.floats(1.05, 3), lambda x: number_is_bad(x, 1.0, INF, high_open=True)),
    "v1": (st.floats(1.05, 3), lambda x: number_is_bad(x, 1.0, INF, high_open=True)),
    "v2": (st.floats(0.05, 0.95), lambda x: number_is_bad(x, 0.0, 1.0, high_open=True)),
    "boundary_layer": (st.floats(0.1, 2), lambda x: number_is_bad(x, 0.0, INF, low_open=False,
                                                                   high_open=True)),
    "smoothing": (st.sampled_from(("max", "add")), lambda x: choice_is_bad(x, ("max", "add"))),
    "linear_fractional": (st.booleans(), bool_is_bad),
    "scaling": (st.sampled_from(("mass_matrix", "inertia", "none")),
                lambda x: choice_is_bad(x, ("mass_matrix", "inertia", "none"))),
}
SMC_FIELDS = {
    "lam": (positive_gain, gain_is_bad),
    "kd": (positive_gain, lambda x: gain_is_bad(x, allow_zero=True)),
    "k": (positive_gain, gain_is_bad),
    "boundary_layer": (st.floats(0.1, 2), lambda x: number_is_bad(x, 0.0, INF, high_open=True)),
    "scaling": FIXED_TIME_FIELDS["scaling"],
}
CTC_FIELDS = {
    "kp": (st.one_of(st.floats(10, 400), st.lists(st.floats(10, 400), min_size=2, max_size=2)),
           gain_is_bad),
    "kd": (st.one_of(st.floats(5, 40), st.lists(st.floats(5, 40), min_size=2, max_size=2)),
           gain_is_bad),
}
RBF_FIELDS = {
    "nodes": (st.integers(1, 20), lambda x: True if isinstance(x, bool) or not isinstance(
        x, (int, np.integer)) or not 1 <= x <= 10_000 else None),
    "width": (st.floats(0.1, 5), lambda x: number_is_bad(x, 0.0, INF, high_open=True)),
    "adaptation_gain": (st.one_of(st.none(), st.floats(1, 500)),
                        lambda x: None if x is None else number_is_bad(x, 0.0, INF, high_open=True)),
    "leakage": (st.sampled_from(("none", "sigma", "e")),
                lambda x: choice_is_bad(x, ("none", "sigma", "e"))),
    "sigma": (st.floats(0, 1), lambda x: number_is_bad(x, 0.0, INF, low_open=False, high_open=True)),
    **{name: (st.floats(0.05, 10), lambda x: number_is_bad(x, 0.0, INF, high_open=True))
       for name in ("error_scale", "error_rate_scale", "acceleration_scale")},
    "velocity_scale": (st.one_of(st.none(), st.floats(0.5, 5)),
                       lambda x: None if x is None else number_is_bad(x, 0.0, INF, high_open=True)),
    "sign": (st.just("lyapunov"), lambda x: choice_is_bad(x, ("lyapunov", "printed"))),
    "normalise_inputs": (st.just(True), bool_is_bad),
}


def _hold_tick(controller) -> None:
    """One tick at the paper arm's hold pose, and a torque that must be finite."""
    out = controller.update(0.0, [0.3, 0.6], [0.0, 0.0], [0.31, 0.6], [0.0, 0.0], [0.0, 0.0])
    assert np.all(np.isfinite(out.torque))


@st.composite
def gains_inputs(draw):
    """``(kind, gains kwargs, rbf kwargs, bad fields, all good)`` for one controller kind."""
    kind = draw(st.sampled_from(("fxtsmc_rbf", "fxtsmc", "smc", "ctc")))
    specs = {"fxtsmc_rbf": FIXED_TIME_FIELDS, "fxtsmc": FIXED_TIME_FIELDS, "smc": SMC_FIELDS,
             "ctc": CTC_FIELDS}[kind]
    kwargs, bad, good = _fields(draw, specs)
    rbf, rbf_bad, rbf_good = ({}, [], True)
    if kind == "fxtsmc_rbf":
        rbf, rbf_bad, rbf_good = _fields(draw, RBF_FIELDS)
    return kind, kwargs, rbf, bad + rbf_bad, good and rbf_good


@fuzz(40)
@given(gains_inputs())
def test_gains(case):
    """FixedTimeGains, SMCGains, CTCGains, RBFParameters: built, put in a controller, one tick."""
    from fxtrbf import (
        ComputedTorque,
        CTCGains,
        FixedTimeGains,
        FixedTimeSMC,
        FixedTimeSMCRBF,
        RBFParameters,
        RobotModel,
        SlidingModeControl,
        SMCGains,
    )

    kind, kwargs, rbf_kwargs, bad, all_good = case
    classes = {"fxtsmc_rbf": (FixedTimeGains, FixedTimeSMCRBF), "fxtsmc": (FixedTimeGains,
                                                                           FixedTimeSMC),
               "smc": (SMCGains, SlidingModeControl), "ctc": (CTCGains, ComputedTorque)}
    gains_class, controller_class = classes[kind]
    gains, error = attempt(gains_class, **kwargs)
    rbf = None
    if error is None and kind == "fxtsmc_rbf":
        rbf, error = attempt(RBFParameters, **rbf_kwargs)
    if error is not None:  # refused by a constructor: the message names a field given
        assert bad or not all_good, f"valid gains refused: {error}"
        assert_names(error, [*kwargs, *rbf_kwargs])
        return
    robot = RobotModel.load("paper_arm")
    options = {"rbf": rbf} if kind == "fxtsmc_rbf" else {}
    controller, error = attempt(controller_class, robot, gains, **options)
    if error is None:
        _, error = attempt(_hold_tick, controller)
    if error is None:
        assert not bad, f"bad {bad} accepted: {kwargs} {rbf_kwargs}"
        return
    assert not all_good, f"valid gains refused: {error}"
    assert_names(error, [*kwargs, *rbf_kwargs, "period", "joint"])


# ----------------------------------------------------------------------------- sensing
SENSING_FIELDS = {
    "position_noise": (st.floats(0, 0.01), lambda x: number_is_bad(x, 0.0, INF, low_open=False,
                                                                    high_open=True)),
    "velocity_noise": (st.just(0.0), lambda x: number_is_bad(x, 0.0, INF, low_open=False,
                                                              high_open=True)),
    "counts_per_revolution": (st.integers(0, 2**20), lambda x: True if isinstance(x, bool) or not
                              isinstance(x, int) or not 0 <= x <= 2**40 else None),
    "velocity": (st.sampled_from(("measured", "difference", "low_pass", "levant")),
                 lambda x: choice_is_bad(x, ("measured", "difference", "low_pass", "levant"))),
    "cutoff": (st.floats(1, 500), lambda x: number_is_bad(x, 0.0, INF, high_open=True)),
    "lipschitz": (st.floats(1, 500), lambda x: number_is_bad(x, 0.0, INF, high_open=True)),
    "delay": (st.integers(0, 5), lambda x: True if isinstance(x, bool) or not isinstance(x, int)
              or not 0 <= x <= 10_000 else None),
    "jitter": (st.floats(0, 4e-4), lambda x: number_is_bad(x, 0.0, INF, low_open=False,
                                                            high_open=True)),
    "seed": (st.integers(0, 2**63), lambda x: True if isinstance(x, bool) or not isinstance(x, int)
             or not 0 <= x <= 2**63 else None),
}


def _simulate_with(sensing) -> None:
    from fxtrbf import ComputedTorque, RobotModel, simulate
    from tests.bad_inputs.common import hold

    robot = RobotModel.load("paper_arm")
    try:
        simulate(robot, ComputedTorque(robot), hold(), duration=0.02, sensing=sensing)
    except SimulationDiverged:
        pass


@fuzz(30)
@given(st.data())
def test_sensor_model(data):
    """``SensorModel(**fields)``: built and used in a 20 ms run, or refused naming a field."""
    from fxtrbf.sim.sensing import SensorModel

    kwargs, bad, _ = _fields(data.draw, SENSING_FIELDS)
    note(f"SensorModel({kwargs})")
    sensing, error = attempt(SensorModel, **kwargs)
    if error is None:
        _, error = attempt(_simulate_with, sensing)
    if error is None:
        assert not bad, f"bad {bad} accepted: {kwargs}"
        return
    assert_names(error, [*kwargs, "jitter", "period"])


# ------------------------------------------------------------------- the robot interface
SAFETY_FIELDS = {
    "position_margin": (st.floats(0, 0.1), lambda x: number_is_bad(x, 0, INF, low_open=False,
                                                                    high_open=True)),
    "velocity_fraction": (st.floats(0.5, 1), lambda x: number_is_bad(x, 0, 1)),
    "watchdog_ticks": (st.floats(1.5, 20), lambda x: number_is_bad(x, 1.5, INF, low_open=False,
                                                                    high_open=True)),
    "late_tick": (st.one_of(st.none(), st.floats(1e-3, 1)),
                  lambda x: None if x is None else number_is_bad(x, 0, INF, high_open=True)),
    "max_late_ticks": (st.integers(1, 100), lambda x: True if isinstance(x, bool) or not
                       isinstance(x, int) or x < 1 else None),
    **{name: (st.floats(0.01, 50), lambda x: number_is_bad(x, 0, INF, high_open=True))
       for name in ("stop_gain", "stop_speed", "hold_gain", "max_stop_time")},
    "hold_time": (st.floats(0, 0.5), lambda x: number_is_bad(x, 0, INF, low_open=False,
                                                              high_open=True)),
}


@fuzz(30)
@given(st.data())
def test_safety_settings(data):
    """``SafetySettings(**fields)``: built, or refused naming the field."""
    from fxtrbf.hardware.safety import SafetySettings

    kwargs, bad, _ = _fields(data.draw, SAFETY_FIELDS)
    note(f"SafetySettings({kwargs})")
    _, error = attempt(SafetySettings, **kwargs)
    if error is None:
        assert not bad, f"bad {bad} accepted: {kwargs}"
        return
    assert_names(error, list(kwargs))


LIMIT_FIELDS = ("effort", "torque_rate", "lower", "upper", "velocity")
def _limit_verdict(value: Any) -> str:
    """"bad" for a value no limit takes (strings, booleans, None, NaN, complex, nested), else unsure."""
    def bad_entry(x: Any) -> bool:
        if isinstance(x, (bool, np.bool_, str, bytes, complex, type(None), dict, set, list, tuple,
                          np.ndarray)):
            return True
        return isinstance(x, float) and math.isnan(x)

    if isinstance(value, np.ndarray):
        return "bad" if value.dtype.kind not in "iuf" or np.any(np.isnan(value)) else "unsure"
    if isinstance(value, (list, tuple)):
        return "bad" if any(bad_entry(x) for x in value) else "unsure"
    return "bad" if bad_entry(value) else "unsure"


limit_values = st.one_of(
    st.lists(st.floats(0.5, 100), min_size=2, max_size=2).map(lambda v: (v, "good")),
    st.lists(st.floats(0.5, 100), min_size=2, max_size=2).map(lambda v: (np.array(v), "good")),
    junk.map(lambda v: (v, _limit_verdict(v))),
    st.lists(junk, min_size=1, max_size=3).map(lambda v: (v, _limit_verdict(v))),
)


@fuzz(30)
@given(st.lists(limit_values, min_size=5, max_size=5))
def test_robot_limits(values):
    """``RobotLimits(effort, torque_rate, lower, upper, velocity)``: built, or refused naming one."""
    from fxtrbf.hardware.interface import RobotLimits

    kwargs = {name: value for name, (value, _) in zip(LIMIT_FIELDS, values)}
    if values[2][1] == "good":  # a good lower limit is below every good upper one
        kwargs["lower"] = -np.abs(np.asarray(kwargs["lower"], dtype=float))
    note(f"RobotLimits({kwargs})")
    limits, error = attempt(RobotLimits, **kwargs)
    bad = [name for name, (_, verdict) in zip(LIMIT_FIELDS, values) if verdict == "bad"]
    if error is None:
        assert not bad, f"bad {bad} accepted: {kwargs}"
        for name in LIMIT_FIELDS:
            value = getattr(limits, name)
            assert value.shape == (limits.n,) and not np.any(np.isnan(value)), name
        return
    assert not all(verdict == "good" for _, verdict in values), f"valid limits refused: {error}"
    assert_names(error, LIMIT_FIELDS)
