"""Every compiled kernel of fxtrbf, compiled (or loaded from numba's cache) at once.

The kernels live beside their equations (:mod:`fxtrbf.control`, :mod:`fxtrbf.robot.rigid_body`,
:mod:`fxtrbf.sim`); this module, at the top of the simulation layer, is the one place that knows
them all. Call :func:`warm_up` once before forking worker processes, so that each worker does not
compile on its own.
"""

from __future__ import annotations

from ..control import (
    ComputedTorque,
    FixedTimeSMCRBF,
    ctc,
    saturation,
    sliding_mode,
)
from ..jit import ENABLED
from ..robot import rigid_body
from ..robot.model import RobotModel
from . import integrator, sensing, velocity
from .reference import default_sinusoid
from .simulator import simulate


def warm_up() -> None:
    """Compile (or load from the cache) every kernel a run calls, on tiny inputs.

    A run: a simulation in either loop, and so a campaign's or a study's. A kernel inlined into
    them that a user may also call on its own from Python (``RBFNetwork.features``,
    ``ReachingLaw.evaluate``, ...) compiles at that first call instead.

    Without the compiler (``FXTRBF_DISABLE_JIT=1``) it only checks that the kernels run.
    """
    sliding_mode.warm_up()
    ctc.warm_up()
    saturation.warm_up()
    integrator.warm_up()
    velocity.warm_up()
    sensing.warm_up()
    rigid_body.warm_up()
    if ENABLED:
        closed_loop_warm_up()


def closed_loop_warm_up() -> None:
    """Compile (or load) :func:`fxtrbf.sim.closed_loop.run_ticks`: a 10-tick run of each kernel code."""
    robot = RobotModel.paper_arm()
    for controller in (FixedTimeSMCRBF(robot), ComputedTorque(robot)):  # every sliding mode, CTC
        simulate(robot, controller, default_sinusoid(robot), duration=0.01, loop="compiled",
                 record_end_effector=False)


def dask_setup(worker=None) -> None:
    """``dask worker ADDRESS --preload fxtrbf.sim.kernels``: compile or load every kernel at start.

    Dask calls this when it preloads the module into a worker, so that the worker's first chunk
    of a campaign does not wait for the compiler.
    """
    warm_up()


def main(argv: list[str] | None = None) -> None:
    """``python -m fxtrbf.sim.kernels [--lock FILE]``: compile every kernel (the background compile)."""
    import argparse
    import os
    from pathlib import Path

    parser = argparse.ArgumentParser(prog="python -m fxtrbf.sim.kernels")
    parser.add_argument("--lock", help="a lock file to remove when done")
    args = parser.parse_args(argv)
    try:
        os.nice(10)  # beside the user's own work
    except OSError:
        pass
    try:
        warm_up()
    finally:
        if args.lock:
            Path(args.lock).unlink(missing_ok=True)


if __name__ == "__main__":
    main()
