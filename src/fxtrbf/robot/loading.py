"""Building a :class:`~fxtrbf.robot.model.RobotModel` from URDF: vetting, parsing, locking joints.

A URDF is checked before Pinocchio reads it (floating, planar, continuous and mimic joints are
refused with a message that names the joint and the fix), then parsed by Pinocchio; joints named
in ``locked_joints`` are locked at their neutral position with ``pinocchio.buildReducedModel``.
Gravity is set on the model (URDF carries none). Robots by name are :mod:`fxtrbf.robot.catalogue`.
"""

from __future__ import annotations

import contextlib
import math
import os
import tempfile
import xml.etree.ElementTree as ET
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..errors import InvalidState, LinkNotFound, ModelError
from ..validation import check_vector
from .description import Description, ModelSource, check_physics, frame_index, gravity_of


def from_urdf(
    path: str | Path,
    *,
    package_dirs: Sequence[str | Path] = (),
    gravity: Sequence[float] = (0.0, 0.0, -9.81),
    locked_joints: Iterable[str] | None = None,
    ee_frame: str | None = None,
    friction: ArrayLike | None = None,
    base: str | None = None,
    tip: str | None = None,
) -> Description:
    """Describe a model from a URDF file (:meth:`RobotModel.from_urdf` wraps it).

    Args:
        path: The URDF file.
        package_dirs: Folders that hold the ``package://`` meshes (for playback only).
        gravity: Gravity in the base frame [m/s^2]; URDF carries none.
        locked_joints: Joints to lock at their neutral position; None (default): the gripper
            joints (:func:`gripper_joints`, mimic fingers included), ``[]``: none.
        ee_frame: End-effector frame; default: ``tip``, else the last frame of the model.
        friction: Viscous friction per joint [N m s/rad]; default: ``<dynamics damping>``.
        base: With ``tip``: control the chain of joints between these two links (the
            KDL / MoveIt convention); every other joint is locked at its neutral position.
        tip: The last link of the chain.

    Raises:
        ModelError: The file is missing or not valid URDF; a floating base or a tree without
            a named chain; a mimic joint that is not locked. Continuous joints become revolute
            joints with unwrapped angles (:func:`revolute_twin`).
    """
    if not isinstance(path, (str, os.PathLike)):
        raise ModelError(f"path must be the path of a URDF file (a str or Path), got {path!r}")
    path = Path(path)
    if not path.is_file():
        raise ModelError(f"URDF file not found: {path} (give the path to an existing .urdf)")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError as error:
        raise ModelError(f"{path} is not UTF-8 text ({error}); is it a URDF file?") from error
    gravity_vector = check_gravity(gravity)
    requested = (gripper_joints(text, str(path)) if locked_joints is None
                 else check_names("locked_joints", locked_joints))
    folders = check_names("package_dirs", package_dirs, kinds=(str, os.PathLike))
    chain = base is not None or tip is not None
    model = build_from_xml(text, str(path), locked=requested, chain=chain)
    dirs: tuple[str, ...] = tuple(str(p) for p in folders) or (str(path.parent),)
    to_lock = select_joints(model, str(path), base=base, tip=tip, locked_joints=requested)

    def geometry() -> tuple[Any, Any]:
        full = build_from_xml(text, str(path), locked=requested, chain=chain)
        geoms = []
        for kind in (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION):
            geom = pin.GeometryModel()
            try:
                with _captured_stderr():
                    pin.buildGeomFromUrdf(full, str(path), kind, geom, list(dirs))
            except (RuntimeError, ValueError) as error:
                raise ModelError(
                    f"{path}: its meshes cannot be loaded for drawing ({error}); the dynamics do not "
                    f"need them, playback does: give the folders that hold them with "
                    f"package_dirs=[...] (searched: {', '.join(dirs)}), or fix the mesh files"
                ) from error
            geoms.append(geom)
        if to_lock:
            _, geoms = lock_joints(full, geoms, to_lock)
        return geoms[0], geoms[1]

    model, _ = finish(model, to_lock, str(path))
    model.gravity.linear = gravity_vector
    source = ModelSource("urdf", str(path.resolve()), dirs, tuple(to_lock), gravity_of(model))
    return Description(model, name=path.stem, ee_frame=ee_frame or tip, friction=friction,
                       source=source, geometry_loader=geometry)


def from_urdf_string(
    urdf: str,
    *,
    name: str = "robot",
    gravity: Sequence[float] = (0.0, 0.0, -9.81),
    ee_frame: str | None = None,
    friction: ArrayLike | None = None,
) -> Description:
    """Describe a model from a URDF document held in a string (meshes are not resolved).

    Gripper joints are locked (:func:`gripper_joints`), as :func:`from_urdf` does by default.
    """
    if not isinstance(urdf, str):
        raise ModelError(f"urdf must be the URDF document as a string, got {type(urdf).__name__}")
    gravity_vector = check_gravity(gravity)
    grippers = gripper_joints(urdf, name)
    model = build_from_xml(urdf, name, locked=grippers)
    try:
        to_lock = select_joints(model, name, locked_joints=grippers)
    except ModelError as error:  # a tree or a floating base: no chain can be named here
        raise ModelError(f"{error}; from_urdf_string takes no chain: save the document to a "
                         "file and load it with from_urdf(path, base=..., tip=...)") from error

    def geometry() -> tuple[Any, Any]:
        full = build_from_xml(urdf, name, locked=grippers)
        geoms = []
        for kind in (pin.GeometryType.VISUAL, pin.GeometryType.COLLISION):
            geom = pin.GeometryModel()
            pin.buildGeomFromUrdfString(full, urdf, kind, geom)
            geoms.append(geom)
        if to_lock:
            _, geoms = lock_joints(full, geoms, to_lock)
        return geoms[0], geoms[1]

    model, _ = finish(model, to_lock, name)
    model.gravity.linear = gravity_vector

    source = ModelSource("urdf_string", name, gravity=gravity_of(model))
    return Description(model, name=name, ee_frame=ee_frame, friction=friction, source=source,
                       geometry_loader=geometry)


def build_from_xml(text: str, where: str, *, locked: Iterable[str] = (),
                   chain: bool = False) -> pin.Model:
    """Vet a URDF document and parse it with Pinocchio; ``where`` names it in messages.

    Mimic joints are refused unless they are among the ``locked`` joints; floating and planar
    joints unless a ``chain`` is named (they are then locked).
    """
    locked = set(locked)
    if "<!DOCTYPE" in text or "<!ENTITY" in text:
        raise ModelError(f"{where} declares a DOCTYPE or an entity, which URDF never needs (and "
                         "which can expand without bound): remove the declaration")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as error:
        raise ModelError(f"{where} is not valid XML: {error}") from error
    if root.tag != "robot":
        raise ModelError(f"{where} is not a URDF document (root element <{root.tag}>, not <robot>)")
    for joint in root.iter("joint"):
        kind, name = joint.get("type"), joint.get("name")
        if kind in ("floating", "planar") and not chain:
            raise ModelError(
                f"{where}: joint {name!r} is {kind}; fxtrbf controls fixed-base serial arms: fix "
                "the base to the world, or name the arm as a chain (base=LINK, tip=LINK)"
            )
        if joint.find("mimic") is not None and name not in locked:
            raise ModelError(
                f"{where}: joint {name!r} mimics another joint; the controllers need every joint "
                "independently actuated: lock it (locked_joints=[...]) or remove the <mimic> tag"
            )
        _vet_joint(joint, where)
    for link in root.iter("link"):
        _vet_link(link, where)
    joints = {str(j.get("name")) for j in root.iter("joint")}
    clash = sorted(n for n in joints if n in {str(link.get("name")) for link in root.iter("link")})
    if clash:
        raise ModelError(f"{where}: {', '.join(map(repr, clash))} names both a joint and a link; "
                         "Pinocchio needs distinct names: rename one of them in the URDF")
    with _captured_stderr() as reasons:
        try:
            return pin.buildModelFromXML(text)
        except (RuntimeError, ValueError) as error:
            failure = error
    said = "; ".join(reasons())
    raise ModelError(f"Pinocchio cannot read {where}: {failure}"
                     + (f" (urdfdom: {said})" if said else "")) from failure


#: Attributes of a URDF joint checked before Pinocchio reads it: element, attribute, count, rule.
_JOINT_ATTRIBUTES = (
    ("limit", "lower", 1, "finite"),
    ("limit", "upper", 1, "finite"),
    ("limit", "effort", 1, ">= 0"),
    ("limit", "velocity", 1, ">= 0"),
    ("axis", "xyz", 3, "axis"),
    ("origin", "xyz", 3, "finite"),
    ("origin", "rpy", 3, "finite"),
    ("dynamics", "damping", 1, ">= 0"),
    ("dynamics", "friction", 1, ">= 0"),
)


#: The six attributes of a URDF ``<inertia>``, all required (urdfdom zeroes the whole tensor
#: when one is missing).
_INERTIA = ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")


def _numbers(text: str | None, count: int) -> list[float] | None:
    """``count`` finite numbers read from ``text`` (space separated), or None."""
    try:
        values = [float(x) for x in (text or "").split()]
    except ValueError:
        return None
    return values if len(values) == count and all(map(math.isfinite, values)) else None


def _vet_link(link: ET.Element, where: str) -> None:
    """Refuse a link whose ``<inertial>`` urdfdom would drop, zero, or read as NaN.

    urdfdom drops an inertial without ``<mass value>`` or ``<inertia>`` (the link becomes
    massless), zeroes the rotational inertia when one of its six attributes is missing, and
    Pinocchio turns a bad ``<origin>`` into NaN: each would be refused later as a singular
    mass matrix, naming neither the link nor the element.
    """
    inertial = link.find("inertial")
    if inertial is None:
        return
    name = link.get("name")
    mass, inertia, origin = (inertial.find(tag) for tag in ("mass", "inertia", "origin"))
    if mass is None or mass.get("value") is None or inertia is None:
        what = ("<mass> without a value" if mass is not None and inertia is not None
                else "no <mass>" if mass is None else "no <inertia>")
        raise ModelError(f"{where}: link {name!r} has an <inertial> with {what}, which urdfdom "
                         "drops (the link would carry no mass): give <mass value=\"...\"/> [kg] "
                         "and <inertia ixx=\"...\" ... izz=\"...\"/> [kg m^2]")
    missing = [key for key in _INERTIA if inertia.get(key) is None]
    if missing:
        raise ModelError(f"{where}: link {name!r} has an <inertia> without {', '.join(missing)}, "
                         "which urdfdom reads as a zero rotational inertia: give all six of "
                         f"{', '.join(_INERTIA)} (0 for a product of inertia that is zero)")
    for node, key, unit in ((mass, "value", "kg"), *((inertia, k, "kg m^2") for k in _INERTIA)):
        text = str(node.get(key))
        value = (_numbers(text, 1) or [math.nan])[0]
        if not math.isfinite(value) or (key == "value" and value < 0):
            raise ModelError(f"{where}: link {name!r} has {node.tag} {key}={text!r}: give a finite "
                             f"number{' >= 0' if key == 'value' else ''} [{unit}]")
    for key in ("xyz", "rpy"):
        given = None if origin is None else origin.get(key)
        if given is not None and _numbers(given, 3) is None:
            raise ModelError(f"{where}: link {name!r} has inertial origin {key}={given!r}: give 3 "
                             "finite numbers [m, rad] (the centre of mass and the axes of its "
                             "inertia)")


def _vet_joint(joint: ET.Element, where: str) -> None:
    """Refuse a joint whose limits, axis, origin or dynamics are not finite numbers in range."""
    for element, attribute, count, rule in _JOINT_ATTRIBUTES:
        node = joint.find(element)
        text = None if node is None else node.get(attribute)
        if text is None and element == "axis" and node is not None:
            raise ModelError(f"{where}: joint {joint.get('name')!r} has an <axis> without xyz, "
                             "which Pinocchio reads as a zero axis: give <axis xyz=\"0 0 1\"/> "
                             "(the joint's axis), or remove the element (the axis is then x)")
        if text is None:
            continue
        values = _numbers(text, count) or []
        ok = bool(values)
        if ok and rule == ">= 0":
            ok = values[0] >= 0
        if ok and rule == "axis":
            ok = math.hypot(*values) > 1e-12
        if not ok:
            need = {"finite": f"{count} finite number{'s' if count > 1 else ''}",
                    ">= 0": "a finite number >= 0 (0: no limit given)",
                    "axis": "3 finite numbers, not all zero (the joint's axis)"}[rule]
            raise ModelError(f"{where}: joint {joint.get('name')!r} has {element} "
                             f"{attribute}={text!r}: give {need}")


@contextlib.contextmanager
def _captured_stderr() -> Iterator:
    """Collect what C++ code writes to file descriptor 2 (urdfdom's reasons) while inside.

    Yields a function returning the ``Error:`` lines written, without the source locations.
    """
    collected: list[str] = []
    try:
        saved = os.dup(2)
    except OSError:  # no stderr to redirect
        yield lambda: collected
        return
    with tempfile.TemporaryFile(mode="w+b") as sink:
        os.dup2(sink.fileno(), 2)
        try:
            yield lambda: collected
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            sink.seek(0)
            text = sink.read().decode("utf-8", "replace")
            collected += [line.strip()[len("Error:"):].strip() for line in text.splitlines()
                          if line.strip().startswith("Error:")]


def select_joints(model: pin.Model, where: str, *, base: str | None = None,
                  tip: str | None = None, locked_joints: Iterable[str] = ()) -> list[str]:
    """The joints to lock: those named, and with a chain every joint outside it.

    Raises:
        LinkNotFound: A named joint or link does not exist (the message lists the valid ones).
        ModelError: Only one of ``base``, ``tip``; no chain between them; a floating base or a
            tree without a chain (the message lists candidate tips).
    """
    to_lock = list(locked_joints)
    check_joint_names(model, to_lock)
    if (base is None) != (tip is None):
        raise ModelError(f"{where}: give both base and tip (the two ends of the chain), or neither")
    if base is not None and tip is not None:
        chain = set(chain_joints(model, base, tip))
        to_lock += [str(model.names[j]) for j in range(1, model.njoints)
                    if j not in chain and str(model.names[j]) not in to_lock]
        return to_lock
    remaining = [j for j in range(1, model.njoints) if str(model.names[j]) not in to_lock]
    floating = [j for j in remaining if model.joints[j].shortname() in _FLOATING]
    children = {j: [k for k in remaining if model.parents[k] == j] for j in remaining}
    branching = [j for j, kids in children.items() if len(kids) > 1]
    roots = [k for k in remaining if int(model.parents[k]) not in remaining]
    if floating or branching or len(roots) > 1:
        what = "has a floating base" if floating else "is a tree, not a serial arm"
        tips = [_body_of(model, j) for j, kids in children.items() if not kids]
        fixed = [f.name for f in model.frames if f.parentJoint == 0 and f.type == pin.FrameType.BODY]
        base_hint = _body_of(model, floating[0]) if floating else (fixed or ["universe"])[-1]
        raise ModelError(
            f"{where} {what}: name the arm to control as a chain, base=LINK tip=LINK (--base, --tip on "
            f"the command line; every other "
            f"joint is then locked at its neutral position); base e.g. {base_hint!r}; candidate "
            f"tips: {', '.join(tips)}"
        )
    return to_lock


def chain_joints(model: pin.Model, base: str, tip: str) -> list[int]:
    """Indices of the joints between link ``base`` and link ``tip``, from base to tip."""
    for link in (base, tip):
        if not (isinstance(link, str) and model.existFrame(link)):
            valid = ", ".join(f.name for f in model.frames if f.type == pin.FrameType.BODY)
            raise LinkNotFound(f"no link {link!r} for the chain; valid links: {valid}")
    base_joint = int(model.frames[frame_index(model, base)].parentJoint)
    joint = int(model.frames[frame_index(model, tip)].parentJoint)
    path = []
    while joint != base_joint:
        if joint == 0:
            raise ModelError(f"link {tip!r} is not below link {base!r}: there is no chain from "
                             f"{base!r} to {tip!r} (swap them, or pick another base)")
        path.append(joint)
        joint = int(model.parents[joint])
    if not path:
        raise ModelError(f"no joint between {base!r} and {tip!r}: pick links further apart")
    return path[::-1]


def finish(model: pin.Model, to_lock: list[str], where: str,
           geometries: list[Any] | None = None) -> tuple[pin.Model, list[Any]]:
    """The model every loader ends with.

    ``to_lock`` locked (with ``geometries``, if given), continuous joints replaced by their
    revolute twins, and the physics checked.
    """
    geometries = list(geometries or [])
    if model.nv == 0:
        raise ModelError(f"{where} has no movable joint (only fixed joints): fxtrbf controls "
                         "arms of revolute and prismatic joints")
    if to_lock:
        if len(set(to_lock)) >= model.njoints - 1:
            raise ModelError(f"{where}: locking {', '.join(to_lock)} leaves no movable joint; "
                             "lock fewer joints (pass locked_joints=[...], or give another chain)")
        model, geometries = lock_joints(model, geometries, to_lock)
    if continuous_joints(model):
        model = revolute_twin(model)
    check_physics(model, triangle=True)
    return model, geometries


_FLOATING = ("JointModelFreeFlyer", "JointModelPlanar", "JointModelSpherical",
             "JointModelSphericalZYX", "JointModelTranslation")


def _body_of(model: pin.Model, joint: int) -> str:
    """The name of the body a joint moves (its first BODY frame)."""
    for frame in model.frames:
        if frame.parentJoint == joint and frame.type == pin.FrameType.BODY:
            return frame.name
    return str(model.names[joint])


def check_joint_names(model: pin.Model, names: Iterable[str]) -> None:
    """Raise :class:`LinkNotFound` for a name that is not a joint of ``model``."""
    valid = [str(n) for n in list(model.names)[1:]]
    for name in names:
        if name not in valid:
            raise LinkNotFound(f"no joint {name!r} to lock; valid joints: {', '.join(valid)}")


def lock_joints(model: pin.Model, geometries: list[Any], joint_names: list[str]):
    """Lock ``joint_names`` at the neutral position: ``(reduced model, reduced geometries)``."""
    ids = [model.getJointId(name) for name in joint_names]
    q_lock = pin.neutral(model)
    try:
        if geometries:
            reduced, reduced_geometries = pin.buildReducedModel(model, geometries, ids, q_lock)
            return reduced, list(reduced_geometries)
        return pin.buildReducedModel(model, ids, q_lock), []
    except (RuntimeError, ValueError) as error:
        names = [f.name for f in model.frames]
        clash = sorted({n for n in names if names.count(n) > 1})
        reason = (f"{', '.join(map(repr, clash))} names both a joint and a link, which Pinocchio "
                  "cannot reduce: rename one of them in the URDF and load it with from_urdf"
                  if clash else str(error))
        raise ModelError(f"{model.name}: cannot lock {', '.join(joint_names)}: {reason}") from error


#: Largest gravity a model accepts [m/s^2] (about 100 g).
MAX_GRAVITY = 1000.0


def check_gravity(gravity: Sequence[float]) -> np.ndarray:
    """Gravity as 3 finite real numbers of norm at most :data:`MAX_GRAVITY` [m/s^2].

    Raises:
        ModelError: Anything else (strings, booleans and complex numbers included).
    """
    try:
        g = check_vector("gravity", gravity, 3, owner="gravity [m/s^2]")
    except InvalidState as error:
        raise ModelError(f"gravity must be 3 finite numbers [m/s^2] (e.g. 0 0 -9.81), got "
                         f"{gravity!r}") from error
    if float(np.linalg.norm(g)) > MAX_GRAVITY:
        raise ModelError(f"gravity {g.tolist()} is above {MAX_GRAVITY:g} m/s^2 (about 100 g): "
                         "give it in m/s^2, e.g. 0 0 -9.81")
    return np.array(g, dtype=float)


#: Substrings of joint names that mark a gripper (locked unless asked otherwise).
GRIPPER_JOINT_MARKERS = ("finger", "gripper")


def is_gripper_joint(name: str) -> bool:
    """Whether a joint's name marks it as a gripper or finger joint."""
    return any(marker in name.lower() for marker in GRIPPER_JOINT_MARKERS)


def gripper_joints(text: str, where: str) -> list[str]:
    """The moving joints of a URDF document that mark a gripper, locked by default.

    This is the rule before the mimic check: a hand's fingers (often one a mimic of the other)
    are locked at their neutral position, so an arm with its hand loads as the arm. A document
    whose moving joints are all gripper joints (a gripper itself) locks none.
    """
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return []  # build_from_xml says what is wrong with the document
    moving = [str(j.get("name")) for j in root.iter("joint") if j.get("type") != "fixed"]
    fingers = [name for name in moving if is_gripper_joint(name)]
    return [] if len(fingers) == len(moving) else fingers


def check_names(name: str, values: Iterable[Any] | None, *,
                kinds: tuple[type, ...] = (str,)) -> list[Any]:
    """``values`` as a list (None: empty), refusing a bare string and non-iterables.

    A bare string would be read one character at a time (``"joint1"`` -> ``j``, ``o``, ...).
    """
    if values is None:
        return []
    if isinstance(values, (str, os.PathLike)) or not isinstance(values, Iterable):
        raise ModelError(f"{name} must be a list, got {values!r}: write [{values!r}] for one")
    items = list(values)
    if kinds != (str,) and not all(isinstance(v, kinds) for v in items):
        raise ModelError(f"{name} must be a list of folder paths, got {values!r}")
    return items


#: Pinocchio's unbounded (continuous) revolute joints and their bounded twins.
_UNBOUNDED = {
    "JointModelRUBX": pin.JointModelRX,
    "JointModelRUBY": pin.JointModelRY,
    "JointModelRUBZ": pin.JointModelRZ,
}


def continuous_joints(model: pin.Model) -> list[str]:
    """Names of the continuous (unbounded revolute) joints of ``model``."""
    return [str(model.names[j]) for j in range(1, model.njoints)
            if model.joints[j].shortname() in _UNBOUNDED
            or model.joints[j].shortname() == "JointModelRevoluteUnboundedUnaligned"]


def revolute_twin(model: pin.Model) -> pin.Model:
    """``model`` with each continuous joint replaced by a revolute joint on the same axis.

    Pinocchio represents a continuous joint by ``(cos q, sin q)`` (nq = 2, nv = 1); the twin
    uses the angle itself, **unwrapped** (it is not reduced modulo 2 pi, so the tracking error
    ``q - q_d`` is the true angular distance along the motion), with position limits of
    +-inf. Placements, inertias, limits, friction, damping, armature and every frame are kept,
    with the same joint and frame indices, so geometry models built for ``model`` draw the twin.
    The dynamics are identical (``tests/test_loading.py`` checks RNEA, ABA and CRBA).
    """
    twin = pin.Model()
    twin.name = model.name
    twin.gravity = model.gravity
    for j in range(1, model.njoints):
        joint = model.joints[j]
        kind = joint.shortname()
        iq, iv = joint.idx_q, joint.idx_v
        if kind in _UNBOUNDED:
            new_joint = _UNBOUNDED[kind]()
            lower, upper = np.array([-np.inf]), np.array([np.inf])
        elif kind == "JointModelRevoluteUnboundedUnaligned":
            new_joint = pin.JointModelRevoluteUnaligned(np.asarray(joint.extract().axis))
            lower, upper = np.array([-np.inf]), np.array([np.inf])
        else:
            new_joint = joint
            lower = np.array(model.lowerPositionLimit[iq:iq + joint.nq])
            upper = np.array(model.upperPositionLimit[iq:iq + joint.nq])
        effort = np.array(model.effortLimit[iv:iv + joint.nv])
        velocity = np.array(model.velocityLimit[iv:iv + joint.nv])
        new_id = twin.addJoint(int(model.parents[j]), new_joint, model.jointPlacements[j],
                               str(model.names[j]), effort, velocity, lower, upper)
        twin.appendBodyToJoint(new_id, model.inertias[j], pin.SE3.Identity())
    for name in ("damping", "friction", "armature", "rotorInertia", "rotorGearRatio"):
        if hasattr(model, name):
            setattr(twin, name, np.array(getattr(model, name)))
    for frame in list(model.frames)[1:]:
        twin.addFrame(pin.Frame(frame), False)
    return twin
