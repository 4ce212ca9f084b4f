"""Reliability-based design (``[design.reliability]``): the certificate's
closed forms, the map of the dispersions' standard normal space, the
section's validation, and the loop on a design whose answer is known."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest
from scipy import stats

from designer.errors import ProblemError
from designer.problem import dispersions
from designer.problem.load import problem_from_dict
from designer.studies import reliability
from designer.studies.montecarlo import montecarlo
from tests.conftest import problem_dict


def test_zero_failure_samples_is_the_success_run_count():
    """Hanson & Beard (NASA/TP-2010-216447): 1,705 samples without failure
    show 99.865 % reliability at 90 % confidence; N is the least with
    (1 - p)^N <= 1 - confidence."""
    assert reliability.zero_failure_samples(1.35e-3, 0.9) == 1705
    for p, c in ((1e-2, 0.95), (1e-4, 0.9), (0.2, 0.5)):
        n = reliability.zero_failure_samples(p, c)
        assert (1 - p) ** n <= 1 - c < (1 - p) ** (n - 1)


@pytest.mark.parametrize("failures, samples", [(0, 1705), (0, 20000), (3, 5000), (254, 20000)])
def test_upper_bound_is_the_one_sided_clopper_pearson_bound(failures, samples):
    """The bound u solves P(X <= k | n, u) = 1 - confidence (binomial), and
    for k = 0 it is 1 - (1 - confidence)^(1/n) in closed form."""
    u = reliability.upper_bound(failures, samples, 0.9)
    assert stats.binom.cdf(failures, samples, u) == pytest.approx(0.1, abs=1e-10)
    if failures == 0:
        assert u == pytest.approx(1 - 0.1 ** (1 / samples), rel=1e-12)


def _reliability_problem(max_probability=0.05, margin=0.0, samples=4096) -> dict:
    """Configuration A at tail-off 0, the bottom thruster level the only
    variable, under a normal dispersion of the top thruster's level (4 kN,
    sigma 400 N): more top thrust turns the aft end in and makes contact,
    more bottom thrust makes it rarer (P(contact) decreases with the
    variable), and the design margin is the requirement's (0 m)."""
    data = copy.deepcopy(problem_dict("config-a-thruster-design"))
    data.pop("scenarios")
    data["mechanism"]["thrusters"][0]["thrust"] = 4.0e3
    data["design"]["margin"] = margin
    data["design"]["variables"] = [v for v in data["design"]["variables"]
                                   if v["path"] == "mechanism.thrusters.1.thrust"]
    data["design"]["transcription"]["intervals"] = 8
    data["design"]["reliability"] = {"max_probability": max_probability, "confidence": 0.9}
    data["dispersions"] = {"samples": samples, "seed": 11,
                           "mechanism.thrusters.0.thrust": {"distribution": "normal", "sigma": 400.0}}
    return data


def test_values_at_the_scores_of_a_sample_are_that_sample():
    """The standard normal space of the dispersions: mapping the scores of
    samples back gives the samples drawn (the design points are placed in
    the same space), with correlation."""
    data = problem_dict("config-a-thruster-montecarlo")
    spec = problem_from_dict(data, source="x.toml").dispersion_spec()
    index = np.arange(100, 140)
    drawn = spec.draw(2026, 100, 140)
    again = dispersions.values_at(spec, dispersions.scores(spec, 2026, index))
    for path in drawn:
        assert again[path] == pytest.approx(drawn[path], rel=1e-9, abs=1e-12)


def test_section_is_validated():
    data = _reliability_problem()
    del data["dispersions"]
    with pytest.raises(ProblemError, match="dispersions") as err:
        problem_from_dict(data, source="x.toml")
    assert err.value.path == "design.reliability"
    data = _reliability_problem()
    data["design"]["reliability"]["criteria"] = ["distance"]
    with pytest.raises(ProblemError) as err:
        problem_from_dict(data, source="x.toml")
    assert err.value.path == "design.reliability.criteria[0]"
    for bad in (True, "0.01", 0.0, 0.7):
        data = _reliability_problem()
        data["design"]["reliability"]["max_probability"] = bad
        with pytest.raises(ProblemError) as err:
            problem_from_dict(data, source="x.toml")
        assert err.value.path == "design.reliability.max_probability"


def _probability(data: dict, thrust: float, seed: int) -> float:
    """P(contact) of the design at bottom thrust ``thrust`` by plain Monte
    Carlo on the stream ``seed`` (zone clearance below 0)."""
    d = copy.deepcopy(data)
    d["mechanism"]["thrusters"][1]["thrust"] = thrust
    d["clearance"]["margin"] = 0.0
    d.pop("design")
    run = montecarlo(problem_from_dict(d, source="x.toml"), seed=seed, worst=0, progress=False)
    return float(np.mean(run.arrays["worst"] < 0.0))


def test_loop_reaches_the_threshold_of_a_monotone_design():
    """The certified design holds the requirement (P <= 0.05 at 90 %) and
    is no costlier than needed: its bottom thrust lies between the exact
    threshold (the least thrust whose P is 0.05 on the certificate's
    stream, bisected on plain Monte Carlo) and the thrust whose P is 0.05 x
    the loop's aim x its stopping fraction (where the loop may stop)."""
    data = _reliability_problem()
    result = reliability.reliable_solve(problem_from_dict(data, source="x.toml"))
    rel = result.summary["reliability"]
    assert rel["certified"] and rel["certificate"]["upper_bound"] <= 0.05
    thrust = result.summary["variables"]["mechanism.thrusters.1.thrust"]
    # the k-th certificate draws from its own stream: the seed + k x the offset
    seed = rel["certificate"]["seed"]
    k, rest = divmod(seed - 11, reliability.CERTIFICATE_SEED_OFFSET)
    assert rest == 0 and 1 <= k <= rel["certificate_attempts"]
    assert _probability(data, thrust, seed) == pytest.approx(rel["certificate"]["estimate"], abs=1e-12)

    def least_thrust(p_target: float) -> float:
        lo, hi = 0.0, 20.0e3
        for _ in range(12):  # 5 N resolution
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if _probability(data, mid, seed) <= p_target else (mid, hi)
        return hi

    floor = reliability.CLOSE_ENOUGH * reliability.AIM * 0.05
    assert least_thrust(0.05) - 5.0 <= thrust <= least_thrust(floor) + 5.0
    assert math.isclose(rel["price"]["scenario_robust"], rel["history"][0]["objective"])


def test_requirement_out_of_reach_exits_1_with_the_last_bound(tmp_path, capsys):
    """With the bottom thruster capped at 4.9 kN the contact probability
    stays above 0.2: ``designer solve`` says the requirement is not
    certified, gives the upper bound of the last design it assessed (one
    design's, not a mix of several), and exits 1."""
    import json

    from designer.cli import main
    from tests.conftest import to_toml

    data = _reliability_problem()
    data["design"]["variables"][0]["upper"] = 4900.0
    data["mechanism"]["thrusters"][1]["thrust"] = 4800.0  # the start, inside the bounds
    data["design"]["reliability"]["max_iterations"] = 3
    path = tmp_path / "capped.toml"
    path.write_text(to_toml(data))
    assert main(["solve", str(path), "--out", str(tmp_path / "out"), "--no-progress"]) == 1
    err = capsys.readouterr().err
    assert "is not certified" in err and "upper bound of the last design assessed" in err
    rel = json.loads((tmp_path / "out" / "design.json").read_text())["reliability"]
    assert rel["certified"] is False and rel["certificate"] is None
    assert rel["last_upper_bound"]["upper_bound"] > 0.2
    assessed = [h for h in rel["history"] if "upper_bound" in h]
    assert rel["last_upper_bound"] == {"iteration": assessed[-1]["iteration"],
                                       "upper_bound": assessed[-1]["upper_bound"]}


def test_loop_is_reproducible_from_its_seed_on_any_number_of_workers(monkeypatch):
    """The loop and its certificate give the same designs, counts and
    bounds in this process and on a local Dask cluster of 1 or 2 workers
    (blocks of 512 samples, so that two workers share each run)."""
    import functools

    monkeypatch.setattr(reliability, "montecarlo", functools.partial(montecarlo, block=512))
    data = _reliability_problem(samples=1500)  # three designs, two certificates
    runs = []
    for workers in (None, 1, 2):
        rel = reliability.reliable_solve(problem_from_dict(copy.deepcopy(data), source="x.toml"),
                                         workers=workers).summary["reliability"]
        rel.pop("wall_time_s")
        runs.append(rel)
    assert runs[0]["certified"] and runs[0]["certificate"]["samples"] == 1500
    assert runs[1] == runs[0]
    assert runs[2] == runs[0]
