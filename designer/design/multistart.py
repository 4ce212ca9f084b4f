"""Starting designs for a multistart solve, and running local solves on them.

Moment objectives are not convex: the spring design's local solves from
other starts stop at 70.9, 180, 504 and 580 N m against 41.8 N m. With
``[design] multistart = N`` the solve (:func:`designer.design.solve.solve`)
also starts from N designs drawn in the bounds by a seeded Latin
hypercube (scipy.stats.qmc), solves every start (in ``workers``
processes), and keeps the best verified and certified optimum.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import ProcessPoolExecutor

import numpy as np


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


def run_starts(function, problem, starts: list[dict], workers: int = 1) -> list:
    """``function(problem, start)`` for every start, in order: in this
    process (``workers = 1``) or in that many new ones ("spawn": no CasADi
    state is shared)."""
    if workers <= 1 or len(starts) <= 1:
        return [function(problem, start) for start in starts]
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        return list(pool.map(function, [problem] * len(starts), starts))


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
