"""The solve's rules after each NLP and each certificate (designer.design.solve).

They decide between re-phasing, deferring to the certificate, re-solving
and polishing; the bundled problems that reach every branch take a minute
each, so the rules are tested here as the functions the solve calls.
"""

import pytest

from designer.design.solve import MAX_REPHASES, MAX_ROUNDS, RESOLVE_GAIN, after_certificate, polish_start, rephase_step


@pytest.mark.parametrize("changed, seen, verified, rephased, rephases, expected", [
    (False, False, True, False, 0, "keep"),  # the sequence holds
    (True, False, True, False, 0, "rephase"),  # first change: the optimum's own phases
    (True, False, False, False, 0, "rephase"),  # even unverified: the phases are wrong
    (True, True, True, False, 1, "cycle"),  # back to a sequence solved before
    (True, True, True, True, 1, "cycle"),  # (a cycle wins over deferring)
    (True, False, True, True, 1, "defer"),  # re-phased from a verified optimum, changed again
    (True, False, False, True, 1, "rephase"),  # not verified: the certificate cannot judge it
    (True, False, False, False, MAX_REPHASES, "keep"),  # re-phasings spent
])
def test_rephase_step(changed, seen, verified, rephased, rephases, expected):
    assert rephase_step(changed, seen, verified, rephased, rephases) == expected


@pytest.mark.parametrize("certified, improvement, rounds, failed, expected", [
    (True, 0.0005, 0, False, "certified"),
    (False, RESOLVE_GAIN, 0, False, "resolve"),  # a step worth a new NLP
    (False, 0.9 * RESOLVE_GAIN, 0, False, "polish"),  # smaller: seconds on the simulator
    (False, 0.07, MAX_ROUNDS, False, "polish"),  # continuations spent
    (False, 0.07, 0, True, "polish"),  # a re-phased NLP failed already
])
def test_after_certificate(certified, improvement, rounds, failed, expected):
    assert after_certificate(certified, improvement, rounds, failed) == expected


class _Spec:
    objective = "total_impulse"  # exact from the parameters: no simulation needed
    objective_scenario = "worst"


class _Sol:
    def __init__(self, objective, status="optimal", variables=None):
        self.objective, self.status = objective, status
        self.variables = variables or {"x": objective}


class _Better:
    values, best_objective = {"x": 90.0}, 90.0


def _kept(*objectives):
    return [{"objective": v, "values": {"x": v}, "source": f"design {v}"} for v in objectives]


def testpolish_start_keeps_a_verified_optimum_nothing_beats():
    """Verified, no better design from the certificate, and the best kept
    design within the certificate's 0.1 %: the solve's design stands."""
    sol = _Sol(100.0)
    assert polish_start(_Spec, sol, [], True, None, None, _kept(100.0, 99.95), sol) is None


def testpolish_start_takes_the_best_verified_design_met():
    """A kept design more than 0.1 % better than the solve's: polished instead
    (issue 24: a re-phased NLP's 41.77 N m had been dropped for 53.58)."""
    sol = _Sol(100.0)
    values, objective, origin = polish_start(_Spec, sol, [], True, None, None, _kept(100.0, 80.0), sol)
    assert values == {"x": 80.0} and objective == 80.0 and "best verified design met" in origin


def testpolish_start_prefers_the_better_of_certificate_and_kept():
    sol = _Sol(100.0)
    assert polish_start(_Spec, sol, [], True, _Better, None, _kept(95.0), sol)[1] == 90.0
    assert polish_start(_Spec, sol, [], True, _Better, None, _kept(70.0), sol)[1] == 70.0


def testpolish_start_recovers_an_unverified_solve():
    """Nothing verified: the best kept design (an infinite objective must
    not hide it), else the last converged NLP's optimum, else its point."""
    failed = _Sol(50.0, status="failed", variables={"x": 1.0})
    converged = _Sol(60.0, variables={"x": 2.0})
    assert polish_start(_Spec, failed, [], False, None, None, _kept(70.0), converged)[1] == 70.0
    values, objective, origin = polish_start(_Spec, failed, [], False, None, None, [], converged)
    assert values == {"x": 2.0} and objective is None and "optimum" in origin
    values, _, origin = polish_start(_Spec, failed, [], False, None, None, [], None)
    assert values == {"x": 1.0} and "failed" in origin
