"""Aerodynamic loads of isolated bodies (issue 26, phase 1;
docs/aerodynamics.md): the vacuum limit to the last bit, the analytic
force and moment of constant coefficients and of a table, the free
pitching oscillation of a strap-on under C_mα (and its damping under
C_mq), the core's aerodynamic moment in its control loop, and bad input
refused with the key path.

Conventions (docs/conventions.md, "Aerodynamic loads"): a body's velocity
relative to the air in its body axes is ``(u, v, w) = R_CBᵀ (V∞ d + v)``,
``α = atan2(w, u)``, ``β = asin(v / V)``; the force is
``q_b S (−C_A, C_Y, −C_N)`` and the moment about the centre of mass
``q_b S l (C_l, C_m, C_n) + r_ref × F``, with ``q_b = q V² / V∞²``.
"""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest
from scipy.interpolate import RegularGridInterpolator
from scipy.optimize import brentq

import designer
from designer.errors import ProblemError
from designer.model.symmetry import orbits, whole_ring
from designer.simulation import core_control
from tests.conftest import problem_dict, to_toml, variant

DEG = math.pi / 180
S, L = 0.785, 1.0  # m^2, m: a strap-on's cross-section (d = 1 m) and its diameter


def _zero_body(**coefficients) -> dict:
    """A body's table with every coefficient 0 but ``coefficients``."""
    return {"reference_area": S, "reference_length": L, **coefficients}


ALL_COEFFICIENTS = _zero_body(
    moment_reference_point=[0.7, -0.1, 0.2], CA0=0.35, CY0=0.01, CN0=-0.02, Cl0=0.003, Cm0=0.05,
    Cn0=-0.04, CN_alpha=2.1, CY_beta=-2.1, Cm_alpha=-3.0, Cn_beta=3.0, Cmq=-40.0, Cnr=-40.0,
    table={"alpha_deg": [-8.0, 0.0, 3.0, 12.0], "beta_deg": [-5.0, 1.0, 6.0],
           "CN": [[-0.2, -0.1, 0.0], [0.0, 0.01, 0.02], [0.05, 0.07, 0.1], [0.3, 0.35, 0.4]],
           "Cn": [[0.01, 0.0, -0.01], [0.02, 0.0, -0.02], [0.03, 0.0, -0.03], [0.04, 0.0, -0.04]]})
"""Every key of a body: constants, derivatives, damping and a table."""


# --------------------------------------------------------------------------
# q = 0 is the vacuum, to the last bit


@pytest.mark.parametrize("name", ["config-a-springs", "config-a-thruster-control"])
def test_zero_dynamic_pressure_is_the_vacuum_to_the_last_bit(name):
    """Springs (spring contact events, the reaction on the core) and the
    core's control loop (the core's aerodynamic moment joins its
    disturbance): with every coefficient non-zero but q = 0 the
    trajectory, the clearances and the verdict are those without
    [aerodynamics], bit for bit (np.array_equal)."""
    vacuum = designer.simulate(variant(name, {}), estimate_error=False)
    air = designer.simulate(variant(name, {"aerodynamics": {
        "q": 0.0, "speed": 800.0, "mach": 2.5, "alpha_deg": 3.0, "beta_deg": -1.0,
        "core": ALL_COEFFICIENTS, "strapons": ALL_COEFFICIENTS}}), estimate_error=False)
    assert np.array_equal(vacuum.times, air.times)
    assert np.array_equal(vacuum.trajectory, air.trajectory)
    for criterion, c in vacuum.clearances.items():
        assert np.array_equal(c.clearance, air.clearances[criterion].clearance), criterion
    assert vacuum.summary["outcome"] == air.summary["outcome"]
    assert vacuum.summary["strapons"] == [{k: v for k, v in e.items() if k != "aerodynamics"}
                                          for e in air.summary["strapons"]]
    assert all(e["aerodynamics"]["peak_force_magnitude"] == 0.0 for e in air.summary["strapons"])
    rows = air.trajectory_solution.evaluate("aerodynamics", air.times)[0]
    assert np.all(rows[:, :, 2:] == 0.0)  # q_b, F, M: no load at all


# --------------------------------------------------------------------------
# constant coefficients and a table: the analytic load at t = 0


def _analytic_load(body: dict, alpha: float, beta: float, q: float, rates=np.zeros(3), V=1.0):
    """Force [N] and moment about the centre of mass [N m], body axes, of
    ``body``'s coefficients at incidence α, β [rad] (docs/aerodynamics.md),
    the table interpolated by scipy."""
    c = {k: body.get(k, 0.0) for k in ("CA0", "CY0", "CN0", "Cl0", "Cm0", "Cn0")}
    CA = c["CA0"]
    CY = c["CY0"] + body.get("CY_beta", 0.0) * beta
    CN = c["CN0"] + body.get("CN_alpha", 0.0) * alpha
    Cl = c["Cl0"]
    Cm = c["Cm0"] + body.get("Cm_alpha", 0.0) * alpha + body.get("Cmq", 0.0) * rates[1] * L / (2 * V)
    Cn = c["Cn0"] + body.get("Cn_beta", 0.0) * beta + body.get("Cnr", 0.0) * rates[2] * L / (2 * V)
    table = body.get("table")
    values = {"CA": CA, "CY": CY, "CN": CN, "Cl": Cl, "Cm": Cm, "Cn": Cn}
    if table:
        point = [np.clip(alpha / DEG, table["alpha_deg"][0], table["alpha_deg"][-1]),
                 np.clip(beta / DEG, table["beta_deg"][0], table["beta_deg"][-1])]
        for name in values:
            if name in table:
                f = RegularGridInterpolator((table["alpha_deg"], table["beta_deg"]), np.array(table[name]))
                values[name] += float(f(point)[0])
    F = q * S * np.array([-values["CA"], values["CY"], -values["CN"]])
    M = q * S * L * np.array([values["Cl"], values["Cm"], values["Cn"]]) \
        + np.cross(body.get("moment_reference_point", [0.0, 0.0, 0.0]), F)
    return F, M


def _loaded_problem(aero: dict, changes: dict | None = None):
    """Example 1 case 1 (side thrusters) without thrusts: the aerodynamic
    load is then the only force on the strap-ons and, with the core's
    thrust, on the core."""
    return variant("config-a-example1-case1", {
        "aerodynamics": aero, "strapons.thrust.magnitude": 0.0, "mechanism.thrusters.0.thrust": 0.0,
        "mechanism.thrusters.1.thrust": 0.0, "clearance.criteria": ["zone"], "clearance.tips": None,
        "problem.duration": 0.2, **(changes or {})})


def test_constant_coefficients_and_a_table_give_the_analytic_load():
    """At t = 0 every body is at rest relative to C with its body frame
    on its S frame: strap-on j (azimuth φ_j = 0°, 180°) sees the free
    stream ``rot_x(φ_j)ᵀ d``, so α_j, β_j follow from the vehicle's α∞, β∞
    in closed form, and its load and accelerations are those of the
    formulas: the aerodynamic row to 1e-12 relative, the right-hand side
    (v̇ = R F / m, ω̇ = M / I; the core's v̇ = (T + F) / m) likewise."""
    q, V, a, b = 42.0e3, 950.0, 4.0 * DEG, 2.5 * DEG
    core = _zero_body(moment_reference_point=[1.5, 0.0, 0.0], CA0=0.4, CN_alpha=3.0, CY_beta=-3.0,
                      Cm_alpha=0.8)
    r = designer.simulate(_loaded_problem({"q": q, "speed": V, "alpha_deg": a / DEG, "beta_deg": b / DEG,
                                           "core": core, "strapons": ALL_COEFFICIENTS}), estimate_error=False)
    traj = r.trajectory_solution
    rows = traj.evaluate("aerodynamics", [0.0])[0][0]
    dx = traj.evaluate("rhs", [0.0])[0][0]
    d = np.array([math.cos(a) * math.cos(b), math.sin(b), math.sin(a) * math.cos(b)])
    p = r.problem
    for j, phi in ((0, 0.0), (1, 0.0), (2, math.pi)):
        c, s = math.cos(phi), math.sin(phi)
        R = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])  # body to C at t = 0
        u = R.T @ d
        alpha, beta = math.atan2(u[2], u[0]), math.asin(u[1])
        F, M = _analytic_load(core if j == 0 else ALL_COEFFICIENTS, alpha, beta, q)
        scale = np.abs(F).max()
        assert rows[j, 0:3] == pytest.approx([alpha, beta, q], rel=1e-12)
        assert np.abs(rows[j, 3:6] - F).max() <= 1e-12 * scale
        assert np.abs(rows[j, 6:9] - M).max() <= 1e-12 * np.abs(M).max()
        if j == 0:
            accel = (R @ F + [p.core.thrust, 0.0, 0.0]) / p.core.mass
            assert np.abs(dx[3:6] - accel).max() <= 1e-12 * np.abs(accel).max()
        else:
            block = 6 + 13 * (j - 1)
            accel = R @ F / p.strapons.mass
            assert np.abs(dx[block + 3:block + 6] - accel).max() <= 1e-12 * np.abs(accel).max()
            w_dot = M / np.array(p.strapons.inertia)
            assert np.abs(dx[block + 10:block + 13] - w_dot).max() <= 1e-12 * np.abs(w_dot).max()
    # the two strap-ons see mirrored incidences: 4 deg and -4 deg of attack
    assert rows[1, 0] == pytest.approx(-rows[2, 0], rel=1e-12) and rows[1, 0] == pytest.approx(a, rel=1e-12)


def test_uncertainty_factors_scale_their_coefficient_groups():
    """``force_factor`` multiplies C_A, C_Y, C_N (every term) and
    ``moment_factor`` C_l, C_m, C_n (damping included): at t = 0 the force
    is 1.3 times the nominal one and the moment about the reference point
    0.7 times (1e-12 relative); the offset's moment follows the force.
    These are the keys a Monte Carlo disperses per coefficient group."""
    q, V, a, b = 42.0e3, 950.0, 4.0 * DEG, 2.5 * DEG
    free = {"q": q, "speed": V, "alpha_deg": a / DEG, "beta_deg": b / DEG}
    nominal = designer.simulate(_loaded_problem({**free, "strapons": ALL_COEFFICIENTS}),
                                estimate_error=False).trajectory_solution
    scaled = designer.simulate(_loaded_problem({**free, "strapons": {**ALL_COEFFICIENTS, "force_factor": 1.3,
                                                                     "moment_factor": 0.7}}),
                               estimate_error=False).trajectory_solution
    r_ref = np.array(ALL_COEFFICIENTS["moment_reference_point"])
    for j in (1, 2):
        F0, M0 = nominal.evaluate("aerodynamics", [0.0])[0][0][j, 3:9].reshape(2, 3)
        F1, M1 = scaled.evaluate("aerodynamics", [0.0])[0][0][j, 3:9].reshape(2, 3)
        assert np.abs(F1 - 1.3 * F0).max() <= 1e-12 * np.abs(F0).max()
        pure0, pure1 = M0 - np.cross(r_ref, F0), M1 - np.cross(r_ref, F1)
        assert np.abs(pure1 - 0.7 * pure0).max() <= 1e-12 * np.abs(pure0).max()


# --------------------------------------------------------------------------
# a free strap-on pitching under C_mα


def _pitching(q: float, Cm_alpha: float, Cmq: float = 0.0, theta0_deg: float = 0.5):
    """Configuration A's black box with a pitch increment θ2 = θ0 and no
    force: each strap-on, in an axial free stream (α∞ = 0), has α = θ2
    exactly (α = atan2(sin θ2, cos θ2)) and only the pitching moment
    ``q S l (C_mα α + C_mq ω2 l / 2V)``; its centre of mass stays at rest,
    so q_b = q. Then I2 θ'' = q S l (C_mα θ + C_mq θ' l / 2V): a linear
    oscillator at any amplitude while the motion stays in one plane."""
    return variant("config-a-black-box", {
        "aerodynamics": {"q": q, "speed": 1000.0, "strapons": _zero_body(Cm_alpha=Cm_alpha, Cmq=Cmq)},
        "strapons.thrust.magnitude": 0.0, "mechanism.delta_velocity": [0.0, 0.0, 0.0],
        "mechanism.delta_rate": [0.0, 0.0, 0.0], "mechanism.delta_angle_deg": [0.0, theta0_deg, 0.0],
        "clearance.criteria": ["zone"], "clearance.tips": None, "problem.duration": 2.5,
        "problem.output_step": 0.01})


def _theta2(result, t) -> np.ndarray:
    """θ2 [rad] of strap-ons 1 and 2 at times ``t`` (trajectory.csv's angles)."""
    rows = result.trajectory_solution.evaluate("outputs", np.atleast_1d(t))[0]
    return rows[:, 1:3, 4]


def test_free_strapon_oscillates_at_the_analytic_frequency_and_amplitude():
    """ω = √(q S l |C_mα| / I2) with q = 60 kPa, C_mα = −5/rad, I2 =
    25,000 kg m²: ω = 3.0692 rad/s, a period of 2.047 s inside the 2.5 s
    window. From θ0 = 0.5° at rest, θ = θ0 cos ωt at every sample to 1e-8
    of θ0 (rtol 1e-12), for both strap-ons; the half period between
    located zero crossings is π/ω to 1e-9 s, and the extreme after one
    half period is −θ0 to 1e-9 relative (no growth, no decay)."""
    q, Cm_alpha, I2 = 60.0e3, -5.0, 25000.0
    theta0 = 0.5 * DEG
    omega = math.sqrt(q * S * L * abs(Cm_alpha) / I2)
    r = designer.simulate(_pitching(q, Cm_alpha), estimate_error=False, rtol=1e-12)
    t = r.times
    theta = _theta2(r, t)
    assert np.abs(theta - theta0 * np.cos(omega * t)[:, None]).max() <= 1e-8 * theta0
    f = lambda s: _theta2(r, s)[0, 0]  # noqa: E731
    first = brentq(f, 0.4, 0.6, xtol=1e-14)       # π/(2ω) = 0.512 s
    second = brentq(f, 1.4, 1.6, xtol=1e-14)      # 3π/(2ω) = 1.536 s
    assert second - first == pytest.approx(math.pi / omega, abs=1e-9)
    assert f(math.pi / omega) == pytest.approx(-theta0, rel=1e-9)
    # the load the model reports is the restoring moment itself
    rows = r.trajectory_solution.evaluate("aerodynamics", t)[0]
    assert np.abs(rows[:, 1, 7] - q * S * L * Cm_alpha * theta[:, 0]).max() <= 1e-9 * q * S * L * abs(Cm_alpha) * theta0


def test_rate_damping_gives_the_damped_oscillation():
    """With C_mq the oscillator is θ'' + 2ζω θ' + ω² θ = 0, 2ζω =
    −q S l² C_mq / (2 V I2): from θ0 at rest
    θ = θ0 e^{−ζωt} (cos ω_d t + ζ/√(1−ζ²) sin ω_d t), ω_d = ω √(1−ζ²),
    at every sample to 1e-8 of θ0 (ζ = 0.0256 here: C_mq = −200)."""
    q, Cm_alpha, Cmq, I2, V = 60.0e3, -5.0, -200.0, 25000.0, 1000.0
    theta0 = 0.5 * DEG
    omega = math.sqrt(q * S * L * abs(Cm_alpha) / I2)
    zeta = -q * S * L ** 2 * Cmq / (2 * V * I2) / (2 * omega)
    wd = omega * math.sqrt(1 - zeta ** 2)
    r = designer.simulate(_pitching(q, Cm_alpha, Cmq), estimate_error=False, rtol=1e-12)
    t = r.times
    analytic = theta0 * np.exp(-zeta * omega * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta ** 2) * np.sin(wd * t))
    assert zeta > 0.02
    assert np.abs(_theta2(r, t) - analytic[:, None]).max() <= 1e-8 * theta0


# --------------------------------------------------------------------------
# the core's aerodynamic moment in its control loop


def test_core_moment_joins_the_loop_as_a_disturbance():
    """The core at rest in C (no thrust; side thrusters load only the
    strap-ons) with only C_m0 keeps q_b = q and takes the constant body
    moment q S l C_m0 whatever its attitude: the loop must respond exactly
    as to ``disturbance_moment`` of that size about X2 (to 1e-10 of the
    error), and the strap-ons move alike."""
    q, Cm0, S0, L0 = 50.0e3, 0.01, 0.785, 1.0  # 392.5 N m
    control = {"bandwidth_rad_s": [10.0, 8.0, 8.0], "damping_ratio": [0.7, 0.7, 0.7]}
    base = {"core.thrust": 0.0, "strapons.thrust.magnitude": 0.0, "problem.duration": 1.0,
            "clearance.criteria": ["zone"], "clearance.tips": None}
    stepped = designer.simulate(variant("config-a-example1-case1", {
        **base, "core.control": {**control, "disturbance_moment": [0.0, q * S0 * L0 * Cm0, 0.0]}}),
        estimate_error=False, rtol=1e-12)
    aero = designer.simulate(variant("config-a-example1-case1", {
        **base, "core.control": control, "aerodynamics": {
            "q": q, "speed": 900.0, "core": {"reference_area": S0, "reference_length": L0, "Cm0": Cm0}}}),
        estimate_error=False, rtol=1e-12)
    e_step = core_control.history(stepped.trajectory_solution, stepped.times)[:, 0:3]
    e_aero = core_control.history(aero.trajectory_solution, aero.times)[:, 0:3]
    assert np.abs(e_step).max() > 1e-6  # rad: the core does turn
    assert np.abs(e_aero - e_step).max() <= 1e-10 * np.abs(e_step).max()
    assert np.abs(aero.trajectory - stepped.trajectory).max() <= 1e-9


# --------------------------------------------------------------------------
# symmetry


def test_aerodynamic_loads_keep_the_batch_from_reducing_the_ring():
    """A free stream at incidence makes the strap-ons see different flows:
    the batch evaluator must integrate every strap-on (q > 0), and may
    reduce the ring again at q = 0; the design NLP keeps only the mirror
    planes under which the model is symmetric."""
    from designer.simulation.trajectory import compiled_model

    model = compiled_model(_pitching(60.0e3, -5.0)).model
    P = np.stack([model.p_nominal, model.parameter_vector({"aerodynamics.q": 0.0})])
    assert not whole_ring(model, P).symmetric
    assert whole_ring(model, P[1:]).symmetric
    # the design NLP's orbits: no turn under q > 0; the pitch plane
    # (X_C1, X_C3) maps strap-on 1 (azimuth 0) onto 2 (180 deg) under an
    # angle of attack, checked on the right-hand side, but not under sideslip
    # (the pitch increment θ2 of the black box is not mirror-symmetric: off)
    level = {"mechanism.delta_angle_deg.1": 0.0}
    turned = orbits(model, model.parameter_vector({**level, "aerodynamics.q": 0.0}))
    assert turned[2].r == 1 and turned[2].turn == 1
    pitched = orbits(model, model.parameter_vector({**level, "aerodynamics.alpha_deg": 5.0}))
    assert pitched[2].r == 1 and pitched[2].turn == 0 and pitched[2].mirror == pytest.approx(math.pi / 2)
    slipped = orbits(model, model.parameter_vector({**level, "aerodynamics.alpha_deg": 5.0,
                                                    "aerodynamics.beta_deg": 2.0}))
    assert slipped[2].r == 2


# --------------------------------------------------------------------------
# bad input: exit 2 with the key path


def _with_aero(aero: dict) -> dict:
    data = problem_dict("config-a-example1-case1")
    data["aerodynamics"] = aero
    return data


GOOD_TABLE = {"alpha_deg": [-10.0, 0.0, 10.0], "beta_deg": [0.0], "CN": [[-0.3], [0.0], [0.3]]}


@pytest.mark.parametrize(("aero", "path", "words"), [
    ({"q": 1e4, "speed": 900.0, "strapons": _zero_body(table={**GOOD_TABLE, "alpha_deg": [-10.0, 10.0, 0.0]})},
     "aerodynamics.strapons.table.alpha_deg[2]", "increase strictly"),
    ({"q": 1e4, "speed": 900.0, "core": _zero_body(table={**GOOD_TABLE, "beta_deg": [0.0, 0.0]})},
     "aerodynamics.core.table.beta_deg[1]", "increase strictly"),
    ({"q": 1e4, "speed": 900.0, "strapons": _zero_body(table={**GOOD_TABLE, "CN": [[-0.3], [math.nan], [0.3]]})},
     "aerodynamics.strapons.table.CN[1][0]", "finite"),
    ({"q": 1e4, "speed": 900.0, "strapons": _zero_body(table={**GOOD_TABLE, "CN": [[-0.3], [0.3]]})},
     "aerodynamics.strapons.table.CN", "2 rows but alpha_deg has 3"),
    ({"q": 1e4, "speed": 900.0, "strapons": _zero_body(table={**GOOD_TABLE, "CN": [[-0.3], [0.0, 1.0], [0.3]]})},
     "aerodynamics.strapons.table.CN[1]", "2 values but beta_deg has 1"),
    ({"q": 1e4, "speed": 900.0, "strapons": _zero_body(table={"alpha_deg": [0.0], "beta_deg": [0.0]})},
     "aerodynamics.strapons.table", "gives no coefficient"),
    ({"q": math.nan, "speed": 900.0, "strapons": _zero_body()}, "aerodynamics.q", "finite"),
    ({"q": -1.0, "speed": 900.0, "strapons": _zero_body()}, "aerodynamics.q", "greater than or equal to 0"),
    ({"q": 1e4, "speed": 0.0, "strapons": _zero_body()}, "aerodynamics.speed", "greater than 0"),
    ({"q": 1e4, "strapons": _zero_body()}, "aerodynamics.speed", "missing"),
    ({"q": 1e4, "speed": 900.0}, "aerodynamics", "no body's coefficients"),
    ({"q": 1e4, "speed": 900.0, "strapons": {**_zero_body(), "CN_alpa": 2.0}},
     "aerodynamics.strapons.CN_alpa", "did you mean 'CN_alpha'"),
    ({"q": 1e4, "speed": 900.0, "beta_deg": 95.0, "strapons": _zero_body()}, "aerodynamics.beta_deg", "90"),
    ({"q": 1e4, "speed": 900.0, "strapons": _zero_body(Cm_alpha=True)}, "aerodynamics.strapons.Cm_alpha",
     "boolean"),
])
def test_bad_input_names_the_key_path(aero, path, words):
    with pytest.raises(ProblemError) as info:
        designer.problem_from_dict(_with_aero(aero))
    assert info.value.path == path, info.value
    assert words in info.value.message


def test_a_scenario_value_is_checked_like_the_file():
    """Every coefficient and q is a key path a study sets; a value the file
    could not hold is refused there too."""
    data = _with_aero({"q": 1e4, "speed": 900.0, "strapons": _zero_body(Cm_alpha=-3.0)})
    data["scenarios"] = {"aerodynamics.q": [1e4, -5.0]}
    with pytest.raises(ProblemError) as info:
        designer.problem_from_dict(data)
    assert info.value.path == "aerodynamics.q" and "scenarios" in info.value.message
    data["scenarios"] = {"aerodynamics.strapons.Cm_alpha": [-3.0, -2.0], "aerodynamics.q": [0.0, 3e4]}
    designer.problem_from_dict(data)


def test_command_line_exits_2_with_the_key_path(tmp_path):
    bad = _with_aero({"q": 1e4, "speed": 900.0,
                      "strapons": _zero_body(table={**GOOD_TABLE, "alpha_deg": [0.0, -10.0, 10.0]})})
    path = tmp_path / "bad.toml"
    path.write_text(to_toml(bad), encoding="utf-8")
    done = subprocess.run([sys.executable, "-m", "designer", "check", str(path)],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert "aerodynamics.strapons.table.alpha_deg[1]" in done.stderr


def test_table_interpolation_is_bilinear_and_holds_its_end_values():
    """The simulator's table lookup (designer.model.aerodynamics.linear_lookup,
    CasADi's linear interpolant on symbolic breakpoints and values) gives
    scipy's bilinear interpolation inside the axes, the nodes' values at
    the nodes, and the nearest edge's value beyond the axes (1e-14: both
    are the same two-point formula per axis, rounding apart)."""
    import casadi as ca

    from designer.model.aerodynamics import linear_lookup

    alpha, beta = [-8.0, 0.0, 3.0, 12.0], [-5.0, 1.0, 6.0]
    rows = np.arange(12.0).reshape(4, 3) ** 1.5
    a, b = ca.SX.sym("a"), ca.SX.sym("b")
    ga, gb, v = ca.SX.sym("ga", 4), ca.SX.sym("gb", 3), ca.SX.sym("v", 4, 3)
    table = [[v[i, k] for k in range(3)] for i in range(4)]
    lookup = ca.Function("f", [a, b, ga, gb, v], [linear_lookup([a, b], [ca.vertsplit(ga), ca.vertsplit(gb)],
                                                               table)])
    f = lambda x, y: lookup(x, y, alpha, beta, rows)  # noqa: E731
    scipy_f = RegularGridInterpolator((alpha, beta), rows)
    for x, y in ((-8.0, -5.0), (0.0, 1.0), (2.0, -1.0), (11.9, 5.5), (3.0, 6.0), (7.5, 3.5)):
        assert float(f(x, y)) == pytest.approx(float(scipy_f([x, y])[0]), rel=1e-14, abs=1e-14)
    for x, y, inside in ((-20.0, 0.0, (-8.0, 0.0)), (30.0, 9.0, (12.0, 6.0)), (5.0, -40.0, (5.0, -5.0))):
        assert float(f(x, y)) == pytest.approx(float(scipy_f(list(inside))[0]), rel=1e-14)
    one = ca.Function("g", [a, b], [linear_lookup([a, b], [[2.0], [1.0]], [[7.0]])])
    assert float(one(-100.0, 3.0)) == 7.0 and float(one(100.0, -3.0)) == 7.0
    column = ca.Function("c", [b], [linear_lookup([0.0, b], [[2.0], beta], [rows[0].tolist()])])
    assert float(column(3.5)) == pytest.approx(float(np.interp(3.5, beta, rows[0])), rel=1e-14)


def test_the_nlps_smooth_form_interpolates_and_is_c1():
    """The design NLP's form of a table (smooth_weights, cubic Hermite
    with central-difference slopes): the table's values at its nodes
    (1e-15), a derivative continuous across every node (one-sided
    differences 1e-7 either side agree to 1e-6 of the table's slopes,
    where the linear form's jump by up to 0.1 per degree), weights that
    sum to 1 and reproduce data linear in x exactly, the end values held."""
    import casadi as ca

    from designer.model.aerodynamics import linear_lookup, smooth_weights

    axis = [-10.0, -5.0, 0.0, 3.0, 12.0]
    f = np.array([0.2, -0.1, 0.4, 0.9, 0.3])
    x = ca.SX.sym("x")
    smooth = ca.Function("s", [x], [sum(w * v for w, v in zip(smooth_weights(x, axis), f))])
    linear = ca.Function("l", [x], [linear_lookup([x], [axis], f.tolist())])
    slope = ca.Function("d", [x], [ca.jacobian(smooth(x), x)])
    kink = ca.Function("k", [x], [ca.jacobian(linear(x), x)])
    for node, value in zip(axis, f):
        assert abs(float(smooth(node)) - value) <= 1e-15
    for node in axis[1:-1]:
        assert abs(float(slope(node - 1e-7)) - float(slope(node + 1e-7))) <= 1e-6
        assert abs(float(kink(node - 1e-7)) - float(kink(node + 1e-7))) > 0.01  # the linear form's kink
    weights = ca.Function("w", [x], [ca.vertcat(*smooth_weights(x, axis))])
    for xv in (-12.0, -7.3, 1.0, 11.9, 15.0):
        w = np.array(weights(xv)).ravel()
        assert w.sum() == pytest.approx(1.0, abs=1e-15)
        assert w @ np.array(axis) == pytest.approx(min(max(xv, -10.0), 12.0), abs=1e-13)


def test_only_the_nlp_takes_the_smooth_form():
    """The simulator's model interpolates linearly; the design NLP's
    (compiled_model(..., smooth_tables=True)) by the C1 form: at a node of
    the table their loads agree (1e-12), between nodes they differ (the
    table is not linear there); a problem without tables gets the
    simulator's model itself."""
    from designer.simulation.trajectory import compiled_model

    problem = _loaded_problem({"q": 20.0e3, "speed": 600.0, "alpha_deg": 0.0,
                               "strapons": ALL_COEFFICIENTS})
    plain, nlp = compiled_model(problem), compiled_model(problem, smooth_tables=True)
    assert not plain.model.smooth_tables and nlp.model.smooth_tables and plain.key != nlp.key
    without = variant("config-a-example1-case1", {})
    assert compiled_model(without, smooth_tables=True) is compiled_model(without)
    x = plain.model.initial_state()
    mode = np.zeros(plain.model.modes.size)
    mode[[plain.model.modes.released(1), plain.model.modes.released(2)]] = 1.0

    def loads(cm, alpha, beta):  # strap-on 1's force and moment at t = 0 (its incidence: the vehicle's)
        p = plain.model.parameter_vector({"aerodynamics.alpha_deg": alpha, "aerodynamics.beta_deg": beta})
        return np.array(cm.functions["aerodynamics"](x, 0.0, p, mode))[1, 3:9]

    at_node, between = loads(plain, 3.0, 1.0), loads(plain, 1.5, 3.5)  # table nodes: alpha 3, beta 1
    assert np.abs(loads(nlp, 3.0, 1.0) - at_node).max() <= 1e-12 * np.abs(at_node).max()
    assert np.abs(loads(nlp, 1.5, 3.5) - between).max() > 1e-4 * np.abs(between).max()


def test_batch_evaluator_agrees_with_the_simulator():
    """The batch evaluator (envelopes, Monte Carlo) steps the same model:
    over q and the vehicle's angle of attack its zone minima are the
    simulator's to 1e-5 m (its RK4 tolerance; measured 2e-6 m), with every
    strap-on integrated (no symmetry reduction under q > 0)."""
    from designer.batch.evaluator import BatchEvaluator

    p = variant("config-a-example1-case1", {
        "clearance.criteria": ["zone"], "clearance.tips": None, "aerodynamics": {
            "q": 40.0e3, "speed": 1200.0, "alpha_deg": 2.0, "core": _zero_body(CA0=0.3),
            "strapons": _zero_body(CA0=0.4, CN_alpha=2.0, CY_beta=-2.0, Cm_alpha=-4.0, Cn_beta=4.0,
                                   Cmq=-200.0, Cnr=-200.0)}})
    cases = [{"aerodynamics.q": q, "aerodynamics.alpha_deg": a}
             for q, a in ((0.0, 0.0), (40.0e3, 2.0), (60.0e3, 6.0), (60.0e3, -4.0))]
    evaluator = BatchEvaluator(p, threads=1)
    batch = evaluator.evaluate(cases).min_clearance["zone"]
    assert not evaluator.reduction.symmetric
    sim = np.array([[s["min_clearance"]["zone"] for s in
                     designer.simulate(p, values=c, estimate_error=False).summary["strapons"]] for c in cases])
    assert np.abs(batch - sim).max() <= 1e-5
    assert sim[1].min() > sim[0].min() + 0.02  # m: the loads do change the clearance
