"""One phase of collocation on an ODE with a known solution.

x' = -x, x(0) = 1 on [0, 1] (solution e^-t), transcribed alone: the NLP of
its defects has one solution, the collocation polynomial, whose error at the
phase's end is the scheme's: of order 2d (Legendre) or 2d - 1 (Radau) in
the interval length. With Radau points each interval starts at its
predecessor's last point, so the transcription has d variables per interval
and state, not d + 1, and the points and quadrature weights must still be
those of the phase (the weights integrate polynomials of degree < 2d - 1
exactly over it).
"""

import casadi as ca
import numpy as np
import pytest

from designer.design.collocation import Scheme, transcribe_phase


def _solve(scheme_name: str, N: int, d: int = 3):
    opti = ca.Opti()
    grid = transcribe_phase(opti, Scheme.build(d, scheme_name), lambda X, T: -X, ca.DM(1.0), 0.0, 1.0, N)
    opti.minimize(0)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "sb": "yes", "tol": 1e-14})
    sol = opti.solve()
    return opti, grid, sol


@pytest.mark.parametrize("scheme", ["legendre", "radau"])
def test_end_state_has_the_schemes_order(scheme):
    """Halving the intervals' length divides the end error by 2^order (to
    within 30 %: the leading term dominates at these lengths)."""
    errors = []
    for N in (2, 4):
        _, grid, sol = _solve(scheme, N)
        errors.append(abs(float(sol.value(grid.x_end)) - np.exp(-1.0)))
    order, bound = (6, 1e-9) if scheme == "legendre" else (5, 1e-7)  # C h^order at h = 1/4
    assert errors[1] < bound
    assert errors[0] / errors[1] == pytest.approx(2.0 ** order, rel=0.3)


def test_radau_intervals_start_at_their_predecessors_end():
    """4 intervals of degree 3: 12 variables (Legendre has 3 more, the
    starts of intervals 2-4), 13 points (the phase's start, then every
    collocation point) at increasing times, the last at the phase's end,
    and weights that integrate t^4 over [0, 1] exactly (1/5). Inside the
    intervals the polynomial is only of the stage order (d + 1 = 4: 4e-6
    at h = 1/4), at their ends of order 5 (5e-8)."""
    opti, grid, sol = _solve("radau", 4)
    assert opti.nx == 12
    assert _solve("legendre", 4)[0].nx == 15
    t = np.asarray(sol.value(grid.t)).ravel()
    w = np.asarray(sol.value(grid.w)).ravel()
    assert grid.size == 13 and np.all(np.diff(t) > 0) and t[0] == 0.0 and t[-1] == pytest.approx(1.0)
    assert float(w @ t**4) == pytest.approx(0.2, rel=1e-12)
    X = np.asarray(sol.value(grid.X)).ravel()
    assert np.abs(X - np.exp(-t)).max() < 1e-5
    assert np.abs(X - np.exp(-t))[3::3].max() < 1e-7  # the intervals' ends
