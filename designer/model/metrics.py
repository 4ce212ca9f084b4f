"""What a mechanism costs, per strap-on, written once for numbers and
CasADi symbols alike: the design objectives and the comparison's figures
(docs/conventions.md for units)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

if TYPE_CHECKING:
    from designer.model.dynamics import SeparationModel

DISTURBANCE_FORCE = slice(0, 3)
"""Columns of the mechanism's force on the core [N], core body axes, in a
row of the model's ``disturbance`` output (Eq. 14a)."""
DISTURBANCE_MOMENT = slice(3, 6)
"""Columns of its moment about the core's centre of mass [N m], core body
axes (Eq. 14b)."""


ZERO_MOMENT = 1e-6
"""A mechanism moment on the core below this [N m] is zero, not a result:
a symmetric ring's reactions cancel to rounding noise (about 1e-10 N m),
and side thrusters put none on the core. Figures and tables say "zero"."""

ZERO_FORCE = 1e-6
"""Likewise for a force component on the core [N]."""


def moment_magnitude(disturbance) -> np.ndarray:
    """|M| [N m] of disturbance rows ``[F; M]`` (last axis of length 6)."""
    return np.linalg.norm(np.asarray(disturbance)[..., DISTURBANCE_MOMENT], axis=-1)


def strapon_spring_energy(model: SeparationModel, p):
    """Energy stored in one strap-on's springs at release [J], ∫_0^ρ P dδ.

    ``p`` is the parameter vector, numbers or CasADi symbols."""
    out = 0
    for k, spring in enumerate(model.springs):
        base = f"mechanism.springs.{k}"
        rho = p[model.index[f"{base}.compression"]]
        if spring.law == "linear":
            out = out + 0.5 * p[model.index[f"{base}.stiffness"]] * rho**2
        elif spring.law == "polynomial":
            n = len(spring.force_polynomial)
            out = out + sum(p[model.index[f"{base}.force_polynomial.{i}"]] * rho ** (i + 1) / (i + 1)
                            for i in range(n))
        else:
            n = len(spring.force_table.deflection)
            d = [p[model.index[f"{base}.force_table.deflection.{i}"]] for i in range(n)]
            f = [p[model.index[f"{base}.force_table.force.{i}"]] for i in range(n)]
            # trapezoids of the table clipped to [0, ρ] (held end values beyond)
            e = f[0] * ca.fmin(ca.fmax(rho, 0), d[0])
            for i in range(n - 1):
                a = ca.fmin(ca.fmax(rho, d[i]), d[i + 1])
                fa = f[i] + (f[i + 1] - f[i]) * (a - d[i]) / (d[i + 1] - d[i])
                e = e + 0.5 * (f[i] + fa) * (a - d[i])
            e = e + f[-1] * ca.fmax(rho - d[-1], 0)
            out = out + e
    return out


def strapon_impulse(model: SeparationModel, p):
    """Side-thruster impulse of one strap-on [N s], Σ T_k ∫ factor_k over
    the burn (T_k (cut-off - ignition) for a thruster without a curve).

    ``p`` is the parameter vector, numbers or CasADi symbols."""
    out = 0
    for k, thruster in enumerate(model.thrusters):
        base = f"mechanism.thrusters.{k}"
        duration = p[model.index[f"{base}.burn.1"]] - p[model.index[f"{base}.burn.0"]]
        if thruster.curve is not None:
            duration = curve_integral(model, p, f"{base}.curve", len(thruster.curve.time), duration)
        out = out + p[model.index[f"{base}.thrust"]] * duration
    return out


def curve_integral(model: SeparationModel, p, prefix: str, nodes: int, span):
    """∫_0^span of the thrust-time curve at ``prefix`` [s]: trapezoids of
    its segments clipped to [0, span], the last value held beyond."""
    t = [p[model.index[f"{prefix}.time.{i}"]] for i in range(nodes)]
    f = [p[model.index[f"{prefix}.factor.{i}"]] for i in range(nodes)]
    out = 0
    for i in range(nodes - 1):
        a = ca.fmin(ca.fmax(span, t[i]), t[i + 1])
        fa = f[i] + (f[i + 1] - f[i]) * (a - t[i]) / (t[i + 1] - t[i])
        out = out + 0.5 * (f[i] + fa) * (a - t[i])
    return out + f[-1] * ca.fmax(span - t[-1], 0)
