"""A design with thrust-time curves against brute force (issue 26).

Configuration A (Example 1 case 1) with a tail-off that decays to zero in
0.8 s and a bottom side thruster that lights 0.05 s after its command,
rises in 0.1 s and decays to half: the least bottom-thruster level keeping
a 0.05 m zone margin. The curves' nodes are phase boundaries of the
collocation; the optimum is the level whose simulated minimum clearance
is the margin, which a bisection of forward simulations finds
independently (as tests/integration/test_design.py does without curves).
"""

from __future__ import annotations

import pytest
from scipy.optimize import brentq

import designer
from tests.conftest import variant

MARGIN = 0.05
TAIL = {"time": [0.0, 0.3, 0.8], "factor": [1.0, 0.6, 0.0]}
BOTTOM = {"time": [0.0, 0.1, 0.5], "factor": [0.0, 1.0, 0.5]}
BURN = [0.0, 1.4]
BOTTOM_INTEGRAL = 0.05 + 0.3 + 0.5 * 0.9  # s, ∫ of BOTTOM over the 1.4 s burn
TOP = 4.0e3  # N, the top thruster's constant level over its 1.5 s burn


def _problem():
    design = {"objective": "total_impulse", "criteria": ["zone"], "margin": MARGIN,
              "variables": [{"path": "mechanism.thrusters.1.thrust", "lower": 0.0, "upper": 3.0e4,
                             "initial": 8.0e3, "scale": 1.0e4}],
              "transcription": {"intervals": 16, "degree": 3}}
    return variant("config-a-example1-case1", {
        "design": design, "clearance.criteria": ["zone"], "clearance.tips": None,
        "strapons.thrust.curve": TAIL,
        "mechanism.thrusters.1.burn": BURN, "mechanism.thrusters.1.ignition_delay": 0.05,
        "mechanism.thrusters.1.curve": BOTTOM})


def _min_zone(thrust: float) -> float:
    r = designer.simulate(_problem(), values={"mechanism.thrusters.1.thrust": thrust},
                          estimate_error=False)
    return min(e["min_clearance"]["zone"] for e in r.summary["strapons"])


def test_curve_design_matches_brute_force():
    """Optimal and verified; the level agrees with the bisection to 2 N
    (the margin holds at collocation points only: 1 N of 5 kN without
    curves, test_design.py; the curves' kinks sit on phase boundaries, so
    no interval straddles one); the impulse counts the curve's integral."""
    s = designer.solve(_problem()).summary
    assert s["status"] == "optimal" and s["verified"]
    t_nlp = s["variables"]["mechanism.thrusters.1.thrust"]
    # too much thrust turns the nose in (-0.087 m at 30 kN): the threshold is bracketed near the optimum
    assert _min_zone(1.0e3) < MARGIN < _min_zone(1.2 * t_nlp)
    t_true = brentq(lambda T: _min_zone(T) - MARGIN, 1.0e3, 1.2 * t_nlp, xtol=1e-6)
    assert t_nlp == pytest.approx(t_true, abs=2.0)
    impulse = 2 * (TOP * 1.5 + t_nlp * BOTTOM_INTEGRAL)
    assert s["objective"]["value"] == pytest.approx(impulse, rel=1e-9)
