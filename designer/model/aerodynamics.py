"""Aerodynamic loads of isolated bodies, written once with CasADi
operations (issue 26, phase 1; docs/aerodynamics.md, docs/conventions.md
"Aerodynamic loads").

Every body's load follows from its velocity relative to the air. The C
frame moves with the vehicle's velocity at separation, ``V∞ d`` relative
to the air (no wind), so a body whose centre of mass moves at ``v``
relative to C (C axes) has the air-relative velocity ``V∞ d + v``; in its
body axes ``(u, v, w) = R_CBᵀ (V∞ d + v)``, and its

* angle of attack ``α = atan2(w, u)`` and sideslip
  ``β = atan2(v, √(u² + w²))`` (= asin(v/V)) [rad],
* dynamic pressure ``q_b = ½ ρ V² = q V² / V∞²`` [Pa] (ρ = 2 q / V∞²).

Its coefficients (:func:`coefficients`) give, in body axes,

* the force ``F = q_b S (−C_A, C_Y, −C_N)`` [N],
* the moment about the moment reference point
  ``q_b S l (C_l, C_m, C_n)`` [N m], and about the centre of mass
  ``M = q_b S l (C_l, C_m, C_n) + r_ref × F``.

The vehicle's direction at separation, in C axes, is
``d = (cos α∞ cos β∞, sin β∞, sin α∞ cos β∞)``: the vehicle's own α∞, β∞
by the same definitions, the core's body frame coinciding with C at t = 0.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import casadi as ca

from designer.model.geometry import radial_frame

DEG = math.pi / 180

MIN_SPEED = 1e-3
"""m/s: the air speed the rate damping's l / (2V) is taken at, at least (a
body at rest in the air has no load, q_b = 0, and a finite one)."""

LOAD_COLUMNS = ("alpha", "beta", "dynamic_pressure", "force_1", "force_2", "force_3",
                "moment_1", "moment_2", "moment_3")
"""Columns of one body's row of the model's ``aerodynamics`` function:
α, β [rad], q_b [Pa], the force [N] and the moment about the centre of
mass [N m] in body axes."""


@dataclass(frozen=True)
class BodyCoefficients:
    """One body's aerodynamic data as symbols (or numbers).

    Attributes
    ----------
    area, length : scalar
        Reference area S [m²] and length l [m].
    reference_point : SX 3
        Moment reference point in the body frame, from the centre of mass [m].
    constant : list of 6 scalars
        C_A0, C_Y0, C_N0, C_l0, C_m0, C_n0.
    CN_alpha, CY_beta, Cm_alpha, Cn_beta : scalar
        Static derivatives [1/rad].
    Cmq, Cnr : scalar
        Rate damping, per unit of ``ω2 l / (2V)`` and ``ω3 l / (2V)``.
    table : tuple or None
        ``(alpha_deg, beta_deg, values)``: the axes [deg] and, for each of
        C_A, C_Y, C_N, C_l, C_m, C_n in that order, its values (a list of
        rows over α of values over β) or None when the table leaves it out.
    force_factor, moment_factor : scalar
        Uncertainty factors: multiply C_A, C_Y, C_N and C_l, C_m, C_n
        (every term: constants, derivatives, table, damping).
    """

    area: Any
    length: Any
    reference_point: Any
    constant: list
    CN_alpha: Any
    CY_beta: Any
    Cm_alpha: Any
    Cn_beta: Any
    Cmq: Any
    Cnr: Any
    table: tuple | None = None
    force_factor: Any = 1.0
    moment_factor: Any = 1.0
    smooth: bool = False  # the table by smooth_weights (the design NLP's form), not linear_lookup


def free_stream_direction(alpha, beta):
    """Unit vector of the vehicle's velocity relative to the air, C axes,
    from its angle of attack and sideslip [rad] at separation."""
    return ca.vertcat(ca.cos(alpha) * ca.cos(beta), ca.sin(beta), ca.sin(alpha) * ca.cos(beta))


def incidence(u):
    """α, β [rad] and the speed [m/s] of an air-relative velocity ``u``
    (body axes, m/s)."""
    alpha = ca.atan2(u[2], u[0])
    beta = ca.atan2(u[1], ca.sqrt(u[0] ** 2 + u[2] ** 2))
    return alpha, beta, ca.norm_2(u)


@functools.lru_cache(maxsize=None)
def _linear_interpolant(shape: tuple[int, ...]) -> ca.Function:
    """CasADi's parametric linear interpolant ``(x, grid, values) -> f`` on
    a grid of ``shape`` points per axis (the first axis varying fastest in
    ``values``)."""
    return ca.interpolant("table_" + "x".join(map(str, shape)), "linear", list(shape), 1)


def _flat(values) -> list:
    """Nested lists flattened, the last level varying fastest."""
    if not isinstance(values, (list, tuple)):
        return [values]
    return [v for item in values for v in _flat(item)]


def linear_lookup(coordinates: list, axes: list, values) -> Any:
    """A gridded table's multilinear interpolation at ``coordinates``, the
    form the simulator and the batch evaluator use.

    Parameters
    ----------
    coordinates : list of scalars (numbers or symbols)
        One per axis, in the table's units.
    axes : list of lists
        Each axis' increasing breakpoints (numbers or symbols).
    values : nested lists
        One level per axis, the first axis outermost.

    Returns
    -------
    scalar
        The value: each coordinate clipped to its axis (the end values held
        beyond it), then interpolated linearly between the nodes, the tensor
        product over the axes. An axis of one point holds its value.

    Notes
    -----
    The lookup is one call of CasADi's parametric ``linear`` interpolant: a
    search for the cell and its 2^d corners, instead of a weight for every
    node. In generated code the call is a few lines whatever the table's
    size, and the breakpoints and values are passed by pointer when they
    lie in order in the parameter vector, which the problem's layout gives
    (a table's rows in order). The result is the same interpolation as a
    sum of hat weights, to rounding.
    """
    keep = [i for i, axis in enumerate(axes) if len(axis) > 1]

    def squeeze(v, level):
        if level == len(axes):
            return v
        if len(axes[level]) == 1:
            return squeeze(v[0], level + 1)
        return [squeeze(item, level + 1) for item in v]

    reduced = squeeze(values, 0)
    if not keep:
        return reduced
    order = keep[::-1]  # CasADi's first grid axis varies fastest; the table's last does
    x = ca.vertcat(*[ca.fmin(ca.fmax(coordinates[i], axes[i][0]), axes[i][-1]) for i in order])
    grid = ca.vertcat(*[node for i in order for node in axes[i]])
    f = _linear_interpolant(tuple(len(axes[i]) for i in order))
    return f(x, grid, ca.vertcat(*_flat(reduced)))


def smooth_weights(x, axis) -> list:
    """Weights of C1 cubic Hermite interpolation at ``x`` on the increasing
    ``axis`` (numbers or symbols): the design NLP's form of a table.

    On the cell [x_k, x_k+1] the value is the cubic through f_k and f_k+1
    with the slopes m_k = (f_k+1 − f_k−1)/(x_k+1 − x_k−1) at the nodes
    (one-sided at the ends), so the interpolant passes through every table
    value, is continuously differentiable across the nodes (linear
    interpolation's kinks put a jump in the dynamics' derivative inside a
    collocation interval, and its error there falls only as h) and, being
    linear in the values, is a weight per point: the weights sum to 1, and
    data linear in x come out exact. ``x`` is clipped to the axis (the end
    values held beyond it)."""
    n = len(axis)
    if n == 1:
        return [1.0]
    xc = ca.fmin(ca.fmax(x, axis[0]), axis[-1])

    def slope_weights(k) -> dict:
        """m_k as weights of the values: {point: coefficient}."""
        a, b = max(k - 1, 0), min(k + 1, n - 1)
        return {b: 1.0 / (axis[b] - axis[a]), a: -1.0 / (axis[b] - axis[a])}

    weights: list = [0] * n
    for k in range(n - 1):
        h = axis[k + 1] - axis[k]
        s = (xc - axis[k]) / h
        h00, h10 = 2 * s ** 3 - 3 * s ** 2 + 1, s ** 3 - 2 * s ** 2 + s
        h01, h11 = -2 * s ** 3 + 3 * s ** 2, s ** 3 - s ** 2
        inside = (xc >= axis[k]) * (xc < axis[k + 1]) if k < n - 2 else (xc >= axis[k])
        cell = {k: h00, k + 1: h01}
        for j, c in slope_weights(k).items():
            cell[j] = cell.get(j, 0) + h10 * h * c
        for j, c in slope_weights(k + 1).items():
            cell[j] = cell.get(j, 0) + h11 * h * c
        for j, w in cell.items():
            weights[j] = weights[j] + inside * w
    return weights


def bilinear(wa: list, wb: list, rows) -> Any:
    """``Σ_i Σ_k wa_i wb_k rows[i][k]``: a table's value from the weights
    of its two axes (:func:`smooth_weights`)."""
    out = 0
    for i, row in enumerate(rows):
        inner = 0
        for k, value in enumerate(row):
            inner = inner + wb[k] * value
        out = out + wa[i] * inner
    return out


def coefficients(c: BodyCoefficients, alpha, beta, rates, speed) -> list:
    """The six coefficients C_A, C_Y, C_N, C_l, C_m, C_n at the body's
    incidence α, β [rad], body rates [rad/s] and air speed V [m/s]:
    constants, derivatives, the table (bilinear over α, β in degrees) and
    the rate damping."""
    CA0, CY0, CN0, Cl0, Cm0, Cn0 = c.constant
    out = [CA0, CY0 + c.CY_beta * beta, CN0 + c.CN_alpha * alpha, Cl0, Cm0 + c.Cm_alpha * alpha,
           Cn0 + c.Cn_beta * beta]
    if c.table is not None:
        alpha_axis, beta_axis, values = c.table
        if c.smooth:
            wa = smooth_weights(alpha / DEG, alpha_axis)
            wb = smooth_weights(beta / DEG, beta_axis)
        for i, rows in enumerate(values):
            if rows is not None:
                out[i] = out[i] + (bilinear(wa, wb, rows) if c.smooth else
                                   linear_lookup([alpha / DEG, beta / DEG], [alpha_axis, beta_axis], rows))
    scale = c.length / (2 * ca.fmax(speed, MIN_SPEED))
    out[4] = out[4] + c.Cmq * rates[1] * scale
    out[5] = out[5] + c.Cnr * rates[2] * scale
    return [v * c.force_factor for v in out[:3]] + [v * c.moment_factor for v in out[3:]]


def loads(c: BodyCoefficients, R, w, v, air, q, speed):
    """A body's aerodynamic force and moment about its centre of mass.

    Parameters
    ----------
    c : BodyCoefficients
    R : SX 3x3
        Body-to-C rotation ``R_CB``.
    w : SX 3
        Body rates in body axes [rad/s].
    v : SX 3
        Velocity of its centre of mass relative to C, C axes [m/s].
    air : SX 3
        The C frame's velocity relative to the air, ``V∞ d``, C axes [m/s].
    q, speed : scalar
        Free-stream dynamic pressure [Pa] and speed V∞ [m/s].

    Returns
    -------
    F, M : SX 3
        Force [N] and moment about the centre of mass [N m], body axes.
    row : SX 9
        :data:`LOAD_COLUMNS`: α, β [rad], q_b [Pa], F, M.
    """
    u = ca.mtimes(R.T, air + v)
    alpha, beta, V = incidence(u)
    q_b = q * (V / speed) ** 2
    CA, CY, CN, Cl, Cm, Cn = coefficients(c, alpha, beta, w, V)
    qS = q_b * c.area
    F = qS * ca.vertcat(-CA, CY, -CN)
    M = qS * c.length * ca.vertcat(Cl, Cm, Cn) + ca.cross(c.reference_point, F)
    return F, M, ca.vertcat(alpha, beta, q_b, F, M)


# --------------------------------------------------------------------------
# proximity increments (issue 26, phase 2a)

PROXIMITY_DEGREES = ("theta2", "theta3")
"""Proximity axes in degrees (the others in metres)."""


@dataclass(frozen=True)
class ProximityIncrements:
    """The strap-ons' proximity table as symbols (or numbers).

    Attributes
    ----------
    axes : list of str
        The table's axes in nesting order, of
        :data:`designer.problem.aerodynamics.PROXIMITY_AXES`.
    breakpoints : list of lists
        Each axis' increasing breakpoints [m or deg].
    values : list
        For each of ΔC_A, ΔC_Y, ΔC_N, ΔC_l, ΔC_m, ΔC_n: nested lists, one
        level per axis, or None when the table leaves it out.
    factor : scalar
        Uncertainty factor on every increment.
    smooth : bool
        Interpolate by :func:`smooth_weights` (the design NLP's form).
    """

    axes: list
    breakpoints: list
    values: list
    factor: Any = 1.0
    smooth: bool = False


def proximity_coordinates(core, strapon, core_diameter, strapon_diameter, height) -> dict:
    """A strap-on's position and attitude relative to the core, the
    proximity table's coordinates.

    Parameters
    ----------
    core, strapon : designer.model.dynamics.Body
    core_diameter, strapon_diameter : scalar
        D and d [m].
    height : scalar
        The strap-on's mated height above the core's centre of mass along
        its axis [m] (``strapons.height``).

    Returns
    -------
    dict
        ``gap`` = r − (D + d)/2 [m], ``axial`` = h − height [m],
        ``theta3`` (tilt in the radial plane, nose outward) and ``theta2``
        (out of it) [deg] (:func:`designer.model.geometry.radial_frame`).
    """
    r, h, theta3, theta2 = radial_frame(core, strapon)
    return {"gap": r - (core_diameter + strapon_diameter) / 2, "axial": h - height,
            "theta3": theta3 / DEG, "theta2": theta2 / DEG}


def multilinear(weights: list, values) -> Any:
    """``Σ w1_i w2_k … values[i][k]…``: a table's value from its axes'
    weights (:func:`smooth_weights`, one list per nesting level)."""
    if not weights:
        return values
    out = 0
    for w, v in zip(weights[0], values, strict=True):
        out = out + w * multilinear(weights[1:], v)
    return out


def increments(table: ProximityIncrements, coordinates: dict) -> list:
    """ΔC_A..ΔC_n at a strap-on's coordinates (:func:`proximity_coordinates`):
    multilinear over the table's axes, the end values held beyond them
    (0 for a coefficient the table leaves out)."""
    x = [coordinates[a] for a in table.axes]
    if not table.smooth:
        return [0 if v is None else table.factor * linear_lookup(x, table.breakpoints, v)
                for v in table.values]
    weights = [smooth_weights(c, bp) for c, bp in zip(x, table.breakpoints, strict=True)]
    return [0 if v is None else table.factor * multilinear(weights, v) for v in table.values]


def increment_wrench(c: BodyCoefficients, dC: list, q):
    """The strap-on's increment load, on its own reference quantities and
    the free-stream dynamic pressure.

    Parameters
    ----------
    c : BodyCoefficients
        The strap-on's (its S, l and moment reference point).
    dC : list of 6
        ΔC_A..ΔC_n (:func:`increments`).
    q : scalar
        Free-stream dynamic pressure [Pa].

    Returns
    -------
    F : SX 3
        ``q S (−ΔC_A, ΔC_Y, −ΔC_N)`` [N], strap-on body axes.
    M_ref : SX 3
        ``q S l (ΔC_l, ΔC_m, ΔC_n)`` [N m], the moment about the moment
        reference point, strap-on body axes.
    M : SX 3
        The moment about its centre of mass, ``M_ref + r_ref × F`` [N m].
    """
    dCA, dCY, dCN, dCl, dCm, dCn = dC
    qS = q * c.area
    F = qS * ca.vertcat(-dCA, dCY, -dCN)
    M_ref = qS * c.length * ca.vertcat(dCl, dCm, dCn)
    return F, M_ref, M_ref + ca.cross(c.reference_point, F)


def reaction_on_core(F, M_ref, R_strapon, reference_point_C, R_core, x_core):
    """The equal and opposite increment wrench on the core, core body axes.

    The strap-on's increment (force ``F`` at its moment reference point,
    couple ``M_ref``, both strap-on body axes) is an interference load
    between the two bodies, so the core takes −F at the same point and
    −M_ref: linear and angular momentum of the pair are unchanged by it.

    Parameters
    ----------
    F, M_ref : SX 3
        From :func:`increment_wrench` [N, N m], strap-on body axes.
    R_strapon, R_core : SX 3x3
        Body-to-C rotations.
    reference_point_C : SX 3
        The strap-on's moment reference point in the C frame [m].
    x_core : SX 3
        The core's centre of mass in the C frame [m].

    Returns
    -------
    F0, M0 : SX 3
        Force [N] and moment about the core's centre of mass [N m], core
        body axes.
    """
    F_C = -ca.mtimes(R_strapon, F)
    M_C = -ca.mtimes(R_strapon, M_ref) + ca.cross(reference_point_C - x_core, F_C)
    return ca.mtimes(R_core.T, F_C), ca.mtimes(R_core.T, M_C)
