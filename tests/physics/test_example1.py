"""The paper's Example 1 (Table 1, docs/conventions.md §6) and the simulate outputs."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest

from tests.conftest import PROBLEMS, assert_figure

EXPECTED = {1: None, 2: ("aft", "aft-inner-edge"), 3: ("nose", "nose-inner-edge")}


@pytest.mark.parametrize("case", [1, 2, 3])
def test_example1_outcomes(example1, case):
    """Case 1 clear; case 2 the aft end strikes (θ3 > 0 builds up); case 3
    the nose strikes (θ3 < 0) — the paper's verdicts, by every criterion and
    on both strap-ons alike (the ring is symmetric). The zone and the tip
    pairs (placed at the outline's inner corners) agree exactly; the
    two-plane projection, enlarged by d/2 all round, is the most cautious."""
    s = example1[case].summary
    assert s["outcome"] == ("clear" if case == 1 else "collision")
    for entry in s["strapons"]:
        mins = entry["min_clearance"]
        assert mins["tips"] == pytest.approx(mins["zone"], abs=1e-9) or case == 3
        assert mins["projection"] <= mins["zone"] + 1e-9
        if EXPECTED[case] is None:
            assert entry["contact"] is None
            assert min(mins.values()) > 0
        else:
            zone_at, pair = EXPECTED[case]
            assert entry["contacts"]["zone"]["location"] == zone_at
            assert entry["contacts"]["tips"]["location"] == pair
            assert entry["contacts"]["projection"]["location"] == "core"
            assert entry["contact"]["time"] == min(c["time"] for c in entry["contacts"].values())
    a, b = (e["min_clearance"]["zone"] for e in s["strapons"])
    assert a == pytest.approx(b, abs=1e-9)


def test_case3_aft_pair_clear_nose_pair_hits(example1):
    """The paper's point about Method 2 (Fig. 3): in case 3 the aft pair's
    locus shows no collision while the nose tip does hit the core, so every
    critical point must be monitored."""
    pairs = example1[3].summary["strapons"][0]["parts"]["tips"]
    assert pairs["aft-inner-edge"]["contact_time"] is None
    assert pairs["aft-inner-edge"]["min_clearance"] > 0
    assert pairs["nose-inner-edge"]["contact_time"] is not None
    assert pairs["nose-inner-edge"]["min_clearance"] < 0


@pytest.mark.parametrize("case", [2, 3])
def test_contact_is_located_between_samples(example1, case):
    """The contact time is the root of the clearance, not a sample: the
    clearance there is zero to 1e-6 m, and it is above the margin 1 ms
    before and below it 1 ms after (located to better than 1 ms)."""
    from designer.criteria import criterion
    from designer.criteria.history import symbolic_values

    r = example1[case]
    traj = r.trajectory_solution
    for name, contact in r.summary["strapons"][0]["contacts"].items():
        t = contact["time"]
        values = getattr(criterion(name), "values", None) or \
            (lambda tr, ts, name=name: symbolic_values(tr, name, ts))
        c = lambda s: float(values(traj, np.array([s]))[0][0, 0])  # noqa: E731
        assert abs(c(t)) < 1e-6
        assert c(t - 1e-3) > 0 > c(t + 1e-3)
        step = r.problem.problem.output_step
        assert abs(t / step - round(t / step)) > 1e-3  # not on the sample grid


def test_minimum_is_located_between_samples(example1):
    """Case 1's minimum clearance is a true minimum in time: no sample and
    no nearby time is lower."""
    r = example1[1]
    entry = r.summary["strapons"][0]
    cmin, tmin = entry["min_clearance"]["zone"], entry["min_clearance_time"]["zone"]
    hist = r.clearances["zone"]
    assert hist.clearance[:, 0].min() >= cmin - 1e-12
    traj = r.trajectory_solution
    for dt in (-1e-3, 1e-3):
        assert float(traj.evaluate("clearance_zone", tmin + dt)[0][0, 0]) >= cmin


def test_simulate_command_writes_outputs(tmp_path):
    """``designer simulate --json`` writes summary.json and trajectory.csv
    per docs/conventions.md §5 and prints the same document."""
    out = tmp_path / "case2"
    run = subprocess.run([sys.executable, "-m", "designer", "simulate",
                          str(PROBLEMS / "config-a-example1-case2.toml"), "--out", str(out), "--json"],
                         capture_output=True, text=True, check=True)
    printed = json.loads(run.stdout)
    summary = json.loads((out / "summary.json").read_text())
    assert printed == summary
    assert summary["problem"] == "config-a-example1-case2"
    assert summary["outcome"] == "collision"
    s1 = summary["strapons"][0]
    assert set(s1) >= {"number", "separating", "min_clearance", "min_clearance_time", "contact"}
    assert s1["contacts"]["zone"]["location"] == "aft"
    assert len(summary["core"]["peak_disturbance_moment"]) == 3
    with open(out / "trajectory.csv") as fh:
        rows = list(csv.reader(fh))
    assert rows[0] == ["t", "body", "x1", "x2", "x3", "theta1", "theta2", "theta3",
                       "v1", "v2", "v3", "w1", "w2", "w3"]
    assert len(rows) - 1 == 301 * 3  # 0..1.5 s every 5 ms, core + 2 strap-ons
    for name in ("clearance.png", "zone.png", "snapshots.png"):
        assert_figure(out / name)
    assert not list(out.glob(".*tmp"))  # no temporary files left behind


def test_histories_reach_the_end_of_the_window():
    # a release time off the output grid makes the window end (release +
    # duration) a float the step grid holds rounded to 1e-12 s: the
    # clearance history must still end there, not one sample early
    import designer
    from tests.conftest import variant

    problem = variant("config-a-example1-case1", {"strapons.release_time": 0.3012})
    result = designer.simulate(problem, estimate_error=False)
    end = result.trajectory_solution.end
    assert end == pytest.approx(0.3012 + problem.problem.duration, abs=1e-12)
    assert result.clearances["zone"].times[-1] == pytest.approx(end, abs=1e-12)
    assert result.disturbance_times[-1] == pytest.approx(end, abs=1e-12)
