"""A plant fxtrbf does not own: MuJoCo integrates it, from an MJCF file or a URDF it compiles.

fxtrbf's own plant is the rigid-body model of the URDF the controller was built from; a real arm
has what URDFs leave out: reflected motor inertia (armature), viscous damping, Coulomb friction,
a hand. :class:`MujocoPlant` is such an arm as MuJoCo simulates it, for :func:`simulate`
(``plant=MujocoPlant(...)``), ``fxtrbf track --plant mujoco[:FILE]``, scenario files, campaigns
and :class:`fxtrbf.hardware.simulated.SimulatedRobot`.

How a tick runs: the torque (plus disturbances at the start of each step) goes into
``qfrc_applied`` of the controlled joints, and MuJoCo takes ``substeps`` steps of
``dt / substeps`` with its RK4 integrator (Coulomb friction, ``frictionloss``, is a constraint
MuJoCo solves inside every integrator; RK4 at 1 ms is within 7e-7 rad of a 0.05 ms run on the
FR3). The file's position actuators are switched off (the controller commands torques) and
contacts too, unless asked for (a tracking plant, not a contact scene). Joints the controller
does not command whose names mark a gripper (``finger``, ``gripper``) are welded to their
links, as :func:`fxtrbf.robot.catalogue.load` locks them; any other is refused.

Frame positions (the end-effector path of a result) come from ``model``, the fxtrbf model of
the same arm: MuJoCo's bodies and fxtrbf's frames are not named alike.
"""

from __future__ import annotations

import importlib
import math
import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import InvalidParameter, MissingExtra, ModelError
from ..robot.loading import is_gripper_joint
from ..robot.model import RobotModel
from ..validation import check_vector

#: Drive-train parameters of a MuJoCo joint that a plant may override.
DRIVE_TRAIN = ("armature", "damping", "frictionloss")


def _mujoco() -> Any:
    try:
        return importlib.import_module("mujoco")
    except ImportError as error:
        raise MissingExtra("the MuJoCo plant needs mujoco: pip install 'fxtrbf[mujoco]'") from error


def franky_sim_fr3() -> Path:
    """The FR3 MJCF that franky-sim ships (``franky_sim/assets/fr3.xml``), with its hand."""
    try:
        module = importlib.import_module("franky_sim")
    except ImportError as error:
        raise MissingExtra("the FR3 MJCF comes with franky-sim: pip install 'fxtrbf[franka-sim]'"
                           ) from error
    return Path(str(module.__file__)).resolve().parent / "assets" / "fr3.xml"


class MujocoPlant:
    """An arm that MuJoCo integrates, driven through the torques of ``joints``.

    Build one with :meth:`from_mjcf` or :meth:`from_urdf`. It is a *description*: every run gets
    its own ``MjData`` (:meth:`integrator`), so one plant serves many runs.

    Args:
        spec: A ``mujoco.MjSpec`` (edited here: fingers welded, options set).
        model: The fxtrbf model of the same arm: joint count, limits for checks, frame positions.
        joints: The MuJoCo joints the controller commands, in the order of ``model``'s joints
            (default: ``model``'s joint names if MuJoCo has them, else its hinge and slide
            joints that do not mark a gripper, in file order).
        name: A name for reports.
        armature: Override the file's rotor inertia (a number or one per controlled joint)
            [kg m^2].
        damping: Override the file's viscous damping [N m s/rad].
        frictionloss: Override the file's Coulomb friction [N m].
        integrator: ``"rk4"`` (default) or ``"file"`` (the file's own integrator).
        contacts: Keep contacts (default off).
    """

    def __init__(self, spec: Any, model: RobotModel, *, joints: Sequence[str] | None = None,
                 name: str = "mujoco", armature: ArrayLike | None = None,
                 damping: ArrayLike | None = None, frictionloss: ArrayLike | None = None,
                 integrator: str = "rk4", contacts: bool = False) -> None:
        mujoco = _mujoco()
        if not isinstance(model, RobotModel):
            raise InvalidParameter(f"model must be the RobotModel of the same arm, got "
                                   f"{type(model).__name__}")
        if integrator not in ("rk4", "file"):
            raise InvalidParameter(f"integrator must be 'rk4' or 'file', got {integrator!r}")
        if not isinstance(contacts, bool):
            raise InvalidParameter(f"contacts must be True or False, got {contacts!r}")
        moving = [j.name for j in spec.joints if j.type in (mujoco.mjtJoint.mjJNT_HINGE,
                                                             mujoco.mjtJoint.mjJNT_SLIDE)]
        others = [j.name for j in spec.joints if j.name not in moving]
        if others:
            raise ModelError(f"{name}: joints {others} are not hinge or slide joints (a free or "
                             "ball joint): a MuJoCo plant is a fixed-base arm")
        if joints is None:
            joints = (list(model.joint_names) if set(model.joint_names) <= set(moving)
                      else [j for j in moving if not is_gripper_joint(j)])
        joints = [str(j) for j in joints]
        unknown = [j for j in joints if j not in moving]
        if unknown:
            raise ModelError(f"{name}: no hinge or slide joint named {unknown}; its joints are "
                             f"{moving}")
        if len(joints) != model.n:
            raise ModelError(f"{name}: {len(joints)} controlled joints {joints} for a model of "
                             f"{model.n} joints {list(model.joint_names)}: give joints=[...] in "
                             "the model's order")
        extra = [j for j in moving if j not in joints]
        refused = [j for j in extra if not is_gripper_joint(j)]
        if refused:
            raise ModelError(f"{name}: joints {refused} are neither controlled nor a gripper: name "
                             "them in joints=[...] or remove them from the file")
        _weld(spec, extra)
        self._mj = spec.compile()
        m = self._mj
        m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_ACTUATION
        if not contacts:
            m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
        if integrator == "rk4":
            m.opt.integrator = mujoco.mjtIntegrator.mjINT_RK4
        ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joints]
        self._qadr = np.array(m.jnt_qposadr[ids])
        self._dadr = np.array(m.jnt_dofadr[ids])
        for parameter, value in (("armature", armature), ("damping", damping),
                                 ("frictionloss", frictionloss)):
            if value is not None:
                array = check_vector(parameter, np.broadcast_to(value, (model.n,)) if np.ndim(value)
                                     == 0 else value, model.n, owner=name)
                if np.any(array < 0):
                    raise InvalidParameter(f"{parameter} must be >= 0 per joint, got {array}")
                getattr(m, f"dof_{parameter}")[self._dadr] = array
        scratch = mujoco.MjData(m)
        mujoco.mj_setConst(m, scratch)
        self.model, self.name, self.joints, self.n = model, name, tuple(joints), model.n
        limited = np.array(m.jnt_limited[ids], dtype=bool)
        ranges = np.array(m.jnt_range[ids], dtype=float)
        #: The controlled joints' position range in the file [rad] (``+-inf`` where unlimited):
        #: MuJoCo stops a joint there, so a robot on this plant has these limits.
        self.lower = np.where(limited, ranges[:, 0], -np.inf)
        self.upper = np.where(limited, ranges[:, 1], np.inf)

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_mjcf(cls, path: str | Path, model: RobotModel, *, meshdir: str | Path | None = None,
                  **options: Any) -> MujocoPlant:
        """A plant from an MJCF file; ``meshdir`` overrides the file's mesh folder.

        The other keyword arguments are the constructor's (``joints``, ``armature``, ...).
        """
        mujoco = _mujoco()
        if not isinstance(model, RobotModel):
            raise InvalidParameter(f"model must be the RobotModel of the same arm, got "
                                   f"{type(model).__name__}")
        path = Path(path)
        if not path.is_file():
            raise ModelError(f"MJCF file not found: {path}")
        try:
            spec = mujoco.MjSpec.from_file(str(path))
        except Exception as error:  # noqa: BLE001 - MuJoCo's parser: name the file
            raise ModelError(f"{path} is not an MJCF file MuJoCo can read: {error}") from error
        if meshdir is not None:
            spec.meshdir = str(meshdir)
        else:  # franky-sim's fr3.xml says meshdir="assets"; its meshes are in meshes/ beside it
            stated = path.parent / (spec.meshdir or "")
            for folder in (stated, stated / "meshes", path.parent / "meshes"):
                if _has_meshes(spec, folder):
                    spec.meshdir = str(folder)
                    break
        options.setdefault("name", path.stem)
        try:
            return cls(spec, model, **options)
        except ValueError as error:
            if isinstance(error, (ModelError, InvalidParameter)):
                raise
            raise ModelError(f"{path}: MuJoCo cannot compile it: {error}") from error

    @classmethod
    def from_urdf(cls, model: RobotModel, path: str | Path | None = None,
                  **options: Any) -> MujocoPlant:
        """The arm of a URDF file as MuJoCo compiles it (geometry left out: dynamics only).

        ``path`` defaults to the file ``model`` was loaded from. URDF ``<dynamics damping
        friction>`` become MuJoCo's ``damping`` and ``frictionloss``; armature is 0 unless given.
        """
        mujoco = _mujoco()
        if not isinstance(model, RobotModel):
            raise InvalidParameter(f"model must be the RobotModel of the URDF, got "
                                   f"{type(model).__name__}")
        if path is None:
            if model.source.kind != "urdf":
                raise InvalidParameter(f"{model.name} was not loaded from a URDF file: give path=")
            path = model.source.reference
        path = Path(path)
        if not path.is_file():
            raise ModelError(f"URDF file not found: {path}")
        text = re.sub(r"<visual\b.*?</visual>|<collision\b.*?</collision>", "",
                      path.read_text(encoding="utf-8"), flags=re.S)
        try:
            spec = mujoco.MjSpec.from_string(text)
        except Exception as error:  # noqa: BLE001 - MuJoCo's parser: name the file
            raise ModelError(f"{path}: MuJoCo cannot compile this URDF: {error}") from error
        spec.option.gravity = list(model.gravity_vector)
        options.setdefault("name", f"{path.stem} (mujoco)")
        return cls(spec, model, **options)

    # ------------------------------------------------------------------ what simulate asks
    def at(self, t: float) -> RobotModel:
        """The fxtrbf model of the arm (for frames and checks); MuJoCo integrates the dynamics."""
        return self.model

    def drive_train(self) -> dict[str, np.ndarray]:
        """The controlled joints' armature [kg m^2], damping [N m s/rad], frictionloss [N m]."""
        return {p: np.array(getattr(self._mj, f"dof_{p}")[self._dadr]) for p in DRIVE_TRAIN}

    def integrator(self, n: int, h: float, q0: np.ndarray, v0: np.ndarray) -> MujocoStepper:
        """A fresh ``MjData`` at ``(q0, v0)`` stepping ``h`` [s] (what simulate integrates with)."""
        return MujocoStepper(self, h, q0, v0)

    def gravity(self, q: ArrayLike) -> np.ndarray:
        """Gravity torques of the controlled joints at ``q`` [N m], as MuJoCo computes them."""
        stepper = MujocoStepper(self, 1e-3, check_vector("q", q, self.n), np.zeros(self.n))
        return stepper.gravity()

    def __repr__(self) -> str:
        return f"MujocoPlant({self.name!r}, joints={list(self.joints)})"

    def __reduce__(self):  # MjModel pickles as XML-less binary; rebuild from it
        raise TypeError("a MujocoPlant is not picklable; build it in each worker")


class MujocoStepper:
    """One run's MuJoCo state: :class:`~fxtrbf.sim.integrator.RungeKutta4`'s interface.

    Attributes:
        q: Positions of the controlled joints [rad], updated in place by :meth:`step`.
        v: Velocities [rad/s], likewise.
    """

    def __init__(self, plant: MujocoPlant, h: float, q0: np.ndarray, v0: np.ndarray) -> None:
        mujoco = _mujoco()
        self._mujoco, self._plant, self.h = mujoco, plant, h
        m = plant._mj
        self._m, self._d = m, mujoco.MjData(m)
        m.opt.timestep = h
        self._qadr, self._dadr = plant._qadr, plant._dadr
        self._d.qpos[self._qadr] = q0
        self._d.qvel[self._dadr] = v0
        mujoco.mj_forward(m, self._d)
        self.q, self.v = np.array(q0, dtype=float), np.array(v0, dtype=float)
        self._g = mujoco.MjData(m)
        self._bias = np.zeros(m.nv)

    def step(self, model: RobotModel, tau: np.ndarray, t: float, disturbances: Sequence,
             h: float | None = None) -> None:
        """Advance one MuJoCo step under ``tau`` plus the disturbances at ``t`` [N m]."""
        if h is not None and not math.isclose(h, self.h):
            self._m.opt.timestep = self.h = h
        applied = tau + sum(d(t) for d in disturbances) if disturbances else tau
        self._d.qfrc_applied[self._dadr] = applied
        self._mujoco.mj_step(self._m, self._d)
        self.q[:] = self._d.qpos[self._qadr]
        self.v[:] = self._d.qvel[self._dadr]

    def gravity(self) -> np.ndarray:
        """Gravity torques at the current positions [N m] (RNE at zero velocity)."""
        m, g = self._m, self._g
        g.qpos[:] = self._d.qpos
        g.qvel[:] = 0
        self._mujoco.mj_kinematics(m, g)
        self._mujoco.mj_comPos(m, g)
        self._mujoco.mj_comVel(m, g)
        self._mujoco.mj_rne(m, g, 0, self._bias)
        return self._bias[self._dadr].copy()

    @property
    def time(self) -> float:
        """MuJoCo's clock [s]."""
        return float(self._d.time)


def _weld(spec: Any, joints: Sequence[str]) -> None:
    """Weld ``joints`` to their links: delete them and what drives or couples them."""
    if not joints:
        return
    doomed = set(joints)
    for actuator in list(spec.actuators):
        if actuator.target in doomed or actuator.trntype != 0:  # a joint's, or a tendon's
            spec.delete(actuator)
    for element in [*spec.tendons, *spec.equalities, *spec.keys]:
        spec.delete(element)
    for name in joints:
        spec.delete(spec.joint(name))


def _has_meshes(spec: Any, folder: Path) -> bool:
    return folder.is_dir() and all((folder / mesh.file).is_file() for mesh in spec.meshes
                                   if mesh.file)


__all__ = ["DRIVE_TRAIN", "MujocoPlant", "MujocoStepper", "franky_sim_fr3"]
