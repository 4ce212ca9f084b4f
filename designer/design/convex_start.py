"""A better starting design from convex subproblems (cvxpy).

The collocation NLP starts from a forward simulation of its starting
design. When that design misses a margin or is far from the optimum,
IPOPT spends most of its iterations (and its robustness) getting back.
Before transcribing, :func:`convex_start` therefore improves the start by
a few steps of sequential convex programming on the forward simulator:

1. simulate every scenario at the current design and at one finite-
   difference step of each variable (forward differences, step 1e-3 of
   the variable's scale): the objective and, per scenario, the least
   clearance over the design's criteria minus the margin (exact criteria,
   the simulator's refined minima) and the conditions of
   ``[design.constraints]`` (end gap, end rates, core-moment cap, least
   permissible excursion), each as a number that is >= 0 when kept;
2. solve the convex quadratic program of the linearised problem in the
   scaled variables — linearised objective, linearised clearance
   constraints softened by penalised slacks (a start may be infeasible),
   the variable bounds, a trust region ``|d|_inf <= radius`` and a small
   proximal term — with cvxpy;
3. accept the step when it reduces the constraint violation (the sum of
   the shortfalls), or keeps the design feasible and lowers the objective;
   otherwise halve the radius.

It is a start, not the answer: the NLP then solves the full problem
(constraints at every collocation point, every scenario) from there. The report goes into ``design.json`` (``start``).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, field

import numpy as np

from designer.design.evaluate import Evaluator, violation

FD_STEP = 1e-3
"""Finite-difference step, in units of each variable's scale."""
PENALTY = 1e3
"""Weight of the slack of a violated clearance (per metre, relative to the
objective normalised by its starting magnitude)."""
PROXIMAL = 1e-3
FEASIBLE = 1e-6
"""m, a clearance within this of its margin counts as kept."""


@dataclass
class ConvexStart:
    """The improved start and how it was found.

    Attributes
    ----------
    values : dict
        Variable name -> starting value for the NLP.
    report : dict
        For ``design.json``: method, iterations, simulations, objective and
        worst margin violation before and after, wall time.
    """

    values: dict
    report: dict = field(default_factory=dict)

def convex_start(problem, scenarios: list[dict], start: dict, *, iterations: int = 6,
                 radius: float = 0.25) -> ConvexStart:
    """Improve ``start`` (variable name -> value) for ``problem.design``.

    Parameters
    ----------
    scenarios : list of dict
        Parameter values of each scenario (key path -> value).
    iterations : int
        Most convex subproblems solved.
    radius : float
        Initial trust region, in scaled variables.
    """
    import cvxpy as cp

    t_start = time.perf_counter()
    spec = problem.design
    variables = spec.variables
    names = [v.name for v in variables]
    scale = np.array([v.scale or max(abs(v.lower), abs(v.upper), abs(start[v.name]), 1e-9)
                      for v in variables])
    lower = np.array([v.lower for v in variables]) / scale
    upper = np.array([v.upper for v in variables]) / scale
    z = np.clip(np.array([start[n] for n in names]) / scale, lower, upper)
    evaluator = Evaluator(problem, scenarios)
    J, c = evaluator(dict(zip(names, z * scale)))
    J_ref = max(abs(J), 1e-9)
    first = (J, violation(c[evaluator.clearance_rows]), violation(c))
    accepted = 0
    k = 0
    for k in range(1, iterations + 1):
        g, A = _gradients(evaluator, names, z, scale, lower, upper, J, c)
        d = cp.Variable(len(z))
        s = cp.Variable(len(c), nonneg=True)
        objective = (g / J_ref) @ d + PENALTY * cp.sum(s) + PROXIMAL * cp.sum_squares(d)
        constraints = [c + A @ d + s >= 0, cp.norm(d, "inf") <= radius,
                       z + d >= lower, z + d <= upper]
        with warnings.catch_warnings():  # "inaccurate": the simulation below judges the step
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            cp.Problem(cp.Minimize(objective), constraints).solve()
        if d.value is None:
            break
        trial = np.clip(z + d.value, lower, upper)
        J_new, c_new = evaluator(dict(zip(names, trial * scale)))
        viol, viol_new = _total_violation(c), _total_violation(c_new)
        better = viol_new < viol - FEASIBLE or (viol_new <= FEASIBLE and J_new < J)
        if better:
            z, J, c = trial, J_new, c_new
            accepted += 1
        else:
            radius *= 0.5
        if radius < 1e-3:
            break
    values = dict(zip(names, (z * scale).tolist()))
    report = {
        "method": "sequential convex programming on the forward simulator: QP of the "
                  "finite-difference linearisation with a trust region (cvxpy)",
        "iterations": k, "accepted_steps": accepted, "simulations": evaluator.calls,
        "objective_start": first[0], "objective_end": J,
        "worst_margin_violation_start_m": first[1],
        "worst_margin_violation_end_m": violation(c[evaluator.clearance_rows]),
        # every condition, the margins in m and the others relative to their bound
        "worst_violation_start": first[2], "worst_violation_end": violation(c),
        "values": values, "wall_time_s": time.perf_counter() - t_start,
    }
    return ConvexStart(values, report)

def _total_violation(c: np.ndarray) -> float:
    """The sum of the shortfalls: the merit of a step, as the QP's L1
    penalty (the largest alone stalls when one condition is flat, e.g. a
    zero permissible excursion while the strap-on still touches the core)."""
    return float(np.sum(np.maximum(0.0, -c)))

def _gradients(evaluator, names, z, scale, lower, upper, J, c):
    """Forward (backward at an upper bound) differences of the objective
    and the clearance constraints in the scaled variables."""
    g = np.zeros(len(z))
    A = np.zeros((len(c), len(z)))
    for i in range(len(z)):
        step = FD_STEP if z[i] + FD_STEP <= upper[i] else -FD_STEP
        zi = z.copy()
        zi[i] += step
        Ji, ci = evaluator(dict(zip(names, zi * scale)))
        g[i] = (Ji - J) / step
        A[:, i] = (ci - c) / step
    return g, A

__all__ = ["ConvexStart", "convex_start"]
