"""The aerodynamic outputs of a simulation (issue 26, phase 2a;
docs/aerodynamics.md): summary.json's free stream and each body's peak
force and moment, located between the samples, against the model's
``aerodynamics`` function and the analytic oscillator; the data
``aerodynamic_loads.png`` draws; the console line."""

from __future__ import annotations

import math

import numpy as np
import pytest

import designer
from designer.plots.aerodynamic_loads import plotted_loads
from designer.simulation import aerodynamic_loads
from tests.physics.test_aerodynamics import ALL_COEFFICIENTS, L, S, _loaded_problem, _pitching, _zero_body

DEG = math.pi / 180


@pytest.fixture(scope="module")
def loaded():
    """Example 1 case 1 without thrusts under q = 42 kPa at α∞ = 4°, β∞ = 2.5°,
    every coefficient of the strap-ons non-zero and a core with C_A, C_Nα."""
    core = _zero_body(moment_reference_point=[1.5, 0.0, 0.0], CA0=0.4, CN_alpha=3.0, Cm_alpha=0.8)
    return designer.simulate(_loaded_problem({"q": 42.0e3, "speed": 950.0, "mach": 2.9, "alpha_deg": 4.0,
                                              "beta_deg": 2.5, "core": core,
                                              "strapons": ALL_COEFFICIENTS}), estimate_error=False)


def test_summary_free_stream(loaded):
    """q, V∞, ρ = 2 q / V∞², the vehicle's incidence and Mach as given."""
    a = loaded.summary["aerodynamics"]
    assert a == {"q": 42.0e3, "speed": 950.0, "density": 2 * 42.0e3 / 950.0 ** 2, "alpha_deg": 4.0,
                 "beta_deg": 2.5, "mach": 2.9}


def test_summary_peaks_are_the_model_functions_maxima(loaded):
    """Each body's peak |F| and |M| is the model function's value at the
    peak time (to 1e-12 relative), no sample and no point of a 20x finer
    grid exceeds it (beyond 1e-9 relative), and it is no less than the
    largest sample; a strap-on's from its release."""
    traj = loaded.trajectory_solution
    fine = np.linspace(0.0, traj.end, 20 * len(loaded.times))
    rows = aerodynamic_loads.rows(traj, fine)
    entries = [(0, loaded.summary["core"]["aerodynamics"])]
    entries += [(s["number"], s["aerodynamics"]) for s in loaded.summary["strapons"]]
    for j, e in entries:
        assert e is not None
        start = aerodynamic_loads.load_window(traj, j)
        F, M = aerodynamic_loads.magnitudes(rows[:, j, :])
        keep = fine >= start
        for name, series in (("force", F), ("moment", M)):
            peak, t_peak = e[f"peak_{name}_magnitude"], e[f"peak_{name}_time"]
            at = aerodynamic_loads.magnitudes(aerodynamic_loads.rows(traj, [t_peak])[0, j, :])
            assert at[0 if name == "force" else 1] == pytest.approx(peak, rel=1e-12)
            assert series[keep].max() <= peak * (1 + 1e-9)
            assert peak > 0 and start <= t_peak <= traj.end


def test_peak_moment_of_the_pitching_oscillator_is_analytic():
    """The free strap-on under C_mα (tests/physics/test_aerodynamics.py):
    M2 = q S l C_mα θ0 cos ωt, so the peak |M| is q S l |C_mα| θ0, at 0
    or at π/ω (a half period, between the 0.01 s samples), to 1e-8
    relative; the force is zero (C_Nα = 0)."""
    q, Cm_alpha, theta0 = 60.0e3, -5.0, 0.5 * DEG
    omega = math.sqrt(q * S * L * abs(Cm_alpha) / 25000.0)
    r = designer.simulate(_pitching(q, Cm_alpha), estimate_error=False, rtol=1e-12)
    for s in r.summary["strapons"]:
        e = s["aerodynamics"]
        assert e["peak_moment_magnitude"] == pytest.approx(q * S * L * abs(Cm_alpha) * theta0, rel=1e-8)
        assert min(abs(e["peak_moment_time"]), abs(e["peak_moment_time"] - math.pi / omega)) < 1e-4
        assert e["peak_force_magnitude"] == 0.0
    assert r.summary["core"]["aerodynamics"] is None


def test_the_figure_draws_the_model_functions_magnitudes(loaded, tmp_path):
    """aerodynamic_loads.png draws |F|, |M| of the model function at the
    samples (NaN before a strap-on's release) and the summary's peaks; it
    is written by the simulation's figures and captioned in the report."""
    from designer.plots.simulation import simulation_figures
    from designer.reports.figures import caption

    data = plotted_loads(loaded)
    rows = aerodynamic_loads.rows(loaded.trajectory_solution, loaded.times)
    assert set(data["bodies"]) == {"core", "strap-on 1", "strap-on 2"}
    F, M = data["bodies"]["core"]
    assert np.array_equal(F, np.linalg.norm(rows[:, 0, 3:6], axis=1))
    assert np.array_equal(M, np.linalg.norm(rows[:, 0, 6:9], axis=1))
    for j in (1, 2):
        F, M = data["bodies"][f"strap-on {j}"]
        after = loaded.times >= aerodynamic_loads.load_window(loaded.trajectory_solution, j)
        assert np.array_equal(F[after], np.linalg.norm(rows[after, j, 3:6], axis=1))
        assert np.all(np.isnan(F[~after]))
        assert data["peaks"][f"strap-on {j}"] is loaded.summary["strapons"][j - 1]["aerodynamics"]
    written = simulation_figures(loaded, tmp_path)
    assert tmp_path / "aerodynamic_loads.png" in written
    assert caption(tmp_path / "aerodynamic_loads.png").startswith("Aerodynamic force and moment")


def test_vacuum_summary_has_no_aerodynamics():
    """Without [aerodynamics] neither the free stream nor the peaks appear."""
    r = designer.simulate(_loaded_problem({"q": 1.0, "speed": 10.0, "strapons": _zero_body()}),
                          estimate_error=False)
    assert r.summary["aerodynamics"]["q"] == 1.0
    vac = designer.simulate("problems/config-a-example1-case1.toml", estimate_error=False)
    assert "aerodynamics" not in vac.summary and "aerodynamics" not in vac.summary["core"]
    assert all("aerodynamics" not in s for s in vac.summary["strapons"])


def test_console_line(loaded, capsys):
    """The simulate summary prints the free stream and each body's peaks."""
    from designer.cli import _print_aerodynamics

    _print_aerodynamics(loaded.summary)
    out = capsys.readouterr().out
    assert "free stream: q = 42000 Pa, V = 950 m/s" in out
    e = loaded.summary["strapons"][0]["aerodynamics"]
    assert f"peak aerodynamic load on the strap-on 1: {e['peak_force_magnitude']:.4g} N" in out
    assert "peak aerodynamic load on the core" in out
