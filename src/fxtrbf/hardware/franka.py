"""A Franka FR3 through libfranka's own network protocol, with ``franky-control`` as the client.

:class:`FrankaRobot` is a :class:`~fxtrbf.hardware.interface.RobotInterface`: ``run(tick)``
starts a ``franky.SimpleTorqueMotion`` whose callback (franky calls it every millisecond, on
its own thread) hands the measured state to the tick and sets the torque it returns; the
motion ends with franky's ``TorqueStopMotion`` once the tick has finished its controlled stop.
The same code drives a real FR3 and ``franky-sim``, the drop-in MuJoCo FR3 that speaks the same
protocol (``franky-sim --simulator mujoco --hostname 127.0.0.1``).

What the robot does and fxtrbf must match (checked against franky-sim, docs/hardware.md):

* **The robot adds gravity** to every command (its own model, with the configured hand):
  ``adds_gravity = True``; the drive loop sends ``tau - G(q)``.
* A torque step above **1000 N m/s** is refused by a real Franka: the safety layer's
  ``torque_rate``. The callback must set a torque at least every 50 ms or franky ends the
  motion (``TorqueSignalTimeoutException``): a lost motion, recorded as such.
* franky swallows exceptions raised in the callback (it prints ``Error in callback``): the
  tick never raises, and this callback catches anything around it too.
* The nominal model is the robot's own URDF (``Robot.model_urdf``), its gripper joints locked
  (the gripper rule of :func:`fxtrbf.robot.loading.gripper_joints`), the hand as a known load
  on the flange, and the drive train (:data:`FR3_DRIVE_TRAIN`) the URDF leaves out.
"""

from __future__ import annotations

import importlib
import socket
import threading
import time
from typing import Any

import numpy as np

from ..errors import InvalidParameter, MissingExtra, RobotConnectionLost, RobotUnreachable
from ..robot.model import RobotModel
from ..robot.perturb import add_payload
from ..validation import finite_real
from .interface import Command, RobotInterface, RobotLimits, RobotState, Tick

#: The port of libfranka's command connection.
FRANKA_PORT = 1337
#: Largest change of the commanded torque a Franka accepts [N m/s].
FRANKA_TORQUE_RATE = 1000.0
#: The flange frame of the FR3 URDF (``Robot.model_urdf``).
FR3_FLANGE = "link8"
#: The Franka Hand as a load on the flange: mass [kg] and centre of mass in the flange frame [m]
#: (what franky-sim's gravity model and a Franka's default end-effector configuration use).
FRANKA_HAND = (0.73, (-0.01, 0.0, 0.03))
#: The FR3's drive train as MuJoCo Menagerie models it (franky-sim's ``fr3.xml``): reflected
#: rotor inertia (armature) [kg m^2] and viscous damping [N m s/rad] per joint. URDFs leave both
#: out; the armature is 10-70x a wrist link's own inertia, so a nominal model without it gives
#: the controller a 70x too small inertia on joint 7 (docs/hardware.md measures what it costs).
FR3_DRIVE_TRAIN = {
    "armature": (0.195, 0.195, 0.195, 0.195, 0.074, 0.074, 0.074),
    "damping": (0.21,) * 7,
}


def _franky() -> Any:
    try:
        return importlib.import_module("franky")
    except ImportError as error:
        raise MissingExtra("driving a Franka needs franky-control: pip install 'fxtrbf[franka]'"
                           ) from error


def fr3_model(urdf: str, *, hand: bool = True, payload: float = 0.0,
              drive_train: dict[str, tuple[float, ...]] | None = None) -> RobotModel:
    """The nominal model of an FR3 from its URDF text.

    Args:
        urdf: The robot's URDF (``franky.Robot.model_urdf``; a URDF with the hand and fingers
            loads too: the fingers are locked).
        hand: Add the Franka Hand (:data:`FRANKA_HAND`) as a load on the flange (unless the
            URDF has its hand already, as franky-sim's full ``fr3.urdf`` does).
        payload: A further known load at the flange [kg] (an unknown one is the controller's).
        drive_train: Armature and damping per joint (default :data:`FR3_DRIVE_TRAIN`; ``{}``
            for the URDF alone).
    """
    if not (finite_real(payload) and payload >= 0):
        raise InvalidParameter(f"payload must be a mass >= 0 [kg], got {payload!r}")
    probe = RobotModel.from_urdf_string(urdf, name="fr3")
    frames = probe.frame_names
    flange = next((f for f in frames if f.endswith(FR3_FLANGE)), probe.ee_frame)
    modelled_hand = any("hand" in f for f in frames)  # the full fr3.urdf carries its hand
    tool = next((f for f in frames if f.endswith("hand_tcp")), flange)
    model = RobotModel.from_urdf_string(urdf, name="fr3", ee_frame=tool)
    if hand and not modelled_hand:
        mass, com = FRANKA_HAND
        model = add_payload(model, flange, mass, com)
    if payload:
        model = add_payload(model, flange, float(payload))
    train = FR3_DRIVE_TRAIN if drive_train is None else drive_train
    if train:
        model = model.with_drive_train(armature=train.get("armature"),
                                       friction=train.get("damping"))
    return model.modified(lambda pinocchio_model: None, name="fr3")


class FrankaRobot(RobotInterface):
    """A Franka FR3 (or franky-sim) at ``host``, torque-controlled at 1 kHz.

    Args:
        host: The robot's address (``127.0.0.1`` for franky-sim on this machine).
        connect_timeout: Seconds to wait for the robot to answer before giving up.
        cutoff_frequency: libfranka's low-pass filter on the command [Hz] (franky's default is
            100 Hz, which lags a 1 kHz loop; 1000 Hz is libfranka's maximum, i.e. off).
        hand: The nominal model carries the Franka Hand (:func:`fr3_model`).
        payload: A further known load at the flange [kg] (:func:`fr3_model`).
        drive_train: Armature and damping per joint (:func:`fr3_model`).

    Raises:
        RobotUnreachable: Nothing answers at ``host`` within ``connect_timeout`` seconds.
        MissingExtra: franky-control is not installed.
    """

    def __init__(self, host: str = "127.0.0.1", *, connect_timeout: float = 10.0,
                 cutoff_frequency: float = 1000.0, hand: bool = True, payload: float = 0.0,
                 drive_train: dict[str, tuple[float, ...]] | None = None) -> None:
        if not isinstance(host, str) or not host or any(c.isspace() for c in host):
            raise InvalidParameter(f"host must be the robot's address (e.g. 127.0.0.1), got {host!r}")
        if not (finite_real(connect_timeout) and 0 < connect_timeout <= 600):
            raise InvalidParameter(f"connect_timeout must be seconds in (0, 600], got "
                                   f"{connect_timeout!r}")
        if not (finite_real(cutoff_frequency) and 1 <= cutoff_frequency <= 1000):
            raise InvalidParameter(f"cutoff_frequency must be in [1, 1000] Hz, got "
                                   f"{cutoff_frequency!r}")
        franky = _franky()
        self.host, self.cutoff_frequency = host, float(cutoff_frequency)
        self._franky = franky
        self._robot = _connect(franky, host, float(connect_timeout))
        try:
            urdf = self._robot.model_urdf
        except Exception as error:  # noqa: BLE001 - franky's own exceptions: say what failed
            raise RobotUnreachable(f"the robot at {host} did not send its model: {error}") from error
        #: The robot's own URDF text (``Robot.model_urdf``).
        self.urdf = urdf
        self.model = fr3_model(urdf, hand=hand, payload=payload, drive_train=drive_train)
        self.joint_names = tuple(self.model.joint_names)
        self.period = 1e-3
        self.adds_gravity = True
        self.name = f"franka at {host}"
        self.limits = RobotLimits.of_model(self.model, torque_rate=FRANKA_TORQUE_RATE)
        if len(self.joint_names) != 7:
            raise RobotUnreachable(f"the robot at {host} sent a model of {len(self.joint_names)} "
                                   "joints; an FR3 has 7")

    def current_state(self) -> RobotState:
        """The robot's state now (outside a motion)."""
        try:
            state = self._robot.state
        except Exception as error:  # noqa: BLE001 - franky's NetworkException and the like
            raise RobotConnectionLost(f"the robot at {self.host} does not answer: {error}") from error
        return RobotState(state.time.to_sec(), np.array(state.q, dtype=float),
                          np.array(state.dq, dtype=float))

    def run(self, tick: Tick) -> None:
        """One torque motion: ``tick`` every millisecond until it finishes, then franky's stop."""
        franky, robot = self._franky, self._robot
        motion = franky.SimpleTorqueMotion()
        callback = _Callback(franky, robot, motion, tick)
        motion.register_callback(callback)
        try:
            try:
                robot.move(motion, asynchronous=True, cutoff_frequency=self.cutoff_frequency)
            except Exception as error:  # noqa: BLE001 - franky refuses the motion (robot in error)
                raise RobotConnectionLost(f"the robot at {self.host} refused the motion: {error}"
                                          ) from error
            while True:
                try:
                    if robot.join_motion(timeout=0.05):  # short waits: Ctrl-C is seen between
                        return
                except KeyboardInterrupt:
                    tick.request_stop()
                except Exception as error:  # noqa: BLE001 - NetworkException, watchdog, preempted
                    raise RobotConnectionLost(f"the motion on the robot at {self.host} ended: "
                                              f"{type(error).__name__}: {error}") from error
        finally:
            # franky keeps the motion, and so the callback, until the next one: the callback must
            # not keep the robot alive (a cycle through C++ that Python cannot collect would hold
            # the connection open, and the next client would wait for it forever)
            callback.release()

    def close(self) -> None:
        """Drop the connection (franky closes it when its Robot object goes)."""
        self._robot = None


class _Callback:
    """franky's per-tick callback (on franky's thread): the tick's torque, and the finish."""

    def __init__(self, franky: Any, robot: Any, motion: Any, tick: Tick) -> None:
        self.franky, self.robot, self.motion = franky, robot, motion
        self.tick: Tick | None = tick
        self.ending = threading.Event()
        self.hold = np.zeros(7)

    def __call__(self, state, dt, rel_time, abs_time, signal) -> None:
        if self.ending.is_set() or self.tick is None:
            return
        try:
            command: Command = self.tick(RobotState(state.time.to_sec(), state.q, state.dq))
            self.motion.set_torque(command.torque)
            self.hold[:] = command.torque
            if command.finished:
                self.finish()
        except BaseException:  # noqa: BLE001 - the tick never raises; this is the last guard
            try:
                self.motion.set_torque(self.hold)
                self.finish()
            except BaseException:  # noqa: BLE001, S110 - franky's watchdog ends the motion
                pass

    def finish(self) -> None:
        """Hand over to franky's ``TorqueStopMotion`` (at once: the tick held the arm already)."""
        self.ending.set()
        self.robot.move(self.franky.TorqueStopMotion(ramp_duration=0.0, max_duration=0.001),
                        asynchronous=True)

    def release(self) -> None:
        """Drop every reference (the robot, the motion, the tick)."""
        self.ending.set()
        self.franky = self.robot = self.motion = self.tick = None


def _connect(franky: Any, host: str, timeout: float) -> Any:
    """A ``franky.Robot`` at ``host``, or :class:`RobotUnreachable` within ``timeout`` seconds.

    libfranka has no connect timeout (a silent host hangs it for minutes), so the port is tried
    first and the connection is made on a helper thread that is given up after ``timeout``.
    """
    try:
        with socket.create_connection((host, FRANKA_PORT), timeout=min(timeout, 3.0)):
            pass
    except OSError as error:
        raise RobotUnreachable(f"no robot answers at {host}:{FRANKA_PORT} ({error}); check the "
                               "address, that the robot is on with FCI enabled, or start "
                               "franky-sim (franky-sim --simulator mujoco --hostname 127.0.0.1)"
                               ) from error
    box: dict[str, Any] = {}
    deadline = time.monotonic() + timeout

    def connect() -> None:
        # a robot (or franky-sim) that has just started opens its port before it answers:
        # libfranka then says "Connection timeout" after a second; try again until the deadline
        while True:
            try:
                box["robot"] = franky.Robot(host, realtime_config=franky.RealtimeConfig.Ignore)
                box.pop("error", None)
                return
            except BaseException as error:  # noqa: BLE001 - carried to the caller's thread
                box["error"] = error
                if time.monotonic() + 1.2 > deadline:
                    return
                time.sleep(0.2)

    thread = threading.Thread(target=connect, name="fxtrbf-franka-connect", daemon=True)
    thread.start()
    thread.join(max(0.0, deadline - time.monotonic()) + 0.1)
    if thread.is_alive():
        raise RobotUnreachable(f"the robot at {host} accepted a connection but did not answer "
                               f"within {timeout:g} s (another client connected? a robot in "
                               "another mode?)")
    if "error" in box:
        raise RobotUnreachable(f"cannot connect to the robot at {host}: {box['error']}"
                               ) from box["error"]
    return box["robot"]


__all__ = ["FR3_DRIVE_TRAIN", "FRANKA_HAND", "FRANKA_TORQUE_RATE", "FrankaRobot", "fr3_model"]

