"""The batch evaluator against the single-case simulator, its symmetry
reduction against the full state, and its sample refinement."""

from __future__ import annotations

import numpy as np
import pytest

import designer
from designer.batch.evaluator import DEPTH_CUTOFF, BatchEvaluator, refine_samples
from tests.conftest import PROBLEMS, variant

AGREEMENT = 1e-4  # m, batch vs single-case minimum clearance (issue 5)


def _reference(problem, values: dict, k: int) -> dict:
    """Single-case minimum clearance per criterion, separating strap-ons (k, S)."""
    out = {c: [] for c in problem.clearance.criteria}
    for i in range(k):
        # the window's minima are compared: the completion test is not (tests/physics/test_completion.py)
        s = designer.simulate(problem, estimate_error=False, check_completion=False,
                              values={p: float(v[i]) for p, v in values.items()}).summary
        for c in out:
            out[c].append([e["min_clearance"][c] for e in s["strapons"] if e["separating"]])
    return {c: np.array(v) for c, v in out.items()}


def _check(problem, values, k, evaluator=None, tol=AGREEMENT):
    ev = evaluator or BatchEvaluator(problem)
    res = ev.evaluate(values)
    ref = _reference(problem, values, k)
    margin = problem.clearance.margin
    compared = 0
    for c, r in ref.items():
        keep = r >= margin - DEPTH_CUTOFF  # deeper: a collision whatever its depth
        err = np.abs(res.min_clearance[c] - r)[keep]
        compared += keep.sum()
        assert np.all(err <= tol), (c, err.max())
    assert compared >= k // 2
    return ev, res


def test_example2_random_cases_agree_with_simulator():
    problem = designer.load_problem(PROBLEMS / "config-a-example2.toml")
    rng = np.random.default_rng(7)
    k = 16
    values = {"mechanism.delta_velocity.1": rng.uniform(0.0, 4.0, k),
              "mechanism.delta_rate.2": rng.uniform(-0.8, 0.4, k),
              "strapons.thrust.magnitude": rng.choice([0.0, 10e3, 20e3, 30e3], k)}
    ev, res = _check(problem, values, k)
    assert ev.reduction.symmetric
    report = ev.describe()
    assert report["max_step_s"] == ev.step
    assert report["step_choice"]["ladder"][-1]["change_on_halving_m"] <= ev.tolerance


def test_3d_thrusters_random_cases_agree_with_simulator():
    problem = designer.load_problem(PROBLEMS / "config-a-thrusters-3d.toml")
    rng = np.random.default_rng(8)
    k = 8
    values = {"mechanism.thrusters.0.thrust": rng.uniform(2e3, 8e3, k),
              "mechanism.thrusters.1.thrust": rng.uniform(3e3, 15e3, k),
              "strapons.thrust.magnitude": rng.uniform(0.0, 40e3, k)}
    _check(problem, values, k)


def test_springs_random_cases_agree_with_simulator():
    # the batch evaluator runs the symbolic criteria (not coal's distance)
    problem = variant("config-a-springs", {"problem.duration": 0.8, "strapons.thrust.cant_deg": 5.0,
                                           "strapons.thrust.cant_azimuth_deg": 180.0,
                                           "clearance.criteria": ["zone", "tips", "projection"]})
    rng = np.random.default_rng(9)
    k = 5
    values = {"mechanism.springs.1.stiffness": rng.uniform(1e5, 6e5, k),
              "strapons.thrust.magnitude": rng.uniform(0.0, 10e3, k)}
    ev, _ = _check(problem, values, k, BatchEvaluator(problem, step=0.0125))
    assert ev.passes >= 2  # contact changes located, then the grid aligned to them


def test_per_strapon_differences_agree_with_simulator():
    # each strap-on its own release delay, thrust level and misalignment
    # (a Monte Carlo sample): the ring is not symmetric, the time plan
    # differs from case to case, and the batch must still match
    problem = designer.load_problem(PROBLEMS / "config-a-thrusters-3d.toml")
    rng = np.random.default_rng(10)
    k = 6
    values = {"strapons.release_delay.0": rng.uniform(0.0, 0.03, k),
              "strapons.release_delay.1": rng.uniform(0.0, 0.03, k),
              "strapons.thrust_factor.0": rng.uniform(0.9, 1.1, k),
              "strapons.cant_error_deg.1": rng.normal(0.0, 0.5, k),
              "strapons.cant_azimuth_error_deg.0": rng.normal(0.0, 20.0, k)}
    ev, res = _check(problem, values, k)
    assert not ev.reduction.symmetric
    assert np.all(np.abs(res.min_clearance["zone"][:, 0] - res.min_clearance["zone"][:, 1]) > 1e-5)


def test_core_moment_peak_agrees_with_simulator():
    # an asynchronous release and unequal springs leave a net moment on the
    # core (a symmetric ring's spring moments cancel); the batch's sampled,
    # parabola-refined peak must match the simulator's node-refined one
    problem = designer.load_problem(PROBLEMS / "config-a-spring-design.toml")
    k0 = problem.mechanism.springs[1].stiffness
    values = {"mechanism.springs.1.stiffness": k0 * np.array([0.8, 1.0, 1.2]),
              "strapons.release_delay.1": np.array([0.0, 0.01, 0.02]),
              "strapons.spring_force_factor.0": np.array([1.0, 0.9, 1.0])}
    res = BatchEvaluator(problem, ["zone"], core_moment=True).evaluate(values)
    for i in range(3):
        s = designer.simulate(problem, estimate_error=False, check_completion=False,
                              values={p: float(v[i]) for p, v in values.items()}).summary
        peak = s["core"]["peak_disturbance_moment_magnitude"]
        assert peak > 1.0 or i == 0
        # 1e-4 relative: RK4 at the chosen step (1e-5 m in clearance) and
        # the parabola refinement of a smooth peak
        assert res.core_moment_peak[i] == pytest.approx(peak, rel=1e-4, abs=1e-6)


def test_symmetry_reduction_equals_full_state():
    problem = designer.load_problem(PROBLEMS / "config-a-thrusters-3d.toml")
    values = {"mechanism.thrusters.1.thrust": np.linspace(3e3, 15e3, 5),
              "strapons.thrust.magnitude": np.linspace(0.0, 40e3, 5)}
    reduced = BatchEvaluator(problem, step=0.05).evaluate(values)
    full_ev = BatchEvaluator(problem, step=0.05, reduce=False)
    full = full_ev.evaluate(values)
    assert not full_ev.reduction.symmetric
    for c in problem.clearance.criteria:
        assert reduced.min_clearance[c] == pytest.approx(full.min_clearance[c], abs=1e-9)


def test_rotating_core_is_not_reduced_and_agrees():
    problem = variant("config-a-example2", {"core.rates": [0.0, 0.0, 0.05]})
    values = {"mechanism.delta_velocity.1": np.array([1.5, 2.5, 3.5]),
              "mechanism.delta_rate.2": np.array([0.1, -0.1, -0.3])}
    ev, res = _check(problem, values, 3)
    assert not ev.reduction.symmetric
    # the ring is no longer symmetric: the two strap-ons differ
    final = res.final_clearance["zone"]
    assert np.all(np.abs(final[:, 0] - final[:, 1]) > 1e-4)


def test_refine_samples_finds_vertex_and_crossing():
    t = np.linspace(0.0, 1.0, 21)[None, :]
    c = (t - 0.333) ** 2 - 0.01  # a parabola: refinement is exact
    seg = np.zeros(21, dtype=int)
    cmin, tmin, first = refine_samples(t, c, seg, 0.0)
    assert cmin[0] == pytest.approx(-0.01, abs=1e-12)
    assert tmin[0] == pytest.approx(0.333, abs=1e-12)
    assert first[0] == pytest.approx(0.233, abs=1e-9)
    # a dip between samples that stay above the margin is still a contact
    c2 = (t - 0.325) ** 2 - 0.0005
    cmin2, _, first2 = refine_samples(t, c2, seg, 0.0)
    assert np.all(c2 >= 0) and cmin2[0] < 0
    assert first2[0] == pytest.approx(0.325 - np.sqrt(0.0005), abs=1e-9)
