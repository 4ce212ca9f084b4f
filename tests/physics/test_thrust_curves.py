"""Thrust-time curves (issue 26, docs/conventions.md "Thrust-time curves"):
the strap-ons' tail-off over the time since release, a side thruster's
curve over the time since its ignition (with an ignition delay), the
core's thrust over time.

The analytic check: Configuration A (Example 1 case 1) with every thrust
through the strap-on's centre of mass puts no moment on a released
strap-on, so it keeps its attitude and, with nothing else acting on it
(no springs, no aerodynamics), its velocity changes by exactly
R_CB ∫F dt / m: the curves' integrals, in closed form (trapezoids).
"""

from __future__ import annotations

import numpy as np
import pytest

import designer
from designer.batch.evaluator import BatchEvaluator
from designer.errors import ProblemError
from designer.model.forces import thrust_vector
from designer.model.metrics import strapon_impulse
from designer.model.state import VELOCITY, strapon_block, within
from designer.simulation.trajectory import compiled_model
from tests.conftest import variant

TAIL = {"time": [0.0, 0.3, 0.8], "factor": [1.0, 0.6, 0.0]}  # a tail-off to zero in 0.8 s
THRUSTER = {"time": [0.0, 0.1, 0.5], "factor": [0.0, 1.0, 0.5]}  # a 0.1 s rise, then a decay
BURN = [0.1, 1.0]
DELAY = 0.05  # s, ignition delay: the burn runs from 0.15 s to 1.05 s
MASS = 2000.0  # kg, Configuration A's strap-on
TAIL_THRUST, SIDE_THRUST = 35.0e3, 4.0e3  # N


def _through_cg(**changes):
    thruster = {"point": [0.0, 0.0, 0.0], "thrust": SIDE_THRUST, "cant_deg": 90.0,
                "cant_azimuth_deg": 0.0, "burn": BURN, "ignition_delay": DELAY, "curve": THRUSTER}
    base = {"strapons.thrust.point": [0.0, 0.0, 0.0], "strapons.thrust.cant_deg": 0.0,
            "strapons.thrust.curve": TAIL, "mechanism.thrusters": [thruster]}
    base.update(changes)
    return variant("config-a-example1-case1", base)


def _integral(curve: dict, tau: float) -> float:
    """∫_0^tau of a curve (linear between nodes, held after the last), by
    trapezoids: the independent closed form."""
    t, f = curve["time"], curve["factor"]
    out = 0.0
    for i in range(len(t) - 1):
        b = min(max(tau, t[i]), t[i + 1])
        fb = f[i] + (f[i + 1] - f[i]) * (b - t[i]) / (t[i + 1] - t[i])
        out += 0.5 * (f[i] + fb) * (b - t[i])
    return out + f[-1] * max(tau - t[-1], 0.0)


def _rotation(traj, t: float) -> np.ndarray:
    """Strap-on 1's R_CB at t (the poses' columns are R_CB column by column)."""
    return traj.evaluate("poses", t)[0][0][1, 3:12].reshape(3, 3, order="F")


def test_velocity_change_is_the_curves_integral():
    """Between and on the nodes, before and after the burn: the strap-on's
    Δv agrees with the closed form to 1e-9 m/s (DOP853 at its default
    tolerance integrates a piecewise-linear force exactly when no step
    straddles a node, which the events guarantee)."""
    result = designer.simulate(_through_cg(), estimate_error=False, check_completion=False)
    traj = result.trajectory_solution
    times = np.array([0.0, 0.1, 0.2, 0.3, 0.55, 0.8, 0.9, 1.05, 1.2, 1.5])
    x, _ = traj.states(times)
    v = x[:, within(strapon_block(1), VELOCITY)]
    R0 = _rotation(traj, 0.0)
    tail = np.array(thrust_vector(TAIL_THRUST, 0.0, 0.0)).ravel()
    side = np.array(thrust_vector(SIDE_THRUST, np.pi / 2, 0.0)).ravel()
    start, span = BURN[0] + DELAY, BURN[1] - BURN[0]
    for t, vt in zip(times, v):
        np.testing.assert_allclose(_rotation(traj, t), R0, rtol=0, atol=1e-12)  # no moment: no rotation
        burned = _integral(THRUSTER, min(max(t - start, 0.0), span))
        expected = R0 @ (tail * _integral(TAIL, t) + side * burned) / MASS
        np.testing.assert_allclose(vt - v[0], expected, rtol=0, atol=1e-9)


def test_nodes_are_time_events():
    """Every node of both curves starts or ends an integration step (to
    rounding): no step straddles a kink of the thrust."""
    traj = designer.simulate(_through_cg(), estimate_error=False, check_completion=False).trajectory_solution
    nodes = TAIL["time"] + [BURN[0] + DELAY + t for t in THRUSTER["time"]]
    ends = np.concatenate([traj.t0, traj.t1])
    for t in nodes:
        assert np.min(np.abs(ends - t)) < 1e-12, t


def test_impulse_counts_the_curve():
    """The thruster design objective's impulse: thrust times the curve's
    integral over the burn (0.9 s: 0.05 + 0.3 + 0.2 = 0.55 s of full thrust)."""
    model = compiled_model(_through_cg()).model
    p = model.p_nominal
    assert float(strapon_impulse(model, p)) == pytest.approx(SIDE_THRUST * 0.55, rel=1e-14)


def test_a_flat_curve_changes_nothing():
    """A curve of factor 1 gives the constant-thrust separation: at a local
    tolerance of 1e-12 the minimum clearances agree to 1e-10 m (only the
    step grid differs, by the curve's extra events: the two runs differ by
    their integration errors, about 1e-9 m at the default 1e-10)."""
    plain = variant("config-a-example1-case1", {})
    flat = variant("config-a-example1-case1", {"strapons.thrust.curve": {"time": [0.0, 0.4], "factor": [1.0, 1.0]}})
    a = designer.simulate(plain, rtol=1e-12, estimate_error=False, check_completion=False).summary
    b = designer.simulate(flat, rtol=1e-12, estimate_error=False, check_completion=False).summary
    for sa, sb in zip(a["strapons"], b["strapons"]):
        for c, value in sa["min_clearance"].items():
            assert sb["min_clearance"][c] == pytest.approx(value, abs=1e-10)


def test_core_thrust_curve():
    """The core's thrust curve over t: with the strap-on released at once
    and nothing between them, the core's velocity changes by
    T ∫factor dt / m_core (20,000 kg, 400 kN, Configuration A)."""
    curve = {"time": [0.0, 0.5, 1.0], "factor": [1.0, 0.2, 0.2]}
    problem = _through_cg(**{"core.thrust_curve": curve})
    traj = designer.simulate(problem, estimate_error=False, check_completion=False).trajectory_solution
    x, _ = traj.states(np.array([0.0, 0.25, 0.5, 1.5]))
    for t, row in zip([0.0, 0.25, 0.5, 1.5], x):
        dv = row[VELOCITY] - x[0][VELOCITY]
        np.testing.assert_allclose(dv, [400.0e3 * _integral(curve, t) / 20000.0, 0.0, 0.0],
                                   rtol=0, atol=1e-9)


def test_batch_evaluator_agrees_with_the_simulator():
    """The batch evaluator plans the same events: over dispersed ignition
    delays and tail-off levels its minimum clearances agree with the
    simulator's to the batch tolerance (1e-4 m, tests/integration/test_batch.py)."""
    problem = variant("config-a-thrusters-3d", {
        "strapons.thrust.curve": TAIL,
        "mechanism.thrusters.0.curve": THRUSTER})
    rng = np.random.default_rng(3)
    k = 6
    values = {"mechanism.thrusters.0.ignition_delay": rng.uniform(0.0, 0.1, k),
              "strapons.thrust.magnitude": rng.uniform(10e3, 40e3, k)}
    res = BatchEvaluator(problem).evaluate(values)
    for i in range(k):
        s = designer.simulate(problem, estimate_error=False, check_completion=False,
                              values={p: float(v[i]) for p, v in values.items()}).summary
        for c in problem.clearance.criteria:
            ref = [e["min_clearance"][c] for e in s["strapons"] if e["separating"]]
            np.testing.assert_allclose(res.min_clearance[c][i], ref, rtol=0, atol=1e-4)


@pytest.mark.parametrize("curve, path, words", [
    ({"time": [0.1, 0.5], "factor": [1.0, 0.0]}, "strapons.thrust.curve.time[0]", "must be 0"),
    ({"time": [0.0, 0.5, 0.5], "factor": [1.0, 0.5, 0.0]}, "strapons.thrust.curve.time[2]", "increase"),
    ({"time": [0.0, 0.5], "factor": [1.0, 0.5, 0.0]}, "strapons.thrust.curve.factor", "entries"),
    ({"time": [0.0, 0.5], "factor": [1.0, -0.5]}, "strapons.thrust.curve.factor", ""),
])
def test_bad_curves_name_their_key(curve, path, words):
    with pytest.raises(ProblemError) as err:
        variant("config-a-example1-case1", {"strapons.thrust.curve": curve})
    assert path in str(err.value) and words in str(err.value)
