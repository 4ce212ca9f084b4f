"""Force laws (paper Eqs. 4-5, 11-15), written once with CasADi operations."""

from __future__ import annotations

import casadi as ca


def thrust_vector(magnitude, cant, cant_azimuth):
    """Thrust in body axes, T (cos η, sin η cos ψ, sin η sin ψ) [N] (Eq. 4).

    Parameters
    ----------
    magnitude : scalar
        T [N].
    cant, cant_azimuth : scalar
        η and ψ [rad]; ψ = 0 points the lateral part along +X2 (radially
        outward on a strap-on at t = 0).
    """
    return magnitude * ca.vertcat(
        ca.cos(cant),
        ca.sin(cant) * ca.cos(cant_azimuth),
        ca.sin(cant) * ca.sin(cant_azimuth),
    )


def spring_force_linear(deflection, stiffness):
    """P(δ) = k δ [N]."""
    return stiffness * deflection


def spring_force_polynomial(deflection, coefficients):
    """P(δ) = Σ c_i δ^i [N] (Horner's scheme)."""
    out = 0
    for c in reversed(list(coefficients)):
        out = out * deflection + c
    return out


def spring_force_table(deflection, deflections, forces):
    """Tabulated P(δ) [N]: linear between points, end values held.

    Written as a sum of clipped ramps, which is continuous in δ and takes
    symbolic forces (design variables) as well as numbers.
    """
    out = forces[0]
    for k in range(len(deflections) - 1):
        d0, d1 = deflections[k], deflections[k + 1]
        slope = (forces[k + 1] - forces[k]) / (d1 - d0)
        out = out + slope * (ca.fmin(ca.fmax(deflection, d0), d1) - d0)
    return out
