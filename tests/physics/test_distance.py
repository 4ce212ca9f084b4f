"""The exact 3-D distance criterion (coal) and its smooth capsule form.

Geometry first, on hand-built cylinders with closed-form answers (gaps and
penetration depths), then on simulations: against the zone criterion where
both are exact (planar motion, long core), against the zone where the core
is short (a finite core is inside the infinite one), and the smooth form
against the exact one.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize, minimize_scalar

import designer
import designer.criteria
from designer.criteria import distance as dist
from tests.conftest import variant

TOL = 2e-8  # m, what the checked coal answers are held to
EX = np.array([1.0, 0.0, 0.0])
EY = np.array([0.0, 1.0, 0.0])
EZ = np.array([0.0, 0.0, 1.0])


def sd(a, b):
    """Signed distance, checked to be symmetric."""
    ab, ba = dist.signed_distance(a, b), dist.signed_distance(b, a)
    assert ab == pytest.approx(ba, abs=TOL)
    return ab


def tilted_strapon(r, theta, phi=0.0, h=0.0, lf=6.0, la=4.0, d=1.0):
    """A strap-on of Configuration A beside a core along X: centre of mass
    at distance r from the axis in the radial plane at angle phi about X,
    height h, tilted by theta in that plane (positive: nose outward)."""
    e_r = np.array([0.0, math.cos(phi), math.sin(phi)])
    axis = math.cos(theta) * EX + math.sin(theta) * e_r
    com = h * EX + r * e_r
    return dist.cylinder(com + axis * (lf - la) / 2, axis, lf + la, d)


def zone_clearance(r, theta, D=1.0, d=1.0, lf=6.0, la=4.0):
    """Paper Eq. 18: exact for an infinite core and planar geometry."""
    l = la if theta > 0 else lf
    return r - D / 2 - (l * math.sin(abs(theta)) + d / 2 * math.cos(theta))


LONG_CORE = dist.cylinder(np.zeros(3), EX, 2 * dist.INFINITE_LENGTH, 1.0)


# --------------------------------------------------------------------------
# Hand-built geometries with known answers


@pytest.mark.parametrize("gap", [0.3, 0.1, 1e-3, 1e-5, 0.0])
def test_parallel_cylinders_gap_is_centre_distance_less_radii(gap):
    a = dist.cylinder([0.0, 0.0, 0.0], EX, 10.0, 1.0)
    b = dist.cylinder([2.0, 0.5 + 0.3 + gap, 0.0], EX, 4.0, 0.6)
    assert sd(a, b) == pytest.approx(gap, abs=TOL)


@pytest.mark.parametrize("depth", [1e-6, 1e-3, 0.05, 0.3])
def test_parallel_overlap_is_the_penetration_depth(depth):
    """Side by side the cheapest escape is sideways, by the overlap."""
    a = dist.cylinder([0.0, 0.0, 0.0], EX, 10.0, 1.0)
    b = dist.cylinder([1.0, 0.0, 0.5 + 0.3 - depth], EX, 6.0, 0.6)
    assert sd(a, b) == pytest.approx(-depth, abs=TOL)


@pytest.mark.parametrize("gap", [0.2, 1e-4, 0.0, -1e-4, -0.1])
def test_crossed_cylinders(gap):
    """Perpendicular axes one above the other: gap = offset - radii (and
    the same penetration depth below zero: the escape is along the common
    normal)."""
    a = dist.cylinder([0.0, 0.0, 0.0], EX, 8.0, 1.0)
    b = dist.cylinder([1.0, -0.5, 0.5 + 0.4 + gap], EY, 5.0, 0.8)
    assert sd(a, b) == pytest.approx(gap, abs=TOL)


@pytest.mark.parametrize("gap", [0.25, 1e-3, -0.02])
def test_end_face_against_side_and_against_end_face(gap):
    # core-like cylinder along X ending at x = 5; a cylinder along Y lying
    # across its end face, its side at x = 5 + gap
    a = dist.cylinder([0.0, 0.0, 0.0], EX, 10.0, 1.0)
    b = dist.cylinder([5.0 + gap + 0.3, 0.2, -0.1], EY, 4.0, 0.6)
    assert sd(a, b) == pytest.approx(gap, abs=TOL)
    # coaxial, end face to end face
    c = dist.cylinder([5.0 + gap + 2.0, 0.1, 0.0], EX, 4.0, 0.6)
    assert sd(a, c) == pytest.approx(gap, abs=TOL)


@pytest.mark.parametrize("theta", [-0.12, -0.05, 0.03, 0.1])
@pytest.mark.parametrize("phi", [0.0, 0.7])
@pytest.mark.parametrize("gap", [0.1, 1e-3, 1e-6, 0.0, -1e-3, -0.05])
def test_tilted_strapon_corner_against_core_side(theta, phi, gap):
    """The strap-on's nose or aft rim against a long core: the zone formula
    is exact here (planar), and so is its negative value as a penetration
    depth: the radial translation by it separates the bodies, and the
    support bound along the radial direction equals it."""
    r = gap - zone_clearance(0.0, theta)  # the zone clearance is `gap`
    s = tilted_strapon(r, theta, phi, h=0.7)
    assert zone_clearance(r, theta) == pytest.approx(gap, abs=1e-15)
    assert sd(s, LONG_CORE) == pytest.approx(gap, abs=TOL)


@pytest.mark.parametrize("rho, expected", [(1.1, lambda g: math.hypot(0.1, g)),
                                           (0.3, lambda g: g)])
@pytest.mark.parametrize("g", [0.5, 0.05, 0.0])
def test_strapon_beyond_the_core_end(rho, expected, g):
    """A parallel strap-on entirely aft of the core's aft face by g: rim to
    rim when they do not face each other (radial offset 1.1 m: radial gap
    0.1 m), face to face when they do (offset 0.3 m)."""
    core = dist.body_cylinder(np.zeros(3), np.eye(3), 1.0, 10.0, 10.0)  # x in [-10, 10]
    s = dist.body_cylinder([-10.0 - g - 6.0, rho, 0.0], np.eye(3), 1.0, 6.0, 4.0)
    assert sd(s, core) == pytest.approx(expected(g), abs=TOL)


@pytest.mark.parametrize("depth", [1e-4, 0.01, 0.2])
def test_coaxial_end_overlap_depth(depth):
    """Coaxial cylinders overlapping by depth along the axis: the escape is
    axial (sideways would need the sum of the radii)."""
    a = dist.cylinder([0.0, 0.0, 5.0], EZ, 10.0, 1.0)
    b = dist.cylinder([0.0, 0.0, 15.0 - depth], EZ, 10.0, 1.0)
    assert sd(a, b) == pytest.approx(-depth, abs=TOL)


def test_body_cylinder_maps_body_x1_to_the_axis_and_inf_to_one_km():
    th = 0.3
    R = np.array([[math.cos(th), -math.sin(th), 0.0],
                  [math.sin(th), math.cos(th), 0.0],
                  [0.0, 0.0, 1.0]])
    c = dist.body_cylinder([1.0, 2.0, 3.0], R, 1.0, 6.0, 4.0)
    np.testing.assert_allclose(c.axis, R[:, 0], atol=1e-15)
    np.testing.assert_allclose(c.centre, np.array([1.0, 2.0, 3.0]) + R[:, 0], atol=1e-15)
    assert (c.half_length, c.radius) == (5.0, 0.5)
    np.testing.assert_allclose(c.rotation.T @ c.rotation, np.eye(3), atol=1e-15)
    assert np.linalg.det(c.rotation) == pytest.approx(1.0)
    core = dist.body_cylinder(np.zeros(3), np.eye(3), 1.0, math.inf, 10.0)
    assert core.half_length == pytest.approx((dist.INFINITE_LENGTH + 10.0) / 2)
    np.testing.assert_allclose(core.centre, [(dist.INFINITE_LENGTH - 10.0) / 2, 0, 0])


def test_pose_rows_give_the_cylinders():
    """``poses`` rows: position, then R_CB column by column."""
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    row = np.concatenate([[1.0, 2.0, 3.0], R.flatten(order="F")])
    poses = np.stack([np.concatenate([np.zeros(3), np.eye(3).flatten()]), row])[None]
    core, s = dist.pose_cylinders(poses, (1.0, math.inf, math.inf, 0.8, 6.0, 4.0))[0]
    np.testing.assert_allclose(s.axis, [0.0, 1.0, 0.0])
    np.testing.assert_allclose(s.centre, [1.0, 3.0, 3.0])
    assert s.radius == 0.4 and core.half_length == dist.INFINITE_LENGTH


def test_local_piece_changes_nothing():
    s = tilted_strapon(1.3, 0.08, 0.4, h=250.0)
    piece = dist.local_piece(LONG_CORE, s)
    assert piece.half_length < 30
    lo = np.dot(piece.centre, EX) - piece.half_length
    hi = np.dot(piece.centre, EX) + piece.half_length
    assert lo < 250.0 - 6.0 - 1 and hi > 250.0 + 6.0 + 1
    assert dist.signed_distance(s, LONG_CORE) == pytest.approx(
        zone_clearance(1.3, 0.08), abs=TOL)
    # near a real end face the piece keeps it
    core = dist.cylinder(np.zeros(3), EX, 100.0, 1.0)
    s = dist.cylinder([53.0, 0.0, 0.0], EX, 4.0, 1.0)
    piece = dist.local_piece(core, s)
    assert np.dot(piece.centre, EX) + piece.half_length == pytest.approx(50.0)
    assert dist.signed_distance(s, core) == pytest.approx(1.0, abs=TOL)


# --------------------------------------------------------------------------
# Against an independent support-function reference, and coal itself


def reference_signed_distance(a, b):
    """max over unit n of -(h_a(n) + h_b(-n)), by a dense set of directions
    refined by Nelder-Mead from the best few (independent of the module)."""
    def h(c, n):
        un = n @ c.axis
        return n @ c.centre + c.half_length * np.abs(un) + \
            c.radius * np.sqrt(np.maximum(1 - un**2, 0))

    i = np.arange(4000) + 0.5
    polar, az = np.arccos(1 - 2 * i / 4000), np.pi * (1 + 5**0.5) * i
    dirs = np.stack([np.cos(az) * np.sin(polar), np.sin(az) * np.sin(polar), np.cos(polar)], 1)
    vals = -(h(a, dirs) + h(b, -dirs))
    best = -np.inf
    for n0 in dirs[np.argsort(-vals)[:6]]:
        x = n0
        for _ in range(3):
            res = minimize(lambda v: (h(a, v / np.linalg.norm(v)) + h(b, -v / np.linalg.norm(v))),
                           x, method="Nelder-Mead",
                           options={"xatol": 1e-13, "fatol": 1e-15, "maxiter": 5000})
            x = res.x / np.linalg.norm(res.x)
        best = max(best, -res.fun)
    return best


def random_pairs(n, seed):
    rng = np.random.default_rng(seed)
    core = dist.cylinder(np.zeros(3), EX, 20.0, 1.0)
    out = []
    for _ in range(n):
        axis = EX + rng.normal(size=3) * rng.choice([0.01, 0.1, 1.0])
        c = np.array([rng.uniform(-12, 12), *rng.normal(size=2)])
        c[1:] *= rng.uniform(0.3, 1.6) / np.linalg.norm(c[1:])
        out.append((core, dist.cylinder(c, axis, 10.0, 1.0)))
    return out


def test_random_poses_against_the_support_reference():
    pairs = random_pairs(40, seed=0)
    n_overlap = 0
    for core, s in pairs:
        ref = reference_signed_distance(core, s)
        n_overlap += ref < 0
        assert dist.signed_distance(s, core) == pytest.approx(ref, abs=1e-7)
    assert 10 < n_overlap < 35  # both kinds are exercised


def test_what_coal_alone_returns():
    """coal's raw answers, as documented in the module: exact apart bodies
    (1e-8 m) away from contact, EPA's negative value the true penetration
    depth, and an inexact answer right at contact (which the module's
    check catches and replaces)."""
    solver = dist.DistanceSolver()
    for gap in (0.1, 1e-3, -1e-3, -0.05):  # nose rim against the core side
        s = tilted_strapon(gap - zone_clearance(0.0, -0.05), -0.05, 0.3)
        core = dist.local_piece(LONG_CORE, s)
        d, n = solver.coal_distance(s, core)
        assert d == pytest.approx(gap, abs=1e-7)
        assert np.linalg.norm(n) == pytest.approx(1.0)
    # touching: coal says apart by ~1e-6 m; the checked answer is exact
    s = tilted_strapon(-zone_clearance(0.0, 0.03), 0.03, 0.3)
    core = dist.local_piece(LONG_CORE, s)
    raw, _ = solver.coal_distance(s, core)
    assert 1e-7 < raw < 1e-5
    assert solver(s, LONG_CORE) == pytest.approx(0.0, abs=TOL)


# --------------------------------------------------------------------------
# Smooth form


def exact_segment_distance(p, u, lo, hi, q, w, wlo, whi):
    def to_segment(s):
        x = p + s * u - q
        t = min(max(x @ w, wlo), whi)
        return np.linalg.norm(x - t * w)

    res = minimize_scalar(to_segment, bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-12})
    return min(res.fun, to_segment(lo), to_segment(hi))


def test_smooth_segment_distance_is_a_tight_lower_bound():
    import casadi as ca

    P, U, Q, W = (ca.SX.sym(n, 3) for n in "puqw")
    B = ca.SX.sym("b", 4)
    f = ca.Function("f", [P, U, Q, W, B],
                    [dist.smooth_segment_distance(P, U, B[0], B[1], Q, W, B[2], B[3])])
    rng = np.random.default_rng(3)
    for k in range(300):
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        w = u + rng.normal(size=3) * [0.0, 1e-8, 1e-4, 1e-2, 1.0][k % 5]  # parallel to crossed
        w /= np.linalg.norm(w)
        p, q = rng.normal(size=3) * 3, rng.normal(size=3) * 3
        b = [-rng.uniform(0, 5), rng.uniform(0, 5), -rng.uniform(0, 8), rng.uniform(0, 8)]
        exact = exact_segment_distance(p, u, b[0], b[1], q, w, b[2], b[3])
        smooth = float(f(p, u, q, w, b))
        assert exact - dist.SMOOTHING_BOUND - 1e-9 <= smooth <= exact + 1e-9


def test_capsule_conservatism_at_a_tilted_corner():
    """Beside the core's side the capsule misses the cylinder's rim corner
    by (d/2)(1 - cos θ), and the smoothing takes at most SMOOTHING_BOUND."""
    import casadi as ca

    from designer.model.dynamics import Body

    for theta in (-0.1, 0.02, 0.15):
        r = 1.3 + 6 * abs(theta)
        s = tilted_strapon(r, theta, 0.4, h=1.0)
        R = s.rotation @ dist._LOCAL_TO_BODY.T  # back to body axes
        com = s.centre - s.axis * 1.0
        z = ca.SX.zeros(3)
        sb = Body(ca.SX(ca.DM(com)), z, ca.SX(ca.DM(R)), z, ca.SX.zeros(4))
        cb = Body(ca.SX.zeros(3), z, ca.SX.eye(3), z, ca.SX.zeros(4))
        smooth = float(ca.evalf(dist.smooth_pair_clearance(sb, 6.0, 4.0, 0.5,
                                                           cb, 1e3, 1e3, 0.5)))
        exact = dist.signed_distance(s, LONG_CORE)
        capsule = exact - 0.5 * (1 - math.cos(theta))
        assert capsule - dist.SMOOTHING_BOUND <= smooth <= capsule + 1e-12


# --------------------------------------------------------------------------
# On simulations


@pytest.fixture(scope="module")
def registered():
    with pytest.MonkeyPatch.context() as mp:
        mp.setitem(designer.criteria.CRITERIA, "distance", dist)
        yield


@pytest.fixture(scope="module")
def runs(registered):
    """Example 1 cases with zone and distance: as given (10 m + 10 m core),
    with an "inf" core, and case 1 with a core shorter than the strap-on
    reaches aft."""
    out = {}
    for case in (1, 2, 3):
        for core in ("given", "inf"):
            changes = {"clearance.criteria": ["zone", "distance"]}
            if core == "inf":
                changes.update({"core.forward_length": "inf", "core.aft_length": "inf"})
            out[case, core] = designer.simulate(
                variant(f"config-a-example1-case{case}", changes), estimate_error=False)
    out[1, "short"] = designer.simulate(variant("config-a-example1-case1", {
        "clearance.criteria": ["zone", "distance"], "core.aft_length": 3.0}),
        estimate_error=False)
    return out


def test_zone_and_distance_agree_for_a_long_core_in_plane(runs):
    """θ2 = 0 and a long core: zone is exact there (its negative values are
    penetration depths, see the corner test), so the two agree everywhere;
    the 1 km core stands for the infinite one."""
    for case in (1, 2, 3):
        r = runs[case, "inf"]
        z, d = r.clearances["zone"], r.clearances["distance"]
        assert np.max(np.abs(z.clearance - d.clearance)) < 1e-7
        for s in r.summary["strapons"]:
            mc = s["min_clearance"]
            assert mc["distance"] == pytest.approx(mc["zone"], abs=1e-7)
            assert s["min_clearance_time"]["distance"] == pytest.approx(
                s["min_clearance_time"]["zone"], abs=1e-5)
    # case 1 is clear by 4.4 cm, case 2 collides (the paper's verdicts)
    assert runs[1, "inf"].summary["strapons"][0]["min_clearance"]["distance"] == \
        pytest.approx(0.04418, abs=1e-5)
    for j in (1, 2):
        hz = runs[2, "inf"].clearances["zone"].strapons[j].contact
        hd = runs[2, "inf"].clearances["distance"].strapons[j].contact
        assert hd["time"] == pytest.approx(hz["time"], abs=1e-6)
        assert hd["location"] == "core"


def test_the_given_core_is_long_enough_for_example1(runs):
    """The 20 m core of Example 1 reaches past the strap-ons throughout."""
    for case in (1, 2, 3):
        a = runs[case, "given"].clearances["distance"].clearance
        b = runs[case, "inf"].clearances["distance"].clearance
        assert np.max(np.abs(a - b)) < 1e-7


def test_a_short_core_only_adds_clearance(runs):
    """A finite core is inside the infinite one: the distance is never less
    than the (infinite-core) zone clearance, and more once the strap-on's
    aft end hangs past the core's aft face."""
    r = runs[1, "short"]
    z, d = r.clearances["zone"].clearance, r.clearances["distance"].clearance
    assert np.all(d >= z - 1e-9)
    assert np.max(d - z) > 1e-3


def test_location_and_parts(runs):
    r = runs[3, "given"]
    h = r.clearances["distance"]
    model = r.trajectory_solution.model
    assert dist.location({k: v[-1] for k, v in h.aux.items()}, 1, model) == "core"
    assert set(h.strapons[1].parts) == {"core", "strap-on 2"}  # not itself
    assert h.strapons[1].parts["core"]["min_clearance"] == pytest.approx(
        h.strapons[1].min_clearance, abs=1e-12)
    np.testing.assert_array_equal(h.aux["body1"][:, 0], dist.FAR)
    np.testing.assert_allclose(h.aux["body2"][:, 0], h.aux["body1"][:, 1])
    aux = {"body0": np.array([0.5, 0.2]), "body1": np.array([dist.FAR, -0.1]),
           "body2": np.array([-0.1, dist.FAR])}
    assert dist.location(aux, 1) == "strap-on 2"
    assert dist.location(aux, 2) == "strap-on 1"


def test_strapons_side_by_side_at_start(registered):
    """Six strap-ons on r = 1.1 m: neighbours start 2 r sin(π/6) - d = 0.1 m
    apart, parallel, and every strap-on 0.1 m from the core."""
    p = variant("six-strapons-fig4", {"clearance.criteria": ["distance"], "problem.duration": 0.02,
                                      "problem.output_step": 0.01})
    r = designer.simulate(p, estimate_error=False)
    h = r.clearances["distance"]
    gap = 2 * p.strapons.radius * math.sin(math.pi / 6) - p.strapons.diameter
    for j in range(1, 7):
        for k in (j % 6 + 1, (j - 2) % 6 + 1):
            assert h.aux[f"body{k}"][0, j - 1] == pytest.approx(gap, abs=TOL)
        assert h.aux["body0"][0, j - 1] == pytest.approx(0.1, abs=TOL)
    assert h.aux["body4"][0, 0] == pytest.approx(2 * 1.1 - 1.0, abs=TOL)


def test_smooth_form_against_the_exact_distance(runs):
    """Along the trajectories: never above the exact distance to the core,
    and below it by at most the capsule's (d/2)(1 - cos θ3) at the strap-on
    ends plus SMOOTHING_BOUND (3.0 mm). build_smooth and the registry's
    smooth rows give the same."""
    import casadi as ca

    for case in (1, 2, 3):
        for core in ("given", "inf"):
            r = runs[case, core]
            traj = r.trajectory_solution
            model = traj.model
            f = dist.build_smooth(model)
            t = traj.nodes()
            x, mode = traj.states(t)
            smooth = np.array([np.asarray(f(x[i], t[i], traj.p, mode[i])).ravel()
                               for i in range(len(t))])
            exact = r.clearances["distance"].aux["body0"]
            theta3 = r.clearances["zone"].aux["theta3"]
            capsule = 0.5 * (1 - np.cos(theta3))
            assert np.all(smooth <= exact + 1e-9)
            assert np.all(exact - smooth <= capsule + dist.SMOOTHING_BOUND + 1e-9)
    # the rows for designer.criteria.build_smooth: core first, then others
    bodies = model.bodies(model.effective_state(model.x, model.t, model.mode), model.t, model.mode)
    rows = dist.smooth(model, bodies)
    assert [len(row) for row in rows] == [2, 2]
    g = ca.Function("g", [model.x, model.t, model.p, model.mode], [ca.vertcat(*rows[0])])
    i = len(t) // 2
    v = np.asarray(g(x[i], t[i], traj.p, mode[i])).ravel()
    assert v[0] == pytest.approx(smooth[i, 0], abs=1e-12)
    assert v[1] <= r.clearances["distance"].aux["body2"][i, 0] + 1e-9
