"""Figures draw the bodies that were simulated, at the actual parameters."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.patches import Polygon, Rectangle

import designer
from designer.plots.snapshots import plot_snapshots
from tests.conftest import PROBLEMS


def test_snapshots_draw_the_simulated_diameters():
    """With ``values=`` changing both diameters, the strap-on outlines are
    d = 1.3 m wide (the distance between the two corners at its nose) and
    the core D = 0.9 m, not the file's 1.0 m and 1.0 m: the outlines come
    from the model at the run's parameter vector."""
    problem = designer.load_problem(PROBLEMS / "config-a-example1-case1.toml")
    assert (problem.strapons.diameter, problem.core.diameter) == (1.0, 1.0)
    result = designer.simulate(problem, estimate_error=False,
                               values={"strapons.diameter": 1.3, "core.diameter": 0.9})
    fig = plot_snapshots(result)
    outlines = [p.get_xy() for p in fig.axes[0].patches if isinstance(p, Polygon)]
    core = [p for p in fig.axes[0].patches if isinstance(p, Rectangle)]
    assert outlines and len(core) == 1
    for xy in outlines:
        assert np.linalg.norm(xy[0] - xy[3]) == pytest.approx(1.3, abs=1e-12)
    assert core[0].get_width() == pytest.approx(0.9, abs=1e-12)
