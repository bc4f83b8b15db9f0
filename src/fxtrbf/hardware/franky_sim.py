"""franky-sim as a process of its own: a MuJoCo FR3 that speaks libfranka's protocol, on loopback.

``franky-sim --simulator mujoco --hostname 127.0.0.1`` listens on port 1337 (TCP and UDP) like a
real Franka. Run in the same process as the client it would share the GIL with the 1 kHz
callback, so :class:`FrankySim` starts it as a separate process (its own session), waits until
it answers, and stops it by its PID (SIGTERM, then SIGKILL), waiting until the port is free::

    with FrankySim() as sim:                     # 127.0.0.1:1337
        robot = FrankaRobot(sim.host)
        result = drive(robot, controller, reference, duration=10.0)

The simulator keeps its physics between connections (the arm stays where a motion left it) and
paces itself with sleeps at about 0.85-0.9x real time here (docs/hardware.md).
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

from ..errors import InvalidParameter, MissingExtra, RobotUnreachable
from .franka import FRANKA_PORT


def port_open(host: str, port: int = FRANKA_PORT) -> bool:
    """Whether something accepts TCP connections at ``host:port``."""
    with socket.socket() as probe:
        probe.settimeout(0.2)
        return probe.connect_ex((host, port)) == 0


class FrankySim:
    """A franky-sim process on ``host`` (default 127.0.0.1: this machine only).

    Args:
        host: The address it listens on.
        log: File for its output (default: discarded).
        timeout: Seconds to wait for it to listen.

    Raises:
        MissingExtra: franky-sim is not installed.
        RobotUnreachable: The port is taken, or the simulator did not start.
    """

    def __init__(self, host: str = "127.0.0.1", *, log: str | Path | None = None,
                 timeout: float = 30.0) -> None:
        if not isinstance(host, str) or not host:
            raise InvalidParameter(f"host must be an address, got {host!r}")
        self.host, self.log, self.timeout = host, log, timeout
        self.process: subprocess.Popen | None = None

    def start(self) -> FrankySim:
        """Start the simulator and wait until it listens."""
        program = shutil.which("franky-sim") or str(Path(sys.executable).with_name("franky-sim"))
        if not Path(program).exists():
            raise MissingExtra("franky-sim is not installed: pip install 'fxtrbf[franka-sim]'")
        if port_open(self.host):
            raise RobotUnreachable(f"port {FRANKA_PORT} on {self.host} is taken (another "
                                   "franky-sim or a robot?); stop it first")
        output = open(self.log, "w") if self.log else subprocess.DEVNULL  # noqa: SIM115
        self.process = subprocess.Popen(
            [program, "--simulator", "mujoco", "--hostname", self.host],
            stdout=output, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
            start_new_session=True)
        deadline = time.monotonic() + self.timeout
        while not port_open(self.host):
            if self.process.poll() is not None:
                raise RobotUnreachable(f"franky-sim exited with status {self.process.returncode}"
                                       + (f" (see {self.log})" if self.log else ""))
            if time.monotonic() > deadline:
                self.stop()
                raise RobotUnreachable(f"franky-sim did not listen within {self.timeout:g} s")
            time.sleep(0.05)
        return self

    def stop(self) -> None:
        """Stop the simulator by its PID and wait until its port is free (idempotent)."""
        process = self.process
        if process is not None and process.poll() is None:
            os.kill(process.pid, signal.SIGTERM)
            try:
                process.wait(5)
            except subprocess.TimeoutExpired:
                os.kill(process.pid, signal.SIGKILL)
                process.wait(5)
        deadline = time.monotonic() + 5
        while port_open(self.host) and time.monotonic() < deadline:
            time.sleep(0.05)

    def kill(self) -> None:
        """Kill the simulator at once (SIGKILL): a robot that vanishes mid-motion."""
        if self.process is not None and self.process.poll() is None:
            os.kill(self.process.pid, signal.SIGKILL)

    def __enter__(self) -> FrankySim:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


__all__ = ["FrankySim", "port_open"]
