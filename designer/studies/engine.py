"""Where a study's work runs: in this process on both cores, or on a Dask
cluster (a local one started here, or an existing one by its address).

A sweep (Monte Carlo samples, envelope cases) is a list of independent
blocks; :func:`run_blocks` hands them to an executor, collects each
finished block as it arrives (in any order), checkpoints the finished ones
atomically and drives a progress bar. Blocks are pure functions of (job,
block number), so where and in which order they run never changes a
result.

Dask (``dask.distributed``) is used because it is the standard Python
engine for this shape of work: one scheduler API from a laptop to a
cluster, futures completing in any order, pure-Python workers that need
nothing but this package installed.
"""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np

from designer.errors import ProblemError
from designer.studies.checkpoint import Checkpoint

CHECKPOINT_INTERVAL = 2.0
"""s, least time between two checkpoint writes (the last block is always written)."""
_ONE_AT_A_TIME = threading.Lock()
"""Held by a task while it runs in a worker process: the batch evaluator a
job keeps per process is not thread-safe (two envelope blocks at once on
a worker of two threads failed, sharing its case plans), so a worker
started with several threads runs its tasks one after another."""


@dataclass
class Engine:
    """How to run blocks.

    Attributes
    ----------
    kind : str
        ``"local"`` (this process), ``"dask-local"`` (a local cluster of
        ``workers`` single-threaded processes started for the run) or
        ``"dask"`` (the running cluster at ``scheduler``).
    workers : int or None
    scheduler : str or None
    threads : int
        Cores a local run spreads each block over.
    """

    kind: str = "local"
    workers: int | None = None
    scheduler: str | None = None
    threads: int = 2

    @classmethod
    def choose(cls, workers: int | None = None, scheduler: str | None = None,
               threads: int = 2) -> Engine:
        """The running cluster of ``scheduler``, else a local cluster of
        ``workers``, else this process on ``threads`` cores (both given:
        ProblemError)."""
        if scheduler is not None and workers is not None:
            raise ProblemError("workers", "give either workers (a local Dask cluster) or scheduler "
                                          "(a running one), not both")
        if scheduler is not None:
            return cls("dask", scheduler=scheduler, threads=1)
        if workers is not None:
            if workers < 1:
                raise ProblemError("workers", f"must be at least 1 (got {workers})")
            return cls("dask-local", workers=int(workers), threads=1)
        return cls("local", threads=max(1, int(threads)))

    def describe(self) -> dict:
        return {"kind": self.kind, "workers": self.workers, "scheduler": self.scheduler,
                "threads_per_worker": self.threads}

def run_blocks(engine: Engine, task: Callable, job: dict, blocks: int, store: Callable,
               checkpoint: Checkpoint | None, arrays: dict, done: np.ndarray,
               progress=None) -> None:
    """Run every block not yet ``done``.

    Parameters
    ----------
    task : callable
        ``task(job, block) -> dict of arrays``: a module-level function (Dask
        pickles it by reference).
    store : callable
        ``store(arrays, block, result)`` copies a finished block into ``arrays``.
    checkpoint : Checkpoint or None
        Saved with ``arrays`` and ``done`` (under ``__done__``) as blocks finish.
    arrays : dict of ndarray
        The run's result arrays, filled in place.
    done : ndarray of bool (blocks,)
        Finished blocks, updated in place.
    progress : callable, optional
        Called with the number of each block as it finishes.
    """
    todo = [b for b in range(blocks) if not done[b]]
    last = [time.perf_counter()]

    def finished(block, result):
        store(arrays, block, result)
        done[block] = True
        if checkpoint is not None and (time.perf_counter() - last[0] >= CHECKPOINT_INTERVAL
                                       or done.all()):
            checkpoint.save(int(done.sum()), {**arrays, "__done__": done})
            last[0] = time.perf_counter()
        if progress is not None:
            progress(block)

    try:
        if engine.kind == "local":
            for b in todo:
                finished(b, task(job, b))
        else:
            _run_dask(engine, task, job, todo, finished)
    finally:
        # whatever stopped the run, what finished is kept
        if checkpoint is not None and done.any() and not done.all():
            checkpoint.save(int(done.sum()), {**arrays, "__done__": done})

@contextmanager
def dask_client(engine: Engine) -> Iterator:
    """A ``distributed.Client`` of the engine: of a local cluster of
    ``engine.workers`` single-threaded processes started here (closed with
    the client), or of the running cluster at ``engine.scheduler``."""
    from distributed import Client, LocalCluster

    if engine.kind not in ("dask-local", "dask"):
        raise ValueError(f"not a Dask engine: {engine.kind!r}")
    cluster = None
    try:
        if engine.kind == "dask-local":
            # ":0", a free port: with None the scheduler's HTTP server still
            # takes 8787 and warns when another cluster holds it
            cluster = LocalCluster(n_workers=engine.workers, threads_per_worker=1, processes=True,
                                   dashboard_address=":0", silence_logs=logging.ERROR)
            client = Client(cluster)
        else:
            client = Client(engine.scheduler)
        try:
            yield client
        finally:
            client.close()
    finally:
        if cluster is not None:
            cluster.close()


def _run_dask(engine: Engine, task, job, todo, finished) -> None:

    from distributed import as_completed

    with dask_client(engine) as client:
        # one copy of the job per worker (a list: scatter would split a dict)
        job_future = client.scatter([job], broadcast=True)[0]
        futures = {client.submit(one_at_a_time, task, job_future, b, pure=False): b for b in todo}
        for future in as_completed(futures):
            finished(futures[future], future.result())

def one_at_a_time(task: Callable, shared, item):
    """``task(shared, item)``, one task at a time in this process
    (:data:`_ONE_AT_A_TIME`): the studies' blocks and the multistart's solves."""
    with _ONE_AT_A_TIME:
        return task(shared, item)

__all__ = ["Engine", "dask_client", "one_at_a_time", "run_blocks"]
