"""Rare-event estimators (``designer montecarlo --method``): exact on a
linear limit state, in agreement with plain Monte Carlo on a real design,
reproducible from their seed."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import designer
from designer.cli import main
from designer.studies.montecarlo import montecarlo
from designer.studies.rare_events import estimate, rare_event
from tests.conftest import PROBLEMS

BETA = 4.5
EXACT = 0.5 * math.erfc(BETA / math.sqrt(2))  # Φ(-4.5) = 3.3977e-6
DIRECTION = np.array([0.6, 0.8, 0.0])  # unit: g is linear with |∇g| = 1


def _linear(u: np.ndarray) -> np.ndarray:
    """g(u) = β - a·u in standard normal space: P(g < 0) = Φ(-β) exactly."""
    return BETA - u @ DIRECTION


def test_form_is_exact_on_a_linear_limit_state():
    """FORM's P = Φ(-β) with β the distance to the plane: exact here, to the
    optimiser's tolerance; its design point is β along the plane's normal."""
    est, u_star = estimate(_linear, 3, "form", seed=1)
    assert est.probability == pytest.approx(EXACT, rel=1e-8)
    assert est.beta == pytest.approx(BETA, rel=1e-9)
    assert u_star == pytest.approx(BETA * DIRECTION, abs=1e-6)


@pytest.mark.parametrize("method", ["importance", "subset"])
def test_sampling_estimators_agree_with_the_exact_probability(method):
    """Within three coefficients of variation of Φ(-4.5) (a 3-sigma band of
    the estimator's own spread), with the CoV at most 0.25 (importance
    sampling stops near 0.1; subset's is set by its 10,000 samples per
    level, about 0.2 at 3e-6 once the correlation between its six levels
    is counted, studies/subset.py level_cov)."""
    est, _ = estimate(_linear, 3, method, seed=3)
    assert est.cov <= 0.25
    assert abs(est.probability - EXACT) <= 3 * est.cov * EXACT


def test_estimates_are_reproducible_from_the_seed():
    a, _ = estimate(_linear, 3, "importance", seed=7)
    b, _ = estimate(_linear, 3, "importance", seed=7)
    assert a.probability == b.probability and a.evaluations == b.evaluations


def test_rare_event_estimators_agree_with_plain_monte_carlo():
    """On the scenario-robust thruster design under its tolerances, where
    P(contact) is about 1.3e-2 and plain sampling is affordable: the 95 %
    interval of subset simulation overlaps the exact binomial interval of
    20,000 plain samples, and FORM's estimate lies within a factor 1.5 of
    it (the limit state is not linear). Importance sampling on a
    separation is in the known-probability benchmark, and NAIS on the
    analytic limit states in tests/integration/test_known_probability.py."""
    problem = designer.load_problem(PROBLEMS / "config-a-thruster-montecarlo.toml")
    plain = montecarlo(problem, samples=20000, worst=0, progress=False).document
    lo, hi = plain["ci95"]
    # importance sampling (NAIS) on a separation: benchmarks/known_probability.py
    # (5 of 5 intervals hold a brute-force P, 42 s a run); here subset only
    doc = rare_event(problem, "subset")
    a, b = doc["ci95"]
    assert a <= hi and lo <= b, (doc["ci95"], plain["ci95"])
    form = rare_event(problem, "form")
    assert plain["p_collision"] / 1.5 <= form["probability"] <= plain["p_collision"] * 1.5


def test_cli_method_writes_rare_event_json(tmp_path, capsys):
    out = tmp_path / "rare"
    path = str(PROBLEMS / "config-a-thruster-rare.toml")
    assert main(["montecarlo", path, "--method", "subset", "--out", str(out)]) == 0
    doc = json.loads((out / "rare_event.json").read_text())
    assert doc["method"] == "subset" and doc["probability"] < 1e-6 and doc["cov"] <= 0.35
    assert doc["status"] == "ok" and doc["ci95"][0] < doc["probability"] < doc["ci95"][1]
    assert doc["separations"] == doc["evaluations"] > 0
    assert "P(contact) =" in capsys.readouterr().out
