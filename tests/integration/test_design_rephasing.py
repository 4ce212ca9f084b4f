"""Re-phasing (issue 11, item 2) and what binds (item 5).

The test problem: Example 1 case 1 with the bottom thruster cut off at
1.0 s, and two design variables, the top thruster's cut-off time (starting
at 1.4 s, after the bottom one's) and the bottom thruster's level, for the
least total impulse keeping a 0.05 m zone margin. Burning the top
thruster for the whole window is not needed: the optimum cuts it off at
about 0.4 s, *before* the bottom one. The start's phases put the top
cut-off after the bottom one, and an NLP that keeps them can only bring
the two cut-offs together (about 18,064 N s); re-phasing from the
optimum's simulation reaches the other order.
"""

from __future__ import annotations

import pytest

import designer
from designer.design.phases import phases_of
from tests.conftest import variant

TOP_CUT = "mechanism.thrusters.0.burn.1"
BOTTOM = "mechanism.thrusters.1.thrust"
BOTTOM_CUT = 1.0  # s


def _problem():
    design = {"objective": "total_impulse", "criteria": ["zone"], "margin": 0.05,
              "start": "simulation",
              "variables": [{"path": TOP_CUT, "lower": 0.05, "upper": 1.5, "initial": 1.4,
                             "scale": 1.0},
                            {"path": BOTTOM, "lower": 0.0, "upper": 2e4, "initial": 8e3,
                             "scale": 1e4}],
              "transcription": {"intervals": 12, "degree": 3}}
    return variant("config-a-example1-case1", {
        "design": design, "clearance.criteria": ["zone"], "clearance.tips": None,
        "mechanism.thrusters.1.burn": [0.0, BOTTOM_CUT]})


@pytest.fixture(scope="module")
def solved():
    return designer.solve(_problem())


def test_rephasing_reaches_the_other_event_order(solved):
    """The first solve keeps the start's order and is told its optimum
    separates otherwise (mesh_history); after re-phasing the top thruster
    is cut off before the bottom one, in the NLP's phases and in the
    re-simulation alike, and the impulse is that of the levels and times
    (exact formula) and about a quarter lower than with the start's order."""
    s = solved.summary
    assert s["status"] == "optimal" and s["verified"] and s["optimality"]["certified"]
    first = s["mesh_history"][0]
    assert first["event_sequence_agrees"] is False
    assert s["mesh_history"][-1]["event_sequence_agrees"] is True
    top_cut, level = s["variables"][TOP_CUT], s["variables"][BOTTOM]
    assert top_cut < BOTTOM_CUT - 0.1
    impulse = 2 * (4.0e3 * top_cut + level * BOTTOM_CUT)  # two strap-ons, burns from 0
    assert s["objective"]["value"] == pytest.approx(impulse, rel=1e-9)
    assert s["objective"]["value"] < 0.8 * first["objective"]
    ends = [ph.end for ph in phases_of(solved.verification[0].trajectory_solution)]
    assert ends[0] == pytest.approx(top_cut, abs=1e-9)  # the first event: the top cut-off
    assert ends[1] == pytest.approx(BOTTOM_CUT, abs=1e-9)


def test_summary_says_what_binds(solved):
    """design.json lists the margin per scenario: achieved value (the
    re-simulated least clearance), active (the margin binds an impulse
    optimum), and its multiplier, whose sum over scenarios is
    d(objective)/d(margin)."""
    s = solved.summary
    rows = [c for c in s["conditions"] if c["condition"] == "clearance_margin"]
    assert len(rows) == len(s["scenarios"]) == 1
    row = rows[0]
    # the same simulation; the two minimum searches refine to ~1e-9 m
    assert row["value"] == pytest.approx(s["scenarios"][0]["min_clearance_sim"]["zone"], abs=1e-8)
    assert row["active"] and row["value"] >= row["bound"] == 0.05
    assert row["multiplier"] == pytest.approx(s["sensitivity"]["objective_per_margin"], rel=1e-9)
    assert row["multiplier"] > 0  # a larger margin costs impulse
    from designer.design.report import lines

    text = "\n".join(lines(s))
    assert "certified on the simulator" in text and "clearance_margin" in text
    assert "active in 1 of 1" in text
