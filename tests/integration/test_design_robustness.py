"""A designer that solves the user's problem, not only its own (issue 24).

The bundled spring design (two springs' stiffness, compression and axial
position; least peak core moment) on a coarse mesh (degree 1, 2 intervals,
no refinement) was certified at 70.50 N m, where a plain local search
found 63.28 N m at a scaled distance of 0.068: its optimum sits on a kink
of the peak moment (the preload moment at release and a let-go corner
0.1 s later of equal height, two let-go events 0.3 us apart), where a
first-order check proves little. These tests hold the certificate, the
local search and the solve to what an independent plain local search
finds from the same points.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize

import designer
from designer.design.certificate import IMPROVEMENT, certify
from designer.design.evaluate import Evaluator
from designer.design.local_search import epigraph_search, scaling
from designer.problem.load import load_problem
from designer.problem.scenarios import expand

ROOT = Path(__file__).resolve().parents[2]
SPRING = ROOT / "problems" / "config-a-spring-design.toml"

# The coarse-mesh optimum the previous version certified (design.json of
# that solve): 70.5035 N m, both positions near their bounds.
FALSE_CERTIFICATE = {
    "mechanism.springs.0.stiffness": 111106.8232240262,
    "mechanism.springs.1.stiffness": 200873.6652748904,
    "mechanism.springs.0.compression": 0.0318211547753878,
    "mechanism.springs.1.compression": 0.033130384570427746,
    "mechanism.springs.0.core_point.0": 5.440358107748909,
    "mechanism.springs.1.core_point.0": -2.996185439534132,
}


def _coarse(tmp_path) -> Path:
    text = SPRING.read_text().replace("degree = 3\nintervals = 30",
                                      "degree = 1\nintervals = 2\nmax_refinements = 0")
    assert "max_refinements = 0" in text
    path = tmp_path / "coarse.toml"
    path.write_text(text)
    return path


def plain_slsqp(problem, values: dict, maxiter: int = 60) -> float:
    """The best feasible objective a plain SLSQP (the peak itself, every
    condition an inequality, scipy's finite differences) sees from
    ``values``, in the bounds."""
    spec = problem.design
    names = [v.name for v in spec.variables]
    scale, lo, up = scaling(spec, values)
    ev = Evaluator(problem, expand(problem))
    cache: dict = {}
    best = [np.inf]

    def run(z):
        z = np.clip(z, lo, up)
        if z.tobytes() not in cache:
            e = ev.evaluate(dict(zip(names, (z * scale).tolist())))
            cache[z.tobytes()] = e
            if e.conditions.min() >= 0.0:
                best[0] = min(best[0], e.objective)
        return cache[z.tobytes()]

    z0 = np.array([values[n] for n in names]) / scale
    J0 = run(z0).objective
    minimize(lambda z: run(z).objective / J0, z0, method="SLSQP", bounds=list(zip(lo, up)),
             constraints=[{"type": "ineq", "fun": lambda z: run(z).conditions}],
             options={"maxiter": maxiter})
    return best[0]


def test_certificate_refuses_the_kinked_optimum():
    """At the falsely certified 70.50 N m the certificate's local search
    finds a feasible design more than 0.1 % better: not certified."""
    problem = load_problem(SPRING)
    cert = certify(problem, expand(problem), FALSE_CERTIFICATE)
    assert cert.objective == pytest.approx(70.5035, abs=1e-3)
    assert not cert.certified
    assert cert.best_improvement_found > IMPROVEMENT
    assert cert.local_search is not None and cert.local_search["found"]


def test_local_search_beats_plain_slsqp_at_the_kink():
    """From the same point, with trust radii of at most 0.1, the epigraph
    search walks into the bundled optimum's basin: at most 42.5 N m, 1.7 %
    above the bundled optimum's 41.80 (measured 41.773 in 794 simulations;
    the issue's independent search stopped at 63.28), where plain SLSQP on
    the peak itself stops within 1 % of the start (measured 70.15): the
    peak's kinks stop it."""
    problem = load_problem(SPRING)
    s = epigraph_search(problem, expand(problem), FALSE_CERTIFICATE, radius=0.1)
    assert s.start_objective == pytest.approx(70.5035, abs=1e-3)
    assert s.values is not None and s.objective <= 42.5
    e = Evaluator(problem, expand(problem)).evaluate(s.values)
    assert e.conditions.min() >= 0.0 and e.objective == pytest.approx(s.objective, rel=1e-12)
    assert plain_slsqp(problem, FALSE_CERTIFICATE) > 0.99 * 70.5035


def test_coarse_mesh_solve_is_certified_where_plain_slsqp_cannot_improve(tmp_path):
    """The coarse-mesh solve ends verified and certified at most 63.3 N m
    (issue 24's bound), and a plain SLSQP from its design finds nothing
    0.1 % better."""
    problem = load_problem(_coarse(tmp_path))
    s = designer.solve(problem).summary
    assert s["verified"] and s["status"] == "optimal" and s["optimality"]["certified"]
    value = s["objective"]["value_sim"]
    assert value <= 63.3
    assert plain_slsqp(problem, s["variables"]) >= value * (1 - IMPROVEMENT)


def test_max_seconds_returns_the_best_verified_design(tmp_path):
    """With [design] max_seconds = 1 the thruster design's solve stops
    re-solving and certifying after a second and says so; whatever it
    returns is what its re-simulation found (verified only if verified).
    The overrun is one verification and at most one certificate."""
    text = (ROOT / "problems" / "config-a-thruster-design.toml").read_text()
    text = text.replace('start = "simulation"', 'start = "simulation"\nmax_seconds = 1.0')
    path = tmp_path / "budget.toml"
    path.write_text(text)
    problem = load_problem(path)
    designer.simulate(problem)  # the model compiled before the clock starts
    tic = time.perf_counter()
    s = designer.solve(problem).summary
    wall = time.perf_counter() - tic
    assert s["max_seconds"] == {"limit_s": 1.0, "reached": True}
    assert wall < 15.0
    if s["verified"]:
        kept = [sc["margin_kept_sim"] for sc in s["scenarios"]]
        assert all(kept)


def test_generated_problem_no_worse_than_slsqp_multistart():
    """One problem of benchmarks/design_suite.py (two strap-ons, linear
    springs, least spring energy, 0.5 m end gap): designer's verified value
    is within the certificate's 0.1 % of a plain SLSQP multistart's, or
    better."""
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import design_suite

    data = design_suite.generate(0, 18)[17]
    row = design_suite.run_one(data)
    assert row["designer"]["verified"], row
    assert row["no_worse"], row
