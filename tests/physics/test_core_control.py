"""The core under its control system (issue 27): analytic responses of the
loop, the limit of high gains, and the angular momentum balance.

The loop is docs/conventions.md, "The core's control loop": per core body
axis ``I ω̇ = M_dist + M``, ``M`` the saturated PD(+I) command through a
first-order lag (none when τ = 0)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
from scipy.optimize import brentq

import designer
from designer.simulation import core_control
from designer.simulation.run import sample_positions
from tests.conftest import variant

I3 = 4.0e5  # kg m^2: Configuration A's core about X3 (problems/config-a-example1-case1.toml)


def _step_problem(control: dict, duration: float = 1.5):
    """Example 1's thruster separation (side thrusters load only the
    strap-ons, Eq. 14) with a step moment about the core's X3 from t = 0:
    the loop is the only thing that turns the core, about one principal
    axis, so ω × Iω = 0 and the response is the loop's own."""
    return variant("config-a-example1-case1", {"core.control": control, "problem.duration": duration})


def _theta3(result, t):
    """The core's rotation about X3 [rad] at ``t``: e3 = sin θ for a turn
    about X3 alone (the reference is fixed)."""
    return np.arcsin(core_control.history(result.trajectory_solution, t)[:, 2])


def test_step_moment_gives_the_second_order_response():
    """An unsaturated PD loop without lag under a step moment M is the
    second-order system I θ'' + kd θ' + kp sin θ = M. At θ_ss = M/kp =
    5e-4 rad, sin θ differs from θ by θ²/6 = 4e-8 relative, so the
    response must be the linear one,
    θ = θ_ss [1 − e^{−ζωt} (cos ω_d t + ζ/√(1−ζ²) sin ω_d t)],
    to 1e-6 of θ_ss at every sample (DOP853 at rtol 1e-12), with its
    overshoot exp(−ζπ/√(1−ζ²)) at t_p = π/ω_d (located between the
    samples, to 1e-6 relative and 1e-6 s) and its 2 % settling time to
    1e-6 s. The gains are given as bandwidth and damping ratio, so this
    also checks kp = I ω², kd = 2 ζ ω I."""
    omega, zeta = 10.0, 0.5
    kp = I3 * omega**2
    M = 5e-4 * kp
    p = _step_problem({"bandwidth_rad_s": [10.0, omega, omega], "damping_ratio": [0.7, 0.7, zeta],
                       "disturbance_moment": [0.0, 0.0, M]})
    r = designer.simulate(p, estimate_error=False, rtol=1e-12)
    theta_ss = M / kp
    wd = omega * math.sqrt(1 - zeta**2)
    analytic = lambda t: theta_ss * (1 - np.exp(-zeta * omega * t) * (  # noqa: E731
        np.cos(wd * t) + zeta / math.sqrt(1 - zeta**2) * np.sin(wd * t)))
    t = r.times
    assert np.abs(_theta3(r, t) - analytic(t)).max() <= 1e-6 * theta_ss

    c = r.summary["core"]["control"]
    overshoot = math.exp(-zeta * math.pi / math.sqrt(1 - zeta**2))
    assert math.radians(c["attitude_error_peak_deg"]) == pytest.approx(theta_ss * (1 + overshoot), rel=1e-6)
    assert c["attitude_error_peak_time"] == pytest.approx(math.pi / wd, abs=1e-6)
    assert c["saturation"] == [] and c["excursion_verdict"] == "within"

    # 2 % settling: the last time |θ − θ_ss| = 0.02 θ_ss, bracketed on the
    # analytic envelope's crossing and found on each response
    band = lambda f: (lambda s: abs(f(np.array([s]))[0] - theta_ss) - 0.02 * theta_ss)  # noqa: E731
    grid = np.linspace(0.05, 1.5, 30001)
    over = np.abs(analytic(grid) - theta_ss) > 0.02 * theta_ss
    k = np.nonzero(over)[0][-1]
    t_s = brentq(band(analytic), grid[k], grid[k + 1], xtol=1e-13)
    t_s_sim = brentq(band(lambda s: _theta3(r, s)), grid[k], grid[k + 1], xtol=1e-13)
    assert t_s_sim == pytest.approx(t_s, abs=1e-6)


def test_actuator_lag_gives_the_third_order_response():
    """With a lag τ the loop is linear of third order, state (θ, θ', M):
    θ'' = (M + M_d)/I, τ M' = −kp θ − kd θ' − M. Its solution from rest is
    the matrix exponential's; the simulated θ must match it to 1e-6 of
    M_d/kp at every sample. The gains are given directly (kp, kd), with
    an integral gain on the other axes only (which do not move)."""
    kp, kd, tau = 4.0e7, 4.0e6, 0.05
    M_d = 2e-4 * kp
    p = _step_problem({"kp": [1e6, 1e7, kp], "kd": [1e5, 1e6, kd], "ki": [1e5, 1e6, 0.0],
                       "actuator_time_constant": tau, "disturbance_moment": [0.0, 0.0, M_d]})
    r = designer.simulate(p, estimate_error=False, rtol=1e-12)
    A = np.array([[0, 1, 0], [0, 0, 1 / I3], [-kp / tau, -kd / tau, -1 / tau]])
    b = np.array([0, M_d / I3, 0])
    # x' = A x + b from 0: x(t) = A⁻¹ (e^{At} − I) b
    theta = [np.linalg.solve(A, (scipy.linalg.expm(A * s) - np.eye(3)) @ b)[0] for s in r.times]
    assert np.abs(_theta3(r, r.times) - theta).max() <= 1e-6 * M_d / kp
    # the lag makes the applied moment start from 0: it lags the command
    rows = core_control.history(r.trajectory_solution, r.times)
    assert rows[0, 8] == 0.0 and abs(rows[-1, 8] + M_d) <= 0.05 * M_d


def _unbalanced_springs(changes: dict):
    """Configuration A's springs with strap-on 2's at 60 % force: the
    reactions no longer cancel and the core takes a yaw moment (Eq. 14b);
    a light core (inertia / 100) so that it turns measurably."""
    return variant("config-a-springs", {"strapons.spring_force_factor": [1.0, 0.6],
                                        "core.inertia": [1.0e2, 4.0e3, 4.0e3],
                                        "clearance.criteria": ["zone"], "clearance.tips": None,
                                        **changes})


def test_high_gains_approach_the_prescribed_attitude():
    """As the bandwidth ω grows the loop holds the core ever closer to its
    prescribed attitude, and the strap-ons' motion tends to the ideal
    control's, clearances included. The springs' moment is a pulse of
    about 0.1 s, shorter than the loop's response at these bandwidths: the
    peak error of a PD loop under an impulse H is about H/(I ω), so each
    fourfold bandwidth must divide it by about 4 (at least 3 asserted;
    measured 4.6 and 4.4), and the strap-ons' positions likewise."""
    ideal = designer.simulate(_unbalanced_springs({}), estimate_error=False)
    x_ideal = sample_positions(ideal.trajectory_solution)
    end_ideal = ideal.clearances["zone"].clearance[-1, 1]
    errors, gaps, ends = [], [], []
    for omega in (5.0, 20.0, 80.0):
        r = designer.simulate(_unbalanced_springs({"core.control": {
            "bandwidth_rad_s": [omega] * 3, "damping_ratio": [0.8] * 3}}), estimate_error=False)
        errors.append(r.summary["core"]["control"]["attitude_error_peak_deg"])
        gaps.append(np.abs(sample_positions(r.trajectory_solution) - x_ideal).max())
        ends.append(abs(r.clearances["zone"].clearance[-1, 1] - end_ideal))
    assert errors[0] > 0.01  # deg: the light core does turn at low gain
    assert errors[1] < errors[0] / 3 and errors[2] < errors[1] / 3
    assert gaps[1] < gaps[0] / 3 and gaps[2] < gaps[1] / 3 and gaps[2] < 1e-3
    assert ends[1] < ends[0] / 3 and ends[2] < ends[1] / 3


def _angular_momentum(result) -> np.ndarray:
    """Total angular momentum [N m s] of core and strap-ons about C's
    origin, in C axes, at the samples: Σ m r × v + R I ω."""
    p = result.problem
    traj = result.trajectory_solution
    t = result.times
    model = traj.model
    poses = traj.evaluate("poses", t)[0]
    xe = traj.evaluate("effective", t)[0]
    rows = result.trajectory
    H = np.zeros((len(t), 3))
    for b in range(model.n + 1):
        m = p.core.mass if b == 0 else p.strapons.mass
        inertia = np.array(p.core.inertia if b == 0 else p.strapons.inertia)
        v = xe[:, 3:6] if b == 0 else xe[:, model.strapon_slice(b).start + 3:model.strapon_slice(b).start + 6]
        R = poses[:, b, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)  # flattened column by column
        H += m * np.cross(poses[:, b, 0:3], v) + np.einsum("kij,kj->ki", R, inertia * rows[:, b, 9:12])
    return H


def test_saturated_loop_keeps_the_angular_momentum_balance():
    """Springs are internal forces (action and reaction along one line),
    and with every thrust off the only torques on the whole system are
    the control moment M and the step moment M_d on the core. So
    H(t) − H(0) = ∫ R_CB0 (M + M_d) dt, to 1e-8 of the impulse, with the
    loop saturated (a moment limit below M_d, so the command is clipped
    from the first instant) and lagged."""
    M_d = 400.0
    r = designer.simulate(_unbalanced_springs({
        "core.thrust": 0.0, "strapons.thrust.magnitude": 0.0,
        "core.control": {"bandwidth_rad_s": [10.0] * 3, "damping_ratio": [0.7] * 3,
                         "max_moment": [50.0, 100.0, 100.0], "actuator_time_constant": 0.02,
                         "disturbance_moment": [0.0, 0.0, M_d]}}), estimate_error=False, rtol=1e-12)
    c = r.summary["core"]["control"]
    assert any(s["axis"] == 3 for s in c["saturation"])
    traj = r.trajectory_solution
    H = _angular_momentum(r)
    # ∫ R0 (M + M_d) dt by 5-point Gauss-Legendre on each output interval
    x, w = np.polynomial.legendre.leggauss(5)
    a, b = r.times[:-1], r.times[1:]
    ts = (0.5 * (a + b))[:, None] + 0.5 * (b - a)[:, None] * x[None, :]
    rows = core_control.history(traj, ts.ravel())
    R0 = traj.evaluate("poses", ts.ravel())[0][:, 0, 3:12].reshape(-1, 3, 3).transpose(0, 2, 1)
    torque = np.einsum("kij,kj->ki", R0, rows[:, 6:9] + np.array([0.0, 0.0, M_d]))
    impulse = np.cumsum((0.5 * (b - a))[:, None] * np.einsum("q,kqi->ki", w, torque.reshape(len(a), 5, 3)),
                        axis=0)
    scale = np.abs(impulse).max()
    assert scale > 100.0  # N m s: the torques did act
    assert np.abs(H[1:] - H[0] - impulse).max() <= 1e-8 * scale
