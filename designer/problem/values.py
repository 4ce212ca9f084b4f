"""The parameter values a study sets, listed so that each passes the same
validation as the file (:func:`designer.problem.load.with_values`).

A run never changes the problem's numbers without checking them: a
``[scenarios]`` row, the corners of an ``[[envelope.axes]]`` range, the
support of a ``[dispersions]`` distribution and the API's ``values=`` are
each a set of key path -> value that must give a valid problem, so that
``"core.mass" = [-20000]`` is refused before any work instead of being
simulated.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator

import numpy as np
from scipy import special

from designer.problem import dispersions, scenarios
from designer.problem.paths import numeric_leaves, problem_data

ValueSet = tuple[str, dict[str, float]]
"""(where the values come from, for messages; key path -> value)."""


def scenario_sets(problem) -> Iterator[ValueSet]:
    """Every ``[scenarios]`` row (each a whole scenario: rules span keys)."""
    if problem.scenarios is None:
        return
    for k, row in enumerate(scenarios.expand(problem)):
        yield f"scenarios (scenario {k + 1}: {_full_label(row)})", row


def axis_sets(problem) -> Iterator[ValueSet]:
    """The four corners of the ``[envelope]`` grid in every scenario.

    The checks of the file are linear or monotone in each parameter
    (positivity, inertia triangle, ring spacing, spring geometry), so a
    rectangle whose corners pass passes inside.
    """
    env = problem.envelope
    if env is None:
        return
    leaves = numeric_leaves(problem_data(problem))
    ends = []
    for i, ax in enumerate(env.axes):
        ends.append([(i, side, v, {ax.path: v, **{p: v + leaves[p] - leaves[ax.path]
                                                  for p in ax.linked}})
                     for side, v in (("low", ax.range[0]), ("high", ax.range[1]))])
    rows = scenarios.expand(problem) if problem.scenarios is not None else [{}]
    for (ia, sa, va, a), (ib, sb, vb, b) in itertools.product(*ends):
        for k, row in enumerate(rows):
            where = (f"envelope.axes[{ia}].range ({sa} end {va:g}) with "
                     f"envelope.axes[{ib}].range ({sb} end {vb:g})")
            if row:
                where += f" in scenario {k + 1} ({_full_label(row)})"
            yield where, {**row, **a, **b}


def _full_label(row: dict[str, float]) -> str:
    """A scenario's values with their whole key paths (for messages)."""
    return ", ".join(f'"{k}" = {v:g}' for k, v in row.items())


Z_MAX = -float(special.ndtri(2.0 ** -54))
"""Largest |normal score| the generator draws (8.29): its uniforms lie on
the 53-bit grid offset by half a step, never 0 or 1
(:func:`designer.problem.dispersions.uniform_stream`)."""


def support(spec: dispersions.Dispersions) -> list[tuple[float, float]]:
    """The smallest and largest value each quantity can take [its unit].

    Uniform and truncated normal: ``[low, high]``. Normal: ``mean ± s σ``
    with ``s`` the largest score a correlated draw reaches, ``Z_MAX`` times
    the 1-norm of the quantity's row of the Cholesky factor.
    """
    L = np.linalg.cholesky(spec.correlation)
    out = []
    for k, q in enumerate(spec.quantities):
        if q.distribution == "normal":
            s = Z_MAX * float(np.sum(np.abs(L[k])))
            out.append((q.mean - s * q.sigma, q.mean + s * q.sigma))
        else:
            out.append((q.low, q.high))
    return out


def dispersion_sets(problem, spec: dispersions.Dispersions | None) -> Iterator[ValueSet]:
    """Each quantity at either end of its support (the others nominal),
    and every quantity at its low or at its high end together."""
    if spec is None:
        return
    bounds = support(spec)
    for q, (lo, hi) in zip(spec.quantities, bounds):
        for side, v in (("lowest", lo), ("highest", hi)):
            yield (f'dispersions."{q.source}" (its {side} possible sample of {q.path}, {v:g})',
                   {q.path: v})
    for side, k in (("lowest", 0), ("highest", 1)):
        yield (f"dispersions (every quantity at its {side} possible sample)",
               {q.path: b[k] for q, b in zip(spec.quantities, bounds)})


def design_sets(problem) -> Iterator[ValueSet]:
    """Each design variable at its lower and at its upper bound (the
    others at their start): the optimiser may go anywhere in between."""
    if problem.design is None:
        return
    for i, v in enumerate(problem.design.variables):
        for side, bound in (("lower", v.lower), ("upper", v.upper)):
            yield (f"design.variables[{i}].{side} ({bound:g})", {path: bound for path in v.paths})


def is_number(value) -> bool:
    """A finite real number (not a boolean, not a string)."""
    return (not isinstance(value, bool) and isinstance(value, (int, float, np.floating, np.integer))
            and math.isfinite(float(value)))


__all__ = ["Z_MAX", "axis_sets", "design_sets", "dispersion_sets", "is_number", "scenario_sets", "support"]
