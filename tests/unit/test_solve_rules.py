"""The solve's rules after each NLP and each certificate (designer.design.solve).

They decide between re-phasing, deferring to the certificate, re-solving
and polishing; the bundled problems that reach every branch take a minute
each, so the rules are tested here as the functions the solve calls.
"""

import pytest

from designer.design.solve import MAX_REPHASES, MAX_ROUNDS, RESOLVE_GAIN, after_certificate, rephase_step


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
