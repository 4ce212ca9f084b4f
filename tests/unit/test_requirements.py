"""The requirements table (designer.results.requirements): every
requirement a problem file states against the value a run achieved, a
passing and a failing one of each kind, failed first."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from designer.results import requirements as req

RESULTS = Path(__file__).resolve().parents[2] / "results"


def _json(path: str) -> dict:
    return json.loads((RESULTS / path).read_text(encoding="utf-8"))


def _by_name(rows, start: str) -> dict:
    return next(r for r in rows if r["name"].startswith(start))


def test_requirement_margin_and_pass_both_senses():
    at_least = req.requirement("gap", 0.52, 0.5, "m", ">=")
    assert at_least["margin"] == pytest.approx(0.02) and at_least["pass"] is True
    assert req.requirement("gap", 0.48, 0.5, "m", ">=")["pass"] is False
    at_most = req.requirement("rate", 0.3, 0.2, "rad/s", "<=")
    assert at_most["margin"] == pytest.approx(-0.1) and at_most["pass"] is False
    # on the bound to the verification's 1e-6: met, not failed by rounding
    assert req.requirement("gap", 0.5 - 1e-8, 0.5, "m", ">=")["pass"] is True
    assert req.requirement("P", None, 1e-3, "", "<=")["pass"] is None


def test_simulation_clear_passes_and_collision_fails_first():
    clear = req.of_simulation(_json("config-a-example1-case1/summary.json"))
    assert all(r["pass"] for r in clear)
    zone = _by_name(clear, "clearance (zone)")
    assert zone["value"] == pytest.approx(0.04418, abs=5e-6) and zone["limit"] == 0.0
    hit = req.of_simulation(_json("config-a-example1-case2/summary.json"))
    assert all(r["pass"] is False for r in hit)
    assert _by_name(hit, "clearance (zone)")["margin"] == pytest.approx(-0.07453, abs=5e-6)


def test_inconclusive_separation_fails_while_every_clearance_passes():
    rows = req.of_simulation(_json("config-a-black-box/summary.json"))
    assert rows[0]["name"].startswith("separation complete") and rows[0]["pass"] is False
    assert all(r["pass"] for r in rows[1:])


def test_design_constraints_and_margin():
    rows = req.of_design(_json("config-a-spring-design/design.json"))
    names = [r["name"] for r in rows]
    assert any(n.startswith("clearance (zone) ≥ 0.05 m") for n in names)
    gap = _by_name(rows, "radial gap at the window's end")
    assert gap["pass"] is True and gap["limit"] == 0.5  # active: on its bound
    assert not any("window_end" in n for n in names)  # a condition of the method, not of the file
    # the same design held to a gap it misses
    doc = _json("config-a-spring-design/design.json")
    for c in doc["conditions"]:
        if c["condition"] == "final_radial_gap":
            c["bound"] = 0.6
    failed = req.of_design(doc)
    assert failed[0]["name"].startswith("radial gap") and failed[0]["pass"] is False
    assert failed[0]["margin"] == pytest.approx(-0.1, abs=1e-6)


def test_upper_bounds_and_completion_per_scenario():
    doc = {"criteria": ["zone"], "scenarios": [{"values": {}, "separation_complete_sim": True},
                                               {"values": {}, "separation_complete_sim": False}],
           "conditions": [{"condition": "max_final_rate", "scenario": 0, "strapon": 1, "bound": 0.2,
                           "value": 0.15, "unit": "rad/s"},
                          {"condition": "max_core_moment", "scenario": 1, "strapon": None,
                           "bound": 100.0, "value": 120.0, "unit": "N m"}]}
    rows = req.of_design(doc)
    assert _by_name(rows, "body rate")["pass"] is True
    assert _by_name(rows, "peak core moment")["margin"] == pytest.approx(-20.0)
    assert _by_name(rows, "separation complete in every scenario")["pass"] is False
    assert [r["pass"] for r in rows][:2] == [False, False]  # failed first


def test_reliability_requirement():
    rows = req.of_design(_json("config-a-thruster-reliability/design.json"))
    p = _by_name(rows, "P(contact)")
    assert p["pass"] is True and p["value"] <= p["limit"] == 1.35e-3
    mc = _json("config-a-thruster-montecarlo/montecarlo.json")
    met = req.of_montecarlo(mc, 0.02)[0]
    missed = req.of_montecarlo(mc, 1.35e-3)[0]
    assert met["pass"] is True and missed["pass"] is False
    assert req.of_montecarlo(mc)[0]["pass"] is None  # no limit stated: not judged


def test_comparison_rows_per_design():
    rows = req.of_comparison(_json("comparison-example1/comparison.json"))
    failed = [r["name"] for r in rows if r["pass"] is False]
    assert any(n.startswith("config-a-example1-case2") for n in failed)
    assert all(not n.startswith("config-a-thruster-design") for n in failed)
    assert req.lines(rows)[1].lstrip().startswith("FAIL")
