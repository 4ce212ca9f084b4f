"""Starting designs for a multistart solve, and running local solves on them.

Moment objectives are not convex: the spring design's local solves from
other starts stop at 70.9, 180, 504 and 580 N m against 41.8 N m. With
``[design] multistart = N`` the solve (:func:`designer.design.solve.solve`)
also starts from N designs drawn in the bounds by a seeded Latin
hypercube (scipy.stats.qmc), solves every start (in this process, or
each as one task on Dask workers), and keeps the best verified and
certified optimum.
"""

from __future__ import annotations

import logging
import threading

import numpy as np

_ONE_AT_A_TIME = threading.Lock()
"""Held by a start while it is solved in a Dask worker process: a worker
started with several threads solves its starts one after another (a solve
shares its process's caches of compiled models and functions, and is not
made or tested to run beside another)."""


def latin_hypercube_starts(spec, n: int, seed: int) -> list[dict]:
    """``n`` designs (variable name -> value) in the bounds of ``spec``
    (the ``[design]`` section), a Latin hypercube seeded by ``seed``: the
    same designs for the same seed, whatever runs them."""
    if n <= 0:
        return []
    from scipy.stats import qmc  # 0.5 s to import: only when a multistart asks for it

    lower = np.array([v.lower for v in spec.variables])
    upper = np.array([v.upper for v in spec.variables])
    unit = qmc.LatinHypercube(d=len(lower), seed=seed).random(n)
    points = qmc.scale(unit, lower, upper)
    return [{v.name: float(x) for v, x in zip(spec.variables, row)} for row in points]


def run_starts(function, problem, starts: list[dict], workers: int = 1,
               scheduler: str | None = None) -> list:
    """``function(problem, start)`` for every start, in the starts' order.

    Parameters
    ----------
    function : callable
        A module-level function (Dask pickles it by reference).
    workers : int
        1: every start in this process, one after another; more: each
        start one task on a local Dask cluster of this many (at most one a
        start) single-threaded worker processes, started for the call.
    scheduler : str, optional
        Each start one task on the running Dask cluster of this scheduler
        (then ``workers`` is not used).

    Returns
    -------
    list
        The results in the order of ``starts``, whichever finished first:
        the same on any engine.
    """
    if not starts:
        return []
    if scheduler is None and (workers <= 1 or len(starts) <= 1):
        return [function(problem, start) for start in starts]
    return _on_dask(function, problem, starts, min(workers, len(starts)), scheduler)


def _on_dask(function, problem, starts: list[dict], workers: int, scheduler: str | None) -> list:
    """Each start one Dask task, the results gathered in the starts' order.
    (The studies' engine, :mod:`designer.studies.engine`, is a layer above
    this one: its cluster is set up alike, single-threaded workers.)"""
    from distributed import Client, LocalCluster  # Dask: only when asked for

    cluster = None
    try:
        if scheduler is None:
            # ":0", a free port for the dashboard: 8787 may be another cluster's
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=":0", silence_logs=logging.ERROR)
        with Client(cluster if cluster is not None else scheduler) as client:
            # one copy of the problem per worker (in a list: one future for it)
            shared = client.scatter([problem], broadcast=True)[0]
            futures = [client.submit(_solve_alone, function, shared, start, pure=False)
                       for start in starts]
            return client.gather(futures)
    finally:
        if cluster is not None:
            cluster.close()


def _solve_alone(function, problem, start: dict):
    """``function(problem, start)``, one start at a time in this process (:data:`_ONE_AT_A_TIME`)."""
    with _ONE_AT_A_TIME:
        return function(problem, start)


def best_start(outcomes: list[dict]) -> int | None:
    """Index of the best verified and certified outcome (least objective,
    the earlier start on a tie), else of the best verified one, else None."""
    for need in (("verified", "certified"), ("verified",)):
        ok = [i for i, o in enumerate(outcomes) if all(o[k] for k in need)
              and o["objective"] is not None]
        if ok:
            return min(ok, key=lambda i: (outcomes[i]["objective"], i))
    return None


__all__ = ["latin_hypercube_starts", "run_starts", "best_start"]
