"""The core's control loop in the studies and designs (issue 27): the batch
evaluator agrees with the simulator on the loop's numbers, the Monte Carlo
reports P(excursion exceeded), a design with the loop is optimal, verified
and certified, and the loop's objective and constraints are refused where
they cannot apply."""

from __future__ import annotations

import copy
import math
import tomllib

import numpy as np
import pytest

import designer
from designer.cli import main
from tests.conftest import PROBLEMS, to_toml

THRUSTER_CONTROL = PROBLEMS / "config-a-thruster-control.toml"


def _data(name: str) -> dict:
    with open(PROBLEMS / f"{name}.toml", "rb") as fh:
        return tomllib.load(fh)


@pytest.fixture(scope="module")
def dispersed():
    """200 samples of the thruster-control problem's dispersions (the loop's
    gain, lag, authority and disturbance, the tail-off thrust)."""
    return designer.montecarlo(designer.load_problem(THRUSTER_CONTROL), samples=200, worst=0,
                               progress=False)


def test_montecarlo_agrees_with_the_simulator_on_the_loop(dispersed):
    """The batch evaluator's peak error and least permissible excursion of
    three samples (the largest error, the least excursion margin and the
    median) against the simulator's, each re-simulated at its drawn
    values: the error to 1e-3 of itself (the batch samples the window at
    fixed steps; the saturated samples' kinks are between them; measured
    5.5e-5 deg on 1.2 deg), the excursion to 2e-3 deg (its sampled
    minimum; measured 3.4e-4), and the same verdict."""
    r = dispersed
    error, least = r.arrays["core_error_peak"], r.arrays["excursion_min"]
    picks = {int(np.argmax(error)), int(np.argmin(least - error)), int(np.argsort(error)[len(error) // 2])}
    for i in picks:
        sim = designer.simulate(r.problem, values={p: float(v[i]) for p, v in r.values.items()},
                                estimate_error=False)
        c = sim.summary["core"]["control"]
        assert math.degrees(error[i]) == pytest.approx(c["attitude_error_peak_deg"], rel=1e-3)
        assert math.degrees(least[i]) == pytest.approx(c["permissible_excursion_min_deg"], abs=2e-3)
        assert (error[i] >= least[i]) == (c["excursion_verdict"] == "exceeded")


def test_montecarlo_reports_the_probability_of_exceeding_the_excursion(dispersed, tmp_path):
    """P(excursion exceeded) is the count of samples whose peak error
    reaches their least permissible excursion, with its exact interval;
    samples.csv carries the columns it is counted from."""
    doc = dispersed.document["core_control"]
    a = dispersed.arrays
    k = int(np.sum(a["core_error_peak"] >= a["excursion_min"]))
    assert doc["excursion_exceeded"] == k and doc["p_excursion_exceeded"] == k / 200
    lo, hi = doc["ci95_excursion_exceeded"]
    assert lo <= k / 200 <= hi and hi > 0
    assert doc["attitude_error_peak_deg"]["max"] == pytest.approx(np.degrees(a["core_error_peak"].max()))
    dispersed.save(tmp_path, figures=False)
    head, *rows = (tmp_path / "samples.csv").read_text().splitlines()
    cols = head.split(",")
    assert cols[-3:] == ["core_error_peak_deg", "excursion_min_deg", "excursion_exceeded"]
    assert sum(int(row.split(",")[-1]) for row in rows) == k


def test_thruster_design_under_the_loop_is_optimal_verified_and_certified():
    """The thruster design with the core yawing under its loop: IPOPT's
    optimum is verified and certified on the simulator, the NLP's least
    clearance agrees with the re-simulation to 1 mm (10 intervals), and it
    needs more impulse than the same design under ideal control (22,923 N s,
    results/config-a-thruster-design): the core turning toward strap-on 2
    must be outrun."""
    r = designer.solve(designer.load_problem(THRUSTER_CONTROL))
    d = r.summary
    assert d["status"] == "optimal" and d["verified"]
    assert d["optimality"]["certified"]
    for s in d["scenarios"]:
        nlp, sim = s["min_clearance_nlp"]["zone"], s["min_clearance_sim"]["zone"]
        assert abs(nlp - sim) <= 1e-3
    assert d["objective"]["value"] > 22923.0 * 1.001


@pytest.mark.parametrize("change, path, words", [
    ({"design.objective": "core_attitude_error_peak"}, "design.objective", "no [core.control]"),
    ({"design.constraints.max_core_attitude_error_deg": 0.5},
     "design.constraints.max_core_attitude_error_deg", "needs [core.control]"),
    ({"design.constraints.max_core_rate_error_deg_s": 0.5},
     "design.constraints.max_core_rate_error_deg_s", "needs [core.control]"),
])
def test_the_loops_objective_and_constraints_need_a_loop(tmp_path, capsys, change, path, words):
    """Without [core.control] the core follows its prescribed attitude: its
    error is 0 whatever the design, so the loop's objective and
    constraints are refused (exit 2, the key path named, nothing written)."""
    data = _data("config-a-thruster-design")
    for key, value in change.items():
        node = data
        *parents, last = key.split(".")
        for part in parents:
            node = node.setdefault(part, {})
        node[last] = value
    f = tmp_path / "p.toml"
    f.write_text(to_toml(data))
    assert main(["solve", str(f), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert path in err and words in err
    assert not (tmp_path / "out").exists()


def test_a_thruster_loop_objective_needs_a_variable_it_changes_with(tmp_path, capsys):
    """Side thrusters put no moment on the core: with only thruster
    variables the core's error is the same for every design."""
    data = copy.deepcopy(_data("config-a-thruster-control"))
    data["design"]["objective"] = "core_attitude_error_peak"
    f = tmp_path / "p.toml"
    f.write_text(to_toml(data))
    assert main(["check", str(f)]) == 2
    assert "same value" in capsys.readouterr().err


def test_gains_are_given_one_way(tmp_path, capsys):
    """kp with kd, or bandwidth with damping ratio: half of a pair, or both
    forms, is refused with the key path."""
    data = _data("config-a-thruster-control")
    data["core"]["control"]["kp"] = [1e5, 1e5, 1e5]
    f = tmp_path / "p.toml"
    f.write_text(to_toml(data))
    assert main(["check", str(f)]) == 2
    err = capsys.readouterr().err
    assert "core.control" in err and "not both" in err
