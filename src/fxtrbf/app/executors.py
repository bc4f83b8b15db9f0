"""Where work runs, for campaigns and tuning alike: this process, a local pool, or a Dask cluster.

Both are ``concurrent.futures`` executors: :func:`local_pool` (processes forked once every
kernel is loaded, on Linux; spawned elsewhere) or :func:`cluster_executor` (the executor of a
Dask client on a running scheduler, ``dask scheduler`` + ``dask worker ADDRESS``). What to run
on them, and how results are committed, is the caller's (:mod:`fxtrbf.app.campaign.execute`,
:mod:`fxtrbf.app.tune.study`).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import sys
import time
import warnings
from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor

from ..errors import FxtrbfError, InvalidParameter


class CampaignInterrupted(FxtrbfError, RuntimeError):
    """A campaign stopped before every run was done; what was stored is kept (``--resume``)."""


@contextlib.contextmanager
def cluster_executor(scheduler: str) -> Iterator[Executor]:
    """A ``concurrent.futures`` executor on the Dask scheduler at ``scheduler`` (``tcp://HOST:PORT``)."""
    try:
        from distributed import Client
    except ImportError as error:
        raise InvalidParameter("--scheduler needs Dask distributed: pip install 'fxtrbf[cluster]'"
                               ) from error
    try:
        client = Client(scheduler, timeout="10s")
    except (OSError, TimeoutError, ValueError, TypeError) as error:
        raise InvalidParameter(f"cannot reach the Dask scheduler at {scheduler!r} ({error}); start "
                               "one with `dask scheduler` and give its tcp://HOST:PORT") from error
    try:
        _wait_for_workers(client, scheduler)
        yield client.get_executor(pure=False)
    finally:
        client.close()


def _wait_for_workers(client, scheduler: str, timeout: float = 30.0) -> None:
    """Wait until the cluster has a worker; a cluster without any would wait forever."""
    deadline = time.monotonic() + timeout
    while not client.scheduler_info().get("workers"):
        if time.monotonic() > deadline:
            raise InvalidParameter(f"the Dask scheduler at {scheduler} has no worker after "
                                   f"{timeout:g} s; start some with `dask worker {scheduler}`")
        time.sleep(0.5)


#: ``prctl`` option of Linux: the signal a process gets when its parent ends.
PR_SET_PDEATHSIG = 1


class FirstCompile(UserWarning):
    """A local pool compiles every kernel before its workers start: the first run of an install."""


def local_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` local processes that start with every kernel loaded.

    On Linux they are forked from this process once it has compiled or loaded every kernel
    (:func:`fxtrbf.sim.kernels.warm_up`, about 0.5 s with a warm cache): a worker then starts at
    once, where a spawned one paid its own imports and cache loads first (1.6-1.8 s for two,
    ``benchmarks/campaign_throughput.py``). A forked worker uses nothing it inherits from the
    driver (its database connections, its study); it drops its copies of the output folders'
    locks (:mod:`.output`) and leaves by ``os._exit``, without running the driver's finalizers.
    Fork is ``multiprocessing``'s default on Linux before Python 3.14, and ``fxtrbf reproduce``
    forked before campaigns and studies did. macOS and Windows spawn their workers instead (no
    safe fork), and a script that starts them there needs the ``if __name__ == "__main__":``
    guard.

    Warns:
        FirstCompile: The kernels are not in the cache yet (a fresh install): the pool compiles
            them first, under a minute.
    """
    if not sys.platform.startswith("linux"):
        return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
    from .. import jit
    from ..sim import closed_loop
    from ..sim.kernels import warm_up

    if not jit.cached(closed_loop.run_ticks):  # a fresh install: say why nothing moves yet
        warnings.warn("compiling the kernels once, for this and every later run (a fresh "
                      "install; under a minute)", FirstCompile, stacklevel=2)
    warm_up()
    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork"),
                               initializer=_end_with_the_driver, initargs=(os.getpid(),))


def _end_with_the_driver(driver: int) -> None:
    """In a forked worker: be sent SIGTERM when the driver ends, however it ends.

    A forked worker holds both ends of its task queue, so a driver killed outright (SIGKILL,
    the out-of-memory killer) would leave it waiting for work forever; Linux's
    ``PR_SET_PDEATHSIG`` ends it with the driver instead.
    """
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except (OSError, AttributeError):  # pragma: no cover - no prctl: the worker stays as before
        return
    if os.getppid() != driver:  # the driver ended before the call above
        os._exit(1)



__all__ = ["CampaignInterrupted", "FirstCompile", "cluster_executor", "local_pool"]
