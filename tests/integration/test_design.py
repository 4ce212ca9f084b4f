"""The collocation designer against the forward simulator and brute force.

The test problem: Configuration A (Example 1), tail-off thrust 35 kN, one
design variable — the bottom thruster's level — chosen for the least total
impulse keeping a 0.05 m zone margin. Its optimum is the smallest level
whose simulated minimum clearance is exactly the margin, which a bisection
of forward simulations finds independently.
"""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy.optimize import brentq

import designer
from tests.conftest import PROBLEMS, variant

MARGIN = 0.05
DESIGN = {
    "objective": "total_impulse",
    "criteria": ["zone"],
    "margin": MARGIN,
    "variables": [{"path": "mechanism.thrusters.1.thrust", "lower": 0.0, "upper": 2.0e4,
                   "initial": 6.0e3, "scale": 1.0e4}],
    "transcription": {"intervals": 16, "degree": 3},
}


def one_variable(**changes):
    design = {**DESIGN, **changes}
    return variant("config-a-example1-case1", {"design": design, "clearance.criteria": ["zone"],
                                               "clearance.tips": None})


@pytest.fixture(scope="module")
def solved():
    return designer.solve(one_variable())


def _min_zone(thrust):
    r = designer.simulate(one_variable(), values={"mechanism.thrusters.1.thrust": thrust},
                          estimate_error=False)
    return min(e["min_clearance"]["zone"] for e in r.summary["strapons"])


def test_optimum_matches_brute_force(solved):
    """The optimum is where the simulated minimum clearance reaches the
    margin (impulse grows with the level, clearance falls as it drops).
    The NLP keeps the margin at its collocation points only, so it may sit
    a hair below the continuous-time threshold: with 16 intervals of degree
    3 by 0.3 N of 5 kN; 1 N is allowed (2e-4 relative)."""
    s = solved.summary
    assert s["status"] == "optimal" and s["verified"]
    t_nlp = s["variables"]["mechanism.thrusters.1.thrust"]
    t_true = brentq(lambda T: _min_zone(T) - MARGIN, 4.0e3, t_nlp * 1.2, xtol=1e-6)
    assert t_nlp == pytest.approx(t_true, abs=1.0)
    impulse = 2 * (4.0e3 + t_nlp) * 1.5  # two strap-ons, both thrusters, 1.5 s
    assert s["objective"]["value"] == pytest.approx(impulse, rel=1e-9)


def test_collocation_states_agree_with_simulation(solved):
    """The NLP's states at every collocation point agree with the forward
    simulation of the optimum to 1e-4 m (positions) — the transcription and
    the simulator integrate the same model."""
    t, X = solved.nlp.states[0]
    traj = solved.verification[0].trajectory_solution
    x_sim, _ = traj.states(np.clip(t, 0, traj.end))
    model = traj.model
    cols = [0, 1, 2] + [c for j in range(1, model.n + 1)
                        for c in range(model.strapon_slice(j).start, model.strapon_slice(j).start + 3)]
    assert np.abs(X[:, cols] - x_sim[:, cols]).max() <= 1e-4
    # and the NLP's least clearance is the simulation's, to the same order
    s = solved.summary["scenarios"][0]
    assert s["min_clearance_nlp"]["zone"] == pytest.approx(s["min_clearance_sim"]["zone"], abs=1e-4)


def test_other_starting_points_reach_the_same_optimum(solved):
    """Starting from either side of the optimum gives the same objective
    to 1e-6 relative."""
    J = solved.summary["objective"]["value"]
    for start in (4.5e3, 12.0e3):
        v = [{**DESIGN["variables"][0], "initial": start}]
        other = designer.solve(one_variable(variables=v)).summary
        assert other["status"] == "optimal"
        assert other["objective"]["value"] == pytest.approx(J, rel=1e-6)


def test_margin_multiplier_matches_finite_differences(solved):
    """d(objective)/d(margin) from the NLP's multipliers agrees with central
    differences of re-solved optima at margin ± 2 mm (to 2 %: the optimum's
    curvature in the margin and the mesh both enter the difference)."""
    eps = 2e-3
    J, m = [], []
    for s in (-1, 1):
        out = designer.solve(one_variable(margin=MARGIN + s * eps)).summary
        J.append(out["objective"]["value"])
        # the NLP's own margin: the margin plus the back-off that closed
        # the clearance's dip between collocation points
        m.append(MARGIN + s * eps + out["mesh_history"][-1]["margin_backoff"])
    fd = (J[1] - J[0]) / (m[1] - m[0])
    assert solved.summary["sensitivity"]["objective_per_margin"] == pytest.approx(fd, rel=0.02)


def test_infeasible_margin_is_reported(tmp_path):
    """A margin above the gap the strap-ons start with (0.1 m) cannot be
    met: IPOPT says infeasible, the report says which constraint, and the
    command exits with 1."""
    r = designer.solve(one_variable(margin=0.15))
    s = r.summary
    assert s["status"] == "infeasible" and not s["verified"]
    assert s["violated"] and "zone clearance >= margin" in s["violated"][0]["constraint"]
    from tests.conftest import to_toml

    path = tmp_path / "infeasible.toml"
    import tomllib

    with open(PROBLEMS / "config-a-example1-case1.toml", "rb") as fh:
        base = tomllib.load(fh)
    base["clearance"] = {"criteria": ["zone"], "margin": 0.0}
    base["design"] = {**DESIGN, "margin": 0.15}
    path.write_text(to_toml(base))
    run = subprocess.run([sys.executable, "-m", "designer", "solve", str(path), "--out",
                          str(tmp_path / "out"), "--no-figures"], capture_output=True, text=True)
    assert run.returncode == 1
    assert "infeasible" in run.stderr
    assert (tmp_path / "out" / "design.json").exists()


def test_solve_writes_design_files(tmp_path, solved):
    """design.json holds the documented fields (docs/conventions.md §5); design.toml is the problem with the
    optimum filled in: it loads, and simulating it reproduces the verified
    clearance."""
    import json

    solved.save(tmp_path, figures=False)
    doc = json.loads((tmp_path / "design.json").read_text())
    assert set(doc) >= {"problem", "status", "verified", "objective", "variables", "scenarios", "solver"}
    assert doc["solver"]["name"] == "ipopt" and doc["solver"]["iterations"] > 0
    assert set(doc["scenarios"][0]) >= {"values", "min_clearance_nlp", "min_clearance_sim"}
    (tmp_path / "design.toml").write_text(solved.design_toml)
    reloaded = designer.problem_from_dict(__import__("tomllib").loads(solved.design_toml))
    value = reloaded.mechanism.thrusters[1].thrust
    assert value == pytest.approx(doc["variables"]["mechanism.thrusters.1.thrust"], rel=1e-12)
    r = designer.simulate(reloaded, estimate_error=False)
    least = min(e["min_clearance"]["zone"] for e in r.summary["strapons"])
    assert least == pytest.approx(doc["scenarios"][0]["min_clearance_sim"]["zone"], abs=1e-6)


@pytest.mark.parametrize("initial", [3.0e3, 12.0e3])
def test_convex_start_keeps_the_margin_and_lowers_the_objective(initial):
    """The cvxpy start (sequential convex steps on the simulator): from a
    level that misses the margin it reaches one that keeps it; from one
    with impulse to spare it lowers the impulse and keeps the margin. Its
    clearances are the simulator's exact ones, so "kept" is checked by a
    fresh simulation (to the 1e-6 m the start itself allows)."""
    from designer.design.convex_start import convex_start

    problem = one_variable(variables=[{**DESIGN["variables"][0], "initial": initial}])
    path = "mechanism.thrusters.1.thrust"
    out = convex_start(problem, [{}], {path: initial})
    r = out.report
    assert r["worst_margin_violation_end_m"] <= 1e-6
    assert _min_zone(out.values[path]) >= MARGIN - 1e-6
    if initial > 6e3:
        assert r["worst_margin_violation_start_m"] == 0.0
        assert r["objective_end"] < r["objective_start"]
    else:
        assert r["worst_margin_violation_start_m"] > 1e-3


def _min_excursion(thrust):
    r = designer.simulate(one_variable(), values={"mechanism.thrusters.1.thrust": thrust},
                          estimate_error=False)
    return r.summary["core"]["permissible_excursion_min_deg"]


def test_min_excursion_constraint_matches_brute_force():
    """With the zone margin at 0 and a 0.75 deg least permissible core
    excursion (Eqs. 20-23) required, the least bottom-thruster level is
    where the simulated minimum excursion reaches 0.75 deg (it grows with
    the level between 5 and 6 kN, case 1 giving 0.566 deg). The NLP holds
    it at the collocation points and a back-off covers the dips between
    them, so the verified optimum sits within 0.5 % of the threshold,
    above it."""
    problem = one_variable(margin=0.0, constraints={"min_excursion_deg": 0.75})
    s = designer.solve(problem).summary
    assert s["status"] == "optimal" and s["verified"]
    t_nlp = s["variables"]["mechanism.thrusters.1.thrust"]
    t_true = brentq(lambda T: _min_excursion(T) - 0.75, 5.0e3, 6.0e3, xtol=1e-6)
    assert t_true - 1e-6 <= t_nlp <= t_true * 1.005
    assert _min_excursion(t_nlp) >= 0.75


SIX = "six-strapon-spring-design"


def _six_model_and_scenarios():
    from designer.problem import scenarios as scenario_mod
    from designer.simulation.trajectory import compiled_model

    problem = designer.load_problem(PROBLEMS / f"{SIX}.toml")
    model = compiled_model(problem).model
    return problem, model, scenario_mod.expand(problem)


def test_copies_are_strapons_a_ring_symmetry_maps_onto_each_other():
    """Opposite pairs released together with equal springs are copies (a
    half turn maps the ring onto itself): 4, 5, 6 stand for nothing new.
    One strap-on's springs 10 % weaker break every symmetry: the core
    drifts sideways and 2 and 5, equal in their own values, no longer move
    alike, so every strap-on carries its own constraints."""
    from designer.design.nlp import representatives
    from designer.model.symmetry import ring_turns as ring_symmetries

    _, model, scenarios = _six_model_and_scenarios()
    nominal, weak = (model.parameter_vector(v) for v in scenarios)
    assert ring_symmetries(model, nominal) == {3}
    assert representatives(model, nominal) == [1, 2, 3]
    assert ring_symmetries(model, weak) == set()
    assert representatives(model, weak) == [1, 2, 3, 4, 5, 6]


def test_simultaneous_releases_are_one_phase_condition():
    """The releases of an opposite pair are one condition on the phase's end
    (two equal rows would make the constraint Jacobian lose rank); releases
    whose times differ through a design variable stay two conditions."""
    import casadi as ca

    from designer.design.nlp import distinct_event_times

    _, model, _ = _six_model_and_scenarios()
    p_num = model.parameter_vector()
    z = ca.MX.sym("z")
    pair = [("release", 2, None), ("release", 5, None)]
    p = ca.vertcat(*[float(v) for v in p_num])
    assert len(distinct_event_times(model, p, z, pair)) == 1
    i = model.index["strapons.release_delay.4"]
    p_var = ca.vertcat(*[z if k == i else float(v) for k, v in enumerate(p_num)])
    assert len(distinct_event_times(model, p_var, z, pair)) == 2


def _initial_imbalance(v):
    """Peak core moment of the weak-spring scenario when it falls at
    release: strap-on 1's springs 10 % weaker leave 0.1 of its springs'
    moment about the core's centre of mass unbalanced (3.0 and -2.0 m)."""
    k0, k1 = v["mechanism.springs.0.stiffness"], v["mechanism.springs.1.stiffness"]
    r0, r1 = v["mechanism.springs.0.compression"], v["mechanism.springs.1.compression"]
    return 0.1 * abs(3.0 * k0 * r0 - 2.0 * k1 * r1)


def test_six_strapon_weak_scenario_converges_on_a_coarse_mesh():
    """The six-strap-on design's weak-spring scenario alone (84 states once
    all are released, fifteen phases, two of them 1e-7 s long) on a coarse
    mesh: IPOPT converges in few iterations to the optimum of the start's event
    sequence (not the real problem's: see
    test_six_strapon_spring_design_is_optimal_and_verified), whose
    peak is the imbalance at release (mesh independent): 20 iterations,
    about 4 s (22 and 40 s before the state reduction and the phases' start
    variables). With IPOPT's default MUMPS pivot threshold the same solve
    took 83 iterations and 6.5 minutes (about 14 factorisations per
    iteration, see nlp.MUMPS_PIVTOL). The full solve is
    test_six_strapon_spring_design_is_optimal_and_verified."""
    from designer.design.nlp import solve_nlp
    from designer.problem.paths import numeric_leaves, problem_data

    problem, _, scenarios = _six_model_and_scenarios()
    leaves = numeric_leaves(problem_data(problem))
    start = {v.name: leaves[v.name] for v in problem.design.variables}
    sol = solve_nlp(problem, scenarios[1:], start, intervals=4)
    assert sol.status == "optimal" and sol.iterations <= 40
    assert sol.objective == pytest.approx(_initial_imbalance(sol.variables), rel=1e-6)
    assert sol.objective == pytest.approx(331.536, rel=1e-3)


def test_six_strapon_spring_design_is_optimal_and_verified():
    """The bundled six-strap-on design (both scenarios, 30 intervals on
    Radau points, 12,386 variables). The first NLP keeps the start's event
    sequence and stops at 331.5 N m, where the weak strap-on's aft spring
    lets go just as the third pair is released; its re-simulation separates
    otherwise, and the
    certificate finds feasible designs below it. The result is verified
    and certified at or below the 304 N m a derivative-free search found
    (issue 11), with every margin and the 0.5 m end gap kept in both
    re-simulations. About 25 s (in the suite since the state reduction
    made it affordable: it was the one slow test)."""
    r = designer.solve(designer.load_problem(PROBLEMS / f"{SIX}.toml"))
    s = r.summary
    assert s["status"] == "optimal" and s["verified"] and s["optimality"]["certified"]
    assert all(sc["margin_kept_sim"] for sc in s["scenarios"])
    assert s["mesh_history"][0]["objective"] == pytest.approx(331.536, rel=1e-3)
    assert s["mesh_history"][0]["event_sequence_agrees"] is False
    assert s["objective"]["value_sim"] <= 304.0
    gaps = [c for c in s["conditions"] if c["condition"] == "final_radial_gap"]
    assert len(gaps) == 12 and min(c["value"] for c in gaps) >= 0.5
    assert s["scenarios"][0]["peak_core_moment_sim"] < 1e-6  # opposite pairs cancel


def test_convex_start_keeps_design_constraints():
    """The convex start sees ``[design.constraints]`` too: with the margin
    at 0 and a 0.75 deg least permissible core excursion asked for, a
    start at 3 kN (below the 5-6 kN where the excursion reaches 0.75 deg)
    is moved to a level whose fresh simulation keeps the excursion, to the
    linearisation's accuracy (0.5 % of the bound)."""
    from designer.design.convex_start import convex_start

    problem = one_variable(margin=0.0, constraints={"min_excursion_deg": 0.75},
                           variables=[{**DESIGN["variables"][0], "initial": 3.0e3}])
    path = "mechanism.thrusters.1.thrust"
    out = convex_start(problem, [{}], {path: 3.0e3})
    assert out.report["worst_violation_start"] > 0.1  # well short at the start
    assert _min_excursion(3.0e3) < 0.75
    assert _min_excursion(out.values[path]) >= 0.75 * (1 - 5e-3)


def test_moment_phases_get_the_intervals_the_moment_needs():
    """With a moment objective the intervals go where the core moment
    changes. In the weak-spring scenario the first spring phase (0.09 s
    of the 1.5 s window, where the moment rises towards its peak) gets at
    least twice its share by time, the free flight (no moment) less;
    without a moment reference the shares are the durations'."""
    from designer.design.nlp import phase_intervals
    from designer.design.phases import phases_of
    from designer.simulation.trajectory import compiled_model, integrate

    problem = designer.load_problem(PROBLEMS / "config-a-spring-design.toml")
    cm = compiled_model(problem)
    traj = integrate(cm, cm.model.parameter_vector({"strapons.spring_force_factor.1": 0.9}))
    phases = phases_of(traj)
    assert len(phases) == 5  # four spring phases, then free flight
    by_time = phase_intervals(phases, traj, 30)
    M = traj.core_moment(traj.nodes())
    by_moment = phase_intervals(phases, traj, 30, moment_ref=float(M.max()))
    first, last = 0, len(phases) - 1
    assert phases[first].end < 0.1 and phases[last].end == pytest.approx(1.5)
    assert by_time[last] == round(30 * (1.5 - phases[last].start) / 1.5)  # the durations' shares
    assert by_moment[first] >= 2 * by_time[first]
    assert by_moment[last] < by_time[last]


def test_a_symmetric_scenario_is_meshed_where_the_others_load_the_core():
    """The six-strap-on design's nominal scenario puts no moment on the core
    (opposite pairs cancel), so by its own moment its intervals would go by
    time: 25 of 41 into the 0.92 s of free flight after the springs. Meshed
    by the largest moment of any scenario at each time, its free flight gets
    what the weak-spring scenario's gets (6), and its spring phases the rest."""
    from designer.design.nlp import phase_intervals
    from designer.design.phases import phases_of
    from designer.simulation.trajectory import compiled_model, integrate

    problem, model, scenarios = _six_model_and_scenarios()
    cm = compiled_model(problem)
    nominal, weak = (integrate(cm, model.parameter_vector(v)) for v in scenarios)
    M_ref = float(weak.core_moment(weak.nodes()).max())
    assert float(nominal.core_moment(nominal.nodes()).max()) < 1e-6 * M_ref
    alone = phase_intervals(phases_of(nominal), nominal, 30, M_ref)
    meshed = phase_intervals(phases_of(nominal), nominal, 30, M_ref, others=(weak,))
    by_weak = phase_intervals(phases_of(weak), weak, 30, M_ref)
    assert alone[-1] == 25
    assert meshed[-1] == by_weak[-1] == 6
    assert sum(meshed[:-1]) > sum(alone[:-1])


def test_moment_peak_of_the_nlp_is_the_simulated_one():
    """The spring design with its four stiffness and compression variables
    on 12 intervals: the peak core moment the NLP minimises (at its
    collocation points) is within 1 % of the re-simulated peak, because the
    spring phase, where the peak is, gets the intervals (a mesh in
    proportion to time missed it by 12 % on the bundled spring design)."""
    import tomllib

    with open(PROBLEMS / "config-a-spring-design.toml", "rb") as fh:
        base = tomllib.load(fh)["design"]
    design = {**base, "variables": base["variables"][:4],
              "transcription": {"degree": 3, "intervals": 12}}
    s = designer.solve(variant("config-a-spring-design", {"design": design})).summary
    assert s["status"] == "optimal" and s["verified"]
    assert s["objective"]["value"] == pytest.approx(s["objective"]["value_sim"], rel=1e-2)


def test_limited_memory_hessian_reaches_the_exact_hessians_optimum(solved):
    """IPOPT with a quasi-Newton Hessian (``hessian = "limited-memory"``)
    solves the same NLP: the same optimum (1e-6 relative: both converge to
    IPOPT's 1e-9 tolerance on the same transcription), verified."""
    problem = one_variable(transcription={**DESIGN["transcription"], "hessian": "limited-memory"})
    s = designer.solve(problem).summary
    assert s["status"] == "optimal" and s["verified"]
    assert s["objective"]["value"] == pytest.approx(solved.summary["objective"]["value"], rel=1e-6)
    assert s["solver"]["hessian_evaluations"] == 0 < solved.summary["solver"]["hessian_evaluations"]
