"""A verdict only when the separation is over (docs/conventions.md §3, "When
a separation is complete"), and peaks located in continuous time."""

from __future__ import annotations

import numpy as np
import pytest

from designer import simulate
from designer.criteria import history
from tests.conftest import variant


def test_case2_cut_before_its_strike_is_inconclusive(example1):
    """Example 1 case 2 with its window cut to 0.4 s is 0.022 m clear at the
    window's end, still closing: not CLEAR. The continuation finds what the
    1.5 s window finds: the zone clearance falls to the same least value
    (to 1e-6 m; both are the same model at the same tolerance), first below
    the margin at the 1.5 s window's contact time (to 1e-6 s)."""
    full = example1[2].summary
    cut = simulate(variant("config-a-example1-case2", {"problem.duration": 0.4})).summary
    assert cut["outcome"] == "inconclusive"
    done = cut["completion"]
    assert done["complete"] is False
    assert min(cut["strapons"][0]["min_clearance"].values()) > 0  # clear inside its window
    after = done["strapons"][0]
    assert after["least_clearance_after"]["zone"] == pytest.approx(
        full["strapons"][0]["min_clearance"]["zone"], abs=1e-6)
    assert "below the margin" in done["reason"]
    first = full["strapons"][0]["contacts"]["projection"]["time"]
    assert f"{first:.4g}" in done["reason"]
    # the window it suggests holds the passage of both strap-ons
    assert done["suggested_duration"] >= max(e["passed_time"] for e in done["strapons"])


def test_case1_cut_before_its_minimum_is_inconclusive(example1):
    """Case 1 cut to 0.5 s ends before its least clearance (0.04418 m at
    0.6146 s): inconclusive, and the continuation finds that minimum (to
    1e-6 m) though the margin is kept."""
    full = example1[1].summary
    cut = simulate(variant("config-a-example1-case1", {"problem.duration": 0.5})).summary
    assert cut["outcome"] == "inconclusive"
    after = cut["completion"]["strapons"][0]
    assert after["least_clearance_after"]["zone"] == pytest.approx(
        full["strapons"][0]["min_clearance"]["zone"], abs=1e-6)
    assert after["least_clearance_after_time"]["zone"] == pytest.approx(
        full["strapons"][0]["min_clearance_time"]["zone"], abs=1e-5)
    assert "below the margin" not in cut["completion"]["reason"]


def test_bundled_windows_are_complete(example1):
    """The bundled Example 1 windows (1.5 s) hold their separations: case 1
    is complete (both strap-ons pass the core's aft end, 10 m aft, before
    the continuation's limit and come no closer); cases 2 and 3 collide
    inside the window, which needs no continuation."""
    done = example1[1].summary["completion"]
    assert done["complete"] is True and done["reason"] is None
    for e in done["strapons"]:
        assert 1.5 < e["passed_time"] < done["checked_until"]
        for name, value in e["least_clearance_after"].items():
            assert value >= example1[1].summary["strapons"][0]["min_clearance"][name]
    for case in (2, 3):
        assert example1[case].summary["completion"]["complete"] is None


def test_passage_is_where_the_nose_meets_the_aft_plane(example1):
    """At the located passage time the strap-on's forward-most point is on
    the plane of the core's aft face (to 1e-6 m): the function whose root
    it is, evaluated independently from the poses."""
    from designer.simulation.completion import passage_values as aft_passage

    res = example1[1]
    t_pass = res.summary["completion"]["strapons"][0]["passed_time"]
    traj = res.trajectory_solution
    # the window's solution ends at 1.5 s: continue it as the test does
    model = traj.model
    p = traj.p.copy()
    p[model.index["problem.duration"]] = 3.0
    from designer.simulation.trajectory import integrate

    ext = integrate(traj.compiled, p)
    assert abs(aft_passage(ext, [t_pass])[0, 0]) < 1e-6
    assert aft_passage(ext, [t_pass - 0.01])[0, 0] < 0 < aft_passage(ext, [t_pass + 0.01])[0, 0]


@pytest.fixture(scope="module")
def spring_design():
    """The bundled spring design's weak-spring scenario (the one whose
    moment is the objective)."""
    from designer import load_problem
    from tests.conftest import PROBLEMS

    problem = load_problem(PROBLEMS.parent / "results" / "config-a-spring-design" / "design.toml")
    return problem


def test_peak_moment_is_the_dense_time_peak(spring_design):
    """The reported peak |M| equals the maximum of |M| on a 10 µs grid
    over the whole window to 1e-6 relative: a peak of curvature κ sampled
    10 µs apart is at most κ (5 µs)² / 2 low, far below that. And it does
    not depend on the output step (5 ms and 1 ms agree to 1e-9 relative),
    which a sampled peak does."""
    values = {"strapons.spring_force_factor.1": 0.9}
    res = simulate(spring_design, values=values)
    traj = res.trajectory_solution
    t = np.arange(0.0, traj.end, 1e-5)
    dense = float(traj.core_moment(t).max())
    peak = res.summary["core"]["peak_disturbance_moment_magnitude"]
    assert peak == pytest.approx(dense, rel=1e-6)
    assert peak >= dense - 1e-9
    finer = simulate(spring_design, values={**values, "problem.output_step": 0.001})
    assert finer.summary["core"]["peak_disturbance_moment_magnitude"] == pytest.approx(peak, rel=1e-9)


def test_refined_peaks_find_the_peak_between_samples():
    """An analytic history: sin(2πt/T) sampled where no sample is on its
    crest; the refined maximum is 1 at T/4 (to 1e-7 s, the search's
    tolerance, so the value to 1e-12)."""
    T = 1.0
    t = np.linspace(0.0, 1.0, 12)  # nodes k/11: none at 0.25
    f = lambda s: float(np.sin(2 * np.pi * s / T))  # noqa: E731
    tp, vp = history.refined_maximum(t, np.sin(2 * np.pi * t / T), f)
    assert tp == pytest.approx(0.25, abs=1e-6)
    assert vp == pytest.approx(1.0, abs=1e-10)
    assert np.sin(2 * np.pi * t / T).max() < 1 - 1e-3  # the samples alone miss it


@pytest.mark.parametrize("name", ["config-a-spring-design", "six-strapon-spring-design",
                                  # compiles the eight-strap-on model for this test alone (about 20 s
                                  # from an empty cache); the six-strap-on case covers the same code
                                  pytest.param("eight-strapon-spring-design", marks=pytest.mark.slow)])
def test_bundled_design_objectives_are_dense_time_peaks(name):
    """Each bundled moment design's ``objective.value_sim`` is the peak |M|
    of its worst scenario's trajectory to 1e-5 relative, as a 10 µs grid
    over the whole window, with every event time, measures it (the grid's
    own error, κ (5 µs)² / 2, is below 1e-8 relative here). A sampled peak
    was up to 0.75 % low (eight strap-ons: 290.021 against 292.203 N m).
    The design is re-simulated at the simulator's tolerance, 100 times
    looser than the verification's: the two agree to about 1e-9."""
    import json

    from designer import load_problem
    from designer.problem import scenarios
    from tests.conftest import PROBLEMS

    folder = PROBLEMS.parent / "results" / name
    doc = json.loads((folder / "design.json").read_text())
    problem = load_problem(folder / "design.toml")
    dense = 0.0
    for values in scenarios.expand(problem):
        traj = simulate(problem, values=values, estimate_error=False, check_completion=False).trajectory_solution
        # the grid and the event times: a spring that starts pushing at a
        # release is a jump of |M|, whose top is the event itself
        t = np.union1d(np.arange(0.0, traj.end, 1e-5), traj.nodes())
        dense = max(dense, float(traj.core_moment(t).max()))
    assert doc["objective"]["value_sim"] == pytest.approx(dense, rel=1e-5)
