"""A certificate of first-order optimality from the forward simulator.

The NLP's optimum is optimal for the transcription (collocation points,
smooth criteria, the event sequence of its phases). Whether it is optimal
for the real problem — the simulator with the exact criteria — is checked
here, at the verified optimum ``z`` (scaled variables):

1. central differences (step :data:`FD_STEP` of each variable's scale) of
   every objective piece (:class:`designer.design.evaluate.Evaluator`: one
   per scenario, the peak moment one per mode) and every condition;
2. the best descent direction inside the bounds, by the convex QP (cvxpy)
   ``min t + PROXIMAL |d|^2`` subject to ``(J_k + g_k d) / |J| <= t`` for
   every piece within :data:`NEAR` of the objective, ``c_i + A_i d >= 0``
   for every condition within :data:`ACTIVE` of its bound, the bounds and
   ``|d|_inf <= r``, for trust radii :data:`RADII`;
3. steps ``α d`` (α = 1, 1/2, 1/4) along each direction, simulated: a step
   counts only when every condition is kept exactly (>= 0) and the
   objective falls;
4. a compass poll: ``z ± r e_i`` for the smallest radius, simulated (a
   direction the differences cannot see, e.g. across a kink of a piece);
5. a bounded local search from ``z`` with trust radii of at most the largest
   (:func:`designer.design.local_search.epigraph_search`: a trust-region
   bundle method on the epigraph of every local peak's moment vector and
   every event's corner, at most :data:`SEARCH_ITERATIONS` iterations'
   simulations). The first four see one linearisation at ``z``; at a kink
   (two peaks, or two let-go events, changing hands) that proves little,
   and both of issue 24's false certificates sat on one. The search adds
   the linearisation wherever its model was wrong.

The design is *certified* when none of these feasible steps improves the
objective by more than :data:`IMPROVEMENT` (relative). Otherwise the best
design found is returned, and the solve continues from it
(:func:`designer.design.solve.solve`).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np

from designer.design.evaluate import Evaluator
from designer.design.local_search import epigraph_search, scaling

FD_STEP = 1e-4
"""Central-difference step, in units of each variable's scale."""
RADII = (0.1, 0.02, 0.004, 0.001)
"""Trust radii of the descent QP, in scaled variables."""
STEPS = (1.0, 0.5, 0.25)
POLL = (0.02, 0.004, 0.001)
"""Compass-poll radii, in scaled variables."""
IMPROVEMENT = 1e-3
"""Relative improvement beyond which a design is not optimal (issue 11: 0.1 %)."""
ACTIVE = 1e-2
"""A condition within this of its bound (m, or relative) is linearised in the QP."""
NEAR = 0.05
"""An objective piece within this (relative) of the objective is linearised."""
PROXIMAL = 1e-4
CORRECTIONS = 3
CORRECTION_AIM = 1e-6
"""m or relative: where a correction aims, inside the conditions it restores."""
SEARCH_ITERATIONS = 40
"""The bounded local search's budget: this many iterations' simulations
(each the variables' differences and a trial, in every scenario)."""
METHOD = ("first-order check on the forward simulator: central differences of the "
          "objective pieces and near-active conditions, descent QP in the bounds (cvxpy) "
          "at trust radii 0.1, 0.02, 0.004, 0.001 with steps along it, a compass poll "
          "at 0.02, 0.004, 0.001, and a bounded local search with trust radii of at most "
          "0.1 (a trust-region bundle method on the epigraph of every peak's moment "
          "vector); "
          f"certified when no feasible step improves the objective by more than "
          f"{IMPROVEMENT:.1%}")


@dataclass
class Certificate:
    """The outcome of :func:`certify`.

    Attributes
    ----------
    certified : bool
        No feasible step found improves the objective by more than
        :data:`IMPROVEMENT`.
    values : dict
        The best design found (variable name -> value); the given one
        when nothing better was found.
    objective, best_objective : float
        The objective at the given design and at ``values`` (their units).
    best_improvement_found : float
        (objective - best_objective) / |objective|, >= 0.
    predicted_improvement : float
        The first QP's predicted relative decrease (linear model, radius
        :data:`RADII[0]`).
    evaluations : int
        Forward simulations run (all scenarios counted).
    wall_time_s : float
    flat_directions : list of dict
        Of a certified design: the directions of the free variables along
        which the active conditions and the objective stay put
        (:func:`flat_directions`); empty when the optimum is isolated.
    """

    certified: bool
    values: dict
    objective: float
    best_objective: float
    best_improvement_found: float
    predicted_improvement: float
    evaluations: int
    wall_time_s: float
    flat_directions: list | None = None
    local_search: dict | None = None
    preceded_by: dict | None = None

    def report(self) -> dict:
        """The ``design.json`` entry ``optimality``."""
        return {"certified": self.certified, "method": METHOD,
                "best_improvement_found": self.best_improvement_found,
                "threshold": IMPROVEMENT,
                "objective_checked": self.objective, "best_objective_found": self.best_objective,
                "predicted_improvement": self.predicted_improvement,
                "evaluations": self.evaluations, "wall_time_s": self.wall_time_s,
                "flat_directions": self.flat_directions or [],
                "unique": not self.flat_directions,
                "local_search": self.local_search}


def certify(problem, scenarios: list[dict], values: dict, *, stop_early: bool = True) -> Certificate:
    """Check the design ``values`` (variable name -> value) for first-order
    optimality on the forward simulator (module docstring).

    Parameters
    ----------
    problem : designer.problem.Problem
        With a ``[design]`` section.
    scenarios : list of dict
        Parameter values of each scenario (key path -> value).
    values : dict
        The design to check; it should keep every condition.
    stop_early : bool
        Return as soon as a step improves by more than the threshold (the
        solve continues from it anyway).
    """
    import cvxpy as cp

    tic = time.perf_counter()
    spec = problem.design
    names = [v.name for v in spec.variables]
    scale, lower, upper = scaling(spec, values)
    z0 = np.clip(np.array([values[n] for n in names]) / scale, lower, upper)
    ev = Evaluator(problem, scenarios)

    def run(z):
        return ev.evaluate(dict(zip(names, (z * scale).tolist())))

    base = run(z0)
    J0 = base.objective
    J_ref = max(abs(J0), 1e-9)
    best = {"J": J0, "z": z0}

    def consider(z) -> bool:
        """Simulate a trial, corrected back onto the conditions it misses
        (:data:`CORRECTIONS` times at most); keep it when feasible and
        better. True when it beats the threshold."""
        e = run(z)
        for _ in range(CORRECTIONS):
            if not len(e.conditions) or e.conditions.min() >= 0.0 or e.objective >= best["J"]:
                break
            z = _correction(z, e.conditions, rows, A, lower, upper)
            if z is None:
                return False
            e = run(z)
        if len(e.conditions) and e.conditions.min() < 0.0:
            return False
        if e.objective < best["J"]:
            best.update(J=e.objective, z=z.copy())
        return (J0 - best["J"]) / J_ref > IMPROVEMENT

    # 1. central differences (one-sided at a bound)
    keys = list(base.pieces)
    near = [k for k in keys if base.pieces[k] >= J0 - NEAR * J_ref]
    rows = np.nonzero(base.conditions <= ACTIVE)[0]
    G = np.zeros((len(near), len(z0)))
    A = np.zeros((len(rows), len(z0)))
    done = False
    for i in range(len(z0)):
        hi = min(z0[i] + FD_STEP, upper[i])
        lo = max(z0[i] - FD_STEP, lower[i])
        ends = []
        for zi in (hi, lo):
            z = z0.copy()
            z[i] = zi
            ends.append(run(z))
        span = hi - lo
        for r, k in enumerate(near):
            # a piece that vanishes with the step (a mode no longer entered): the scenario's max
            vals = [e.pieces.get(k, _scenario_max(e.pieces, k[0])) for e in ends]
            G[r, i] = (vals[0] - vals[1]) / span
        A[:, i] = (ends[0].conditions[rows] - ends[1].conditions[rows]) / span
    c = base.conditions[rows]
    Jk = np.array([base.pieces[k] for k in near])

    # 2-3. descent QP at each radius, steps along it
    predicted = 0.0
    for n_r, radius in enumerate(RADII):
        d = cp.Variable(len(z0))
        t = cp.Variable()
        cons = [(Jk + G @ d) / J_ref <= t, z0 + d >= lower, z0 + d <= upper,
                cp.norm(d, "inf") <= radius]
        if len(rows):
            cons.append(c + A @ d >= 0)
        with warnings.catch_warnings():  # "inaccurate": the simulation judges the step
            warnings.filterwarnings("ignore", message="Solution may be inaccurate")
            try:
                cp.Problem(cp.Minimize(t + PROXIMAL * cp.sum_squares(d)), cons).solve()
            except cp.error.SolverError:
                continue
        if d.value is None or t.value is None:
            continue
        gain = J0 / J_ref - float(np.asarray(t.value))
        if n_r == 0:
            predicted = max(gain, 0.0)
        if gain <= 0.1 * IMPROVEMENT:
            continue  # the linear model sees no descent at this radius
        for alpha in STEPS:
            if consider(np.clip(z0 + alpha * d.value, lower, upper)):
                done = stop_early
                break
        if done:
            break

    # 4. compass poll at shrinking radii (directions the differences cannot
    # see: across a kink of a piece, where a mode's peak changes hands)
    for radius in POLL:
        if done:
            break
        for i in range(len(z0)):
            for sign in (1.0, -1.0):
                z = z0.copy()
                z[i] = np.clip(z[i] + sign * radius, lower[i], upper[i])
                if z[i] != z0[i] and consider(z) and stop_early:
                    done = True
                    break
            if done:
                break

    # 5. a bounded local search: a model that learns the kinks
    search = None
    if not done:
        budget = SEARCH_ITERATIONS * (len(z0) + 1) * len(scenarios)
        search = epigraph_search(problem, scenarios, dict(zip(names, (z0 * scale).tolist())),
                                 radius=RADII[0], max_simulations=budget, evaluator=ev,
                                 target=J0 - IMPROVEMENT * J_ref if stop_early else None)
        if search.values is not None and search.objective < best["J"]:
            best.update(J=search.objective, z=np.array([search.values[n] for n in names]) / scale)

    gain = (J0 - best["J"]) / J_ref
    flat = []
    if gain <= IMPROVEMENT:
        flat = _flat(run, z0, J0, J_ref, base.conditions, A, rows, lower, upper, scale, names)
    return Certificate(certified=bool(gain <= IMPROVEMENT),
                       values=dict(zip(names, (best["z"] * scale).tolist())),
                       objective=J0, best_objective=float(best["J"]),
                       best_improvement_found=float(max(gain, 0.0)),
                       predicted_improvement=float(predicted), evaluations=ev.calls,
                       wall_time_s=time.perf_counter() - tic, flat_directions=flat,
                       local_search=search.report() if search is not None else None)


FLAT_ACTIVE = 1e-4
"""A condition this close to its bound (m, or relative) is held along a flat direction."""
FLAT_STEP = 0.05
"""Scaled step along a candidate flat direction, each way."""
FLAT_TOL = 1e-4
"""A direction is flat when both steps, corrected back onto the active
conditions, keep every condition and change the objective by at most this
(relative): 0.01 %, ten times below the certificate's threshold."""


def _flat(run, z0, J0, J_ref, conditions, A, rows, lower, upper, scale, names) -> list:
    """The flat directions of a certified optimum (issue 24 item 6).

    The candidates are the null space of the active conditions' gradients
    over the free variables (those not at a bound): directions along which
    no active condition moves to first order, where the objective's
    gradient, a combination of theirs at a KKT point, is zero too. Each is
    stepped :data:`FLAT_STEP` both ways on the simulator, corrected back
    onto the active conditions; it is flat when both steps keep every
    condition and move the objective by at most :data:`FLAT_TOL`.
    Directions are reported in the variables' own units per scaled unit.
    """
    free = np.nonzero((z0 > lower + 1e-9) & (z0 < upper - 1e-9))[0]
    if not len(free):
        return []
    active = [k for k, r in enumerate(rows) if conditions[r] <= FLAT_ACTIVE]
    M = A[np.ix_(np.array(active, dtype=int), free)] if active else np.zeros((0, len(free)))
    if len(M):
        _, sv, vt = np.linalg.svd(M)
        rank = int(np.sum(sv > 1e-6 * max(sv.max(), 1e-300)))
        basis = vt[rank:]
    else:
        basis = np.eye(len(free))
    out = []
    for v in basis:
        d = np.zeros(len(z0))
        d[free] = v / np.abs(v).max()
        changes: list[float] = []
        kept = True
        for sign in (1.0, -1.0):
            z = np.clip(z0 + sign * FLAT_STEP * d, lower, upper)
            e = run(z)
            for _ in range(CORRECTIONS):
                if not len(e.conditions) or e.conditions.min() >= 0.0:
                    break
                z = _correction(z, e.conditions, rows, A, lower, upper)
                if z is None:
                    break
                e = run(z)
            if z is None or (len(e.conditions) and e.conditions.min() < 0.0):
                kept = False
                break
            changes.append(float((e.objective - J0) / J_ref))
        if kept and max(abs(x) for x in changes) <= FLAT_TOL:
            out.append({"direction": {n: float(d[i] * scale[i]) for i, n in enumerate(names)},
                        "step_scaled": FLAT_STEP, "objective_change": changes})
    return out


POLISH_SEARCH = 3000
"""Simulations at most of the local search before each polish round's certificate."""


def polish(problem, scenarios: list[dict], values: dict, rounds: int = 20,
           deadline: float | None = None) -> tuple[dict, list]:
    """Descend on the simulator alone, no transcription: a local search
    over the whole bounds (:func:`designer.design.local_search.epigraph_search`),
    then :func:`certify` its best design; repeated from the best design the
    certificate finds until it certifies one (at most ``rounds`` times, or
    until ``deadline``, a ``time.perf_counter()`` value). Returns the
    design the last certificate checked (certified, unless the rounds ran
    out) and every round's :class:`Certificate` (``preceded_by``: the
    search's report)."""
    out = []
    for _ in range(rounds):
        search = epigraph_search(problem, scenarios, values, max_simulations=POLISH_SEARCH,
                                 deadline=deadline)
        if search.values is not None and (search.objective < search.start_objective
                                          or not search.start_feasible):
            values = search.values
        cert = certify(problem, scenarios, values)
        cert.preceded_by = search.report()
        out.append(cert)
        if deadline is not None and time.perf_counter() >= deadline:
            break
        if cert.certified:
            break  # the design checked, not a step of it that was not checked in turn
        values = cert.values
    return values, out


def _correction(z, conditions, rows, A, lower, upper):
    """The least step back onto the linearised conditions of a trial that
    misses some (a second-order correction: the gradients are the base
    point's, the values the trial's); None when a missed condition was
    not linearised."""
    import cvxpy as cp

    missed = np.nonzero(conditions < 0.0)[0]
    if not set(missed) <= set(rows):
        return None
    d = cp.Variable(len(z))
    # aim a little inside: the correction's own curvature error is of its size squared
    cons = [conditions[rows] + A @ d >= CORRECTION_AIM, z + d >= lower, z + d <= upper]
    cp.Problem(cp.Minimize(cp.sum_squares(d)), cons).solve()
    return None if d.value is None else np.clip(z + d.value, lower, upper)


def _scenario_max(pieces: dict, scenario: int) -> float:
    return max(v for (s, _), v in pieces.items() if s == scenario)


__all__ = ["Certificate", "certify", "polish", "IMPROVEMENT"]
