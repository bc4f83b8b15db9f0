"""How a campaign's chunks run, on the executors of :mod:`fxtrbf.app.executors`.

This process, a local process pool or a Dask cluster are driven the same way
(``concurrent.futures``): the driver submits chunks, takes results as they complete and hands
each to a callback that commits it. A local pool whose worker dies (SIGKILL, out of memory) is
restarted and the chunks not yet delivered are sent again, at most :data:`MAX_RESTARTS` times;
a Dask cluster reschedules the work of a lost worker itself. Chunks delivered twice are
harmless: the database ignores rows it already has.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Sequence
from concurrent.futures import Executor, Future, as_completed
from concurrent.futures.process import BrokenProcessPool

from ..executors import CampaignInterrupted, local_pool
from .evaluate import Chunk, run_chunk

#: Restarts of a local pool after a worker died, before the campaign stops (resumable).
MAX_RESTARTS = 3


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
            # its workers are dead or ending: wait for its threads, so that the next pool forks
            # from a driver with none of them running
            pool.shutdown(wait=True, cancel_futures=True)  # type: ignore[union-attr]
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
