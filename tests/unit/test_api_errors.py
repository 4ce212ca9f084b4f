"""The Python API's errors (issue 28, section 3): an input that cannot run
is a ProblemError (naming what is wrong), a method that does not succeed a
SolverError; every study takes a path as well as a Problem."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import designer
from designer.errors import NonFiniteError, ProblemError, SolverError

PROBLEMS = Path(__file__).resolve().parents[2] / "problems"
PLAIN = PROBLEMS / "config-a-example1-case1.toml"
DISPERSED = PROBLEMS / "config-a-thruster-montecarlo.toml"


def test_reliable_solve_takes_a_path_and_names_the_missing_section():
    with pytest.raises(ProblemError) as err:
        designer.reliable_solve(str(PLAIN))
    assert err.value.path == "design.reliability" and err.value.file == str(PLAIN)


def test_compare_of_nothing_is_a_problem_error():
    with pytest.raises(ProblemError, match="at least one design"):
        designer.compare([])


@pytest.mark.parametrize("kwargs, key", [({"samples": 0}, "samples"),
                                         ({"workers": 2, "scheduler": "tcp://x:1"}, "workers"),
                                         ({"workers": 0}, "workers")])
def test_montecarlo_arguments_out_of_range_are_problem_errors(kwargs, key):
    with pytest.raises(ProblemError) as err:
        designer.montecarlo(DISPERSED, progress=False, **kwargs)
    assert err.value.path == key


def test_rare_event_method_and_non_finite_clearances():
    from designer.studies.rare_events import estimate

    with pytest.raises(ProblemError, match="must be one of"):
        estimate(lambda u: u[:, 0], 2, "bogus")

    def g(u):  # finite for FORM's pilot block, NaN at its searches' single points
        if len(u) < 10:
            raise NonFiniteError("least clearance", 1, len(u), "point 0")
        return 3.0 - u[:, 0]

    for method in ("form", "importance"):  # OpenTURNS re-raises it as a RuntimeError of its own
        with pytest.raises(NonFiniteError):
            estimate(g, 2, method, seed=1)


def test_a_convex_region_that_cannot_be_built_is_a_solver_error():
    from designer.studies import region

    segments = np.array([[[0.4, 0.5], [0.6, 0.5]]])  # through the seed
    with pytest.raises(SolverError, match="seed lies on the boundary"):
        region.separating_lines(np.eye(2), np.array([0.5, 0.5]), segments)


def test_dir_lists_every_public_name():
    assert set(designer.__all__) <= set(dir(designer))
    for name in ("simulate", "solve", "envelope", "montecarlo", "compare", "reliable_solve"):
        assert callable(getattr(designer, name))
