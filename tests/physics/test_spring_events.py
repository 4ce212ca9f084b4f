"""Spring contact changes located by the simulator: every one found, each
at a root of its deflection, also when several fall within one step.

The six-strap-on design's weak-spring scenario (strap-on 1's springs 10 %
weaker) lets its twelve springs go at twelve distinct times, pairs of them
a few nanoseconds to a fraction of a microsecond apart (strap-ons 2 and 5,
3 and 6, on either side of the weak one): far inside one integration step,
so the step's event search must locate the earliest and find the other
again from it (designer.simulation.trajectory._first_spring_event).
"""

from __future__ import annotations

import numpy as np

import designer
from designer.problem.scenarios import expand
from designer.simulation.trajectory import EVENT_TIME_TOL, compiled_model, integrate
from tests.conftest import PROBLEMS


def test_every_spring_lets_go_once_at_a_root_of_its_deflection():
    problem = designer.load_problem(PROBLEMS / "six-strapon-spring-design.toml")
    cm = compiled_model(problem)
    weak = expand(problem)[1]
    assert weak == {"strapons.spring_force_factor.0": 0.9}
    traj = integrate(cm, cm.model.parameter_vector(weak))
    ns = len(cm.model.springs)
    events = traj.events
    # every spring of every strap-on, once, and only letting go (they start compressed)
    assert sorted((e["strapon"], e["spring"]) for e in events) == \
        [(j, k) for j in range(1, 7) for k in range(ns)]
    assert all(e["kind"] == "separation" for e in events)
    times = np.array([e["time"] for e in events])
    assert np.all(np.diff(times) > 0)
    # the same-step case is covered: some changes less than a microsecond apart
    assert np.diff(times).min() < 1e-6
    delta = 1e-9  # s, either side of each event
    for e in events:
        i = (e["strapon"] - 1) * ns + e["spring"]
        before, after = traj.evaluate("deflection", [e["time"] - delta, e["time"] + delta])[0][:, i]
        assert before > 0 > after, e
        # the root by the secant through the two sides (the deflection is
        # smooth: its curvature moves this by ~1e-17 s over 2 ns); Brent's
        # search stops within EVENT_TIME_TOL of it
        rate = (before - after) / (2 * delta)
        assert abs((before + after) / (2 * rate)) <= 2 * EVENT_TIME_TOL, e
