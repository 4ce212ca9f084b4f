"""Rare-event estimators on limit states of known probability: their
intervals must keep their promise (docs/reliability.md, "Do the intervals
hold?"). The full tables (100 seeds of each analytic case, 10 of the
separation) are ``python benchmarks/known_probability.py``; these are
their CI-sized parts."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, stats

from designer.studies.rare_events import estimate
from designer.studies.subset import subset_simulation

BETA = 3.5
DIM = 4


def _parabolic_probability(kappa: float = 0.2) -> float:
    """P(β + κ(u₂² − 1) − u₁ < 0) by quadrature over u₂ (to 1e-10)."""
    return integrate.quad(lambda x: stats.norm.pdf(x) * stats.norm.sf(BETA + kappa * (x * x - 1)),
                          -12, 12, epsabs=1e-14)[0]


CASES = {
    # a plane: P = Φ(−β)
    "linear": (lambda u: BETA - u[:, 0], stats.norm.sf(BETA)),
    # two failure modes in orthogonal directions: P = 1 − (1 − Φ(−β))²
    "two modes": (lambda u: np.minimum(BETA - u[:, 0], BETA + u[:, 1]), 1 - stats.norm.cdf(BETA) ** 2),
    # a plateau: 99.9 % of samples share g = 1 (a least clearance that is
    # the gap at release), the failures are those of the plane
    "plateau": (lambda u: np.minimum(BETA - u[:, 0], 1.0), stats.norm.sf(BETA)),
    # a curved surface
    "parabolic": (lambda u: BETA + 0.2 * (u[:, 1] ** 2 - 1) - u[:, 0], _parabolic_probability()),
}


@pytest.mark.parametrize("name", list(CASES))
def test_subset_intervals_cover_the_truth(name):
    """20 seeds of subset simulation (2,000 samples per level): the mean is
    within 15 % of the exact P, the seeds' spread is within 1.5 times the
    CoV the runs report, and at least 17 of the 20 95 % intervals hold P
    (a binomial(20, 0.95) count is below 17 with probability 1.6 %; 100
    seeds of each case in the benchmark gave 90-95 of 100)."""
    g, P = CASES[name]
    runs = [subset_simulation(g, DIM, samples=2000, seed=s) for s in range(20)]
    est = np.array([r.probability for r in runs])
    assert all(r.status == "ok" for r in runs)
    assert abs(est.mean() / P - 1) <= 0.15
    assert est.std() / est.mean() <= 1.5 * np.mean([r.cov for r in runs])
    assert sum(r.ci95[0] <= P <= r.ci95[1] for r in runs) >= 17


@pytest.mark.parametrize("name", ["linear", "two modes", "plateau"])
def test_importance_sampling_finds_every_mode(name):
    """NAIS (OpenTURNS) on the same cases, 10 seeds: mean within 15 % and at
    least 8 of 10 intervals holding P. A sampler centred on one design
    point would find half the two-mode probability."""
    g, P = CASES[name]
    runs = [estimate(g, DIM, "importance", seed=s)[0] for s in range(10)]
    est = np.array([r.probability for r in runs])
    assert abs(est.mean() / P - 1) <= 0.15
    assert sum(r.ci95[0] <= P <= r.ci95[1] for r in runs) >= 8
    assert all(r.status == "ok" for r in runs)


def test_form_reports_every_design_point_and_checks_itself():
    """Two orthogonal modes: FORM finds both design points (β each, to
    1e-6), gives Φ(−β) of the first, the union of both tangent half-spaces
    as ``series_probability`` (exact here: the planes are the limit state,
    the modes independent) and a sampling check; Φ(−β) is half the truth,
    within the factor 2 that FORM is held to, so it is ``ok``. On a plane
    whose failure domain FORM cannot see (a limit state that fails in a
    ring around the origin) it says ``unreliable``."""
    g, P = CASES["two modes"]
    est, _ = estimate(g, DIM, "form", seed=2)
    betas = sorted(d["beta"] for d in est.details["design_points"])
    assert betas == pytest.approx([BETA, BETA], abs=1e-6)
    assert est.probability == pytest.approx(stats.norm.sf(BETA), rel=1e-6)
    assert est.details["series_probability"] == pytest.approx(P, rel=1e-4)
    assert est.status == "ok"

    # failure outside a sphere of radius 4.2 in 4-D: every direction is a
    # design point, FORM's Φ(−4.2) is far below the chi-square truth
    def sphere(u):
        return 4.2 - np.linalg.norm(u, axis=1)
    truth = stats.chi2.sf(4.2 ** 2, DIM)
    est, _ = estimate(sphere, DIM, "form", seed=1)
    assert est.probability < truth / 2
    assert est.status == "unreliable" and "factor" in est.reason
    check = est.details["check"]
    assert check["ci95"][0] <= truth <= check["ci95"][1]


SEPARATION_P = 1190 / 2_000_000
"""P(contact) of ``tests/data/known-p-thruster.toml`` (zone, margin 0): 1,190
contacts in 2,000,000 plain samples, computed once (10 Monte Carlo runs of
200,000, seeds 1000-1009; exact 95 % interval [5.62e-4, 6.30e-4])."""


def test_subset_on_a_separation_of_known_probability():
    """Three seeds of subset simulation on the separation (10,000 samples
    per level, about 40,000 separations each): every interval holds the
    brute-force P (the benchmark's 10 seeds give the coverage rate), each
    estimate is within 3 of its own CoVs of it, and the mean is within
    20 % (3 seeds of CoV ~0.1)."""
    from designer import load_problem
    from designer.studies.rare_events import rare_event
    from tests.conftest import PROBLEMS

    problem = load_problem(PROBLEMS.parent / "tests" / "data" / "known-p-thruster.toml")
    runs = [rare_event(problem, "subset", seed=s) for s in range(3)]
    for r in runs:
        assert r["status"] == "ok"
        assert r["ci95"][0] <= SEPARATION_P <= r["ci95"][1]
        assert abs(r["probability"] - SEPARATION_P) <= 3 * r["cov"] * SEPARATION_P
    assert abs(np.mean([r["probability"] for r in runs]) / SEPARATION_P - 1) <= 0.2


def test_lognormal_interval_has_its_coverage():
    """The interval's form: a log-normal estimate with CoV δ lies inside
    [p e^{−1.96σ}, p e^{1.96σ}] (σ² = ln(1 + δ²)) of the truth 95 % of the
    time, to 0.5 % (the estimate is unbiased, so ln p is centred at −σ²/2:
    0.9476 exactly; 200,000 draws add 0.05 %)."""
    from designer.studies.subset import lognormal_interval

    rng = np.random.default_rng(0)
    delta = 0.3
    s = math.sqrt(math.log1p(delta ** 2))
    draws = np.exp(rng.normal(-0.5 * s * s, s, 200_000))  # mean 1, CoV 0.3
    lo, hi = lognormal_interval(1.0, delta)
    inside = np.mean((draws * lo <= 1.0) & (1.0 <= draws * hi))
    assert inside == pytest.approx(0.95, abs=0.005)  # 0.9476: the mean of ln p is −σ²/2, not 0
