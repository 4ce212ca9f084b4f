"""Geometric primitives of the clearance criteria and their smooth forms,
written once with CasADi operations (symbols or numbers).

The primitives are exact and therefore not smooth (they clamp, take minima
and switch on signs). The smooth forms below them (log-sum-exp minima and
maxima, softplus clamps, one :data:`SHARPNESS`) are the optimiser's: every
criterion's smooth form is built from them, with its error bound stated.
"""

from __future__ import annotations

import casadi as ca


def point_in_cylinder_frame(point, centre, axis):
    """Axial coordinate z and radial distance ρ [m] of ``point`` about a
    cylinder whose axis passes through ``centre`` along unit ``axis``."""
    d = point - centre
    z = ca.dot(d, axis)
    rho = ca.norm_2(d - z * axis)
    return z, rho


def signed_distance_to_cylinder(z, rho, radius, forward, aft):
    """Signed distance [m] of a point (axial z, radial ρ) from the solid
    cylinder of ``radius`` spanning z in [-aft, forward]: positive outside,
    minus the depth inside. ``forward``/``aft`` may be infinite."""
    dr = rho - radius
    dz = ca.fmax(z - forward, -aft - z)
    outside = ca.sqrt(ca.fmax(dr, 0) ** 2 + ca.fmax(dz, 0) ** 2)
    inside = ca.fmax(dr, dz)
    return ca.if_else(ca.logic_and(dr <= 0, dz <= 0), inside, outside)


def point_segment_distance(p, a, b):
    """Distance [m] from point ``p`` to the segment ``a``-``b`` (any dimension)."""
    ab = b - a
    s = ca.dot(p - a, ab) / ca.fmax(ca.dot(ab, ab), 1e-300)
    s = ca.fmin(ca.fmax(s, 0), 1)
    return ca.norm_2(p - (a + s * ab))


def _cross2(u, v):
    return u[0] * v[1] - u[1] * v[0]


def segment_segment_distance_2d(a, b, c, d):
    """Distance [m] between the 2-D segments ``a``-``b`` and ``c``-``d``:
    zero when they cross, else the least end-point-to-segment distance
    (in the plane a non-crossing pair is closest at an end point)."""
    ends = ca.fmin(ca.fmin(point_segment_distance(a, c, d), point_segment_distance(b, c, d)),
                   ca.fmin(point_segment_distance(c, a, b), point_segment_distance(d, a, b)))
    o1 = _cross2(b - a, c - a)
    o2 = _cross2(b - a, d - a)
    o3 = _cross2(d - c, a - c)
    o4 = _cross2(d - c, b - c)
    crossing = ca.logic_and(o1 * o2 < 0, o3 * o4 < 0)
    return ca.if_else(crossing, 0, ends)


# --------------------------------------------------------------------------
# Smooth forms, for the optimiser (path constraints of the collocation)

SHARPNESS = 1e3  # 1/m: smooth min/max err by at most log(n)/SHARPNESS (0.7 mm for n = 2)


def smooth_max(values, k: float = SHARPNESS):
    """Log-sum-exp of ``values`` [m]: smooth, and max <= result <= max + log(n)/k.

    Written about the exact max so it cannot overflow; the max cancels
    analytically, so the function stays smooth."""
    v = ca.vertcat(*values)
    m = ca.mmax(v)
    return m + ca.log(ca.sum1(ca.exp(k * (v - m)))) / k


def smooth_min(values, k: float = SHARPNESS):
    """Smooth lower bound of min: min - log(n)/k <= result <= min."""
    return -smooth_max([-v for v in values], k)


def softplus(y, k: float = SHARPNESS):
    """log(1 + exp(k y)) / k, written so it cannot overflow: smooth,
    max(y, 0) <= result <= max(y, 0) + log(2)/k."""
    return ca.fmax(y, 0) + ca.log(1 + ca.exp(-k * ca.fabs(y))) / k


def smooth_clamp(s, lo, hi, k: float = SHARPNESS):
    """Smooth clamp of ``s`` to [lo, hi]: lo + softplus(s - lo) -
    softplus(s - hi). Increasing, 1-Lipschitz, strictly inside (lo, hi),
    within log(2)/k of the exact clamp everywhere (0.69 mm for k = 1e3/m)."""
    return lo + softplus(s - lo, k) - softplus(s - hi, k)


def smooth_clamp01(s, k: float = SHARPNESS * 10):
    """Smooth clamp of s to [0, 1]: softplus from below, then from above
    (error <= log(2)/k)."""
    return 1 - softplus(1 - softplus(s, k), k)


def smooth_point_segment_distance(p, a, b, eps: float = 1e-6):
    """Point-to-segment distance [m] with the closest-point parameter
    clamped smoothly and the norm regularised (sqrt(d² + eps²) - eps)."""
    ab = b - a
    s = smooth_clamp01(ca.dot(p - a, ab) / (ca.dot(ab, ab) + 1e-12))  # a point when a = b
    d = p - (a + s * ab)
    return ca.sqrt(ca.dot(d, d) + eps**2) - eps
