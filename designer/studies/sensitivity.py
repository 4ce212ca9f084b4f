"""Which tolerance matters: Sobol indices of the least clearance and of the
contact indicator to every dispersed quantity (``designer montecarlo
--sobol N``; docs/montecarlo.md).

The indices are Saltelli's estimators (first order S1 and total ST, with
bootstrap 95 % intervals) from SALib, the kept library of global
sensitivity analysis, on a Sobol' sequence of N (Q + 2) points of the
dispersions' independent scores (Q quantities). Each point is one
separation evaluated by the batch evaluator, in blocks. The inputs are the
independent scores before the correlation of ``[dispersions.correlation]``
(Sobol indices need independent inputs): correlated quantities share theirs.
"""

from __future__ import annotations

import time

import numpy as np
from scipy import special

from designer.batch.evaluator import BatchEvaluator
from designer.problem import dispersions
from designer.problem.schema import Problem
from designer.studies.montecarlo import STEP_SAMPLES, batch_criteria

BLOCK = 4096
"""Points per batch call."""


def sobol_indices(problem: Problem, base_samples: int = 1024, *, seed: int = 0) -> dict:
    """First-order and total Sobol indices of the least clearance [m] and of
    contact (least clearance below ``clearance.margin``).

    Parameters
    ----------
    problem : designer.problem.Problem
        With ``[dispersions]``.
    base_samples : int
        N of the Saltelli design (a power of 2; N (Q + 2) separations).
    seed : int
        Scrambling seed of the Sobol' sequence and of the bootstrap.

    Returns
    -------
    dict
        The ``sensitivity`` entry of ``montecarlo.json``.
    """
    from SALib.analyze import sobol as analyze  # only for this study
    from SALib.sample import sobol as sample

    start = time.perf_counter()
    spec = problem.dispersion_spec()
    names = spec.paths
    design = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}
    X = sample.sample(design, int(base_samples), calc_second_order=False, seed=seed)
    u = special.ndtri(np.clip(X, 1e-12, 1 - 1e-12)).T  # uniform -> independent normal scores
    criteria, _ = batch_criteria(problem)
    evaluator = BatchEvaluator(problem, criteria, threads=2)
    step = evaluator.choose_step(spec.draw(spec.seed, 0, STEP_SAMPLES))
    worst = np.concatenate([
        evaluator.evaluate(dispersions.values_at(spec, u[:, k:k + BLOCK]), step=step).worst
        for k in range(0, u.shape[1], BLOCK)])
    if not np.all(np.isfinite(worst)):
        raise ValueError("the batch evaluator gave a non-finite clearance")
    out = {"method": "Saltelli (SALib), first-order and total indices, bootstrap 95 % intervals",
           "base_samples": int(base_samples), "separations": int(len(worst)), "seed": int(seed),
           "inputs": "independent normal scores of the dispersed quantities (before correlation)"}
    contact = (worst < problem.clearance.margin).astype(float)
    for key, y in (("min_clearance", worst), ("contact", contact)):
        if np.ptp(y) == 0.0:
            out[key] = None  # constant output: no variance to share
            continue
        si = analyze.analyze(design, y, calc_second_order=False, conf_level=0.95, seed=seed)
        out[key] = {name: {"S1": float(si["S1"][k]), "S1_conf": float(si["S1_conf"][k]),
                           "ST": float(si["ST"][k]), "ST_conf": float(si["ST_conf"][k])}
                    for k, name in enumerate(names)}
    out["wall_time_s"] = time.perf_counter() - start
    return out
