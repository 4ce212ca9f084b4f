"""Smooth clearances (for the optimiser) against the exact criteria."""

from __future__ import annotations

import numpy as np
import pytest

import designer
from designer.criteria import build_smooth
from tests.conftest import PROBLEMS

NAMES = ["config-a-example1-case1", "config-a-example1-case2", "config-a-example1-case3",
            "six-strapons-fig4"]
# What each smooth form may differ from the exact one by [m], from their
# docstrings: zone exact; tips 1.1 mm conservative beside the wall (corner
# regions are not reached on these problems); projection 3.1 mm conservative
# smoothing plus sampling of the segment (1 mm allowed).
BOUNDS = {"zone": (1e-12, 1e-12), "tips": (1.2e-3, 1e-12), "projection": (3.6e-3, 1e-3)}


@pytest.mark.parametrize("name", NAMES)
def test_smooth_forms_track_the_exact_criteria(name):
    """At every node, the least smooth constraint of each criterion lies
    within [exact - conservatism, exact + excess] of the exact clearance,
    where the clearance is within 0.1 m of contact (the region that
    decides a design; far away only the sign matters)."""
    r = designer.simulate(designer.load_problem(PROBLEMS / f"{name}.toml"), estimate_error=False)
    traj = r.trajectory_solution
    crit = [c for c in r.problem.clearance.criteria if c in BOUNDS]  # distance: test_distance.py
    f, labels = build_smooth(traj.model, crit)
    t = traj.nodes()
    x, mode = traj.states(t)
    g = np.array([np.asarray(f(x[i], t[i], traj.p, mode[i])).ravel() for i in range(len(t))])
    for c in crit:
        exact = r.clearances[c].clearance
        below, above = BOUNDS[c]
        for j in r.problem.separating:
            cols = [i for i, lab in enumerate(labels) if lab == (c, j)]
            smooth = g[:, cols].min(axis=1)
            near = np.abs(exact[:, j - 1]) < 0.1
            diff = smooth[near] - exact[near, j - 1]
            assert diff.min() >= -below, (c, j, diff.min())
            assert diff.max() <= above, (c, j, diff.max())
            # the sign (collision or not) agrees wherever it is not marginal
            clear = np.abs(exact[:, j - 1]) > below + above
            assert np.all(np.sign(smooth[clear]) == np.sign(exact[clear, j - 1]))
