"""Proximity increments of the strap-ons' coefficients (issue 26, phase
2a; docs/aerodynamics.md, "Proximity increments"): a table that vanishes
beyond a gap gives the isolated model there to the last bit; constant
increments give the analytic load on the strap-on and the exact reaction
on the core, so the pair's linear momentum changes by the external forces
only; a trajectory that leaves a table under ``outside = "refuse"`` and
bad tables exit 2 with the key path."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

import designer
from designer.errors import ProblemError
from designer.model.aerodynamics import linear_lookup, multilinear, smooth_weights
from designer.simulation import aerodynamic_loads
from tests.conftest import problem_dict, to_toml, variant
from tests.physics.test_aerodynamics import L, S, _loaded_problem, _zero_body

Q, V = 30.0e3, 800.0  # Pa, m/s
STRAPON = _zero_body(moment_reference_point=[-1.0, 0.05, -0.1], CA0=0.3, CN_alpha=2.0, Cm_alpha=-1.5,
                     Cmq=-20.0)
"""Isolated strap-on coefficients: every term of the isolated load acts."""

VANISHING = {"axes": ["gap", "theta3"], "gap": [0.0, 0.4, 1.0], "theta3": [-5.0, 0.0, 20.0],
             "CN": [[0.5, 0.4, 0.3], [0.2, 0.1, 0.05], [0.0, 0.0, 0.0]],
             "Cm": [[0.1, 0.08, 0.02], [-0.03, 0.04, 0.01], [0.0, 0.0, 0.0]],
             "CY": [[0.02, 0.0, -0.02], [0.01, 0.0, -0.01], [0.0, 0.0, 0.0]]}
"""Increments that vanish from a 1 m gap on (the last row)."""


def _example1(proximity: dict | None, changes: dict | None = None):
    """Example 1 case 1 (side thrusters push the strap-ons out to a gap of
    3.5 m within the 1.5 s window) at q = 30 kPa, α∞ = 2°."""
    aero = {"q": Q, "speed": V, "alpha_deg": 2.0, "strapons": STRAPON}
    if proximity is not None:
        aero["proximity"] = proximity
    return variant("config-a-example1-case1", {"aerodynamics": aero, **(changes or {})})


def test_increments_that_vanish_beyond_a_gap_give_the_isolated_model_there():
    """At every node where both strap-ons are beyond the 1 m gap, the
    right-hand side, the aerodynamic rows and the reaction on the core of
    the model with the table equal the isolated model's at the same state
    bit for bit; nearer the core they differ."""
    with_table = designer.simulate(_example1(VANISHING), estimate_error=False, check_completion=False)
    isolated = designer.simulate(_example1(None), estimate_error=False, check_completion=False)
    traj = with_table.trajectory_solution
    iso = isolated.trajectory_solution
    nodes = traj.nodes()
    gaps = aerodynamic_loads.proximity_rows(traj, nodes)[:, :, 0]  # gap, the first axis [m]
    beyond = np.all(gaps >= 1.0, axis=1)
    assert beyond.sum() > 20 and (~beyond).sum() > 5
    x, mode = traj.states(nodes)
    f, g = traj.compiled.functions, iso.compiled.functions
    for k in range(len(nodes)):
        args_t = (x[k], nodes[k], traj.p, mode[k])
        args_i = (x[k], nodes[k], iso.p, mode[k])
        same = all(np.array_equal(np.asarray(f[name](*args_t)), np.asarray(g[name](*args_i)))
                   for name in ("rhs", "aerodynamics", "disturbance"))
        assert same == bool(beyond[k]), (nodes[k], gaps[k])


CONSTANT = {"CA": 0.05, "CY": -0.12, "CN": 0.3, "Cl": 0.002, "Cm": -0.04, "Cn": 0.03}
R_REF = np.array([1.2, 0.05, -0.1])  # m, the strap-ons' moment reference point


def _constant_problem(changes: dict | None = None):
    """No thrust on any body and no isolated coefficients: constant
    increments (a one-point gap axis) are the only forces but the core's
    thrust."""
    prox = {"axes": ["gap"], "gap": [0.0], **{c: [v] for c, v in CONSTANT.items()}}
    return _loaded_problem({"q": Q, "speed": V, "strapons": _zero_body(moment_reference_point=list(R_REF)),
                            "proximity": prox}, {"problem.duration": 0.6, **(changes or {})})


def test_constant_increments_give_the_analytic_load_and_the_exact_reaction():
    """The strap-on's row is q S (−ΔC_A, ΔC_Y, −ΔC_N) and q S l (ΔC_l,
    ΔC_m, ΔC_n) + r_ref × F (1e-12); the core's reaction (the disturbance
    function, which feeds the core's moment objectives and its loop) is
    −Σ R_j F in core axes with the moment of −R_j F at each reference point
    and −R_j M_ref about the core's centre of mass (1e-12); the pair's
    linear momentum changes by the core's thrust only: m_c a_c + Σ m a_j =
    R_0 (T, 0, 0) at every node (1e-12 of the increments' force), and the
    momentum integrated over the window obeys it (1e-9)."""
    r = designer.simulate(_constant_problem(), estimate_error=False, rtol=1e-12)
    traj = r.trajectory_solution
    p = r.problem
    F = Q * S * np.array([-CONSTANT["CA"], CONSTANT["CY"], -CONSTANT["CN"]])
    M_ref = Q * S * L * np.array([CONSTANT["Cl"], CONSTANT["Cm"], CONSTANT["Cn"]])
    M = M_ref + np.cross(R_REF, F)
    nodes = traj.nodes()
    rows = traj.evaluate("aerodynamics", nodes)[0]
    poses = traj.evaluate("poses", nodes)[0]
    dist = traj.evaluate("disturbance", nodes)[0]
    dx = traj.evaluate("rhs", nodes)[0]
    mc, ms = p.core.mass, p.strapons.mass
    scale = np.linalg.norm(F)
    for k in range(len(nodes)):
        R = [poses[k, b, 3:12].reshape(3, 3, order="F") for b in range(3)]
        x = [poses[k, b, 0:3] for b in range(3)]
        F0, M0 = np.zeros(3), np.zeros(3)
        for j in (1, 2):
            assert np.abs(rows[k, j, 3:6] - F).max() <= 1e-12 * scale
            assert np.abs(rows[k, j, 6:9] - M).max() <= 1e-12 * np.linalg.norm(M)
            F_C = -R[j] @ F
            F0 += R[0].T @ F_C
            M0 += R[0].T @ (-R[j] @ M_ref + np.cross(x[j] + R[j] @ R_REF - x[0], F_C))
        assert np.abs(dist[k, 0:3] - F0).max() <= 1e-12 * scale
        assert np.abs(dist[k, 3:6] - M0).max() <= 1e-12 * np.linalg.norm(M0)
        assert np.abs(rows[k, 0, 3:9] - dist[k]).max() <= 1e-12 * np.linalg.norm(M0)
        momentum_rate = mc * dx[k, 3:6] + ms * (dx[k, 9:12] + dx[k, 22:25])
        assert np.abs(momentum_rate - R[0] @ [p.core.thrust, 0.0, 0.0]).max() <= 1e-12 * scale
    # integrated: Δ(m_c v_c + Σ m v_j) = ∫ R_0 T e1 dt, the core's attitude constant here (rates 0)
    out = traj.evaluate("outputs", [0.0, traj.end])[0]
    pose = traj.evaluate("poses", [0.0, traj.end])[0]
    momentum = [mc * pose[i, 0, 3:12].reshape(3, 3, order="F") @ out[i, 0, 6:9]
                + ms * sum(pose[i, j, 3:12].reshape(3, 3, order="F") @ out[i, j, 6:9] for j in (1, 2))
                for i in (0, 1)]
    R0 = pose[0, 0, 3:12].reshape(3, 3, order="F")
    assert np.abs(R0 - np.eye(3)).max() == 0.0
    change = momentum[1] - momentum[0] - p.core.thrust * traj.end * np.array([1.0, 0.0, 0.0])
    assert np.abs(change).max() <= 1e-9 * ms * np.linalg.norm(out[1, 1, 6:9])
    # the strap-ons did move under the increments alone
    assert np.linalg.norm(out[1, 1, 6:9]) > 0.1


def test_the_uncertainty_factor_scales_every_increment():
    """``[aerodynamics.proximity] factor`` multiplies every ΔC: at t = 0 the
    strap-on's increment load is 0.6 times the nominal one (1e-12), as is
    the core's reaction."""
    def rows(changes):
        traj = designer.simulate(_constant_problem(changes), estimate_error=False).trajectory_solution
        return traj.evaluate("aerodynamics", [0.0])[0][0]

    nominal, scaled = rows({}), rows({"aerodynamics.proximity.factor": 0.6})
    for j in (0, 1, 2):
        assert np.abs(scaled[j, 3:9] - 0.6 * nominal[j, 3:9]).max() <= 1e-12 * np.abs(nominal[j, 3:9]).max()


def test_multilinear_lookup_matches_scipy_and_holds_end_values():
    """Three axes: the simulator's lookup (linear_lookup) gives scipy's
    RegularGridInterpolator inside and the clipped value outside (1e-13:
    the same formula, rounding apart), and the NLP's smooth form
    (tensor-product smooth_weights through multilinear) the table's values
    at its nodes."""
    from scipy.interpolate import RegularGridInterpolator

    axes = [[0.0, 0.4, 1.0], [-5.0, 5.0], [-10.0, 0.0, 3.0, 20.0]]
    rng = np.random.default_rng(3)
    values = rng.normal(size=(3, 2, 4))
    f = RegularGridInterpolator(axes, values)
    for point in ([0.1, 2.0, 1.0], [0.9, -4.0, 15.0], [0.4, 5.0, 0.0], [2.0, -9.0, -30.0]):
        got = float(linear_lookup(point, axes, values.tolist()))
        clipped = [min(max(c, a[0]), a[-1]) for c, a in zip(point, axes)]
        assert got == pytest.approx(float(f(clipped)[0]), rel=1e-13, abs=1e-15)
    node = (2, 0, 1)
    w = [[float(v) for v in smooth_weights(a[i], a)] for i, a in zip(node, axes)]
    assert float(multilinear(w, values.tolist())) == pytest.approx(values[node], rel=1e-14)


def test_outside_refuse_exits_2_with_the_axis_key_path():
    """The strap-ons reach a 3.5 m gap: a table to 1 m refuses the run
    under outside = "refuse" (ProblemError, exit 2) naming
    aerodynamics.proximity.gap; under "hold" the summary says it left."""
    held = designer.simulate(_example1(VANISHING), estimate_error=False, check_completion=False)
    gap = held.summary["strapons"][0]["aerodynamics"]["proximity"]["gap"]
    assert gap["outside"] and gap["max"] > 3.0 and gap["table"] == [0.0, 1.0]
    with pytest.raises(ProblemError) as info:
        designer.simulate(_example1({**VANISHING, "outside": "refuse"}), estimate_error=False,
                          check_completion=False)
    assert info.value.path == "aerodynamics.proximity.gap"
    assert "beyond the table's [0, 1] m" in info.value.message
    inside = {**VANISHING, "outside": "refuse", "gap": [0.0, 0.4, 10.0], "theta3": [-5.0, 0.0, 60.0]}
    designer.simulate(_example1(inside), estimate_error=False, check_completion=False)  # inside: runs


def _with_prox(prox: dict, strapons: dict | None = STRAPON) -> dict:
    data = problem_dict("config-a-example1-case1")
    data["aerodynamics"] = {"q": Q, "speed": V, "proximity": prox}
    if strapons is not None:
        data["aerodynamics"]["strapons"] = strapons
    return data


GOOD = {"axes": ["gap", "axial"], "gap": [0.0, 1.0], "axial": [-2.0, 0.0, 2.0],
        "CN": [[0.1, 0.2, 0.1], [0.0, 0.0, 0.0]]}


@pytest.mark.parametrize(("prox", "path", "words"), [
    ({**GOOD, "gap": [1.0, 0.0]}, "aerodynamics.proximity.gap[1]", "increase strictly"),
    ({**GOOD, "axial": None}, "aerodynamics.proximity.axial", "is missing"),
    ({**GOOD, "theta3": [0.0, 1.0]}, "aerodynamics.proximity.theta3", "leaves 'theta3' out"),
    ({**GOOD, "axes": ["gap", "gap"]}, "aerodynamics.proximity.axes[1]", "twice"),
    ({**GOOD, "axes": ["gap", "radius"]}, "aerodynamics.proximity.axes[1]", "'gap'"),
    ({**GOOD, "CN": [[0.1, 0.2, 0.1]]}, "aerodynamics.proximity.CN", "1 entries but gap has 2"),
    ({**GOOD, "CN": [[0.1, 0.2], [0.0, 0.0, 0.0]]}, "aerodynamics.proximity.CN[0]", "2 entries but axial has 3"),
    ({**GOOD, "CN": [[0.1, math.nan, 0.1], [0.0, 0.0, 0.0]]}, "aerodynamics.proximity.CN[0][1]", "finite"),
    ({**GOOD, "CN": [[0.1, "x", 0.1], [0.0, 0.0, 0.0]]}, "aerodynamics.proximity.CN[0][1]", "a number"),
    ({**GOOD, "CN": [[0.1, 2e4, 0.1], [0.0, 0.0, 0.0]]}, "aerodynamics.proximity.CN[0][1]", "limit"),
    ({**GOOD, "CN": [[0.1, [0.2], 0.1], [0.0, 0.0, 0.0]]}, "aerodynamics.proximity.CN[0][1]", "a number"),
    ({**GOOD, "CN": None}, "aerodynamics.proximity", "gives no coefficient"),
    ({**GOOD, "outside": "clip"}, "aerodynamics.proximity.outside", "hold"),
])
def test_bad_tables_name_the_key_path(prox, path, words):
    prox = {k: v for k, v in prox.items() if v is not None}
    with pytest.raises(ProblemError) as info:
        designer.problem_from_dict(_with_prox(prox))
    assert info.value.path == path, info.value
    assert words in info.value.message, info.value.message


def test_a_table_needs_the_strapons_reference_quantities():
    with pytest.raises(ProblemError) as info:
        designer.problem_from_dict(_with_prox(GOOD, strapons=None))
    assert info.value.path == "aerodynamics.proximity" and "[aerodynamics.strapons]" in info.value.message


def test_command_line_exits_2_with_the_key_path(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text(to_toml(_with_prox({**GOOD, "axial": [0.0, -2.0, 2.0]})), encoding="utf-8")
    done = subprocess.run([sys.executable, "-m", "designer", "check", str(path)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert "aerodynamics.proximity.axial[1]" in done.stderr


def test_the_reaction_joins_the_core_loops_disturbance():
    """Under [core.control] the reaction's moment on the core is part of
    the loop's disturbance: at a state after release, the loop's
    derivatives with the table equal those without it but with
    ``core.control.disturbance_moment`` set to the reaction's moment
    there (1e-12 relative)."""
    prox = {"axes": ["gap"], "gap": [0.0], **{c: [v] for c, v in CONSTANT.items()}}
    aero = {"q": Q, "speed": V, "strapons": _zero_body(moment_reference_point=list(R_REF))}
    window = {"problem.duration": 0.3, "clearance.criteria": ["zone"], "clearance.tips": None}
    r = designer.simulate(variant("config-a-thruster-control", {"aerodynamics": {**aero, "proximity": prox},
                                                               **window}),
                          estimate_error=False, check_completion=False)
    traj = r.trajectory_solution
    t = 0.2
    x, mode = traj.states([t])
    M0 = traj.evaluate("disturbance", [t])[0][0, 3:6]
    assert np.linalg.norm(M0) > 100.0
    base = problem_dict("config-a-thruster-control")["core"]["control"].get("disturbance_moment", [0.0] * 3)
    plain = designer.simulate(variant("config-a-thruster-control", {
        "aerodynamics": aero, "core.control.disturbance_moment": list(np.asarray(base) + M0), **window}),
        estimate_error=False, check_completion=False)
    sl = traj.model.control_slice()
    with_table = np.asarray(traj.compiled.functions["rhs"](x[0], t, traj.p, mode[0])).ravel()[sl]
    p2 = plain.trajectory_solution
    given = np.asarray(p2.compiled.functions["rhs"](x[0], t, p2.p, mode[0])).ravel()[sl]
    assert np.abs(with_table - given).max() <= 1e-12 * np.abs(given).max()
