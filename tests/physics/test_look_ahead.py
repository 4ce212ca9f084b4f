"""The design's window-end condition: the smooth clearances extrapolated
one window ahead (designer.criteria.build_look_ahead, docs/conventions.md
§3).

Its rate term is the total derivative of each smooth clearance along the
one model's right-hand side (the core's attitude prescribed in time), so
it must equal the slope of the same clearance along a simulated
trajectory. The evaluator's row is that look-ahead's least entry minus the
margin, at the window's end.
"""

from __future__ import annotations

import numpy as np
import pytest

from designer.criteria import build_look_ahead, build_smooth
from designer.design.evaluate import Evaluator
from designer.problem.load import load_problem
from designer.problem.paths import numeric_leaves, problem_data
from designer.simulation.trajectory import compiled_model, integrate
from tests.conftest import PROBLEMS

STEP = 1e-5  # s: central differences of the dense output, error ~ STEP^2 g''' ~ 1e-10 m/s


@pytest.mark.parametrize("name", ["config-a-spring-design", "config-a-thruster-design"])
def test_rate_is_the_clearance_slope_along_the_trajectory(name):
    problem = load_problem(PROBLEMS / f"{name}.toml")
    cm = compiled_model(problem)
    model = cm.model
    ahead, labels = build_look_ahead(model, ["zone"])
    smooth, same = build_smooth(model, ["zone"])
    assert labels == same
    p = model.parameter_vector({})
    traj = integrate(cm, p, rtol=1e-12)
    for t in (0.35 * traj.end, 0.8 * traj.end):  # inside a step of one mode
        x, mode = traj.states(np.array([t - STEP, t, t + STEP]))
        assert (mode[0] == mode[2]).all()
        g = [np.asarray(smooth(x[i], t + (i - 1) * STEP, p, mode[1])).ravel() for i in range(3)]
        slope = (g[2] - g[0]) / (2 * STEP)
        tau = 0.7  # s, any look-ahead: the function is g + tau dg/dt
        extrapolated = np.asarray(ahead(x[1], t, p, mode[1], tau)).ravel()
        # the dense output's interpolation error (DOP853, rtol 1e-12) and
        # the differencing error together stay below 1e-7 m/s
        np.testing.assert_allclose((extrapolated - g[1]) / tau, slope, rtol=0, atol=1e-7)
        assert np.abs(slope).max() > 1e-2  # a clearance that moves: the check could fail


def test_evaluator_row_is_the_least_look_ahead_minus_margin():
    problem = load_problem(PROBLEMS / "config-a-spring-design.toml")
    ev = Evaluator(problem, [{}])
    leaves = numeric_leaves(problem_data(problem))
    e = ev.evaluate({v.name: leaves[v.name] for v in problem.design.variables})
    row = [i for i, lab in enumerate(ev.labels) if lab[1] == "window_end"]
    assert len(row) == 1
    traj = e.trajectories[0]
    cm = compiled_model(problem)
    ahead, _ = build_look_ahead(cm.model, problem.design.criteria)
    x, mode = traj.states([traj.end])
    tau = float(traj.p[cm.model.index["problem.duration"]])
    expected = float(np.asarray(ahead(x[0], traj.end, traj.p, mode[0], tau)).min()) - ev.margin
    assert e.conditions[row[0]] == pytest.approx(expected, abs=1e-12)
