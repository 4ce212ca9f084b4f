"""Small probabilities of contact: FORM, importance sampling and subset
simulation (``designer montecarlo --method``; docs/reliability.md).

Plain Monte Carlo needs about 100/P samples to estimate P to 10 %: fine for
1e-2, out of reach for 1e-6. The estimators here work in the standard
normal space of the problem's ``[dispersions]`` (independent scores u, the
space :meth:`designer.problem.dispersions.Dispersions.draw` maps from), on
the limit state

    g(u) = least clearance of the separation at the dispersed values(u) - margin,

contact where g < 0; the least clearance is the separation's, over the
window and after it up to the strap-ons' passage past the vehicle's aft
end (:mod:`designer.batch.completion`), so a separation not over when its
window ends counts as what follows it. The limit state is the batch evaluator, called on
whole blocks of points. A separation's limit state can have several
failure modes (aft strike at high tail-off, nose strike near none,
strap-on against strap-on) and plateaus (most separations' least clearance
is the gap at release), so:

* ``form``: FORM (OpenTURNS, Cobyla on g = 0) from several starts (the
  failing pilot samples nearest the origin, one per direction), every
  distinct design point kept; P ≈ Φ(−β) of the most probable one, and
  ``series_probability`` the union of all their tangent half-spaces
  (1 − Φ_m(β; R)); no interval. An approximation, checked against a small
  subset simulation: ``unreliable`` when they differ by more than a factor
  2;
* ``importance``: OpenTURNS's non-parametric adaptive importance sampling
  (NAIS; Morio 2011): its auxiliary density is a kernel estimate of the
  failing samples of each level, so several failure modes each get their
  share, no design point needed;
* ``subset``: subset simulation (Au & Beck 2001) by :mod:`designer.studies.subset`,
  whose CoV counts the chains' correlation and whose levels count ties.

Every estimate carries ``status`` (``ok`` or ``unreliable``, with
``reason``); an unreliable one is printed as such and certifies nothing.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from designer.batch.completion import separation_worst
from designer.batch.evaluator import BatchEvaluator
from designer.errors import NonFiniteError, ProblemError, SolverError
from designer.problem import dispersions
from designer.problem.schema import Problem
from designer.studies.montecarlo import STEP_SAMPLES, batch_criteria
from designer.studies.subset import lognormal_interval, subset_simulation

METHODS = ("form", "importance", "subset")
TARGET_COV = 0.1
"""Coefficient of variation at which the sampling estimators stop."""
NAIS_QUANTILE = 0.1
"""Quantile of each intermediate level of NAIS."""
IMPORTANCE_LEVEL_SAMPLES = 4000
"""Samples per level of NAIS."""
UNRELIABLE_COV = 0.5
"""An estimate whose coefficient of variation passes this is unreliable."""
SAME_POINT = 0.9
"""Design points (and FORM starts) closer in direction than this cosine are one."""
FORM_ON_SURFACE = 1e-3
"""m; a FORM design point farther than this from the limit state is dropped."""
FORM_FACTOR = 2.0
"""FORM is ``ok`` when within this factor of its sampling check."""
FORM_CHECK_SAMPLES = 2000
"""Samples per level of FORM's subset-simulation check."""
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
        Log-normal 95 % interval of the sampling estimators (CoV as given).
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
    status: str = "ok"
    reason: str | None = None
    details: dict = field(default_factory=dict)

    def describe(self) -> dict:
        return {"method": self.method, "probability": self.probability, "cov": self.cov,
                "ci95": list(self.ci95) if self.ci95 is not None else None,
                "status": self.status, "reason": self.reason,
                "evaluations": self.evaluations, "beta": self.beta, "design_point": self.design_point,
                "wall_time_s": self.wall_time_s, **self.details}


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
        The random generators' seed (runs are reproducible from it).
    max_evaluations : int
        Budget of limit-state evaluations of importance sampling.
    target_cov : float
        Importance sampling stops at this coefficient of variation.
    block : int

    Returns
    -------
    RareEventEstimate, and the most probable design point u* (dim,) or None.
    """
    import openturns as ot  # heavy: only for these estimators

    if method not in METHODS:
        raise ProblemError("method", f"must be one of {', '.join(METHODS)} (got {method!r})")
    ot.RandomGenerator.SetSeed(int(seed))
    calls = [0]
    failed: list[SolverError] = []  # OpenTURNS re-raises a callback's error as its own RuntimeError

    def sample(points):
        u = np.asarray(points, dtype=float).reshape(-1, dim)
        calls[0] += len(u)
        try:
            return np.asarray(limit_state(u), dtype=float).reshape(-1, 1)
        except SolverError as exc:
            failed.append(exc)
            raise

    start = time.perf_counter()
    if method == "subset":
        r = subset_simulation(lambda u: sample(u)[:, 0], dim, samples=SUBSET_LEVEL_SAMPLES, seed=seed)
        return RareEventEstimate("subset", r.probability, r.cov, r.ci95, calls[0], status=r.status,
                                 reason=r.reason, details={"levels": r.levels},
                                 wall_time_s=time.perf_counter() - start), None
    g = ot.PythonFunction(dim, 1, func_sample=sample)
    event = ot.ThresholdEvent(ot.CompositeRandomVector(g, ot.RandomVector(ot.Normal(dim))), ot.Less(), 0.0)
    if method == "importance":
        algo = ot.NAIS(event, NAIS_QUANTILE)
        algo.setMaximumOuterSampling(IMPORTANCE_LEVEL_SAMPLES)
        try:
            algo.run()
        except RuntimeError as exc:
            raise (failed[0] if failed else SolverError(f"NAIS stopped: {exc}")) from None
        res = algo.getResult()
        p = float(res.getProbabilityEstimate())
        cov = float(res.getCoefficientOfVariation())
        status, reason = "ok", None
        if not (p > 0.0 and math.isfinite(cov)) or cov > UNRELIABLE_COV:
            status, reason = "unreliable", (f"the estimate's coefficient of variation is {cov:.3g} "
                                            f"(above {UNRELIABLE_COV:g}) or it found no failure")
        return RareEventEstimate("importance", p, cov, lognormal_interval(p, cov), calls[0],
                                 status=status, reason=reason,
                                 wall_time_s=time.perf_counter() - start), None
    # FORM from several starts: every distinct design point, and a sampling check
    points: list[tuple[np.ndarray, float]] = []
    for u0 in _starting_points(sample, dim, block, seed):
        solver = ot.Cobyla()
        solver.setMaximumCallsNumber(2000)
        solver.setMaximumAbsoluteError(1e-10)
        solver.setMaximumConstraintError(1e-10)
        solver.setStartingPoint(ot.Point(u0))
        form = ot.FORM(solver, event)
        try:
            form.run()
        except RuntimeError:
            if failed:  # a non-finite clearance: no estimate from it
                raise failed[0] from None
            continue
        result = form.getResult()
        u_star = np.array(result.getStandardSpaceDesignPoint())
        beta = float(result.getHasoferReliabilityIndex())
        if not np.all(np.isfinite(u_star)) or float(sample(u_star[None, :])[0, 0]) > FORM_ON_SURFACE:
            continue  # the search did not end on the limit state
        direction = u_star / max(np.linalg.norm(u_star), 1e-300)
        if all(float(direction @ (q / max(np.linalg.norm(q), 1e-300))) < SAME_POINT for q, _ in points):
            points.append((u_star, beta))
    if not points:
        raise SolverError("FORM found no design point on the limit state; use --method subset")
    points.sort(key=lambda pb: pb[1])
    p = 0.5 * math.erfc(points[0][1] / math.sqrt(2))  # the most probable design point's
    check = subset_simulation(lambda u: sample(u)[:, 0], dim, samples=FORM_CHECK_SAMPLES, seed=seed + 1)
    status, reason = "ok", None
    lo, hi = check.ci95
    if check.status != "ok" or not (check.probability / FORM_FACTOR <= p <= check.probability * FORM_FACTOR):
        status = "unreliable"
        reason = (f"FORM gives {p:.3g} from {len(points)} design point(s); a subset-simulation check "
                  f"gives {check.probability:.3g} (95 % [{lo:.3g}, {hi:.3g}]): they differ by more "
                  f"than a factor {FORM_FACTOR:g}" if check.status == "ok" else
                  f"the sampling check could not confirm it ({check.reason})")
    u_star, beta = points[0]
    details = {"design_points": [{"u": q.tolist(), "beta": b} for q, b in points],
               "series_probability": series_probability([q for q, _ in points]),
               "check": {"method": "subset", "probability": check.probability, "cov": check.cov,
                         "ci95": list(check.ci95), "evaluations": check.evaluations}}
    return RareEventEstimate("form", p, None, None, calls[0], beta, status=status, reason=reason,
                             details=details, wall_time_s=time.perf_counter() - start), u_star


def series_probability(design_points: list[np.ndarray]) -> float:
    """FORM's probability of a series system of failure modes: the union of
    the half-spaces beyond each design point's tangent plane,
    1 − Φ_m(β; R) with R_ij = α_i·α_j the correlation of the modes (α_i the
    unit direction of design point i; Hohenbichler & Rackwitz 1983). One
    design point gives Φ(−β)."""
    from scipy import stats

    betas = np.array([float(np.linalg.norm(q)) for q in design_points])
    if len(betas) == 1:
        return 0.5 * math.erfc(betas[0] / math.sqrt(2))
    A = np.array([q / b for q, b in zip(design_points, betas)])
    R = A @ A.T + 1e-12 * np.eye(len(betas))
    safe = stats.multivariate_normal(mean=np.zeros(len(betas)), cov=R, allow_singular=True).cdf(betas)
    return float(max(1.0 - safe, 0.5 * math.erfc(betas.min() / math.sqrt(2))))


def _starting_points(sample, dim: int, block: int, seed: int, most: int = 6) -> list[np.ndarray]:
    """Where FORM's searches start: points of a pilot sample of one block,
    one per direction (cosine below :data:`SAME_POINT` to the others), at
    most ``most``: its failing points nearest the origin first, then its
    points of least g. The least clearance is flat near the origin (the
    gap at release bounds it), where a search from u = 0 finds no slope;
    starts in several directions find several failure modes."""
    rng = np.random.default_rng(seed)
    u = rng.standard_normal((block, dim))
    g = sample(u)[:, 0]
    failing = np.flatnonzero(g < 0)
    rest = np.flatnonzero(g >= 0)
    order = np.concatenate([failing[np.argsort(np.sum(u[failing] ** 2, axis=1))],
                            rest[np.argsort(g[rest])]])
    starts: list[np.ndarray] = []
    for i in order:
        d = u[i] / max(np.linalg.norm(u[i]), 1e-300)
        if all(float(d @ (s / np.linalg.norm(s))) < SAME_POINT for s in starts):
            starts.append(u[i])
        if len(starts) >= most:
            break
    return starts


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
    evaluator = BatchEvaluator(problem, criteria, threads=2, passage=True)
    evaluator.step = step if step is not None else evaluator.choose_step(spec.draw(spec.seed, 0, STEP_SAMPLES))
    margin = problem.clearance.margin

    def g(u: np.ndarray) -> np.ndarray:
        # the separation's least clearance: the window's, and after it up to
        # the strap-ons' passage (a separation not over is not a success)
        worst = separation_worst(evaluator, dispersions.values_at(spec, u.T), evaluator.step)
        bad = ~np.isfinite(worst)
        if bad.any():
            raise NonFiniteError("least clearance of the batch evaluator", int(bad.sum()), len(worst),
                                 f"point {int(np.flatnonzero(bad)[0])} of the call")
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
    if "design_points" in doc:  # FORM: each design point's dispersed values too
        for entry in doc["design_points"]:
            at = dispersions.values_at(spec, np.asarray(entry["u"])[:, None])
            entry["values"] = {path: float(v[0]) for path, v in at.items()}
    doc["separations"] = est.evaluations
    doc["phi_minus_beta"] = None if est.beta is None else 0.5 * math.erfc(est.beta / math.sqrt(2))
    return doc


def print_rare_event(doc: dict, out) -> None:
    """Terminal summary of ``rare_event.json``."""
    spread = (f", CoV {doc['cov']:.3f}, 95 % interval [{doc['ci95'][0]:.3g}, {doc['ci95'][1]:.3g}]"
              if doc["cov"] is not None else " (FORM: no interval)")
    print(f"{doc['problem']}: P(contact) = {doc['probability']:.4g} by {doc['method']}{spread}")
    if doc.get("status") == "unreliable":
        print(f"  UNRELIABLE: {doc['reason']}; this estimate certifies nothing")
    if doc.get("design_points"):
        print(f"  {len(doc['design_points'])} design point(s), beta "
              + ", ".join(f"{d['beta']:.3f}" for d in doc["design_points"]))
    if doc.get("check"):
        c = doc["check"]
        print(f"  sampling check (subset): {c['probability']:.3g}, 95 % [{c['ci95'][0]:.3g}, {c['ci95'][1]:.3g}]")
    if doc["beta"] is not None:
        top = max(doc["importance_factors"].items(), key=lambda kv: kv[1])
        print(f"  reliability index beta = {doc['beta']:.4g}; the tolerance that drives the risk: "
              f"{top[0]} ({top[1]:.0%})")
    print(f"  {doc['separations']} separations in {doc['wall_time_s']:.1f} s")
    print(f"  written to {out}/")
