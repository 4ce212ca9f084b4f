"""A local search on the forward simulator: a trust-region bundle method on
the epigraph of the objective's smooth pieces.

A peak core moment is a maximum over time, scenarios and spring modes. It
has kinks wherever that maximum changes hands: two local peaks of equal
height, two let-go events that change order (an optimum puts them
microseconds apart), or a moment vector passing near zero, where |M| is a
cone. A method that differentiates the maximum itself sees a gradient that
changes as it steps across; plain SLSQP on it stopped at 70.15 N m from
the coarse-mesh spring design that issue 24 found falsely certified at
70.50. So the search models the epigraph instead::

    min t   subject to   |M_k(z)| <= t   for every smooth piece k near the maximum,
                         conditions(z) >= 0,
                         the variables' bounds, |z - z_now|_inf <= r

(:class:`designer.design.evaluate.Evaluation`: of a peak moment the pieces
are each interior peak's and each nearby event's moment vector, modelled
affine in the design, so that the model keeps the cone; of any other
objective its scalar pieces). The pieces and conditions are differentiated
by forward differences on the simulator (:data:`FD_STEP`). Each step is the
second-order cone program (cvxpy) of that model inside the trust radius r,
elastic in the conditions (:data:`PENALTY`), so that an infeasible start
steps toward feasibility. A trial is taken when its exact merit falls by
:data:`ACCEPT` of the predicted fall; when it does not, the model was wrong
between the two designs (a kink): the trial's own linearisation joins the
model, as in a bundle method, and r halves. From the coarse-mesh design
this reaches 41.77 N m in 794 simulations: the bundled optimum's basin
(41.80 N m), 41 % below the point the old certificate passed.

Every design simulated, its difference steps included, is judged by its
*exact* objective and conditions: the result is the best design seen that
keeps every condition (>= 0). The search stops when the model predicts no
descent, after :data:`STALL_ITERATIONS` iterations without gain or
:data:`MAX_ITERATIONS` in all, when the simulation budget is spent, at a
deadline, or (optionally) as soon as a target is beaten.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np

from designer.design.evaluate import Evaluator

FD_STEP = 1e-6
"""Forward-difference step in scaled variables: far above the simulator's
noise (its local error tolerance is 1e-10), far below the trust radii."""
RADIUS = 0.1
"""First trust radius in scaled variables (the certificate's largest)."""
MAX_RADIUS = 1.6
"""Largest trust radius when the search may roam the whole bounds."""
MIN_RADIUS = 1e-5
"""The search ends when the trust radius falls below this."""
PENALTY = 1e3
"""Merit of a violated condition: relative objective per metre (or per
unit of a relative condition) of the largest shortfall."""
AIM = 1e-6
"""m (or relative): where a step aims inside the conditions a design keeps."""
ACCEPT = 0.1
"""A trial is taken when the merit falls by this fraction of its prediction."""
BUNDLE = 12
"""Rejected trials' linearisations the model keeps (the latest)."""
PROXIMAL = 1e-6
"""A small proximal term: a unique step where the model is flat."""
NEAR = 0.2
"""Pieces within this fraction of the objective are rows of the model
(the fraction within which the peaks are located in continuous time)."""
MAX_ITERATIONS = 100
STALL_ITERATIONS = 5
STALL_GAIN = 1e-4
"""An iteration that lowers the merit by less than this (relative) gains nothing."""


@dataclass
class Search:
    """The outcome of :func:`epigraph_search`.

    Attributes
    ----------
    values : dict or None
        The best design seen that keeps every condition (variable name ->
        value); None when none did.
    objective : float
        Its objective (inf when none).
    start_objective : float
        The objective at the start (feasible or not).
    start_feasible : bool
    evaluations : int
        Forward simulations run (all scenarios counted).
    iterations : int
        Trust-region iterations.
    stop : str
        Why the search stopped: "converged" (no predicted descent, the
        radius spent, or no gain), "no step (QP)" (the cone program
        failed), "iterations", "budget", "deadline" or "target".
    wall_time_s : float
    """

    values: dict | None
    objective: float
    start_objective: float
    start_feasible: bool
    evaluations: int
    iterations: int
    stop: str
    wall_time_s: float

    def report(self) -> dict:
        return {"method": "trust-region bundle method on the epigraph of the objective's "
                          "smooth pieces (cvxpy cone programs), forward differences on the "
                          "forward simulator",
                "start_objective": _finite(self.start_objective),
                "objective": _finite(self.objective),
                "start_feasible": self.start_feasible, "found": self.values is not None,
                "evaluations": self.evaluations, "iterations": self.iterations,
                "stop": self.stop, "wall_time_s": self.wall_time_s}


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


class _Stop(Exception):
    """The budget or the deadline is spent."""


def scaling(spec, values: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each variable's scale and its scaled bounds (the certificate's)."""
    scale = np.array([v.scale or max(abs(v.lower), abs(v.upper), abs(values[v.name]), 1e-9)
                      for v in spec.variables])
    lower = np.array([v.lower for v in spec.variables]) / scale
    upper = np.array([v.upper for v in spec.variables]) / scale
    return scale, lower, upper


def epigraph_search(problem, scenarios: list[dict], values: dict, *, radius: float | None = None,
                    max_simulations: int = 2000, deadline: float | None = None,
                    target: float | None = None, evaluator: Evaluator | None = None) -> Search:
    """Search for a better feasible design near ``values`` (module docstring).

    Parameters
    ----------
    problem : designer.problem.Problem
        With a ``[design]`` section.
    scenarios : list of dict
        Parameter values of each scenario (key path -> value).
    values : dict
        The start (variable name -> value); it need not be feasible.
    radius : float, optional
        Largest trust radius in scaled variables (the infinity norm);
        :data:`MAX_RADIUS` when None. The region moves with the design, so
        either way the search may go anywhere in the bounds.
    max_simulations : int
        Forward simulations at most (all scenarios counted).
    deadline : float, optional
        ``time.perf_counter()`` value at which to stop.
    target : float, optional
        Stop as soon as a feasible design below this objective is seen.
    evaluator : Evaluator, optional
        Reused (its compiled model), else a new one.
    """
    import cvxpy as cp

    tic = time.perf_counter()
    spec = problem.design
    names = [v.name for v in spec.variables]
    scale, lower, upper = scaling(spec, values)
    z = np.clip(np.array([values[n] for n in names]) / scale, lower, upper)
    biggest = MAX_RADIUS if radius is None else radius
    ev = evaluator or Evaluator(problem, scenarios)
    calls0 = ev.calls
    best: dict = {"J": np.inf, "z": None}

    def run(zt):
        if ev.calls - calls0 >= max_simulations:
            raise _Stop("budget")
        if deadline is not None and time.perf_counter() >= deadline:
            raise _Stop("deadline")
        e = ev.evaluate(dict(zip(names, (zt * scale).tolist())))
        if _violation(e) == 0.0 and e.objective < best["J"]:
            best.update(J=e.objective, z=zt.copy())
            if target is not None and e.objective < target:
                raise _Stop("target")
        return e

    def linearise(zl, el) -> _Plane:
        """The pieces of ``el`` near its objective and its conditions, with
        forward differences (inward at an upper bound)."""
        keys = _keys(el, J_ref)
        f0, c0 = _rows(el, keys)
        F, C = np.zeros((len(f0), len(zl))), np.zeros((len(c0), len(zl)))
        for i in range(len(zl)):
            h = FD_STEP if zl[i] + FD_STEP <= upper[i] else -FD_STEP
            zi = zl.copy()
            zi[i] += h
            fi, ci = _rows(run(zi), keys)
            F[:, i], C[:, i] = (fi - f0) / h, (ci - c0) / h
        return _Plane(zl.copy(), f0 / J_ref, F / J_ref, 3 if el.peaks else 1, c0, C)

    stop, iterations = "converged", 0
    J0, feasible0 = np.inf, False
    try:
        e = run(z)
        J0, feasible0 = e.objective, _violation(e) == 0.0
        J_ref = max(abs(J0), 1e-9)
        r = min(RADIUS, biggest)
        stalled = 0
        here = linearise(z, e)
        while True:
            if iterations >= MAX_ITERATIONS:
                stop = "iterations"
                break
            iterations += 1
            merit0 = _merit(e, J_ref)
            # the model: this design's linearisation and those of the trials
            # rejected from it (each marks a kink between the two); an
            # accepted step starts afresh, as earlier designs' planes need
            # not bound a non-convex function here
            planes = [here]
            d, failed = None, False
            while r >= MIN_RADIUS:
                d, model = _step(cp, planes, here, z, lower, upper, r)
                if d is None:
                    failed = True
                    break
                pred = merit0 - model
                if pred <= 1e-12:
                    d = None
                    break
                zt = np.clip(z + d, lower, upper)
                trial = run(zt)
                rho = (merit0 - _merit(trial, J_ref)) / pred
                if rho <= ACCEPT and _violation(trial) > 0.0 and trial.objective < e.objective:
                    # better but just outside a curved condition: one
                    # second-order correction back onto it (the trial's
                    # values, this design's gradients)
                    zc = _corrected(cp, zt, trial.conditions, here, lower, upper)
                    if zc is not None:
                        corrected = run(zc)
                        rho_c = (merit0 - _merit(corrected, J_ref)) / pred
                        if rho_c > rho:
                            zt, trial, rho = zc, corrected, rho_c
                if rho > ACCEPT:
                    z, e = zt, trial
                    here = linearise(z, e)
                    if rho > 0.75 and np.abs(d).max() >= 0.9 * r:
                        r = min(2 * r, biggest)
                    break
                plane = linearise(zt, trial)
                if _model_value(plane, z) <= merit0 + 1e-9:  # a plane above this design misleads
                    planes.append(plane)
                    del planes[1:-BUNDLE]
                r /= 2
            gain = merit0 - _merit(e, J_ref)
            stalled = stalled + 1 if gain < STALL_GAIN else 0
            if d is None or r < MIN_RADIUS or stalled >= STALL_ITERATIONS:
                stop = "no step (QP)" if failed else "converged"
                break
    except _Stop as why:
        stop = str(why)
    found = best["z"] is not None
    return Search(values=dict(zip(names, (best["z"] * scale).tolist())) if found else None,
                  objective=float(best["J"]), start_objective=float(J0),
                  start_feasible=bool(feasible0), evaluations=ev.calls - calls0,
                  iterations=iterations, stop=stop, wall_time_s=time.perf_counter() - tic)


def _violation(e) -> float:
    return float(max(0.0, -e.conditions.min())) if len(e.conditions) else 0.0


def _merit(e, J_ref: float) -> float:
    """Relative objective plus :data:`PENALTY` per unit of the largest violation."""
    return e.objective / J_ref + PENALTY * _violation(e)


def _keys(e, J_ref: float) -> list:
    """The pieces of ``e`` within :data:`NEAR` of its objective: of a peak
    moment its local peaks in time, (scenario, time [s]); else its pieces'
    keys."""
    floor = e.objective - NEAR * J_ref
    if e.peaks:
        return [(s, key) for s, peaks in e.peaks.items() for key, value, _ in peaks if value >= floor]
    return [k for k, v in e.pieces.items() if v >= floor]


def _rows(e, keys) -> tuple[np.ndarray, np.ndarray]:
    """The pieces ``keys`` of ``e`` and its conditions. Of a peak moment a
    piece is a moment vector (3 rows, N m; an interior peak's: the one
    nearest in time; an event's: the same event's, else the nearest),
    modelled affine in the step and bounded in norm; else a scalar (1
    row; a piece the design lacks, a mode it does not enter: its
    scenario's largest)."""
    out: list = []
    for k in keys:
        if e.peaks:
            s, key = k
            out.append(_matching(e.peaks[s], key))
            continue
        if k not in e.pieces:
            k = max((key for key in e.pieces if key[0] == k[0]), key=e.pieces.get)
        out.append([e.pieces[k]])
    return np.concatenate(out) if out else np.zeros(0), np.asarray(e.conditions, dtype=float)


def _matching(peaks: list, key: tuple) -> np.ndarray:
    """The moment vector of the piece ``key`` among a design's ``peaks``."""
    for other, _, vector in peaks:
        if other == key:
            return vector
    times = [other[1] if other[0] == "t" else np.inf for other, _, _ in peaks]
    when = key[1] if key[0] == "t" else None
    if when is None or not np.isfinite(min(times, default=np.inf)):
        return max(peaks, key=lambda peak: peak[1])[2]  # gone: the largest
    return peaks[int(np.argmin([abs(t - when) for t in times]))][2]


@dataclass
class _Plane:
    """A linearisation at ``z``: pieces ``f + F (z' - z)`` (relative to the
    objective; vectors of ``width`` rows bounded in norm, or scalars) and
    conditions ``c + C (z' - z)``."""

    z: np.ndarray
    f: np.ndarray
    F: np.ndarray
    width: int
    c: np.ndarray
    C: np.ndarray


def _corrected(cp, zt, conditions, here: _Plane, lower, upper):
    """The least step from ``zt`` onto its linearised conditions (aiming
    :data:`AIM` inside), with ``here``'s gradients; None when it fails."""
    d = cp.Variable(len(zt))
    cons = [conditions + here.C @ d >= AIM, zt + d >= lower, zt + d <= upper]
    try:
        cp.Problem(cp.Minimize(cp.sum_squares(d)), cons).solve()
    except cp.error.SolverError:
        return None
    return None if d.value is None else np.clip(zt + np.asarray(d.value, dtype=float), lower, upper)


def _model_value(plane: _Plane, z) -> float:
    """The largest piece of ``plane``'s model at ``z`` (relative to the objective)."""
    f = plane.f + plane.F @ (z - plane.z)
    if not len(f):
        return -np.inf
    return float(np.max(np.linalg.norm(f.reshape(-1, plane.width), axis=1) if plane.width > 1 else f))


def _step(cp, planes: list, here: _Plane, z, lower, upper, r):
    """The trust-region step of the bundle's epigraph (a second-order cone
    program for vector pieces): every plane's pieces below t, the current
    conditions elastic (an infeasible design steps toward feasibility).
    Returns (step, the model's merit there) or (None, None)."""
    d, t = cp.Variable(len(z)), cp.Variable()
    s = cp.Variable(nonneg=True)
    cons = [z + d >= lower, z + d <= upper, cp.norm(d, "inf") <= r]
    for b in planes:
        f = b.f + b.F @ (z - b.z)
        if b.width > 1:
            cons += [cp.norm(f[k:k + b.width] + b.F[k:k + b.width] @ d) <= t
                     for k in range(0, len(f), b.width)]
        elif len(f):
            cons.append(f + b.F @ d <= t)
    if len(here.c):
        # kept conditions aim a little inside: a step along a curved active
        # condition otherwise lands just outside it, and the penalty
        # rejects it at every radius (a generated four-strap-on design's
        # end gap, 2e-5 m from its bound)
        aim = np.where(here.c >= 0.0, AIM, 0.0)
        cons.append(here.c + here.C @ d >= aim - s)
    problem = cp.Problem(cp.Minimize(t + PENALTY * s + PROXIMAL * cp.sum_squares(d)), cons)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message="Solution may be inaccurate")
        try:
            problem.solve()
        except cp.error.SolverError:
            return None, None
    if d.value is None or t.value is None:
        return None, None
    return np.asarray(d.value, dtype=float), float(t.value) + PENALTY * float(s.value)


def _scenario_max(pieces: dict, scenario: int) -> float:
    return max(v for (s, _), v in pieces.items() if s == scenario)


__all__ = ["Search", "epigraph_search", "scaling"]
