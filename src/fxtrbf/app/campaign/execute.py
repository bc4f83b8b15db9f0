"""Where a campaign's chunks run: this process, a local process pool, or a Dask cluster.

All three are driven the same way (``concurrent.futures``): the driver submits chunks, takes
results as they complete and hands each to a callback that commits it. A local pool whose
worker dies (SIGKILL, out of memory) is restarted and the chunks not yet delivered are sent
again, at most :data:`MAX_RESTARTS` times; a Dask cluster reschedules the work of a lost worker
itself. Chunks delivered twice are harmless: the database ignores rows it already has.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import Executor, Future, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

from ...errors import FxtrbfError, InvalidParameter
from .evaluate import Chunk, run_chunk

#: Restarts of a local pool after a worker died, before the campaign stops (resumable).
MAX_RESTARTS = 3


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


def local_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of ``workers`` spawned processes (spawned: no state copied from the driver)."""
    return ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))


def run_chunks(
    chunks: Sequence[Chunk],
    on_rows: Callable[[list[dict]], None],
    *,
    workers: int = 1,
    executor: Executor | None = None,
) -> None:
    """Run ``chunks`` and call ``on_rows`` with each chunk's rows as it completes (in the driver).

    Args:
        chunks: The work.
        on_rows: Called with the rows of one chunk; commits them.
        workers: Local processes (1: this process, no pool) when ``executor`` is None.
        executor: Any ``concurrent.futures`` executor (a Dask client's, say); not shut down here.

    Raises:
        CampaignInterrupted: Ctrl-C, or a pool whose workers kept dying; stored rows are kept.
    """
    try:
        if executor is None and workers == 1:
            for chunk in chunks:
                on_rows(run_chunk(chunk))
        else:
            _run_pooled(chunks, on_rows, workers, executor)
    except KeyboardInterrupt:
        raise CampaignInterrupted("interrupted: the runs stored so far are kept; run the same "
                                  "command with --resume to go on") from None


def _run_pooled(chunks: Sequence[Chunk], on_rows: Callable[[list[dict]], None], workers: int,
                executor: Executor | None) -> None:
    pending = dict(enumerate(chunks))
    restarts = 0
    while pending:
        own = executor is None
        pool: Executor = local_pool(workers) if executor is None else executor
        try:
            _drain(pool, pending, on_rows)
        except BrokenProcessPool as error:
            restarts += 1
            if not own or restarts > MAX_RESTARTS:
                raise CampaignInterrupted(f"worker processes died {restarts} times ({error}); the "
                                          "runs stored so far are kept: --resume goes on") from error
            print(f"a worker died; restarting the pool ({restarts}/{MAX_RESTARTS})", file=sys.stderr)
        finally:
            if own:
                pool.shutdown(wait=False, cancel_futures=True)  # type: ignore[union-attr]


def _drain(pool: Executor, pending: dict[int, Chunk], on_rows: Callable[[list[dict]], None]) -> None:
    """Submit the ``pending`` chunks, commit results as they come and remove each delivered one.

    A broken pool propagates, leaving the undelivered chunks in ``pending``.
    """
    futures: dict[Future, int] = {pool.submit(run_chunk, chunk): key for key, chunk in pending.items()}
    try:
        for future in as_completed(futures):
            try:
                rows = future.result()
            except BrokenProcessPool:
                raise
            except Exception as error:  # a cluster's lost task (KilledWorker), a worker's crash
                raise CampaignInterrupted(
                    f"a chunk of work failed on its worker ({type(error).__name__}: {error}); the "
                    "runs stored so far are kept: run the same command with --resume") from error
            on_rows(rows)
            del pending[futures[future]]
    finally:
        for future in futures:
            future.cancel()


class Progress:
    """A one-line progress bar with rate and ETA on stderr (redrawn on a terminal, else every 10 %)."""

    def __init__(self, total: int, enabled: bool, what: str = "runs", title: str = "campaign") -> None:
        self.total, self.enabled, self.what, self.title = total, enabled and total > 0, what, title
        self.done = 0
        self.started = time.perf_counter()
        self._last_decile = -1
        self._tty = sys.stderr.isatty()

    def advance(self, count: int) -> None:
        """Count ``count`` more done and redraw."""
        self.done += count
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.started
        rate = self.done / elapsed if elapsed > 0 else 0.0
        eta = (self.total - self.done) / rate if rate > 0 else float("inf")
        line = (f"{self.title}: {self.done}/{self.total} {self.what} ({100 * self.done / self.total:.0f} %),"
                f" {rate * 60:.0f}/min, ETA {eta:.0f} s")
        decile = 10 * self.done // self.total
        if self._tty:
            print("\r" + line, end="\n" if self.done >= self.total else "", file=sys.stderr, flush=True)
        elif decile != self._last_decile:
            print(line, file=sys.stderr, flush=True)
        self._last_decile = decile
