"""Small probabilities of contact: FORM, importance sampling at the design
point and subset simulation, by OpenTURNS (``designer montecarlo --method``;
docs/reliability.md).

Plain Monte Carlo needs about 100/P samples to estimate P to 10 %: fine for
1e-2, out of reach for 1e-6. The estimators here work in the standard
normal space of the problem's ``[dispersions]`` (independent scores u, the
space :meth:`designer.problem.dispersions.Dispersions.draw` maps from), on
the limit state

    g(u) = least clearance of the separation at the dispersed values(u) - margin,

contact where g < 0. The limit state is the batch evaluator, called on
whole samples (OpenTURNS asks for blocks of points). OpenTURNS is the
well-kept library of structural reliability (EDF, Airbus, Phimeca, IMACS):
its FORM, importance sampling and subset sampling are used as they are.

* ``form``: the design point u* (Cobyla on g = 0), β = |u*| and P ≈ Φ(-β),
  exact for a limit state linear in u, no interval;
* ``importance``: FORM, then sampling around u* (a unit normal centred
  there) until the coefficient of variation reaches its target;
* ``subset``: subset simulation (Au & Beck 2001), conditional levels of
  probability 0.1 by Markov chains; no design point needed.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from designer.batch.evaluator import BatchEvaluator
from designer.errors import ProblemError
from designer.problem import dispersions
from designer.problem.schema import Problem
from designer.studies.montecarlo import STEP_SAMPLES, batch_criteria

METHODS = ("form", "importance", "subset")
TARGET_COV = 0.1
"""Coefficient of variation at which the sampling estimators stop."""
BLOCK = 1000
"""Points per call of the limit state (the batch evaluator's block)."""
SUBSET_LEVEL_SAMPLES = 10_000
"""Samples per level of subset simulation (levels of conditional probability
0.1: about six for 1e-6)."""


@dataclass
class RareEventEstimate:
    """The estimate of one method.

    Attributes
    ----------
    method : str
    probability : float
    cov : float or None
        Coefficient of variation of the estimate (None for FORM).
    ci95 : (float, float) or None
        Normal-approximation 95 % interval of the sampling estimators.
    evaluations : int
        Limit-state evaluations, i.e. separations simulated.
    beta : float or None
        Reliability index (FORM and importance sampling).
    design_point : dict or None
        Dispersed values at the design point u* (path -> value).
    """

    method: str
    probability: float
    cov: float | None
    ci95: tuple[float, float] | None
    evaluations: int
    beta: float | None = None
    design_point: dict | None = None
    wall_time_s: float = 0.0

    def describe(self) -> dict:
        return {"method": self.method, "probability": self.probability, "cov": self.cov,
                "ci95": list(self.ci95) if self.ci95 is not None else None,
                "evaluations": self.evaluations, "beta": self.beta, "design_point": self.design_point,
                "wall_time_s": self.wall_time_s}


def estimate(limit_state: Callable[[np.ndarray], np.ndarray], dim: int, method: str, *,
             seed: int = 0, max_evaluations: int = 200_000, target_cov: float = TARGET_COV,
             block: int = BLOCK) -> tuple[RareEventEstimate, np.ndarray | None]:
    """Estimate P(g(U) < 0), U standard normal of dimension ``dim``.

    Parameters
    ----------
    limit_state : callable
        ``g(U)`` for points ``U`` (n, dim) -> (n,).
    dim : int
    method : {"form", "importance", "subset"}
    seed : int
        OpenTURNS's random generator seed (runs are reproducible from it).
    max_evaluations : int
        Budget of limit-state evaluations of the sampling methods.
    target_cov : float
    block : int

    Returns
    -------
    RareEventEstimate, and the design point u* (dim,) or None.
    """
    import openturns as ot  # heavy: only for these estimators

    if method not in METHODS:
        raise ValueError(f"method must be one of {', '.join(METHODS)} (got {method!r})")
    ot.RandomGenerator.SetSeed(int(seed))
    calls = [0]

    def sample(points):
        u = np.asarray(points, dtype=float).reshape(-1, dim)
        calls[0] += len(u)
        return np.asarray(limit_state(u), dtype=float).reshape(-1, 1)

    g = ot.PythonFunction(dim, 1, func_sample=sample)
    event = ot.ThresholdEvent(ot.CompositeRandomVector(g, ot.RandomVector(ot.Normal(dim))), ot.Less(), 0.0)
    start = time.perf_counter()
    u_star = None
    beta = None
    if method in ("form", "importance"):
        solver = ot.Cobyla()
        solver.setMaximumCallsNumber(2000)
        solver.setMaximumAbsoluteError(1e-10)
        solver.setMaximumConstraintError(1e-10)
        solver.setStartingPoint(ot.Point(_starting_point(sample, dim, block, seed)))
        form = ot.FORM(solver, event)
        try:
            form.run()
        except RuntimeError as exc:
            raise ValueError(f"FORM found no design point on the limit state ({exc}); "
                             "use --method subset") from None
        result = form.getResult()
        u_star = np.array(result.getStandardSpaceDesignPoint())
        beta = float(result.getHasoferReliabilityIndex())
        if method == "form":
            p = float(result.getEventProbability())
            return RareEventEstimate("form", p, None, None, calls[0], beta,
                                     wall_time_s=time.perf_counter() - start), u_star
        experiment = ot.ImportanceSamplingExperiment(ot.Normal(ot.Point(u_star), ot.Point(dim, 1.0),
                                                               ot.CorrelationMatrix(dim)))
        algo = ot.ProbabilitySimulationAlgorithm(event, experiment)
        algo.setMaximumOuterSampling(max(1, max_evaluations // block))
    else:
        algo = ot.SubsetSampling(event)
        algo.setMaximumOuterSampling(max(1, SUBSET_LEVEL_SAMPLES // block))  # samples per level
    algo.setBlockSize(block)
    algo.setMaximumCoefficientOfVariation(target_cov)
    algo.run()
    res = algo.getResult()
    p = float(res.getProbabilityEstimate())
    cov = float(res.getCoefficientOfVariation())
    half = 1.96 * cov * p
    return RareEventEstimate(method, p, cov, (max(p - half, 0.0), p + half), calls[0], beta,
                             wall_time_s=time.perf_counter() - start), u_star


def _starting_point(sample, dim: int, block: int, seed: int) -> np.ndarray:
    """Where FORM's search starts: the failing point nearest the origin of a
    pilot sample of one block, else its point of least g. The least
    clearance is flat near the origin (the gap at release bounds it), where
    a search from u = 0 finds no slope."""
    rng = np.random.default_rng(seed)
    u = rng.standard_normal((block, dim))
    g = sample(u)[:, 0]
    failing = np.flatnonzero(g < 0)
    if failing.size:
        return u[failing[np.argmin(np.sum(u[failing] ** 2, axis=1))]]
    return u[int(np.argmin(g))]


def clearance_limit_state(problem, *, step: float | None = None):
    """The limit state of ``problem`` in the standard normal space of its
    ``[dispersions]``: u (n, Q) -> least clearance - margin (n,) [m], by the
    batch evaluator over ``clearance.criteria`` (symbolic ones).

    Returns
    -------
    g : callable
    spec : Dispersions
    evaluator : BatchEvaluator
    """
    spec = problem.dispersion_spec()
    if spec is None:
        raise ProblemError("dispersions", "a rare-event estimate needs a [dispersions] section",
                           problem.source)
    criteria, _ = batch_criteria(problem)
    evaluator = BatchEvaluator(problem, criteria, threads=2)
    evaluator.step = step if step is not None else evaluator.choose_step(spec.draw(spec.seed, 0, STEP_SAMPLES))
    margin = problem.clearance.margin

    def g(u: np.ndarray) -> np.ndarray:
        worst = evaluator.evaluate(dispersions.values_at(spec, u.T), step=evaluator.step).worst
        if not np.all(np.isfinite(worst)):
            raise ValueError("the batch evaluator gave a non-finite clearance")
        return worst - margin

    return g, spec, evaluator


def rare_event(problem: Problem, method: str, *, seed: int | None = None,
               max_evaluations: int = 200_000, target_cov: float = TARGET_COV) -> dict:
    """P(contact) of ``problem`` under its ``[dispersions]`` by ``method``:
    the ``rare_event.json`` document."""
    g, spec, evaluator = clearance_limit_state(problem)
    seed = spec.seed if seed is None else int(seed)
    est, u_star = estimate(g, len(spec.quantities), method, seed=seed,
                           max_evaluations=max_evaluations, target_cov=target_cov)
    doc = {"problem": problem.name, "criteria": evaluator.criteria,
           "margin": problem.clearance.margin, "seed": seed, **est.describe(),
           "dispersions": spec.describe()["quantities"], "batch": evaluator.describe()}
    if u_star is not None:
        point = dispersions.values_at(spec, u_star[:, None])
        doc["design_point"] = {path: float(v[0]) for path, v in point.items()}
        doc["importance_factors"] = {q.path: float(u_star[k] ** 2 / max(u_star @ u_star, 1e-300))
                                     for k, q in enumerate(spec.quantities)}
    doc["separations"] = est.evaluations
    doc["phi_minus_beta"] = None if est.beta is None else 0.5 * math.erfc(est.beta / math.sqrt(2))
    return doc


def print_rare_event(doc: dict, out) -> None:
    """Terminal summary of ``rare_event.json``."""
    spread = (f", CoV {doc['cov']:.3f}, 95 % interval [{doc['ci95'][0]:.3g}, {doc['ci95'][1]:.3g}]"
              if doc["cov"] is not None else " (FORM: no interval)")
    print(f"{doc['problem']}: P(contact) = {doc['probability']:.4g} by {doc['method']}{spread}")
    if doc["beta"] is not None:
        top = max(doc["importance_factors"].items(), key=lambda kv: kv[1])
        print(f"  reliability index beta = {doc['beta']:.4g}; the tolerance that drives the risk: "
              f"{top[0]} ({top[1]:.0%})")
    print(f"  {doc['separations']} separations in {doc['wall_time_s']:.1f} s")
    print(f"  written to {out}/")
