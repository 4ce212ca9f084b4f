"""Conservation laws and symmetries the model must keep."""

from __future__ import annotations

import numpy as np
import pytest

import designer
from designer.model.rotations import rot_x
from designer.simulation.run import sample_positions
from tests.conftest import PROBLEMS, variant

SPRINGS_ONLY = {  # no thrust, no core rates: the springs are the only forces
    "core.thrust": 0.0,
    "strapons.thrust.magnitude": 0.0,
    # unequal springs so that the strap-ons also rotate
    "mechanism.springs.1.stiffness": 1.0e5,
}


def _energy_and_momentum(result):
    """Kinetic + spring energy [J] and total linear momentum [N s] (C frame)
    at the samples, from the trajectory and the spring deflections."""
    p = result.problem
    traj = result.trajectory_solution
    t = result.times
    rows = result.trajectory
    m = np.array([p.core.mass] + [p.strapons.mass] * p.strapons.count)
    I = np.array(p.strapons.inertia)
    v_body = rows[:, :, 6:9]
    kinetic = 0.5 * np.sum(m * np.sum(v_body**2, axis=2), axis=1)
    kinetic += 0.5 * np.sum(I * rows[:, 1:, 9:12] ** 2, axis=(1, 2))
    delta = traj.evaluate("deflection", t)[0]
    k = np.tile([s.stiffness for s in p.mechanism.springs], p.strapons.count)
    potential = 0.5 * np.sum(k * np.maximum(delta, 0.0) ** 2, axis=1)
    # momentum in C axes needs the C-frame velocities: take them from the state
    xe = traj.evaluate("effective", t)[0]
    model = traj.model
    v_c = [xe[:, 3:6]] + [xe[:, model.strapon_slice(j).start + 3:model.strapon_slice(j).start + 6]
                          for j in range(1, model.n + 1)]
    momentum = sum(mi * vi for mi, vi in zip(m, v_c))
    return kinetic + potential, momentum


@pytest.mark.parametrize("count", [2, 3])
def test_springs_conserve_momentum_and_energy(count):
    """With springs only, total linear momentum stays zero and kinetic plus
    spring energy stays at the initial ½ Σ k ρ² (the ideal core control does
    no work while the core does not rotate), each to 1e-9 relative: the
    integrator runs at rtol 1e-12, and the contact changes are located to
    1e-12 s, so a smeared event would show here first."""
    p = variant("config-a-springs", {**SPRINGS_ONLY, "strapons.count": count})
    r = designer.simulate(p, estimate_error=False, rtol=1e-12)
    energy, momentum = _energy_and_momentum(r)
    e0 = count * sum(0.5 * s.stiffness * s.compression**2 for s in p.mechanism.springs)
    assert energy == pytest.approx(e0, rel=1e-9)
    p_scale = p.strapons.mass * np.abs(r.trajectory[-1, 1, 6:9]).max()
    assert np.abs(momentum).max() <= 1e-9 * p_scale
    # the springs did let go (the check covers both phases)
    assert {e["kind"] for e in r.summary["events"]} == {"separation"}


@pytest.mark.parametrize("count", [2, 3, 4])
def test_symmetric_ring_gives_no_net_lateral_force_on_core(count):
    """N identical strap-ons released together push the core from all sides
    alike: the net lateral force and the moment on it cancel (to rounding
    of the peak spring force), and the core does not move sideways."""
    p = variant("config-a-springs", {"strapons.count": count})
    r = designer.simulate(p, estimate_error=False)
    F = r.disturbance[:, 0:3]
    M = r.disturbance[:, 3:6]
    peak = np.abs(F).max()
    spring_peak = count * sum(s.stiffness * s.compression for s in p.mechanism.springs)
    assert np.abs(F[:, 1:3]).max() <= 1e-9 * spring_peak
    assert np.abs(M).max() <= 1e-9 * spring_peak * 3.0
    assert peak <= spring_peak
    assert np.abs(r.trajectory[:, 0, 1:3]).max() <= 1e-9


def test_ring_azimuth_does_not_change_motion_in_S_frames():
    """Turning the whole ring about the core's axis changes nothing in each
    strap-on's own S frame: same S-frame displacement, angles, body-axis
    velocities and rates (to 1e-9; both runs at rtol 1e-12, so their
    different step sequences differ by ~1e-11)."""
    a = designer.simulate(designer.load_problem(PROBLEMS / "config-a-example1-case1.toml"),
                          estimate_error=False, rtol=1e-12)
    b = designer.simulate(variant("config-a-example1-case1", {"strapons.azimuth_deg": 37.0}),
                          estimate_error=False, rtol=1e-12)
    for j, phi0 in ((1, 0.0), (2, 180.0)):
        Ra = np.array(rot_x(np.radians(phi0)))
        Rb = np.array(rot_x(np.radians(phi0 + 37.0)))
        da = (a.trajectory[:, j, 0:3] - a.trajectory[0, j, 0:3]) @ Ra
        db = (b.trajectory[:, j, 0:3] - b.trajectory[0, j, 0:3]) @ Rb
        assert db == pytest.approx(da, abs=1e-9)
        assert b.trajectory[:, j, 3:12] == pytest.approx(a.trajectory[:, j, 3:12], abs=1e-9)


@pytest.mark.parametrize("name", ["config-a-example1-case1", "config-a-example1-case2",
                                  "config-a-example1-case3", "config-a-springs",
                                  "config-a-black-box"])
def test_self_convergence(name):
    """The default simulation's positions agree with a reference run at a
    1e5 times tighter tolerance to 1e-6 m (the accuracy the product
    promises), and the error bound ``simulate`` reports is earned: it bounds
    the true error of the trajectory it returns (the run at RTOL/100, whose
    error is measured here against the reference), and it is the default
    run's error to within a factor of 2 (it is |default - RTOL/100|, and the
    RTOL/100 run is 10-100 times closer to the reference: measured
    4.4e-9 vs 2.9e-11 m on Example 1 case 1), not a loose over-estimate."""
    from designer.simulation.trajectory import RTOL, compiled_model, integrate

    p = designer.load_problem(PROBLEMS / f"{name}.toml")
    cm = compiled_model(p)
    reference = sample_positions(integrate(cm, cm.model.p_nominal, RTOL / 1e5))
    default_error = np.abs(sample_positions(integrate(cm, cm.model.p_nominal, RTOL)) - reference).max()
    assert default_error <= 1e-6
    result = designer.simulate(p)
    returned_error = np.abs(sample_positions(result.trajectory_solution) - reference).max()
    reported = result.summary["integration"]["position_error_estimate_m"]
    assert returned_error <= reported
    assert 0.5 * default_error <= reported <= 2.0 * default_error


@pytest.mark.parametrize("name", ["config-a-example1-case1", "config-a-springs",
                                  "six-strapon-spring-design", "six-strapons-fig4"])
def test_steps_tile_the_window(name):
    """Every accepted step starts where the previous one ended and the last
    ends with the window: no stretch of time is skipped, also when a step
    aimed at a time event is rejected and retried shorter (the six-strap-on
    problem's first step is)."""
    from designer.simulation.trajectory import compiled_model, integrate

    p = designer.load_problem(PROBLEMS / f"{name}.toml")
    cm = compiled_model(p)
    traj = integrate(cm, cm.model.p_nominal)
    assert traj.t0[0] == 0.0
    assert np.abs(traj.t0[1:] - traj.t1[:-1]).max() <= 1e-12
    assert traj.t1[-1] == pytest.approx(p.strapons.release_time + max(p.strapons.release_delay)
                                        + p.problem.duration, abs=1e-12)
