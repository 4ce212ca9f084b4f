"""Reliability-based design: ``designer solve`` of a problem with
``[design.reliability]`` (docs/reliability.md).

The loop is sequential optimisation and reliability assessment (SORA; Du &
Chen, J. Mech. Des. 126, 2004) in scenario form, with the reliability
index corrected by Monte Carlo:

1. solve the design NLP over the problem's scenarios plus one *design-point
   scenario* per failure mode found so far: the dispersed values at the
   point of the standard normal space of the dispersions (independent
   scores u) in the failure's direction at distance β, the reliability
   index (the design variables' own dispersions are left out: the
   optimiser sets them), from the previous optimum; a design point with
   room to spare (:data:`PRUNE_SLACK`) leaves the next NLP;
2. run a Monte Carlo of the optimum under ``[dispersions]`` on the batch
   evaluator; the failing sample nearest the origin (largest joint
   density) gives a failure direction, a new one when it lies far from
   those known;
3. correct β by the shortfall of the index the Monte Carlo measured from
   the one aimed at, over the slope of the one in β (:func:`beta_step`),
   and repeat.

It starts from β = Φ⁻¹(1 - P_max), the FORM index of the requirement. A
design whose Monte Carlo estimate is within the requirement gets an
independent certificate:
a Monte Carlo on a fresh sample stream (another seed), with at least the
samples the requirement and confidence need with no failure
(:func:`zero_failure_samples`), and the one-sided Clopper-Pearson bound
(:func:`upper_bound`). The design is *certified* only when that bound
holds; of the certified designs the loop keeps the least costly, and it
stops when the estimate is within a factor of the aim.

The loop makes at most :data:`MAX_CERTIFICATES` certificates, a number
declared before it starts, each at confidence 1 − (1 − c)/MAX_CERTIFICATES
(Bonferroni): whichever passes, the stated confidence c holds for the
whole loop, not only for the certificate that passed. A sample is a
failure when any of the requirement's criteria falls below its margin, or
when its separation was not over when its window ended (inconclusive: not
a success).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import special, stats

from designer.design.solve import DesignResult, solve
from designer.errors import ProblemError, SolverError
from designer.problem import dispersions, scenarios
from designer.problem.load import as_problem, problem_from_dict
from designer.problem.paths import editable_data, numeric_leaves, problem_data, set_path
from designer.problem.reliability import contact_criteria
from designer.problem.schema import Problem
from designer.problem.units import OBJECTIVE_UNITS
from designer.results import requirements, summaries
from designer.results.numbers import number
from designer.studies.montecarlo import montecarlo

AIM = 0.5
"""The loop aims the probability of contact at this fraction of the
requirement, so that the certificate's upper bound, above the estimate by
its sampling uncertainty, can hold."""
CLOSE_ENOUGH = 0.3
"""A certified design whose estimate is at least this fraction of the aim
ends the loop (closer would cost more iterations than it saves)."""
SAME_MODE = 0.9
"""Failure directions closer than this cosine are one failure mode."""
PRUNE_SLACK = 0.01
"""m: a design-point scenario whose re-simulated clearance exceeds the
design margin by more than this leaves the next NLP (inactive there, it
only adds to the build; a sampled failure in its direction brings it back)."""
LOOP_SAMPLE_FACTOR = 3
MIN_LOOP_SAMPLES = 4096
"""Samples of the loop's assessments: three times the zero-failure count,
at least 4096 (the certificate takes the full count)."""

MAX_CERTIFICATES = 3
"""Certificates the loop may make, declared in advance: each is made at
confidence 1 - (1 - confidence) / MAX_CERTIFICATES, so that the loop's
certified design holds at the stated confidence (Bonferroni)."""

MIN_SLOPE = 0.5
"""Least slope of the measured reliability index in β that the loop's step assumes."""

CERTIFICATE_SEED_OFFSET = 1_000_003
"""The k-th certificate (k = 0, 1, ...) draws its samples from the stream
of the loop's seed + (k + 1) times this (a prime: the streams of the loop
and of the certificates share no sample). A fresh stream per attempt: a
failed certificate's failures steer the next design, so testing that
design on the same stream would certify it on samples that chose it."""


def zero_failure_samples(probability: float, confidence: float) -> int:
    """Samples that show P <= ``probability`` at ``confidence`` when none
    fails: the least N with (1 - p)^N <= 1 - confidence (success-run
    theorem; e.g. 1,705 for 1.35e-3 at 90 %)."""
    return math.ceil(math.log(1.0 - confidence) / math.log1p(-probability))


def upper_bound(failures: int, samples: int, confidence: float) -> float:
    """One-sided Clopper-Pearson upper bound on a probability from
    ``failures`` in ``samples``: the ``confidence`` quantile of
    Beta(k + 1, N - k) (1 when every sample failed)."""
    if failures >= samples:
        return 1.0
    return float(stats.beta.ppf(confidence, failures + 1, samples - failures))


@dataclass
class Assessment:
    """One Monte Carlo assessment of a design under the dispersions."""

    samples: int
    seed: int
    failures: int
    estimate: float
    upper_bound: float
    least_clearance: np.ndarray = field(repr=False)
    values: dict = field(repr=False, default_factory=dict)

    def describe(self) -> dict:
        return {"samples": self.samples, "seed": self.seed, "failures": self.failures,
                "estimate": self.estimate, "upper_bound": self.upper_bound}


def certificate_confidence(confidence: float) -> float:
    """Confidence of each of the loop's certificates (Bonferroni over
    :data:`MAX_CERTIFICATES`)."""
    return 1.0 - (1.0 - confidence) / MAX_CERTIFICATES


def assess(optimum, requirement, samples: int, seed: int, workers: int | None = None,
           criteria: list[str] | None = None, confidence: float | None = None,
           scheduler: str | None = None) -> Assessment:
    """P(contact) of a design (``optimum``, a problem with its values set)
    under its ``[dispersions]``: a failure when one of ``criteria`` (the
    requirement's) falls below its margin, or when the separation is not
    over at the window's end (inconclusive). The bound is at
    ``confidence`` (the requirement's by default). The Monte Carlo runs
    in this process, on a local Dask cluster of ``workers`` or on the
    running one at ``scheduler`` (:func:`designer.studies.montecarlo.montecarlo`):
    the same samples and result on each."""
    data = editable_data(optimum)
    data = set_path(data, "clearance.criteria", list(criteria or requirement.criteria))
    data = set_path(data, "clearance.margin", float(requirement.margin))
    data.pop("design", None)
    data.pop("scenarios", None)
    problem = problem_from_dict(data, source=optimum.source)
    run = montecarlo(problem, samples=samples, seed=seed, workers=workers, scheduler=scheduler,
                     worst=0, progress=False)
    worst = run.arrays["worst"]
    if not np.all(np.isfinite(worst)):
        raise SolverError("the Monte Carlo gave a non-finite clearance; no probability can be certified")
    failed = (worst < requirement.margin) | (run.arrays["inconclusive"] > 0.5)
    k = int(np.sum(failed))
    level = requirement.confidence if confidence is None else confidence
    # an inconclusive sample steers the loop like a contact
    steering = np.where(failed, np.minimum(worst, requirement.margin - 1e-12), worst)
    return Assessment(samples, seed, k, k / samples, upper_bound(k, samples, level), steering, run.values)


def failure_direction(spec, a: Assessment, margin: float) -> np.ndarray | None:
    """Unit direction (Q,) of the standard normal space toward the failing
    sample of ``a`` nearest the origin (its most probable failure), or None
    when no sample failed."""
    failing = np.flatnonzero(a.least_clearance < margin)
    if failing.size == 0:
        return None
    u = dispersions.scores(spec, a.seed, failing)
    nearest = int(np.argmin(np.sum(u**2, axis=0)))
    return u[:, nearest] / np.linalg.norm(u[:, nearest])


def importance_factors(spec, direction: np.ndarray) -> dict[str, float]:
    """FORM importance factors α_i² (summing to 1) of the dispersed
    quantities along a failure direction, largest first: the share of each
    tolerance in the reliability index, i.e. which tolerance drives the risk
    (scores before the correlation: correlated quantities share theirs)."""
    shares = direction**2 / float(direction @ direction)
    order = np.argsort(-shares, kind="stable")
    return {spec.quantities[i].path: float(shares[i]) for i in order}


def design_point(spec, direction: np.ndarray, beta: float, chosen: set[str]) -> dict:
    """Dispersed values (path -> value) at ``beta`` along ``direction``,
    without the paths in ``chosen`` (the design variables)."""
    values = dispersions.values_at(spec, (beta * direction)[:, None])
    return {path: float(v[0]) for path, v in values.items() if path not in chosen}


def with_scenarios(problem, rows: list[dict]):
    """The problem with ``rows`` (path -> value) added to its scenarios,
    all of them as one zipped table (the other keys at their nominal values;
    the design variables are left out: the optimiser sets them)."""
    chosen = {path for v in problem.design.variables for path in v.paths}
    nominal = numeric_leaves(problem_data(problem))
    base = scenarios.expand(problem)
    keys = list(dict.fromkeys(k for row in base + rows for k in row if k not in chosen))
    table = [{k: row.get(k, nominal[k]) for k in keys} for row in base + rows]
    data = editable_data(problem)
    data["scenarios"] = {"combine": "zip", **{k: [r[k] for r in table] for k in keys}}
    return problem_from_dict(data, source=problem.source)


def beta_step(steps: list[tuple[float, float]], beta_aim: float) -> float:
    """The change of β for the next iteration from ``steps``, the (β,
    measured index) pairs so far: the index's shortfall from the aim
    divided by the slope of the measured index in β, a secant of the last
    two pairs kept in [:data:`MIN_SLOPE`, 1] (1 with one pair). Design
    points cover only part of the failure domain, so the index measured
    grows more slowly than β (the slope 1 of a linear limit state is the
    most it can be); the floor keeps a noisy secant from a wild step."""
    beta, measured = steps[-1]
    slope = 1.0
    if len(steps) >= 2 and steps[-1][0] != steps[-2][0]:
        slope = (steps[-1][1] - steps[-2][1]) / (steps[-1][0] - steps[-2][0])
        slope = min(max(slope, MIN_SLOPE), 1.0)
    return (beta_aim - measured) / slope


@dataclass
class ReliableDesign:
    """A reliability-based design: the last design solved, its history and
    its certificate."""

    design: DesignResult
    summary: dict

    def __repr__(self) -> str:
        return summaries.reliability_repr(self.summary)

    def _repr_html_(self) -> str:
        """A notebook's table: the design's, with its certificate."""
        return summaries.reliability_html(self.summary)

    def save(self, directory, figures: bool = True):
        """Write design.json (with ``reliability``), design.toml and the
        figures."""
        self.design.summary = self.summary
        return self.design.save(directory, figures=figures)


def reliable_solve(problem: Problem | str | Path, *, verbose: bool = False, progress=None,
                   workers: int | None = None, scheduler: str | None = None) -> ReliableDesign:
    """Solve a design problem with ``[design.reliability]``.

    Parameters
    ----------
    problem : designer.problem.Problem, str or Path
        A design problem with ``[design.reliability]`` and ``[dispersions]``,
        or its file.
    verbose, progress
        As :func:`designer.design.solve.solve`.
    workers : int, optional
        The Monte Carlo runs on a local Dask cluster of this many workers
        (started for each run; default: in this process).
    scheduler : str, optional
        The Monte Carlo runs on the running Dask cluster of this scheduler
        instead. The result does not depend on either.

    Returns
    -------
    ReliableDesign
        ``summary`` is ``design.json`` with ``reliability``: the requirement,
        the loop's history (margin, objective, P and its bound per
        iteration), the certificate and the price of reliability.

    Raises
    ------
    ProblemError
        An invalid file, or a problem without ``[design.reliability]``.
    SolverError
        A Monte Carlo run of non-finite clearances.
    """
    problem = as_problem(problem)
    say = progress or (lambda message: None)
    design = problem.design
    if design is None or design.reliability is None:
        raise ProblemError("design.reliability", "the problem has no [design.reliability] section; "
                           "reliable_solve needs one (docs/reliability.md)", problem.source)
    req = design.reliability
    criteria = contact_criteria(problem)
    level = certificate_confidence(req.confidence)
    spec = problem.dispersion_spec()
    n = max(req.samples or spec.samples, zero_failure_samples(req.max_probability, level))
    n_loop = min(n, max(LOOP_SAMPLE_FACTOR * zero_failure_samples(req.max_probability, req.confidence),
                        MIN_LOOP_SAMPLES))
    chosen = {path for v in design.variables for path in v.paths}
    beta = float(special.ndtri(1.0 - req.max_probability))
    beta_aim = float(special.ndtri(1.0 - AIM * req.max_probability))
    start = time.perf_counter()
    history: list[dict] = []
    directions: list[np.ndarray] = []
    steps: list[tuple[float, float]] = []  # (beta, index measured) of each design-point iteration
    in_nlp: list[bool] = []  # per direction: whether its design point is a scenario of the next NLP
    robust: DesignResult | None = None  # the scenario-robust design (no design-point scenario)
    best: tuple[float, DesignResult, Assessment, Assessment] | None = None  # least costly certified
    result: DesignResult | None = None
    warm: dict | None = None  # the last verified optimum (variable name -> value)
    attempts = 0  # certificates run, each on its own fresh stream
    for iteration in range(req.max_iterations):
        used = [i for i, on in enumerate(in_nlp) if on]
        points = [design_point(spec, directions[i], beta, chosen) for i in used]
        current = with_scenarios(problem, points) if points else problem
        say(f"reliability iteration {iteration + 1}: {len(points)} design-point scenario(s), beta {beta:.4g}")
        # from the last verified optimum: its simulation gives phases and a
        # guess near the new optimum (the problem's own start for the first)
        result = solve(current, verbose=verbose, progress=progress, start=warm)
        s = result.summary
        if warm is not None:
            s["start"] = {"method": "the previous reliability iteration's optimum, simulated",
                          "values": dict(warm)}
        entry = {"iteration": iteration + 1, "beta": beta if points else None,
                 "design_points": points, "status": s["status"], "verified": s["verified"],
                 "objective": s["objective"]["value"], "variables": s["variables"]}
        history.append(entry)
        if robust is None:
            robust = result
        if s["status"] != "optimal" or not s["verified"]:
            entry["note"] = "no verified optimum over these scenarios"
            break
        warm = dict(s["variables"])
        say(f"Monte Carlo of the optimum: {n_loop} samples")
        a = assess(result.optimum, req, n_loop, spec.seed + iteration, workers, criteria,
                   scheduler=scheduler)
        entry.update(a.describe())
        if a.estimate <= req.max_probability and attempts < MAX_CERTIFICATES:  # the certificate decides
            say(f"certificate {attempts + 1} of at most {MAX_CERTIFICATES}: {n} fresh samples")
            attempts += 1
            cert = assess(result.optimum, req, n, spec.seed + attempts * CERTIFICATE_SEED_OFFSET,
                          workers, criteria, level, scheduler=scheduler)
            entry["certificate"] = cert.describe()
            if cert.upper_bound <= req.max_probability:
                if best is None or s["objective"]["value"] < best[0]:
                    best = (s["objective"]["value"], result, cert, a)
                if cert.estimate >= CLOSE_ENOUGH * AIM * req.max_probability or not directions:
                    break  # at the aim (or the robust design already holds)
            a = cert if cert.upper_bound > req.max_probability else a
        # design points with room to spare leave the next NLP (each scenario
        # adds to its build); a failure in their direction brings them back
        base = len(s["scenarios"]) - len(points)
        for i, sc in zip(used, s["scenarios"][base:]):
            slack = min(sc["min_clearance_sim"].values()) - s["margin"]
            in_nlp[i] = slack <= PRUNE_SLACK
        entry["design_points_kept"] = [in_nlp[i] for i in used]
        direction = failure_direction(spec, a, req.margin)
        if direction is not None:
            near = [i for i, d in enumerate(directions) if float(direction @ d) >= SAME_MODE]
            if not near:
                directions.append(direction)
                in_nlp.append(True)
            elif not any(in_nlp[i] for i in near):
                in_nlp[near[0]] = True  # a known mode fails again: back into the NLP
        if len(directions) and points:
            measured = float(special.ndtri(1.0 - max(a.estimate, 0.5 / a.samples)))
            steps.append((beta, measured))
            beta = max(beta + beta_step(steps, beta_aim), 0.0)
    certified = best is not None
    certificate: Assessment | None = None
    final_direction = None
    if best is not None:
        _, result, certificate, loop_run = best
        # the final design's own most probable failure: its certificate's, else its loop run's
        final_direction = failure_direction(spec, certificate, req.margin)
        if final_direction is None:
            final_direction = failure_direction(spec, loop_run, req.margin)
        result.design_toml = with_seed(result.design_toml, certificate.seed)
    assert result is not None and robust is not None  # max_iterations >= 1: one solve at least
    robust_objective = robust.summary["objective"]["value"]
    summary = dict(result.summary)
    summary["reliability"] = {
        "max_probability": req.max_probability,
        "confidence": req.confidence,
        "criteria": criteria,
        "criteria_source": "[design.reliability].criteria" if req.criteria is not None else
        "[clearance].criteria (those the batch evaluator samples)",
        "margin": req.margin,
        "method": "design-point scenarios at reliability index beta along the sampled failure "
                  "directions, beta corrected by Monte Carlo (SORA, scenario form); Monte Carlo on "
                  "the batch evaluator; one-sided Clopper-Pearson bound",
        "zero_failure_samples": zero_failure_samples(req.max_probability, level),
        "certificate": None if certificate is None else {
            **certificate.describe(), "certified": certified},
        "certified": certified,
        # each on a fresh stream, each at the split confidence: the stated
        # confidence holds for the loop, however many were made
        "certificate_attempts": attempts,
        "max_certificates": MAX_CERTIFICATES,
        "certificate_confidence": level,
        # one design's bound: the last design the loop assessed (history has every one)
        "last_upper_bound": next(({"iteration": h["iteration"], "upper_bound": h["upper_bound"]}
                                  for h in reversed(history) if "upper_bound" in h), None),
        "importance": {} if final_direction is None else importance_factors(spec, final_direction),
        "importance_of": None if final_direction is None else
        "the certified design's nearest failing sample (its certificate's, else its loop run's)",
        "history": history,
        "price": {"objective": summary["objective"]["value"], "scenario_robust": robust_objective,
                  "increase": summary["objective"]["value"] - robust_objective,
                  "relative": (summary["objective"]["value"] - robust_objective) / abs(robust_objective)
                  if robust_objective else None},
        "wall_time_s": time.perf_counter() - start,
    }
    summary["requirements"] = requirements.of_design(summary)  # with the probability's
    return ReliableDesign(result, summary)


def with_seed(text: str, seed: int) -> str:
    """``design.toml`` with ``[dispersions] seed`` set to the certificate's
    stream: ``designer montecarlo design.toml`` then re-checks the design on
    the samples that certified it, none of which chose it."""
    import tomlkit

    doc = tomlkit.parse(text)
    if "dispersions" in doc:
        doc["dispersions"]["seed"] = int(seed)
    return tomlkit.dumps(doc)


def reliability_lines(summary: dict) -> list[str]:
    """The terminal summary of ``design.json``'s ``reliability``."""
    rel = summary["reliability"]
    cert = rel["certificate"]
    price = rel["price"]
    out = [f"  reliability: P(contact) <= {rel['max_probability']:g} at {rel['confidence']:.0%} confidence "
           f"({', '.join(rel['criteria'])}): " + ("CERTIFIED" if rel["certified"] else "NOT CERTIFIED"),
           f"    {rel['certificate_attempts']} certificate(s) made of at most {rel['max_certificates']}, "
           f"each at {rel['certificate_confidence']:.2%} (Bonferroni: {rel['confidence']:.0%} for the loop)"]
    if cert is not None:
        out.append(f"    certificate: {cert['failures']} contacts in {cert['samples']} fresh samples "
                   f"(seed {cert['seed']}), estimate {cert['estimate']:.3g}, upper bound {cert['upper_bound']:.3g}")
    unit = OBJECTIVE_UNITS.get(str((summary.get("objective") or {}).get("name")), "")
    out.append(f"    price of reliability: {number(price['objective'], unit, '.6g')} against "
               f"{number(price['scenario_robust'], unit, '.6g')} scenario-robust ({price['relative']:+.1%})"
               if price["relative"] is not None else "")
    if rel["importance"]:
        path, share = next(iter(rel["importance"].items()))
        out.append(f"    the tolerance that drives the risk: {path} ({share:.0%} of the failure direction)")
    out.append(f"    {len(rel['history'])} designs solved, {rel['wall_time_s']:.1f} s")
    return [line for line in out if line]
