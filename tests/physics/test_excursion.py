"""Permissible core attitude excursion ζ (paper Eqs. 20-23, Fig. 5),
checked against a brute-force rotation of the core rectangle.

The brute force is pure numpy and shares nothing with
:mod:`designer.criteria.excursion` but the conventions: in the radial
plane (r, h) of a strap-on, the core is the rectangle |r| <= D/2,
-L_a <= h <= L_f; the strap-on the rectangle of width d about its axis
(sin θ3, cos θ3) through (r, h), from -l_a to +l_f. The core is turned
about its centre of mass in steps of 1e-5 rad (ψ > 0 counter-clockwise in
(r, h): aft end toward the strap-on; ψ < 0 forward end toward it) until the
separating-axis test first finds the rectangles touching, then the angle
is bisected to 1e-14 rad.

Tolerance 1e-12 rad: the bisected brute-force angle is exact to 1e-14 rad
plus the roundoff of its separating-axis gaps (coordinates up to 1e4 m for
an "infinite" core: ~1e-12 m over lever arms >= 1 m); the closed form
(circle-segment intersections and atan2) is exact to roundoff (~1e-15 rad)
away from grazing contacts, which these geometries avoid. Observed: at
most 9e-15 rad over all cases here. A wrong contact feature, end or sign
moves ζ by far more (the nearest alternative event in these geometries is
> 1e-3 rad away), so the tests pass only with the right geometry. The
1e-5 rad step can only miss a contact whose overlap interval is shorter
than 1e-5 rad (a grazing one), which none of these is.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

import designer
from designer.criteria import excursion as ex
from tests.conftest import PROBLEMS, variant

STEP = 1e-5  # rad, brute-force rotation step
TOL = 1e-12  # rad, see the module docstring
LONG = 1e4  # m, an "infinite" core in the brute force

# ---------------------------------------------------------------------------
# brute force


def _rect_core(D, Lf, La):
    Lf, La = min(Lf, LONG), min(La, LONG)
    return np.array([[D / 2, -La], [D / 2, Lf], [-D / 2, Lf], [-D / 2, -La]])


def _rect_strapon(r, h, th, d, lf, la):
    a = np.array([np.sin(th), np.cos(th)])
    n = np.array([np.cos(th), -np.sin(th)])
    c = np.array([r, h])
    return np.array([c + s * a + w * n for s, w in ((-la, -d / 2), (lf, -d / 2), (lf, d / 2), (-la, d / 2))])


def _gap(psi, core0, strap):
    """Separating-axis gap [m] of the core turned by each ψ [rad] and the
    strap-on: > 0 apart, <= 0 touching or overlapping."""
    psi = np.atleast_1d(psi)
    c, s = np.cos(psi)[:, None], np.sin(psi)[:, None]
    core = np.stack([c * core0[:, 0] - s * core0[:, 1], s * core0[:, 0] + c * core0[:, 1]], axis=-1)
    e1 = strap[1] - strap[0]
    e2 = strap[2] - strap[1]
    axes = [np.hstack([c, s]), np.hstack([-s, c]),
            np.broadcast_to(e1 / np.linalg.norm(e1), (len(psi), 2)),
            np.broadcast_to(e2 / np.linalg.norm(e2), (len(psi), 2))]
    gap = np.full(len(psi), -np.inf)
    for ax in axes:
        pc = np.einsum("kvi,ki->kv", core, ax)
        ps = strap @ ax.T  # (4, K)
        g = np.maximum(ps.min(axis=0) - pc.max(axis=1), pc.min(axis=1) - ps.max(axis=0))
        gap = np.maximum(gap, g)
    return gap


def brute_force(r, h, th, D, d, lf, la, Lf, La):
    """(ζ_aft, ζ_forward) [rad]: first touching angle turning the core with
    its aft / forward end toward the strap-on, inf if none within half a
    turn, 0 if the bodies touch already."""
    core0, strap = _rect_core(D, Lf, La), _rect_strapon(r, h, th, d, lf, la)
    if _gap(0.0, core0, strap)[0] <= 0:
        return 0.0, 0.0
    out = []
    grid = np.arange(0, int(math.pi / STEP) + 1) * STEP
    chunk = 20_000  # steps scanned at a time (0.2 rad)
    for sign in (+1, -1):
        first = None
        for start in range(1, len(grid), chunk):
            part = grid[start:start + chunk]
            hit = np.nonzero(_gap(sign * part, core0, strap) <= 0)[0]
            if len(hit):
                first = start + hit[0]
                break
        if first is None:
            out.append(math.inf)
            continue
        lo, hi = grid[first - 1], grid[first]
        while hi - lo > 1e-14:
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if _gap(sign * mid, core0, strap)[0] <= 0 else (mid, hi)
        out.append(hi)
    return tuple(out)


def planar(*args) -> dict:
    out = ex.planar_function()(*args)
    res = {k: float(v) for k, v in zip(ex.OUTPUTS, out)}
    for k in ("zeta", "zeta_aft", "zeta_forward"):
        res[k] = float(ex.to_numeric(res[k]))
    return res


# ---------------------------------------------------------------------------
# hand-built geometries: (r, h, θ3, D, d, l_f, l_a, core L_f, core L_a)

INF = math.inf
GEOMETRIES = {
    "config-a-t0": (1.1, 0.0, 0.0, 1.0, 1.0, 6.0, 4.0, 10.0, 10.0),
    "tilted-aft-in": (1.3, -0.3, 0.06, 1.0, 1.0, 6.0, 4.0, 10.0, 10.0),
    "tilted-nose-in": (1.4, 0.2, -0.05, 1.0, 1.0, 6.0, 4.0, 10.0, 10.0),
    "short-aft-core (paper)": (1.1, 0.0, 0.02, 1.0, 1.0, 6.0, 4.0, 10.0, 3.0),
    "short-forward-core (paper, mirrored)": (1.1, 0.0, -0.02, 1.0, 1.0, 6.0, 4.0, 3.0, 10.0),
    "strapon-below-core-end": (1.1, -5.0, 0.01, 1.0, 1.0, 6.0, 4.0, 10.0, 2.0),
    "large-rotation": (2.5, 0.3, 0.1, 1.0, 1.0, 6.0, 4.0, 3.0, 3.0),
    "infinite-core": (1.15, 0.5, 0.03, 1.0, 1.0, 6.0, 4.0, INF, INF),
    "other-diameters": (1.6, 1.0, -0.04, 2.0, 0.6, 5.0, 5.0, 12.0, 8.0),
    "strapon-above-core-cm": (1.1, 8.0, 0.02, 1.0, 1.0, 6.0, 4.0, 10.0, 10.0),
    "aft-unlimited-within-half-turn": (3.5, 0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 3.0, 0.5),
}


@pytest.mark.parametrize("name", list(GEOMETRIES))
def test_matches_brute_force_hand_built(name):
    """Both directions agree with the brute force to 1e-12 rad, and ζ is
    the smaller of the two."""
    g = GEOMETRIES[name]
    res = planar(*g)
    z_aft, z_fwd = brute_force(*g)
    for got, want in ((res["zeta_aft"], z_aft), (res["zeta_forward"], z_fwd)):
        if math.isinf(want):
            assert math.isinf(got)
        else:
            assert got == pytest.approx(want, abs=TOL)
    assert res["zeta"] == min(res["zeta_aft"], res["zeta_forward"]) > 0
    assert res["direction"] == (1 if res["zeta_aft"] <= res["zeta_forward"] else -1)


def test_hand_built_cover_both_events_and_both_ends():
    """The geometries above exercise both kinds of event and both ends (so
    the brute-force agreement is not about one case only), and the contact
    point Q1 is where the turned core touches: the brute-force gap is 0 there."""
    kinds, ends = set(), set()
    for g in GEOMETRIES.values():
        res = planar(*g)
        kinds.add(res["kind"])
        ends.add(res["direction"])
        # Q1 is on the boundary of the turned core and of the strap-on
        psi = res["direction"] * res["zeta"]
        assert abs(_gap(psi, _rect_core(*g[3:4], *g[7:9]), _rect_strapon(*g[:3], *g[4:7]))[0]) < 1e-9
        q1 = np.array([res["contact_r"], res["contact_h"]])
        c, s = math.cos(-psi), math.sin(-psi)
        q = np.array([c * q1[0] - s * q1[1], s * q1[0] + c * q1[1]])  # in the core frame
        D, Lf, La = g[3], min(g[7], LONG), min(g[8], LONG)
        on_core = max(abs(q[0]) - D / 2, q[1] - Lf, -La - q[1])
        assert abs(on_core) < 1e-9  # on the core's outline
        a = np.array([math.sin(g[2]), math.cos(g[2])])
        n = np.array([math.cos(g[2]), -math.sin(g[2])])
        rel = q1 - np.array(g[:2])
        on_strapon = max(abs(rel @ n) - g[4] / 2, rel @ a - g[5], -g[6] - rel @ a)
        assert abs(on_strapon) < 1e-9  # and on the strap-on's
    assert kinds == {ex.KIND_CORE_CORNER, ex.KIND_STRAPON_CORNER}
    assert ends == {1, -1}


def test_unlimited_and_overlap():
    """The strap-on outside the disc swept by the core (core corners at
    sqrt(0.5² + 0.3²) = 0.583 m < 0.6 m, the strap-on's inner face): no
    rotation touches it, ζ = inf both ways (sentinel inside the symbolic
    function). Overlapping bodies: ζ = 0."""
    g = (1.1, 0.0, 0.0, 1.0, 1.0, 6.0, 4.0, 0.3, 0.3)
    res = planar(*g)
    assert math.isinf(res["zeta"]) and math.isinf(res["zeta_aft"]) and math.isinf(res["zeta_forward"])
    assert res["direction"] == 0 and res["kind"] == ex.KIND_NONE
    assert brute_force(*g) == (INF, INF)
    raw = ex.planar_function()(*g)
    assert float(raw[0]) == ex.UNLIMITED
    # just beyond the reach: sqrt(0.5² + L²) = 0.6 at L = 0.3317
    g = (1.1, 0.0, 0.0, 1.0, 1.0, 6.0, 4.0, 0.34, 0.34)
    assert math.isfinite(planar(*g)["zeta"])
    g = (0.95, 0.0, 0.0, 1.0, 1.0, 6.0, 4.0, 10.0, 10.0)  # 0.05 m interpenetration
    res = planar(*g)
    assert res["zeta"] == res["zeta_aft"] == res["zeta_forward"] == 0.0
    assert brute_force(*g) == (0.0, 0.0)


def test_paper_equations_where_they_apply():
    """Where a core corner meets the strap-on's inner face (the paper's
    Fig. 5 situation: the core's end within the strap-on's length), the
    exact ζ is the paper's Eqs. 20-23 (lower root h*; the forward end is
    the mirror image) to roundoff."""
    g = GEOMETRIES["short-aft-core (paper)"]
    res = planar(*g)
    assert res["kind"] == ex.KIND_CORE_CORNER and res["contact_h"] < 0
    assert res["zeta_aft"] == pytest.approx(ex.paper_excursion(*g[:7], g[8], "aft"), abs=1e-12)
    g = GEOMETRIES["short-forward-core (paper, mirrored)"]
    res = planar(*g)
    assert res["kind"] == ex.KIND_CORE_CORNER and res["contact_h"] > 0
    assert res["zeta_forward"] == pytest.approx(ex.paper_excursion(*g[:7], g[7], "forward"), abs=1e-12)
    g = GEOMETRIES["strapon-below-core-end"]
    assert planar(*g)["zeta_aft"] == pytest.approx(ex.paper_excursion(*g[:7], g[8], "aft"), abs=1e-12)


def test_configuration_a_at_t0_by_hand():
    """Configuration A at t = 0: D = d = 1 m, r = 1.1 m, h = 0, θ3 = 0,
    strap-on from -4 m to +6 m, core from -10 m to +10 m.

    The core's corners are 10.01 m from O¹, beyond every strap-on point
    (at most sqrt(1.6² + 6²) = 6.21 m), so the contact is the core's outer
    side (a line at D/2 = 0.5 m from O¹) meeting a strap-on inner corner.
    Nose toward the strap-on, the corner (0.6, 6) at 6.030 m and
    arctan(0.6/6) from the axis is reached when

        ζ_fwd = arctan(0.1) - arcsin(0.5/sqrt(36.36)) = 5.7106° - 4.7565°
              = 0.95418°,

    and aft toward it, the corner (0.6, -4):

        ζ_aft = arctan(0.15) - arcsin(0.5/sqrt(16.36)) = 8.5308° - 7.1012°
              = 1.42987°.

    So ζ(0) = 0.95418° (forward end). The paper's Eqs. 20-23 taken
    literally say "unlimited" here: the corner circle meets the inner face's
    line at h* = -9.99 m, beyond the strap-on's end."""
    zf = math.atan(0.1) - math.asin(0.5 / math.sqrt(36.36))
    za = math.atan(0.15) - math.asin(0.5 / math.sqrt(16.36))
    assert math.degrees(zf) == pytest.approx(0.95418, abs=1e-5)
    assert math.degrees(za) == pytest.approx(1.42987, abs=1e-5)
    res = planar(*GEOMETRIES["config-a-t0"])
    assert res["zeta_forward"] == pytest.approx(zf, abs=1e-14)
    assert res["zeta_aft"] == pytest.approx(za, abs=1e-14)
    assert (res["direction"], res["kind"]) == (-1, ex.KIND_STRAPON_CORNER)
    assert (res["contact_r"], res["contact_h"]) == pytest.approx((0.6, 6.0), abs=1e-12)
    assert math.isinf(ex.paper_excursion(*GEOMETRIES["config-a-t0"][:7], 10.0, "aft"))
    for name in ("config-a-example1-case1", "config-a-springs"):
        hist = ex.excursion_history(_simulation(name).trajectory_solution)
        assert hist["times"][0] == 0.0
        assert hist["zeta"][0] == pytest.approx([zf, zf], abs=1e-12)
        assert hist["zeta_aft"][0] == pytest.approx([za, za], abs=1e-12)


# ---------------------------------------------------------------------------
# trajectories

_SIMS = {}


def _simulation(name, changes=None):
    key = (name, tuple(sorted((changes or {}).items())))
    if key not in _SIMS:
        problem = variant(name, changes) if changes else designer.load_problem(PROBLEMS / f"{name}.toml")
        _SIMS[key] = designer.simulate(problem, estimate_error=False)
    return _SIMS[key]


def _radial_plane_numpy(traj, t):
    """(r, h, θ3) of every strap-on at times t from the model's poses
    (positions and body-to-C matrices), in numpy: (K, N) each."""
    poses = traj.evaluate("poses", t)[0]  # (K, N+1, 12)
    x0, R0 = poses[:, 0, :3], poses[:, 0, 3:].reshape(-1, 3, 3).transpose(0, 2, 1)
    out = []
    for j in range(1, poses.shape[1]):
        xs, Rs = poses[:, j, :3], poses[:, j, 3:].reshape(-1, 3, 3).transpose(0, 2, 1)
        axis = R0[:, :, 0]
        dv = xs - x0
        h = np.sum(dv * axis, axis=1)
        perp = dv - h[:, None] * axis
        r = np.linalg.norm(perp, axis=1)
        s = Rs[:, :, 0]
        th = np.arctan2(np.sum(s * perp, axis=1) / r, np.sum(s * axis, axis=1))
        out.append((r, h, th))
    return [np.stack(v, axis=1) for v in zip(*out)]


TRAJECTORY_CASES = [
    ("config-a-example1-case1", [0.0, 0.2, 0.5, 0.6265461, 1.0, 1.5]),
    ("config-a-springs", [0.0, 0.1, 0.4, 0.8, 1.2, 1.5]),
    ("config-a-example1-case2", [0.3, 0.7, 1.3]),  # 0.7 s: overlapping (ζ = 0)
    ("config-a-example1-case3", [0.5, 0.9]),
]


@pytest.mark.parametrize("name,times", TRAJECTORY_CASES)
def test_matches_brute_force_on_trajectories(name, times):
    """ζ of the compiled function along the bundled problems' trajectories
    agrees with the brute force applied to the strap-ons' poses."""
    r_sim = _simulation(name)
    traj = r_sim.trajectory_solution
    prob = r_sim.problem
    geom = (prob.core.diameter, prob.strapons.diameter, prob.strapons.forward_length,
            prob.strapons.aft_length, prob.core.forward_length, prob.core.aft_length)
    vals = dict(zip(ex.OUTPUTS, traj.evaluate(ex._function(traj), np.array(times))))
    r, h, th = _radial_plane_numpy(traj, np.array(times))
    assert np.allclose(vals["r"], r, atol=1e-12) and np.allclose(vals["h"], h, atol=1e-12)
    assert np.allclose(vals["theta3"], th, atol=1e-12)
    seen_zero = False
    for k in range(len(times)):
        for j in range(traj.model.n):
            want = brute_force(r[k, j], h[k, j], th[k, j], *geom)
            got = ex.to_numeric([vals["zeta_aft"][k, j], vals["zeta_forward"][k, j]])
            assert got == pytest.approx(want, abs=TOL)
            assert ex.to_numeric(vals["zeta"][k, j]) == pytest.approx(min(want), abs=TOL)
            seen_zero |= min(want) == 0
    assert seen_zero == (name == "config-a-example1-case2")


def test_history_minimum():
    """Case 1: the minimum of ζ is located between the nodes (0.566° at
    0.6265 s, aft end toward the strap-on, its inner aft corner against
    the core's side), is no larger than any node value, and ζ is higher
    1 ms either side; it matches the brute force at that time. The overall
    minimum is the smaller of the strap-ons' (equal here: symmetric ring)."""
    traj = _simulation("config-a-example1-case1").trajectory_solution
    hist = ex.excursion_history(traj)
    K, N = hist["zeta"].shape
    assert K == len(traj.nodes()) and N == 2
    e = hist["strapons"][1]
    zmin, tmin = e["min"], e["min_time"]
    assert math.degrees(zmin) == pytest.approx(0.56605, abs=1e-4)
    assert tmin == pytest.approx(0.62655, abs=1e-4)
    assert np.min(np.abs(hist["times"] - tmin)) > 1e-4  # not a node
    assert hist["zeta"][:, 0].min() >= zmin
    z = lambda s: float(traj.evaluate(ex._function(traj), s)[0][0, 0])  # noqa: E731
    assert z(tmin - 1e-3) > zmin and z(tmin + 1e-3) > zmin
    assert e["at_min"]["direction"] == 1 and e["at_min"]["kind"] == ex.KIND_STRAPON_CORNER
    at = e["at_min"]
    g = traj.model.problem
    want = brute_force(at["r"], at["h"], at["theta3"], g.core.diameter, g.strapons.diameter,
                       g.strapons.forward_length, g.strapons.aft_length,
                       g.core.forward_length, g.core.aft_length)
    assert zmin == pytest.approx(min(want), abs=TOL)
    assert hist["min"] == min(hist["strapons"][j]["min"] for j in (1, 2))
    assert hist["min_strapon"] in (1, 2)
    assert hist["strapons"][2]["min"] == pytest.approx(zmin, abs=1e-9)


def test_contact_time_is_zone_contact_time():
    """Case 2: ζ first reaches 0 when the strap-on's aft corner reaches the
    core's side (within the core's length, so exactly the zone criterion's
    contact), located to 1e-7 s."""
    r_sim = _simulation("config-a-example1-case2")
    hist = ex.excursion_history(r_sim.trajectory_solution)
    t_zone = r_sim.clearances["zone"].strapons[1].contact["time"]
    e = hist["strapons"][1]
    assert e["min"] == 0.0
    assert e["min_time"] == pytest.approx(t_zone, abs=2e-7)
    s = ex.summary_entries(hist)
    assert s["strapons"][1]["permissible_excursion_limit"] == "contact"
    assert s["core"]["permissible_excursion_min_deg"] == 0.0


def test_summary_entries_json_safe():
    """Finite: degrees, time, the end and the event. Unlimited (a core too
    short to reach the strap-ons): null degrees and time, limit
    "unlimited"; the document is strict JSON (no inf, no nan)."""
    s = ex.summary_entries(ex.excursion_history(_simulation("config-a-springs").trajectory_solution))
    assert s["core"]["permissible_excursion_min_deg"] == pytest.approx(0.954179257, abs=1e-8)
    assert s["core"]["permissible_excursion_min_time"] == 0.0
    e = s["strapons"][1]
    assert e["permissible_excursion_limit"] == "forward"
    assert e["permissible_excursion_event"] == "strapon_corner"
    json.dumps(s, allow_nan=False)

    short = _simulation("config-a-example1-case1", {"core.forward_length": 0.3, "core.aft_length": 0.3})
    hist = ex.excursion_history(short.trajectory_solution)
    assert np.all(np.isinf(hist["zeta"]))
    assert math.isinf(hist["min"]) and hist["min_time"] is None and hist["min_strapon"] is None
    s = ex.summary_entries(hist)
    assert s["core"] == {"permissible_excursion_min_deg": None, "permissible_excursion_min_time": None,
                         "permissible_excursion_strapon": None}
    for e in s["strapons"].values():
        assert e["permissible_excursion_min_deg"] is None
        assert e["permissible_excursion_limit"] == "unlimited"
    json.dumps(s, allow_nan=False)


def test_infinite_core_is_the_long_core():
    """A core of infinite length ("inf") gives the same ζ history as the
    20 m core of Configuration A, whose ends never bind (the contacts are
    strap-on corners against the core's side)."""
    a = ex.excursion_history(_simulation("config-a-example1-case1").trajectory_solution)
    b = ex.excursion_history(_simulation("config-a-example1-case1",
                                         {"core.forward_length": "inf",
                                          "core.aft_length": "inf"}).trajectory_solution)
    assert np.array_equal(a["times"], b["times"])
    assert np.allclose(a["zeta"], b["zeta"], atol=1e-12, rtol=0)
    assert math.isinf(b["geometry"]["core_aft_length"])


def test_symbolic_entry_points():
    """``permissible_excursion`` gives one SX per strap-on and is the first
    output of ``build``."""
    import casadi as ca

    traj = _simulation("config-a-springs").trajectory_solution
    model = traj.model
    x, t, mode = model.x, model.t, model.mode
    bodies = model.bodies(model.effective_state(x, t, mode), t, mode)
    zs = ex.permissible_excursion(model, bodies)
    assert len(zs) == model.n
    f = ca.Function("z", [x, t, model.p, mode], [ca.vertcat(*zs)])
    xs, modes = traj.states([0.4])
    want = ex.build(model)(xs[0], 0.4, traj.p, modes[0])[0]
    assert np.allclose(np.array(f(xs[0], 0.4, traj.p, modes[0])), np.array(want), atol=0, rtol=0)


def test_plot(tmp_path):
    """The figure draws the history it is given: ζ(t) of every separating
    strap-on in degrees, the minimum marked where the history puts it; an
    unlimited history (core too short to reach) says so instead of a curve."""
    from designer.plots.excursion import plot_excursion

    hist = ex.excursion_history(_simulation("config-a-example1-case1").trajectory_solution)
    fig = plot_excursion(hist)
    lines = fig.axes[0].get_lines()
    z1 = np.degrees(hist["zeta"][:, 0])
    assert np.allclose(lines[0].get_xdata(), hist["times"]) and np.allclose(lines[0].get_ydata(), z1)
    entry = hist["strapons"][hist["min_strapon"]]
    marks = [ln for ln in lines if ln.get_marker() == "o"]
    assert any(ln.get_xdata()[0] == entry["min_time"]
               and ln.get_ydata()[0] == pytest.approx(math.degrees(entry["min"]), abs=1e-12) for ln in marks)
    assert plot_excursion(hist, filename=tmp_path / "excursion.png") == tmp_path / "excursion.png"
    short = _simulation("config-a-example1-case1", {"core.forward_length": 0.3, "core.aft_length": 0.3})
    fig = plot_excursion(ex.excursion_history(short.trajectory_solution))
    assert "unlimited excursion throughout" in [t.get_text() for t in fig.axes[0].texts]
