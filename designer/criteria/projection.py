"""Method 3, two-plane projection (paper Fig. 4, docs/conventions.md §3).

Each separating strap-on is drawn as the segment from its nose to its aft
centre; every other body (the core, attached strap-ons, other separating
strap-ons) is enlarged all round by the strap-on radius d/2. Both are
projected on two planes: the strap-on's initial radial plane (X_C1, X_S2)
and the lateral plane (normal to X_C1). In each view a body appears as the
projection of its axis segment widened by its enlarged radius (a 2-D
capsule: exact along the sides, rounded where the true outline has square
ends, which only errs on the safe side there). The view clearance against
a body is the distance of the projected strap-on segment from that capsule
[m]; contact with a body needs overlap in both views, so the clearance
against it is the larger of the two view clearances, and a strap-on's
clearance is the least over the bodies.
"""

from __future__ import annotations

import casadi as ca

from designer.criteria.smooth import (
    SHARPNESS,
    segment_segment_distance_2d,
    smooth_max,
    smooth_min,
    smooth_point_segment_distance,
)
from designer.model.rotations import rot_x

NAME = "projection"
FAR = 1e6  # m, clearance against oneself (never the least)


def _axis_segment(body, forward, aft):
    a = body.R[:, 0]
    return body.x + forward * a, body.x - aft * a


def _view(points, u, v):
    return [ca.vertcat(ca.dot(p, u), ca.dot(p, v)) for p in points]


def body_segments(model, bodies):
    """Axis segment (two end points, C frame) and enlarged radius [m] of
    every body, with the strap-on radius added (the enlargement)."""
    half_d = model.par("strapons.diameter") / 2
    # the core's "inf" lengths: a segment far beyond the strap-ons is the same
    reach = 1e3
    core_fwd = ca.fmin(model.par("core.forward_length"), reach)
    core_aft = ca.fmin(model.par("core.aft_length"), reach)
    out = [(*_axis_segment(bodies[0], core_fwd + half_d, core_aft + half_d),
            model.par("core.diameter") / 2 + half_d)]
    lf, la = model.par("strapons.forward_length"), model.par("strapons.aft_length")
    for j in range(1, model.n + 1):
        out.append((*_axis_segment(bodies[j], lf + half_d, la + half_d), 2 * half_d))
    return out


def clearances(model, bodies):
    """Per strap-on: the projection clearance and the clearance against
    each body (list over bodies 0..N) [m]."""
    lf, la = model.par("strapons.forward_length"), model.par("strapons.aft_length")
    segs = body_segments(model, bodies)
    e1 = ca.DM([1.0, 0.0, 0.0])
    least, per_body = [], []
    for j in range(1, model.n + 1):
        R_CS = rot_x(model.azimuth(j))
        radial_plane = (e1, R_CS[:, 1])  # axial, initial radial
        lateral_plane = (R_CS[:, 1], R_CS[:, 2])  # initial radial, tangential
        nose, aft = _axis_segment(bodies[j], lf, la)
        row = []
        for b, (p0, p1, radius) in enumerate(segs):
            if b == j:
                row.append(ca.SX(FAR))
                continue
            views = []
            for u, v in (radial_plane, lateral_plane):
                s0, s1, q0, q1 = _view((nose, aft, p0, p1), u, v)
                views.append(segment_segment_distance_2d(s0, s1, q0, q1) - radius)
            row.append(ca.fmax(views[0], views[1]))
        per_body.append(row)
        least.append(ca.mmin(ca.vertcat(*row)))
    return least, per_body


def build(model) -> ca.Function:
    """``projection(x, t, p, mode) -> (clearance[N], body<b>[N] for b = 0..N)``."""
    x, t, mode = model.x, model.t, model.mode
    bodies = model.bodies(model.effective_state(x, t, mode), t, mode)
    least, per_body = clearances(model, bodies)
    outs = [ca.vertcat(*least)] + [ca.vertcat(*[row[b] for row in per_body])
                                   for b in range(model.n + 1)]
    names = ["clearance"] + [f"body{b}" for b in range(model.n + 1)]
    return ca.Function("projection", [x, t, model.p, mode], outs, ["x", "t", "p", "mode"], names)


def body_name(b: int) -> str:
    return "core" if b == 0 else f"strap-on {b}"


def location(aux: dict, j: int, model) -> str:
    """The body the strap-on's segment meets: ``core`` or ``strap-on k``."""
    b = min(range(model.n + 1), key=lambda i: aux[f"body{i}"][j - 1])
    return body_name(b)


def parts(model) -> dict:
    """Bodies reported one by one: body name -> aux output."""
    return {body_name(b): f"body{b}" for b in range(model.n + 1)}


SMOOTH_POINTS = 9  # points along the strap-on segment in the smooth form


def smooth(model, bodies) -> list[list]:
    """Smooth constraints of the two-plane projection, per strap-on: one per
    other body, the smooth max over the two views of the smooth min over
    ``SMOOTH_POINTS`` points of the strap-on segment (nose, aft and evenly
    between) of their smooth distance to the body's projected axis, and of
    the axis' two end points to the strap-on segment, less the enlarged
    radius. For segments that do not cross, the exact distance is at one of
    the four end points, so only the smoothing separates the two forms: at
    most log(11)/k + log(2)/k ≈ 3.1 mm, conservative. A crossing (exact
    distance 0) is seen through the interior points, which lie within 1/8
    of the segment's length of the crossing: so the smooth form is
    negative there too, though less so than the exact one."""
    lf, la = model.par("strapons.forward_length"), model.par("strapons.aft_length")
    segs = body_segments(model, bodies)
    e1 = ca.DM([1.0, 0.0, 0.0])
    out = []
    for j in range(1, model.n + 1):
        R_CS = rot_x(model.azimuth(j))
        planes = ((e1, R_CS[:, 1]), (R_CS[:, 1], R_CS[:, 2]))
        nose, aft = _axis_segment(bodies[j], lf, la)
        points = [nose + (aft - nose) * (i / (SMOOTH_POINTS - 1)) for i in range(SMOOTH_POINTS)]
        row = []
        for b, (p0, p1, radius) in enumerate(segs):
            if b == j:
                continue
            views = []
            for u, v in planes:
                q0, q1 = _view((p0, p1), u, v)
                pts = _view(points, u, v)
                # the exact 2-D distance of non-crossing segments is at one of
                # the four end points; the interior points catch a crossing
                dists = [smooth_point_segment_distance(pt, q0, q1) for pt in pts]
                dists += [smooth_point_segment_distance(q, pts[0], pts[-1]) for q in (q0, q1)]
                views.append(smooth_min(dists) - radius)
            row.append(smooth_max(views) - ca.log(2.0) / SHARPNESS)
        out.append(row)
    return out
