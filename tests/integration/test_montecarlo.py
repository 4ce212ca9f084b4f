"""Monte Carlo: the random streams, the statistics, the collision
probability against the measure of the collision set, reproducibility over
blocks and Dask workers, resumption, and exact replay of the worst cases."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy import optimize, stats

import designer
from designer.cli import main
from designer.errors import ProblemError
from designer.problem import dispersions
from designer.problem.load import problem_from_dict
from designer.problem.paths import editable_data
from designer.studies.montecarlo import clopper_pearson
from tests.conftest import PROBLEMS, assert_figure, interrupted_montecarlo

MC = PROBLEMS / "config-a-thruster-montecarlo.toml"


def _with_dispersions(section: dict, margin: float | None = None):
    data = editable_data(designer.load_problem(MC))
    data["dispersions"] = section
    if margin is not None:
        data["clearance"]["margin"] = margin
    return problem_from_dict(data, source="test.toml")


# --------------------------------------------------------------------------
# statistics


def test_clopper_pearson_known_values():
    # k = 0 and k = n have closed forms: (alpha/2)^(1/n) at the open end
    n = 10
    assert clopper_pearson(0, n) == pytest.approx((0.0, 1 - 0.025 ** (1 / n)), abs=1e-12)
    assert clopper_pearson(n, n) == pytest.approx((0.025 ** (1 / n), 1.0), abs=1e-12)
    # tabulated exact interval for 5 of 10 (e.g. Clopper & Pearson 1934, Table)
    lo, hi = clopper_pearson(5, 10)
    assert lo == pytest.approx(0.187086, abs=1e-6)
    assert hi == pytest.approx(0.812914, abs=1e-6)
    # and the defining property: the beta quantiles of the bounds
    lo, hi = clopper_pearson(17, 1000)
    assert stats.binom.sf(16, 1000, lo) == pytest.approx(0.025, rel=1e-6)
    assert stats.binom.cdf(17, 1000, hi) == pytest.approx(0.025, rel=1e-6)


# --------------------------------------------------------------------------
# random streams


def test_streams_are_uniform_and_independent_of_blocks():
    u = dispersions.uniform_stream(3, "a.b", np.arange(100_000, dtype=np.uint64))
    assert np.all((u > 0) & (u < 1))
    # deterministic stream: a fixed seed gives a fixed (not flaky) p-value
    assert stats.kstest(u, "uniform").pvalue > 1e-3
    v = dispersions.uniform_stream(3, "a.c", np.arange(100_000, dtype=np.uint64))
    assert abs(np.corrcoef(u, v)[0, 1]) < 0.01  # 3.2 sigma of n = 1e5
    # number i depends on i only
    part = dispersions.uniform_stream(3, "a.b", np.arange(500, 700, dtype=np.uint64))
    assert np.array_equal(part, u[500:700])


def test_distributions_and_correlation():
    p = designer.load_problem(MC)
    spec = p.dispersion_spec()
    n = 40_000
    d = spec.draw(1, 0, n)
    top = d["mechanism.thrusters.0.thrust"]
    bottom = d["mechanism.thrusters.1.thrust"]
    # normal: mean the problem's value, sigma as given (4 standard errors)
    sigma = next(q.sigma for q in spec.quantities if q.path == "mechanism.thrusters.0.thrust")
    assert np.mean(top) == pytest.approx(p.mechanism.thrusters[0].thrust, abs=4 * sigma / math.sqrt(n))
    assert np.std(top) == pytest.approx(sigma, rel=4 / math.sqrt(2 * n))
    # Gaussian copula on two normals: the value correlation is the coefficient
    assert np.corrcoef(top, bottom)[0, 1] == pytest.approx(0.5, abs=4 * (1 - 0.25) / math.sqrt(n))
    # truncated normal inside its bounds; uniform fills its range
    m = d["strapons.mass"]
    assert m.min() >= 1940.0 and m.max() <= 2060.0 and m.min() < 1945 and m.max() > 2055
    T = d["strapons.thrust.magnitude"]
    assert T.min() >= 0.0 and T.max() <= 35e3
    assert np.mean(T) == pytest.approx(17.5e3, abs=4 * 35e3 / math.sqrt(12 * n))
    # per strap-on: independent draws
    r0, r1 = d["strapons.release_delay.0"], d["strapons.release_delay.1"]
    assert abs(np.corrcoef(r0, r1)[0, 1]) < 4 / math.sqrt(n)


def test_adding_a_dispersion_keeps_the_others():
    base = {"strapons.mass": {"distribution": "normal", "sigma": 10.0}}
    more = dict(base, **{"strapons.thrust.magnitude": {"distribution": "uniform",
                                                       "low": 0.0, "high": 1e3}})
    a = _with_dispersions(base).dispersion_spec().draw(5, 0, 100)
    b = _with_dispersions(more).dispersion_spec().draw(5, 0, 100)
    assert np.array_equal(a["strapons.mass"], b["strapons.mass"])


@pytest.mark.parametrize("section, path, words", [
    ({"strapons.mas": {"distribution": "normal", "sigma": 1.0}},
     'dispersions."strapons.mas"', "did you mean 'strapons.mass'"),
    ({"strapons.mass": {"distribution": "gauss", "sigma": 1.0}},
     'dispersions."strapons.mass".distribution', "must be one of"),
    ({"strapons.mass": {"distribution": "normal"}},
     'dispersions."strapons.mass".sigma', "needs sigma"),
    ({"strapons.mass": {"distribution": "normal", "sigma": -1.0}},
     'dispersions."strapons.mass".sigma', "must be > 0"),
    ({"strapons.mass": {"distribution": "uniform", "low": 2.0, "high": 1.0}},
     'dispersions."strapons.mass".high', "greater than low"),
    ({"strapons.mass": {"distribution": "normal", "sigma": 1.0, "per_strapon": True}},
     'dispersions."strapons.mass".per_strapon', "not a per-strap-on list"),
    ({"strapons.release_delay": {"distribution": "uniform", "low": 0.0, "high": 0.01}},
     'dispersions."strapons.release_delay"', "per_strapon = true"),
    ({"strapons.mass": {"distribution": "normal", "sigma": 1.0, "spread": 2.0}},
     'dispersions."strapons.mass".spread', "unknown key"),
    ({"strapons.mass": {"distribution": "normal", "sigma": 1.0},
      "correlation": [{"paths": ["strapons.mass", "core.mass"], "coefficient": 0.5}]},
     "dispersions.correlation[0].paths", "'core.mass' is not dispersed"),
    ({"strapons.mass": {"distribution": "normal", "sigma": 1.0},
      "core.mass": {"distribution": "normal", "sigma": 1.0},
      "correlation": [{"paths": ["strapons.mass", "core.mass"], "coefficient": 1.0}]},
     "dispersions.correlation[0].coefficient", "strictly between"),
])
def test_invalid_dispersions_name_the_key(section, path, words):
    with pytest.raises(ProblemError) as err:
        _with_dispersions(section)
    assert err.value.path == path
    assert words in err.value.message


def test_cli_without_dispersions_exits_2_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["montecarlo", str(PROBLEMS / "config-a-example1-case1.toml"), "--out", str(out)])
    assert code == 2
    assert "dispersions" in capsys.readouterr().err
    assert not out.exists()


# --------------------------------------------------------------------------
# the physics: P(collision) is the measure of the collision set


def test_probability_matches_the_collision_set():
    # only the tail-off thrust T varies, uniform on [20, 60] kN; beyond the
    # design range the strap-on's aft end strikes the core (clearance falls
    # monotonically with T there), so the collision set is T > T* with T*
    # the root of the single-case simulator's clearance: the probability is
    # (60 - T*)/40 kN, and every sample must fall on the right side of T*
    problem = _with_dispersions({"strapons.thrust.magnitude": {
        "distribution": "uniform", "low": 20e3, "high": 60e3}})
    sim = problem_from_dict(editable_data(problem), source="x")

    def clearance(T):
        s = designer.simulate(sim, values={"strapons.thrust.magnitude": T}, estimate_error=False)
        return min(e["min_clearance"]["zone"] for e in s.summary["strapons"]) - 0.0

    T_star = optimize.brentq(clearance, 34e3, 40e3, xtol=1e-3)
    res = designer.montecarlo(problem, samples=2000, seed=11, worst=1, progress=False)
    T = res.values["strapons.thrust.magnitude"]
    collide = res.arrays["worst"] < 0.0
    # the batch's clearance is within 1e-4 m of the simulator's: only samples
    # within dT = 1e-4 m / |dc/dT| of T* could be misjudged
    slope = abs(clearance(T_star + 100.0) - clearance(T_star - 100.0)) / 200.0
    unsure = np.abs(T - T_star) < 1e-4 / slope
    assert np.array_equal(collide[~unsure], (T > T_star)[~unsure])
    p_true = (60e3 - T_star) / 40e3
    lo, hi = res.document["ci95"]
    assert lo <= p_true <= hi
    assert res.document["collisions"] == int(collide.sum())
    # the worst case is the largest thrust; the re-simulation agrees with the batch
    w = res.document["worst_cases"][0]
    assert w["sample"] == int(np.argmax(T))
    assert w["simulated_min_clearance"]["zone"] == pytest.approx(w["batch_min_clearance"], abs=1e-4)


# --------------------------------------------------------------------------
# reproducibility, resumption, replay


def _arrays_equal(a, b):
    assert a.keys() == b.keys()
    for k in a:
        assert np.array_equal(a[k], b[k], equal_nan=True), k


def test_identical_whatever_the_blocks_and_workers():
    problem = designer.load_problem(MC)
    a = designer.montecarlo(problem, samples=600, block=256, worst=0, progress=False, threads=2)
    b = designer.montecarlo(problem, samples=600, block=100, worst=0, progress=False, threads=1)
    c = designer.montecarlo(problem, samples=600, block=150, worst=0, progress=False, workers=2)
    _arrays_equal(a.arrays, b.arrays)
    _arrays_equal(a.arrays, c.arrays)
    assert c.document["engine"]["kind"] == "dask-local"
    for key in ("collisions", "p_collision", "ci95", "min_clearance_quantiles"):
        assert a.document[key] == c.document[key]


def test_existing_dask_cluster_by_address():
    # --scheduler ADDRESS: the path for users who outgrow one machine
    import logging

    from distributed import LocalCluster

    problem = designer.load_problem(MC)
    a = designer.montecarlo(problem, samples=300, block=128, worst=0, progress=False)
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR) as cluster:
        b = designer.montecarlo(problem, samples=300, block=128, worst=0, progress=False,
                                scheduler=cluster.scheduler_address)
    assert b.document["engine"]["kind"] == "dask"
    _arrays_equal(a.arrays, b.arrays)


def test_resume_after_interruption_equals_uninterrupted(tmp_path):
    problem = designer.load_problem(MC)
    whole = designer.montecarlo(problem, samples=500, block=100, worst=0, progress=False)
    assert interrupted_montecarlo(problem, tmp_path, samples=500) == tmp_path / ".montecarlo-checkpoint.npz"
    assert (tmp_path / ".montecarlo-checkpoint.npz").exists()
    resumed = designer.montecarlo(problem, samples=500, block=100, worst=0, checkpoint=tmp_path,
                                  progress=False)
    assert resumed.document["resumed_blocks"] == 2
    _arrays_equal(whole.arrays, resumed.arrays)
    assert (tmp_path / ".montecarlo-checkpoint.npz").exists()  # kept until the results are saved
    resumed.save(tmp_path, figures=False)
    assert not (tmp_path / ".montecarlo-checkpoint.npz").exists()


def test_cli_run_and_worst_case_replays_exactly(tmp_path):
    out = tmp_path / "mc"
    assert main(["montecarlo", str(MC), "--samples", "300", "--seed", "4", "--out", str(out),
                 "--no-progress"]) == 0
    doc = json.loads((out / "montecarlo.json").read_text())
    for key in ("problem", "samples", "seed", "collisions", "p_collision", "ci95",
                "min_clearance_quantiles"):
        assert key in doc
    assert doc["samples"] == 300 and doc["seed"] == 4
    lines = (out / "samples.csv").read_text().splitlines()
    assert len(lines) == 301
    assert_figure(out / "montecarlo_clearance.png")
    w = doc["worst_cases"][0]
    replay = tmp_path / "replay"
    assert main(["simulate", str(out / w["file"]), "--out", str(replay), "--no-figures"]) == 0
    summary = json.loads((replay / "summary.json").read_text())
    got = min(e["min_clearance"]["zone"] for e in summary["strapons"] if e["separating"])
    # the same file, the same deterministic simulator: equal to round-off
    assert got == pytest.approx(w["simulated_min_clearance"]["zone"], abs=1e-9)
    assert w["simulated_min_clearance"]["zone"] == pytest.approx(w["batch_min_clearance"], abs=1e-4)
