"""The clearance primitives on hand-built geometries with known answers."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

import designer
from designer.criteria.smooth import (
    point_in_cylinder_frame,
    point_segment_distance,
    segment_segment_distance_2d,
    signed_distance_to_cylinder,
)
from tests.conftest import PROBLEMS, variant


def _sd(point, radius=0.5, forward=10.0, aft=10.0):
    z, rho = point_in_cylinder_frame(ca.DM(point), ca.DM.zeros(3), ca.DM([1.0, 0.0, 0.0]))
    return float(signed_distance_to_cylinder(z, rho, radius, forward, aft))


@pytest.mark.parametrize("point, expected", [
    ([0.0, 0.7, 0.0], 0.2),                  # beside the side wall
    ([3.0, 0.0, -0.5], 0.0),                 # on the wall
    ([0.0, 0.2, 0.0], -0.3),                 # inside, nearer the wall
    ([9.9, 0.0, 0.0], -0.1),                 # inside, nearer the forward face
    ([10.3, 0.1, 0.0], 0.3),                 # beyond the forward face, within the radius
    ([-13.0, 0.0, 4.5], 5.0),                # beyond the aft corner: 3-4-5
])
def test_point_against_finite_cylinder(point, expected):
    assert _sd(point) == pytest.approx(expected, abs=1e-12)


def test_point_against_infinite_cylinder():
    assert _sd([1e4, 0.0, 0.9], forward=math.inf, aft=math.inf) == pytest.approx(0.4, abs=1e-12)
    assert _sd([-1e4, 0.1, 0.0], forward=math.inf, aft=math.inf) == pytest.approx(-0.4, abs=1e-12)


def test_point_segment_distance():
    a, b = ca.DM([0.0, 0.0]), ca.DM([2.0, 0.0])
    assert float(point_segment_distance(ca.DM([1.0, 0.5]), a, b)) == pytest.approx(0.5)
    assert float(point_segment_distance(ca.DM([3.0, 4.0]), a, b)) == pytest.approx(math.hypot(1, 4))
    assert float(point_segment_distance(ca.DM([-3.0, -4.0]), a, b)) == pytest.approx(5.0)


@pytest.mark.parametrize("c, d, expected", [
    ([0.0, 1.0], [2.0, 1.0], 1.0),      # parallel, overlapping span
    ([3.0, 0.0], [5.0, 0.0], 1.0),      # collinear, end to end
    ([1.0, -1.0], [1.0, 1.0], 0.0),     # crossing
    ([2.5, 0.5], [4.0, 3.0], math.hypot(0.5, 0.5)),  # closest at two end points
])
def test_segment_segment_distance_2d(c, d, expected):
    got = float(segment_segment_distance_2d(ca.DM([0.0, 0.0]), ca.DM([2.0, 0.0]), ca.DM(c), ca.DM(d)))
    assert got == pytest.approx(expected, abs=1e-12)


def test_segment_against_enlarged_circle_is_projection_lateral_view():
    """A strap-on segment seen end-on in the lateral view is a point at its
    radial distance r; the core enlarged by d/2 is a circle of D/2 + d/2:
    the lateral view clearance is r - (D + d)/2 (0.1 m for Configuration A
    at t = 0), and the radial view agrees (the strap-on is parallel)."""
    r = designer.simulate(designer.load_problem(PROBLEMS / "config-a-example1-case1.toml"),
                          estimate_error=False)
    parts = r.clearances["projection"].aux["body0"]
    assert parts[0, 0] == pytest.approx(0.1, abs=1e-12)


def test_zone_and_tips_agree_on_the_outline_corners():
    """With tip pairs at the inner corners of the strap-on's outline and a
    core long enough, the pair-of-tips clearance of planar motion is the
    zone clearance (both are the radial gap of the corner facing the core)."""
    p = variant("config-a-example1-case2", {"core.forward_length": "inf", "core.aft_length": "inf"})
    r = designer.simulate(p, estimate_error=False)
    zone = r.clearances["zone"].clearance[:, 0]
    tips = r.clearances["tips"].clearance[:, 0]
    assert np.abs(zone - tips).max() <= 1e-12


def test_six_strapon_verdicts():
    """Paper Fig. 4: six strap-ons, 1 and 3 separating. Both stay clear of
    the core (zone and tips), but the two-plane projection finds each
    striking its attached neighbour (1 hits 2, 3 hits 4), and only the
    projection sees it; attached strap-ons never decide the outcome."""
    r = designer.simulate(designer.load_problem(PROBLEMS / "six-strapons-fig4.toml"))
    s = r.summary
    assert s["outcome"] == "collision"
    by_number = {e["number"]: e for e in s["strapons"]}
    for j, neighbour in ((1, "strap-on 2"), (3, "strap-on 4")):
        e = by_number[j]
        assert e["min_clearance"]["zone"] > 0.05 and e["min_clearance"]["tips"] > 0.05
        assert e["contact"]["criterion"] == "projection"
        assert e["contact"]["location"] == neighbour
        assert e["parts"]["projection"]["core"]["contact_time"] is None
    for j in (2, 4, 5, 6):
        assert not by_number[j]["separating"] and by_number[j]["contact"] is None
    # turning the ring by 120 deg takes strap-on 1 to 3 and its neighbour 2 to 4
    assert by_number[1]["contact"]["time"] == pytest.approx(by_number[3]["contact"]["time"], abs=1e-9)
