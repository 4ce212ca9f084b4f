"""The C step loop and dense output (designer.native.driver) against the Python
ones: the same floating-point operations in the same order, so the
trajectories must be identical, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

import designer
from designer.native import driver
from designer.simulation.trajectory import compiled_model, integrate
from tests.conftest import PROBLEMS

pytestmark = pytest.mark.skipif(driver._library() is None, reason="no C compiler")


@pytest.mark.parametrize("name", ["config-a-example1-case2", "config-a-springs",
                                  "config-a-black-box", "six-strapons-fig4"])
def test_c_loop_gives_the_python_loop_trajectory(name):
    # thrusters, springs leaving contact (events handed back to Python),
    # a black box, attached strap-ons
    problem = designer.load_problem(PROBLEMS / f"{name}.toml")
    cm = compiled_model(problem)
    p = cm.model.p_nominal
    for rtol in (1e-10, 1e-6):
        a = integrate(cm, p, rtol)
        b = integrate(cm, p, rtol, use_driver=False)
        for key in ("t0", "t1", "h", "y0", "F", "mode"):
            assert np.array_equal(getattr(a, key), getattr(b, key)), key
        assert a.events == b.events


def test_c_dense_output_matches_numpy():
    problem = designer.load_problem(PROBLEMS / "config-a-springs.toml")
    cm = compiled_model(problem)
    traj = integrate(cm, cm.model.p_nominal)
    t = np.sort(np.concatenate([traj.samples, traj.t0, traj.t1]))
    x, mode = traj.states(t)
    lib = driver._LIBRARY[0]
    driver._LIBRARY[0] = None  # the numpy path
    try:
        y, mode_np = traj.states(t)
    finally:
        driver._LIBRARY[0] = lib
    # the same seven products, summed in another order: round-off only
    assert np.abs(x - y).max() <= 1e-12 * max(1.0, np.abs(y).max())
    assert np.array_equal(mode, mode_np)
