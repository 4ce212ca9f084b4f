"""``designer compare``: the metrics against physics, missing quantities,
robustness, the files and the command line."""

from __future__ import annotations

import copy
import csv
import json
import math

import numpy as np
import pytest

import designer
from designer.simulation.trajectory import compiled_model, schedule
from designer.studies import compare as comparison
from tests.conftest import PROBLEMS, assert_figure, variant

DESIGN_TOML = PROBLEMS.parent / "results" / "config-a-thruster-design" / "design.toml"
MIXED = ["config-a-black-box", "config-a-springs", "config-a-example1-case1"]


@pytest.fixture(scope="module")
def mixed():
    """Black box, springs and thrusters, and the optimised thruster design
    (three scenarios, zone criterion only)."""
    problems = [designer.load_problem(PROBLEMS / f"{n}.toml") for n in MIXED]
    problems.append(designer.load_problem(DESIGN_TOML))
    return designer.compare(problems)


def _design(result, name):
    return next(d for d in result.document["designs"] if d["name"] == name)


def _model(problem):
    model = compiled_model(problem).model
    return model, model.p_nominal


# --------------------------------------------------------------------------
# mechanism effort


def test_thruster_impulse_is_thrust_times_burn_times_count(mixed):
    """Example 1 case 1: two strap-ons, each with a 4 kN and a 5 kN thruster
    burning over the whole 1.5 s window, so 2 x (4 + 5) kN x 1.5 s =
    27 kN s exactly (sums and products of exact binary-representable
    numbers: 1e-12 relative). No springs: no spring energy (None, not 0)."""
    sc = _design(mixed, "config-a-example1-case1")["scenarios"][0]
    assert sc["impulse"] == pytest.approx(2 * (4.0e3 + 5.0e3) * 1.5, rel=1e-12)
    assert sc["spring_energy"] is None


def test_thruster_impulse_within_the_window():
    """Burns are cut at the end of the simulated window (the thrusters stop
    acting there). Bottom thruster burning [0.5, 2.5] s after release,
    strap-on 2 released 0.2 s late, so the window is [0, 1.7] s:
    strap-on 1 gets 4 kN x 1.5 s + 5 kN x (1.7 - 0.5) s, strap-on 2
    4 kN x 1.5 s + 5 kN x (1.5 - 0.5) s (its burns count from 0.2 s)."""
    problem = variant("config-a-example1-case1", {"mechanism.thrusters.1.burn": [0.5, 2.5],
                                                  "strapons.release_delay": [0.0, 0.2]})
    model, p = _model(problem)
    end = schedule(model, p).end
    assert end == pytest.approx(1.7, abs=1e-12)
    expected = (4e3 * 1.5 + 5e3 * 1.2) + (4e3 * 1.5 + 5e3 * 1.0)
    assert comparison.thruster_impulse(model, p, end) == pytest.approx(expected, rel=1e-12)


def test_thruster_impulse_is_the_optimisers(mixed):
    """The same formula as the design optimiser's total_impulse objective:
    the re-simulated optimum's impulse equals design.json's objective value
    (it does not depend on the tail-off scenario) to rounding."""
    doc = json.loads((DESIGN_TOML.parent / "design.json").read_text())
    for sc in _design(mixed, "config-a-thruster-design")["scenarios"]:
        assert sc["impulse"] == pytest.approx(doc["objective"]["value"], rel=1e-9)


def test_black_box_impulse_is_mass_times_delta_v(mixed):
    """Black box: impulse m |Δv| per strap-on, 2 x 2000 kg x 1.5 m/s =
    6000 N s (exact arithmetic). Its reaction on the core is not modelled:
    the core moments are missing, not a fake 0."""
    sc = _design(mixed, "config-a-black-box")["scenarios"][0]
    assert sc["impulse"] == pytest.approx(2 * 2000.0 * 1.5, rel=1e-12)
    assert sc["spring_energy"] is None
    assert sc["core_moment"] == {"peak": None, "rms": None}


def test_linear_spring_energy_is_half_k_delta_squared(mixed):
    """config-a-springs: two linear springs per strap-on, k = 2e5 N/m
    compressed 0.05 m, so ½ k ρ² = 250 J per spring and 4 x 250 = 1000 J
    for two strap-ons (exact to rounding). Springs deliver no impulse
    metric (None)."""
    sc = _design(mixed, "config-a-springs")["scenarios"][0]
    assert sc["spring_energy"] == pytest.approx(4 * 0.5 * 2.0e5 * 0.05**2, rel=1e-12)
    assert sc["impulse"] is None


def test_polynomial_and_table_spring_energy():
    """∫_0^ρ P dδ for the other laws, ρ = 0.05 m, integrated by hand:
    polynomial 2e5 δ + 1e6 δ² gives 1e5 ρ² + 1e6 ρ³ / 3; the table
    (0, 0) - (0.02 m, 4 kN) - (0.1 m, 10 kN) is 40 J over [0, 0.02] and a
    trapezoid 0.03 m x (4000 + 6250) N / 2 over [0.02, 0.05] (6250 N by
    linear interpolation). Strap-on 2's springs are 10 % weaker
    (spring_force_factor 0.9), so its energy is 0.9 times strap-on 1's."""
    problem = variant("config-a-springs", {
        "mechanism.springs.0.stiffness": None,
        "mechanism.springs.0.force_polynomial": [0.0, 2.0e5, 1.0e6],
        "mechanism.springs.1.stiffness": None,
        "mechanism.springs.1.force_table": {"deflection": [0.0, 0.02, 0.1],
                                            "force": [0.0, 4.0e3, 1.0e4]},
        "strapons.spring_force_factor": [1.0, 0.9]})
    rho = 0.05
    per_strapon = (1e5 * rho**2 + 1e6 * rho**3 / 3) + (40.0 + 0.03 * (4000.0 + 6250.0) / 2)
    model, p = _model(problem)
    assert comparison.spring_energy(model, p) == pytest.approx(1.9 * per_strapon, rel=1e-12)


# --------------------------------------------------------------------------
# disturbance moment on the core


def test_thrusters_put_no_moment_on_the_core(mixed):
    """Side thrusters act on the strap-ons only (docs/conventions.md §2): peak and
    RMS moment on the core are exactly 0 — a physical zero, reported as 0."""
    for name in ("config-a-example1-case1", "config-a-thruster-design"):
        for sc in _design(mixed, name)["scenarios"]:
            assert sc["core_moment"] == {"peak": 0.0, "rms": 0.0}


def test_rms_not_above_peak(mixed):
    """An RMS is never above the peak (the mean of |M|² cannot exceed its
    maximum); 1e-12 relative for the quadrature's rounding."""
    for d in mixed.document["designs"]:
        for sc in d["scenarios"]:
            m = sc["core_moment"]
            if m["peak"] is not None:
                assert 0.0 <= m["rms"] <= m["peak"] * (1 + 1e-12) + 1e-300


def test_rms_of_a_constant_moment_switched_on_at_release():
    """One strap-on and one spring, both bodies so heavy (1e12 kg,
    1e14 kg m²) that nothing moves over the window: the spring force stays
    k ρ = 1e4 N along X_C2 from the release at t_r = 0.3012 s (between two
    output samples) to the end T = t_r + 1.5 s, and the moment on the core
    is |e x F| = 3 m x 1e4 N = 3e4 N m (e = (3, 0.5, 0) m). So the peak is
    3e4 N m and the RMS over [0, T] is 3e4 sqrt(1.5 / T). The bodies move
    by ~1e-8 m, which changes the force by ~1e-6 relative: tolerance 1e-5.
    (A trapezoid rule on the node values would smear the switch-on over
    the 1.2 ms before it, a 2e-4 error.)"""
    heavy = {"mass": 1.0e12, "inertia": [1.0e14, 1.0e14, 1.0e14]}
    problem = variant("config-a-springs", {
        "strapons.count": 1, "strapons.release_time": 0.3012, "strapons.thrust.magnitude": 0.0,
        "strapons.mass": heavy["mass"], "strapons.inertia": heavy["inertia"],
        "core.mass": heavy["mass"], "core.inertia": heavy["inertia"],
        "mechanism.springs": [{"core_point": [3.0, 0.5, 0.0], "strapon_point": [3.0, -0.5, 0.0],
                               "compression": 0.05, "stiffness": 2.0e5}],
        "clearance.criteria": ["zone"], "clearance.tips": None})
    sim = designer.simulate(problem, estimate_error=False)
    m = comparison.core_moment(sim)
    T = 0.3012 + 1.5
    assert sim.summary["duration"] == pytest.approx(T, abs=1e-12)
    assert m["peak"] == pytest.approx(3.0e4, rel=1e-5)
    assert m["rms"] == pytest.approx(3.0e4 * math.sqrt(1.5 / T), rel=1e-5)


def test_rms_matches_dense_quadrature():
    """Strap-on 2's springs 10 % weaker: the two reactions no longer cancel
    and the core feels a moment while the springs push (first ~0.1 s),
    steeply near the end of the stroke (0.2 to 0.45 kN m within 0.5 ms).
    The RMS agrees with a trapezoid rule on 100,000 uniform samples of the
    same solution: linear springs let go at zero force, so |M| has no jump
    and the trapezoid's error is O(h²) (5e-5 relative at 20,001 samples,
    1e-7 at 100,000), so 1e-5. The trapezoid on the history's own nodes
    would be 1.4 % off here."""
    problem = variant("config-a-springs", {"strapons.spring_force_factor": [1.0, 0.9]})
    sim = designer.simulate(problem, estimate_error=False)
    rms = comparison.core_moment(sim)["rms"]
    t = np.linspace(0.0, sim.summary["duration"], 100000)
    moment = np.vstack([sim.trajectory_solution.evaluate("disturbance", chunk)[0][:, 3:6]
                        for chunk in np.split(t, 10)])  # one mapped function of 10,000
    dense = math.sqrt(np.trapezoid(np.sum(moment**2, axis=1), t) / t[-1])
    assert rms > 1.0  # a real moment, not round-off
    assert rms == pytest.approx(dense, rel=1e-5)
    assert comparison.spring_energy(*_model(problem)) == pytest.approx(1.9 * 500.0, rel=1e-12)


# --------------------------------------------------------------------------
# clearances, contact, motion, robustness


def test_clearance_and_motion_come_from_the_summary(mixed):
    """Per criterion the least minimum over the separating strap-ons, and
    the final motion and excursion, are the simulation's summary.json
    numbers (same run, so equal exactly)."""
    s = designer.simulate(designer.load_problem(PROBLEMS / "config-a-example1-case1.toml")).summary
    sc = _design(mixed, "config-a-example1-case1")["scenarios"][0]
    for c in s["criteria"]:
        least = min(e["min_clearance"][c] for e in s["strapons"] if e["separating"])
        assert sc["min_clearance"][c]["value"] == pytest.approx(least, abs=1e-12)
    assert [f["radial_velocity"] for f in sc["final"]] == pytest.approx(
        [e["final"]["radial_velocity"] for e in s["strapons"]], abs=1e-12)
    assert sc["permissible_excursion"]["min_deg"] == pytest.approx(
        s["core"]["permissible_excursion_min_deg"], abs=1e-9)


def test_robustness_is_the_worst_over_scenarios_and_criteria(mixed):
    """Robustness margin = min over scenarios and criteria of the minimum
    clearance, minus the design's margin: for the thruster design the worst
    of its three tail-off scenarios (zone only, margin 0.05 m), which the
    optimiser put on the margin (|robustness| < 1e-4 m); for case 1 the
    projection (the most cautious criterion, 0.0417 m)."""
    d = _design(mixed, "config-a-thruster-design")
    zone = [sc["min_clearance"]["zone"]["value"] for sc in d["scenarios"]]
    assert len(zone) == 3
    assert d["robustness"]["robustness_margin"] == pytest.approx(min(zone) - 0.05, abs=1e-15)
    assert abs(d["robustness"]["robustness_margin"]) < 1e-4
    c1 = _design(mixed, "config-a-example1-case1")
    mins = c1["scenarios"][0]["min_clearance"]
    assert c1["robustness"]["criterion"] == "projection"
    assert c1["robustness"]["robustness_margin"] == pytest.approx(
        min(v["value"] for v in mins.values()), abs=1e-15)


def test_missing_criteria_and_quantities_are_missing(mixed):
    """The thruster design evaluates only zone: its other criteria are
    null in JSON, empty in CSV and "–" in the markdown table; so are the
    black box's moments and the impulse/energy a mechanism does not have."""
    doc = mixed.document
    assert doc["criteria"] == ["zone", "tips", "projection", "distance"]
    d = _design(mixed, "config-a-thruster-design")
    assert all(sc["min_clearance"]["tips"] is None for sc in d["scenarios"])
    rows = list(csv.DictReader(comparison.comparison_csv(doc).splitlines()))
    assert len(rows) == 6
    by = {(r["design"], r["scenario"]): r for r in rows}
    assert by["config-a-thruster-design", "strapons.thrust.magnitude = 0 N"]["min_clearance_tips_m"] == ""
    assert by["config-a-black-box", "nominal"]["core_moment_peak_Nm"] == ""
    assert by["config-a-springs", "nominal"]["impulse_Ns"] == ""
    assert float(by["config-a-springs", "nominal"]["spring_energy_J"]) == pytest.approx(1000.0)
    assert float(by["config-a-example1-case1", "nominal"]["core_moment_peak_Nm"]) == 0.0
    md = comparison.comparison_markdown(doc)
    table = [line for line in md.splitlines() if line.startswith("|")]
    widths = {line.count(" | ") for line in table if not line.startswith("|---")}
    assert len(widths) == 1  # one header row, every row as wide
    assert len(table) == 2 + 6
    assert comparison.MISSING in next(r for r in table if "config-a-black-box" in r)
    # thrusters (0), a black box (not modelled), a symmetric spring ring (1e-13 N m): no
    # columns of zero moments, and the note says why
    assert "peak core moment" not in table[0] and comparison.ZERO_MOMENTS_NOTE in md
    moved = copy.deepcopy(doc)  # the module's fixture stays as computed
    next(d for d in moved["designs"] if d["name"] == "config-a-springs")["scenarios"][0]["core_moment"]["peak"] = 5.0
    header, cells, zero = comparison.markdown_table(moved)
    assert not zero and "peak core moment (N m)" in header
    assert {len(c) for c in cells} == {len(header)}


# --------------------------------------------------------------------------
# files and command line


def test_cli_compare_writes_the_files(tmp_path, capsys):
    """``designer compare`` exits 0 and writes the CSV, markdown, JSON and
    the clearance figure, and no core-moment figure of zeros (side thrusters
    put no moment on the core, a black box's is not modelled); case 2's
    first contact is the earliest of its strap-ons'."""
    from designer.cli import main

    out = tmp_path / "cmp"
    files = [str(PROBLEMS / "config-a-example1-case2.toml"), str(PROBLEMS / "config-a-black-box.toml")]
    assert main(["compare", *files, "--out", str(out)]) == 0
    assert f"written to {out}/" in capsys.readouterr().out
    for name in ("comparison.csv", "comparison.md", "comparison.json"):
        assert (out / name).stat().st_size > 0
    assert_figure(out / "comparison_clearance.png")
    assert not (out / "comparison_core_moment.png").exists()
    doc = json.loads((out / "comparison.json").read_text())
    contact = doc["designs"][0]["scenarios"][0]["contact"]
    s = designer.simulate(designer.load_problem(files[0])).summary
    assert contact["time"] == pytest.approx(min(e["contact"]["time"] for e in s["strapons"]))
    assert len((out / "comparison.csv").read_text().splitlines()) == 3


def test_cli_bad_file_exits_2_and_writes_nothing(tmp_path, capsys):
    """An invalid file among valid ones: exit 2, the message names the file,
    and no output folder is created (every file is loaded before any work)."""
    from designer.cli import main

    bad = tmp_path / "bad.toml"
    text = (PROBLEMS / "config-a-black-box.toml").read_text().replace("diameter = 1.0",
                                                                      "diamter = 1.0", 1)
    bad.write_text(text)
    out = tmp_path / "cmp"
    assert main(["compare", str(PROBLEMS / "config-a-black-box.toml"), str(bad),
                 "--out", str(out)]) == 2
    assert "bad.toml" in capsys.readouterr().err
    assert not out.exists()


def test_contact_probability_under_each_designs_dispersions():
    """With ``samples``, a design with [dispersions] gets P(contact) and its
    exact interval: the Monte Carlo's own numbers for the same samples and
    seed; a design without dispersions gets None, and the markdown and the
    terminal say so per design."""
    from designer.studies.compare import comparison_markdown, probability_text
    from designer.studies.montecarlo import montecarlo

    dispersed = designer.load_problem(PROBLEMS / "config-a-thruster-montecarlo.toml")
    plain = designer.load_problem(PROBLEMS / "config-a-black-box.toml")
    doc = designer.compare([dispersed, plain], samples=2048).document
    mc = montecarlo(dispersed, samples=2048, worst=0, progress=False).document
    p = doc["designs"][0]["contact_probability"]
    assert (p["p_contact"], p["ci95"], p["collisions"]) == (mc["p_collision"], mc["ci95"], mc["collisions"])
    assert doc["designs"][1]["contact_probability"] is None
    assert probability_text(doc["designs"][0]) in comparison_markdown(doc)
