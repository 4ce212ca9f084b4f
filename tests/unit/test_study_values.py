"""Every value a run sets passes the checks of the file (issue 15 items 1, 3, 7).

A ``[scenarios]`` row, the ends of an ``[[envelope.axes]]`` range, the
support of a ``[dispersions]`` distribution and the API's ``values=`` each
replace numbers of the problem; each is refused with
:class:`designer.errors.ProblemError`, naming the key and where the value
came from, when the file could not hold it.
"""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

from designer.errors import ProblemError
from designer.problem import dispersions
from designer.problem.load import problem_from_dict, with_values
from designer.problem.values import Z_MAX, support
from designer.simulation import run

REPO = Path(__file__).resolve().parents[2]


def bundled(name: str) -> dict:
    return tomllib.loads((REPO / "problems" / name).read_text(encoding="utf-8"))


def refused(data: dict) -> ProblemError:
    with pytest.raises(ProblemError) as info:
        problem_from_dict(data, source="x.toml")
    assert info.value.file == "x.toml"
    return info.value


def test_negative_mass_scenario_is_refused():
    data = bundled("config-a-example1-case1.toml")
    data["scenarios"] = {"core.mass": [20000.0, -20000.0]}
    err = refused(data)
    assert err.path == "core.mass"
    assert "greater than 0" in err.message and "scenario 2" in err.message


def test_scenario_breaking_a_rule_across_keys_is_refused():
    # one inertia component raised past the sum of the other two: no rigid
    # body has it (the triangle rule spans three keys)
    data = bundled("config-a-example1-case1.toml")
    inertia = data["strapons"]["inertia"]
    data["scenarios"] = {"strapons.inertia.0": [inertia[1] + inertia[2] + 1.0]}
    err = refused(data)
    assert err.path == "strapons.inertia[0]" and "triangle" in err.message


def test_scenario_of_a_boolean_is_refused():
    data = bundled("config-a-example1-case1.toml")
    data["scenarios"] = {"core.mass": [True]}
    assert "finite numbers" in refused(data).message


def test_envelope_axis_end_is_checked():
    data = bundled("config-a-springs-envelope.toml")
    axis = data["envelope"]["axes"][0]
    problem_from_dict(data)  # valid as bundled
    axis["path"] = "strapons.mass"
    axis["range"] = [-10.0, 2000.0]
    axis.pop("linked", None)
    err = refused(data)
    assert err.path == "strapons.mass"
    assert "envelope.axes[0].range (low end -10)" in err.message


def test_normal_dispersion_that_can_sample_a_negative_mass_is_refused():
    data = bundled("config-a-thruster-montecarlo.toml")
    # 2000 kg - 8.29 x 300 kg < 0: the generator can draw it
    data["dispersions"]["strapons.mass"] = {"distribution": "normal", "sigma": 300.0}
    err = refused(data)
    assert err.path == "strapons.mass" and "lowest possible sample" in err.message


def test_normal_dispersion_inside_the_support_is_accepted():
    data = bundled("config-a-thruster-montecarlo.toml")
    data["dispersions"]["strapons.mass"] = {"distribution": "normal", "sigma": 200.0}
    problem_from_dict(data)  # 2000 - 8.29 x 200 = 342 kg > 0


def test_uniform_dispersion_reaching_a_negative_thrust_is_refused():
    data = bundled("config-a-thruster-montecarlo.toml")
    data["dispersions"]["strapons.thrust.magnitude"]["low"] = -1.0
    err = refused(data)
    assert err.path == "strapons.thrust.magnitude"


def test_generator_scores_are_bounded_by_z_max():
    # the uniforms lie in [2**-54, 1 - 2**-53]: the extreme integers of the
    # stream map to the two ends, never to 0 or 1 (a normal draw of inf)
    top = np.array([2.0 ** 53 - 1, 0.0])
    u = np.minimum((top + 0.5) * 2.0 ** -53, 1.0 - 2.0 ** -53)
    z = dispersions.special.ndtri(u)
    assert np.all(np.isfinite(z)) and np.max(np.abs(z)) == pytest.approx(Z_MAX, abs=0)
    assert Z_MAX == pytest.approx(8.2924, abs=1e-4)
    streams = dispersions.uniform_stream(3, "x", np.arange(100000, dtype=np.uint64))
    assert 0 < streams.min() and streams.max() < 1


def test_normal_support_grows_with_correlation():
    # with coefficient rho, the second score is rho z1 + sqrt(1 - rho^2) z2:
    # its bound is Z_MAX (|rho| + sqrt(1 - rho^2))
    problem = problem_from_dict(bundled("config-a-thruster-montecarlo.toml"))
    spec = problem.dispersion_spec()
    bounds = dict(zip(spec.paths, support(spec)))
    q = {q.path: q for q in spec.quantities}["mechanism.thrusters.1.thrust"]
    lo, hi = bounds["mechanism.thrusters.1.thrust"]
    s = Z_MAX * (0.5 + np.sqrt(1 - 0.25))
    assert hi - q.mean == pytest.approx(s * q.sigma, rel=1e-12)
    assert q.mean - lo == pytest.approx(s * q.sigma, rel=1e-12)


@pytest.fixture(scope="module")
def problem():
    return problem_from_dict(bundled("config-a-example1-case1.toml"), source="case1.toml")


class TestApiValues:
    """``designer.simulate(problem, values=...)`` validates like the CLI
    (before compiling anything: these tests build no model)."""

    def test_misspelt_key_suggests_the_right_one(self, problem):
        with pytest.raises(ProblemError) as info:
            with_values(problem, {"mechanism.thrusters.1.thrst": 4.5e3})
        assert info.value.path == "values"
        assert "did you mean 'mechanism.thrusters.1.thrust'" in info.value.message

    def test_negative_thrust_is_refused_like_in_the_file(self, problem):
        with pytest.raises(ProblemError) as info:
            with_values(problem, {"mechanism.thrusters.1.thrust": -4.5e3})
        assert info.value.path == "mechanism.thrusters[1].thrust"
        assert "greater than or equal to 0" in info.value.message
        assert "values=" in info.value.message

    @pytest.mark.parametrize("value", [True, "4500", float("nan"), float("inf")])
    def test_non_numbers_are_refused(self, problem, value):
        with pytest.raises(ProblemError) as info:
            with_values(problem, {"mechanism.thrusters.1.thrust": value})
        assert info.value.path == 'values."mechanism.thrusters.1.thrust"'

    def test_valid_values_give_the_problem_with_them(self, problem):
        p = with_values(problem, {"mechanism.thrusters.1.thrust": 4.5e3})
        assert p.mechanism.thrusters[1].thrust == 4.5e3
        assert p.core == problem.core

    def test_simulate_refuses_before_any_work(self, problem, monkeypatch):
        def no_model(*args, **kwargs):
            raise AssertionError("compiled before validating")

        monkeypatch.setattr(run, "compiled_model", no_model)
        with pytest.raises(ProblemError):
            run.simulate(problem, values={"core.mass": -1.0})
