"""A NaN clearance is never read as "no collision" (issue 15 item 3):
``NaN < margin`` is False, so counting contacts with it took a NaN for a
clear case. Monte Carlo, the envelope and simulate refuse such results
with :class:`designer.errors.NonFiniteError` (exit 1)."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

import designer
from designer.batch.evaluator import BatchEvaluator
from designer.errors import NonFiniteError
from designer.simulation import run
from designer.studies import envelope as envelope_module
from tests.integration.test_envelope import small_example2

REPO = Path(__file__).resolve().parents[2]


def _poisoned(original):
    def evaluate(self, values, **kw):
        res = original(self, values, **kw)
        for c in res.min_clearance:
            res.min_clearance[c][0, :] = np.nan  # the first case of every block
        return res

    return evaluate


def test_montecarlo_refuses_nan_clearances(monkeypatch):
    problem = designer.load_problem(REPO / "problems" / "config-a-thruster-montecarlo.toml")
    monkeypatch.setattr(BatchEvaluator, "evaluate", _poisoned(BatchEvaluator.evaluate))
    with pytest.raises(NonFiniteError, match="sample 0"):
        designer.montecarlo(problem, samples=100, block=50, worst=0, progress=False, step=2e-3)


def test_envelope_refuses_nan_clearances(monkeypatch):
    problem = designer.problem_from_dict(small_example2(points=(5, 5)))
    monkeypatch.setattr(envelope_module, "BLOCK", 40)
    monkeypatch.setattr(BatchEvaluator, "evaluate", _poisoned(BatchEvaluator.evaluate))
    with pytest.raises(NonFiniteError, match="scenario 1"):
        designer.envelope(problem, progress=False)


def test_simulate_refuses_nan_clearances_and_states():
    problem = designer.load_problem(REPO / "problems" / "config-a-example1-case1.toml")
    result = designer.simulate(problem, estimate_error=False)
    run._require_finite(result)  # a sound result passes
    bad = copy.deepcopy(result.summary)
    bad["strapons"][1]["min_clearance"]["zone"] = float("nan")
    with pytest.raises(NonFiniteError, match="strap-on 2"):
        run._require_finite(run.SimulationResult(**{**vars(result), "summary": bad}))
    states = result.trajectory.copy()
    states[7, 0, 3] = np.inf
    with pytest.raises(NonFiniteError, match="trajectory"):
        run._require_finite(run.SimulationResult(**{**vars(result), "trajectory": states}))
