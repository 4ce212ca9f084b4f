"""The model and simulator against closed-form solutions.

Every case here has an exact answer; the simulator runs at rtol = 1e-12
(DOP853), so agreement to ~1e-9 in the stated units is the integrator's
accuracy, and anything worse is a modelling error.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import designer
from designer.model.rotations import quat_from_321, quat_to_matrix
from tests.conftest import variant

QUIET = {  # no thrust anywhere: the mechanism alone moves the strap-ons
    "core.thrust": 0.0,
    "strapons.thrust.magnitude": 0.0,
}


def _R_SB(angles):
    return np.array(quat_to_matrix(quat_from_321(angles)))


def test_constant_body_force_on_spinning_strapon():
    """A strap-on spinning at ω about its axis under a constant body-fixed
    force through its centre of mass: the lateral force turns with the body,
    so in the S frame x2 = a(1 - cos ωt)/ω², x3 = a(ωt - sin ωt)/ω² with
    a = T sin η / m, and x1 = ½ T cos η / m t². No torque: ω stays."""
    w1, T, eta = 2.0, 10.0e3, math.radians(30.0)
    p = variant("config-a-black-box", {
        **QUIET,
        "strapons.thrust.magnitude": T, "strapons.thrust.point": [0.0, 0.0, 0.0],
        "strapons.thrust.cant_deg": 30.0, "strapons.thrust.cant_azimuth_deg": 0.0,
        "mechanism.delta_velocity": [0.0, 0.0, 0.0], "mechanism.delta_rate": [w1, 0.0, 0.0],
        "strapons.count": 1,
    })
    r = designer.simulate(p, estimate_error=False, rtol=1e-12)
    t = r.times
    m = p.strapons.mass
    a = T * math.sin(eta) / m
    x = r.trajectory[:, 1, 0:3]
    assert x[:, 0] == pytest.approx(0.5 * T * math.cos(eta) / m * t**2, abs=1e-9)
    assert x[:, 1] - p.strapons.radius == pytest.approx(a * (1 - np.cos(w1 * t)) / w1**2, abs=1e-9)
    assert x[:, 2] == pytest.approx(a * (w1 * t - np.sin(w1 * t)) / w1**2, abs=1e-9)
    assert r.trajectory[:, 1, 9] == pytest.approx(w1, abs=1e-12)
    assert r.trajectory[:, 1, 3] == pytest.approx(np.unwrap(w1 * t + np.pi) - np.pi, abs=1e-9)


def test_torque_free_axisymmetric_precession():
    """Euler's equations for I2 = I3: ω1 constant, the transverse rate turns
    at λ = (I3 - I1) ω1 / I2 in body axes; the angular momentum stays fixed
    in the S frame and the rotational energy is constant."""
    w1, w3 = 1.5, 0.4
    p = variant("config-a-black-box", {
        **QUIET, "mechanism.delta_velocity": [0.0, 0.0, 0.0],
        "mechanism.delta_rate": [w1, 0.0, w3], "strapons.count": 1})
    r = designer.simulate(p, estimate_error=False, rtol=1e-12)
    I = np.array(p.strapons.inertia)
    lam = (I[2] - I[0]) * w1 / I[1]
    t = r.times
    w = r.trajectory[:, 1, 9:12]
    assert w[:, 0] == pytest.approx(w1, abs=1e-12)
    assert w[:, 1] == pytest.approx(w3 * np.sin(lam * t), abs=1e-9)
    assert w[:, 2] == pytest.approx(w3 * np.cos(lam * t), abs=1e-9)
    H0 = I * np.array([w1, 0.0, w3])
    for k in range(0, len(t), 20):
        H = _R_SB(r.trajectory[k, 1, 3:6]) @ (I * w[k])
        assert np.linalg.norm(H - H0) <= 1e-9 * np.linalg.norm(H0)
    energy = 0.5 * np.sum(I * w**2, axis=1)
    assert energy == pytest.approx(energy[0], rel=1e-10)


def test_single_spring_between_two_free_bodies():
    """One strap-on, one linear spring on the line of centres, no thrust:
    a 1-D oscillator in the relative coordinate with reduced mass μ. The
    spring leaves contact after a quarter period, (π/2)√(μ/k), at the
    separation speed ρ√(k/μ); momentum stays zero."""
    k, rho = 3.0e5, 0.04
    p = variant("config-a-springs", {
        **QUIET, "strapons.count": 1,
        "mechanism.springs": [{"core_point": [0.0, 0.5, 0.0], "strapon_point": [0.0, -0.5, 0.0],
                               "compression": rho, "stiffness": k}]})
    r = designer.simulate(p, estimate_error=False, rtol=1e-12)
    m_c, m_s = p.core.mass, p.strapons.mass
    mu = m_c * m_s / (m_c + m_s)
    events = r.summary["events"]
    assert len(events) == 1 and events[0]["kind"] == "separation"
    assert events[0]["time"] == pytest.approx(0.5 * math.pi * math.sqrt(mu / k), abs=1e-9)
    v_rel = r.summary["strapons"][0]["final"]["velocity_relative_S"]
    assert v_rel[1] == pytest.approx(rho * math.sqrt(k / mu), rel=1e-9)
    assert abs(v_rel[0]) < 1e-12 and abs(v_rel[2]) < 1e-12
    v = r.trajectory[:, :, 6:9]  # body axes; both bodies are not rotating
    assert np.abs(m_c * v[:, 0] + m_s * v[:, 1]).max() <= 1e-9 * m_s * abs(v_rel[1])
    assert np.abs(r.trajectory[:, 1, 9:12]).max() < 1e-12


@pytest.mark.parametrize("dv, dw", [(1.5, 0.0), (0.0, -0.1)])
def test_finite_black_box_delivers_its_increments(dv, dw):
    """A finite black box pushes with m Δv / τ and I Δω / τ for τ. With no
    other force, Δv alone (no rotation) is reached at τ exactly, with the
    radial position grown by ½ Δv2 τ; Δω alone about a principal axis is
    reached exactly, with θ3 = ½ Δω3 τ. (Together they couple through
    ω × v, which the contract's constant body-axis push does not undo.)"""
    tau = 0.2
    p = variant("config-a-black-box", {
        **QUIET, "mechanism.duration": tau, "strapons.count": 1,
        "mechanism.delta_velocity": [0.0, dv, 0.0], "mechanism.delta_rate": [0.0, 0.0, dw]})
    r = designer.simulate(p, estimate_error=False, rtol=1e-12)
    row = r.trajectory_solution.evaluate("outputs", tau)[0][0][1]
    assert row[11] == pytest.approx(dw, abs=1e-12)
    assert row[5] == pytest.approx(0.5 * dw * tau, abs=1e-12)
    assert row[7] == pytest.approx(dv, abs=1e-12)
    assert row[1] - p.strapons.radius == pytest.approx(0.5 * dv * tau, abs=1e-12)
    # and it stops pushing at τ
    end = r.trajectory[-1, 1]
    assert end[7] == pytest.approx(dv, abs=1e-12) and end[11] == pytest.approx(dw, abs=1e-12)


def test_attached_strapon_rides_rigidly_with_a_rotating_core():
    """Before its release a strap-on moves with the core: with constant
    core rates Ω its centre of mass is R(t) r0 (rotation by |Ω|t about Ω)
    plus the core's position, its rates are Ω, and its velocity carries
    Ω × r. The core's attitude is the same rotation."""
    W = np.array([0.0, 0.02, 0.05])
    p = variant("config-a-example1-case1", {"core.rates": W.tolist(), "strapons.release_time": 0.5})
    r = designer.simulate(p, estimate_error=False)
    t = r.times
    before = t < 0.5
    from scipy.spatial.transform import Rotation

    r0 = np.array([0.0, p.strapons.radius, 0.0])
    for k in np.nonzero(before)[0][::10]:
        R = Rotation.from_rotvec(W * t[k]).as_matrix()
        x = r.trajectory[k, 1, 0:3] - r.trajectory[k, 0, 0:3]
        assert x == pytest.approx(R @ r0, abs=1e-9)
        assert r.trajectory[k, 1, 9:12] == pytest.approx(W, abs=1e-12)
        assert r.trajectory[k, 0, 9:12] == pytest.approx(W, abs=1e-12)
    # after release the strap-on moves away
    assert r.summary["strapons"][0]["final"]["radial_velocity"] > 1.0


def test_core_attitude_table_is_followed():
    """The core's 3-2-1 angles follow the table linearly between its nodes."""
    table = {"time": [0.0, 0.5, 1.0], "angles_deg": [[0.0, 0.0, 0.0], [0.0, 1.0, 2.0], [1.0, 1.0, 1.0]]}
    p = variant("config-a-example1-case1", {"core.attitude_table": table})
    r = designer.simulate(p, estimate_error=False)
    t = r.times
    for i in range(3):
        expect = np.interp(t, table["time"], [a[i] for a in table["angles_deg"]])
        assert np.degrees(r.trajectory[:, 0, 3 + i]) == pytest.approx(expect, abs=1e-9)
