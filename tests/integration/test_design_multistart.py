"""Multistart (issue 11, item 4): seeded Latin-hypercube starts, solved in
this process or in worker processes, the best verified and certified
optimum kept.

The test problem is that of tests/integration/test_design.py (one
variable, the bottom thruster's level; one optimum, where the least
clearance reaches the margin): every start must reach it, and the
result must not depend on the number of workers.
"""

from __future__ import annotations

import numpy as np
import pytest

import designer
from designer.design.multistart import latin_hypercube_starts
from tests.integration.test_design import DESIGN, one_variable

PATH = "mechanism.thrusters.1.thrust"


def _problem(n=2, seed=3):
    return one_variable(multistart=n, multistart_seed=seed)


def test_latin_hypercube_is_seeded_and_stratified():
    """The same seed gives the same starts; each of the n equal slices of
    the bound holds exactly one start (a Latin hypercube); another seed
    gives other starts."""
    spec = _problem().design
    a = latin_hypercube_starts(spec, 5, 11)
    assert a == latin_hypercube_starts(spec, 5, 11)
    assert a != latin_hypercube_starts(spec, 5, 12)
    lo, up = DESIGN["variables"][0]["lower"], DESIGN["variables"][0]["upper"]
    x = np.array([s[PATH] for s in a])
    slices = np.floor((x - lo) / (up - lo) * 5).astype(int)
    assert sorted(slices) == [0, 1, 2, 3, 4]


@pytest.fixture(scope="module")
def one_worker():
    return designer.solve(_problem(), workers=1).summary


def test_every_start_is_listed_and_reaches_the_one_optimum(one_worker):
    """Start 0 is the problem's own, then the two drawn ones, each with its
    objective, status and time; all reach the same certified optimum (the
    problem has one), to 1e-6 relative."""
    ms = one_worker["multistart"]
    assert len(ms["starts"]) == 3 and ms["starts"][0]["start"] is None
    assert [s["start"] for s in ms["starts"][1:]] == latin_hypercube_starts(
        _problem().design, 2, 3)
    J = one_worker["objective"]["value"]
    for s in ms["starts"]:
        assert s["status"] == "optimal" and s["verified"] and s["certified"]
        assert s["objective"] == pytest.approx(J, rel=1e-6) and s["wall_time_s"] > 0
    assert one_worker["status"] == "optimal" and one_worker["optimality"]["certified"]


def test_same_result_on_two_workers(one_worker):
    """Two worker processes solve the same starts to the same optima (1e-9
    relative: the same computation in another process) and keep the same
    best, re-solved here from the same values."""
    two = designer.solve(_problem(), workers=2).summary
    for a, b in zip(one_worker["multistart"]["starts"], two["multistart"]["starts"]):
        assert a["start"] == b["start"]
        assert b["objective"] == pytest.approx(a["objective"], rel=1e-9)
    assert two["multistart"]["best"] == one_worker["multistart"]["best"]
    assert two["objective"]["value"] == pytest.approx(one_worker["objective"]["value"], rel=1e-12)
