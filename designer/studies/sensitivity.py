"""Which tolerance matters: Sobol indices of the least clearance and of the
contact indicator to every dispersed quantity (``designer montecarlo
--sobol N``; docs/montecarlo.md).

The indices are Saltelli's estimators (first order S1 and total ST, with
bootstrap 95 % intervals) from SALib, the kept library of global
sensitivity analysis, on a Sobol' sequence of N (G + 2) points of the
dispersions' independent scores. Each point is one separation evaluated by
the batch evaluator, in blocks.

Sobol indices need independent inputs, and the dispersed quantities of a
``[dispersions.correlation]`` block are not. The quantities are therefore
split into *groups*: the connected blocks of the correlation (a quantity
correlated with no other is a group of its own), G of them. A group's
physical values are a one-to-one function of its independent scores (the
Cholesky factor of its block), so a group's index over its scores *is* the
index of its physical quantities: the part of the output's variance due to
that group, the same whatever the order of the quantities in the file. A
quantity of a correlated block has no index of its own (the variance its
correlated partners carry cannot be shared out without a convention); the
group is reported under its quantities' names joined by " + ".
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
from scipy import special

from designer.batch.completion import separation_worst
from designer.batch.evaluator import BatchEvaluator
from designer.errors import NonFiniteError
from designer.problem import dispersions
from designer.problem.schema import Problem
from designer.results.notices import caught
from designer.studies.montecarlo import STEP_SAMPLES, batch_criteria

BLOCK = 4096
"""Points per batch call."""

SALIB_MEANINGS = {
    "power of 2": "the Sobol' points are balanced only for N a power of 2, so the indices' error is "
                  "larger than their bootstrap intervals say; use a power of 2",
}
"""What SALib's warnings mean for the indices (:func:`designer.results.notices.caught`); any
other is reported with :data:`designer.results.notices.UNKNOWN`."""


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
    groups = correlation_groups(names, spec.correlation)
    design = {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names),
              "groups": groups}
    labels = list(dict.fromkeys(groups))  # SALib's order: first appearance
    with caught("SALib", SALIB_MEANINGS) as notes:  # reported once, in the document's warnings
        X = sample.sample(design, int(base_samples), calc_second_order=False, seed=seed)
    u = special.ndtri(np.clip(X, 1e-12, 1 - 1e-12)).T  # uniform -> independent normal scores
    criteria, _ = batch_criteria(problem)
    evaluator = BatchEvaluator(problem, criteria, threads=2, passage=True)
    step = evaluator.choose_step(spec.draw(spec.seed, 0, STEP_SAMPLES))
    worst = np.concatenate([separation_worst(evaluator, dispersions.values_at(spec, u[:, k:k + BLOCK]), step)
                            for k in range(0, u.shape[1], BLOCK)])
    bad = ~np.isfinite(worst)
    if bad.any():
        raise NonFiniteError("least clearance of the Sobol study", int(bad.sum()), len(worst),
                             f"point {int(np.flatnonzero(bad)[0])}")
    out: dict[str, Any] = {"method": "Saltelli (SALib), first-order and total indices, bootstrap 95 % intervals",
           "base_samples": int(base_samples), "separations": int(len(worst)), "seed": int(seed),
           "inputs": "groups of dispersed quantities: each block of correlated quantities is one "
                     "group (its index is that of its physical values), every other quantity its own",
           "groups": {label: [n for n, g in zip(names, groups) if g == label] for label in labels}}
    wide, over = [], []
    contact = (worst < problem.clearance.margin).astype(float)
    for key, y in (("min_clearance", worst), ("contact", contact)):
        if np.ptp(y) == 0.0:
            out[key] = None  # constant output: no variance to share
            continue
        with caught("SALib", SALIB_MEANINGS) as more:
            si = analyze.analyze(design, y, calc_second_order=False, conf_level=0.95, seed=seed)
        notes += [n for n in more if n not in notes]
        indices = {name: {"S1": float(si["S1"][k]), "S1_conf": float(si["S1_conf"][k]),
                          "ST": float(si["ST"][k]), "ST_conf": float(si["ST_conf"][k])}
                   for k, name in enumerate(labels)}
        out[key] = indices
        wide += [f"{key} {name}" for name, v in indices.items()
                 if max(v["S1_conf"], v["ST_conf"]) > max(abs(v["S1"]), abs(v["ST"]))]
        over += [f"{key} {name} ST = {v['ST']:.2f}" for name, v in indices.items()
                 if v["ST"] - v["ST_conf"] > 1.0]
    out["warnings"] = ([f"intervals wider than the indices ({', '.join(wide)}): N = {base_samples} "
                        "is too small to rank these inputs; use a larger --sobol N"] if wide else []) + \
        ([f"total indices above 1 beyond their intervals ({', '.join(over)}): an index is at most 1, so "
          "these are the estimator's error (a non-smooth output); use a larger --sobol N"] if over else []) + \
        notes
    out["wall_time_s"] = time.perf_counter() - start
    return out


def correlation_groups(names: list[str], correlation: np.ndarray) -> list[str]:
    """Each quantity's group label: the connected block of the correlation
    matrix it belongs to (nonzero off-diagonal coefficients link two
    quantities), named by its quantities joined by " + " in file order."""
    Q = len(names)
    root = list(range(Q))

    def find(i: int) -> int:
        while root[i] != i:
            i = root[i]
        return i

    for a in range(Q):
        for b in range(a + 1, Q):
            if correlation[a, b] != 0.0:
                root[find(b)] = find(a)
    members: dict[int, list[str]] = {}
    for i in range(Q):
        members.setdefault(find(i), []).append(names[i])
    return [" + ".join(members[find(i)]) for i in range(Q)]


def sensitivity_lines(sensitivity: dict, top: int = 3) -> list[str]:
    """The console's lines of a ``sensitivity`` entry: the leading total
    indices of contact and of the least clearance, with their intervals,
    and any warning."""
    out = []
    for key, what in (("contact", "contact"), ("min_clearance", "least clearance")):
        entry = sensitivity.get(key)
        if not entry:
            continue
        ranked = sorted(entry.items(), key=lambda kv: -kv[1]["ST"])[:top]
        cells = "; ".join(f"{name} {v['ST']:.2f} +/- {v['ST_conf']:.2f}" for name, v in ranked)
        out.append(f"  Sobol total indices of {what} (leading {len(ranked)}): {cells}")
    out += [f"  warning: {w}" for w in sensitivity.get("warnings", [])]
    return out
