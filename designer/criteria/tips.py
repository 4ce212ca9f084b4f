"""Method 2, pair of tips (paper Eq. 19, docs/conventions.md §3).

Declared pairs of critical points: a strap-on point ξ_j (strap-on body
frame) and its counterpart on the core ξ_1 (core body frame, given for a
strap-on at azimuth 0 and turned with each strap-on's azimuth, like the
springs' core points). The core is a finite cylinder. The clearance of a
pair is the signed distance of the strap-on point from the core's solid
[m]; a strap-on's clearance is the least over its pairs. The relative
position W (Eq. 19) of the strap-on tip from the core tip, in the C frame,
is kept projected on the strap-on's initial radial plane (axial X_C1 and
radial X_S2 components) for the paper's Fig. 3.
"""

from __future__ import annotations

import casadi as ca

from designer.criteria.smooth import (
    SHARPNESS,
    point_in_cylinder_frame,
    signed_distance_to_cylinder,
    smooth_max,
)
from designer.model.rotations import rot_x

NAME = "tips"


def tip_points(model, bodies, j: int, k: int):
    """Strap-on tip and core tip of pair k for strap-on j, C frame [m]."""
    base = f"clearance.tips.{k}"
    core, sj = bodies[0], bodies[j]
    R_az = rot_x(model.azimuth(j))
    strapon_tip = sj.x + ca.mtimes(sj.R, model.vec(f"{base}.strapon_point"))
    core_tip = core.x + ca.mtimes(core.R, ca.mtimes(R_az, model.vec(f"{base}.core_point")))
    return strapon_tip, core_tip

def pair_clearance(model, bodies, strapon_tip):
    """Signed distance [m] of a point from the core's finite cylinder."""
    core = bodies[0]
    z, rho = point_in_cylinder_frame(strapon_tip, core.x, core.R[:, 0])
    return signed_distance_to_cylinder(z, rho, model.par("core.diameter") / 2,
                                       model.par("core.forward_length"),
                                       model.par("core.aft_length"))

def build(model) -> ca.Function:
    """``tips(x, t, p, mode) -> (clearance[N], pair<k>[N], axial<k>[N],
    radial<k>[N])``: the least pair clearance, each pair's clearance and
    W (Eq. 19) in the strap-on's initial radial plane."""
    x, t, mode = model.x, model.t, model.mode
    bodies = model.bodies(model.effective_state(x, t, mode), t, mode)
    n_pairs = len(model.problem.clearance.tips)
    pairs = [[] for _ in range(n_pairs)]
    axial = [[] for _ in range(n_pairs)]
    radial = [[] for _ in range(n_pairs)]
    least = []
    for j in range(1, model.n + 1):
        e_r = rot_x(model.azimuth(j))[:, 1]  # X_S2 in C: the initial radial direction
        cj = []
        for k in range(n_pairs):
            s_tip, c_tip = tip_points(model, bodies, j, k)
            c = pair_clearance(model, bodies, s_tip)
            W = s_tip - c_tip  # Eq. 19
            pairs[k].append(c)
            axial[k].append(W[0])
            radial[k].append(ca.dot(W, e_r))
            cj.append(c)
        least.append(ca.mmin(ca.vertcat(*cj)))
    outs = [ca.vertcat(*least)]
    names = ["clearance"]
    for k in range(n_pairs):
        outs += [ca.vertcat(*pairs[k]), ca.vertcat(*axial[k]), ca.vertcat(*radial[k])]
        names += [f"pair{k}", f"axial{k}", f"radial{k}"]
    return ca.Function("tips", [x, t, model.p, mode], outs, ["x", "t", "p", "mode"], names)

def location(aux: dict, j: int, model) -> str:
    """The name of the pair with the least clearance."""
    tips = model.problem.clearance.tips
    values = [aux[f"pair{k}"][j - 1] for k in range(len(tips))]
    return tips[min(range(len(tips)), key=lambda k: values[k])].name

def parts(model) -> dict:
    """Tip pairs reported one by one: pair name -> aux output."""
    return {tip.name: f"pair{k}" for k, tip in enumerate(model.problem.clearance.tips)}

def smooth(model, bodies) -> list[list]:
    """Smooth constraints of the pair-of-tips criterion, per strap-on: one
    per pair, max(ρ - R, z - l_fwd, -l_aft - z) written as a log-sum-exp
    shifted down by log(3)/k. That is never above the exact signed distance
    and at most log(3)/k = 1.1 mm below it beside the core's side wall or
    inside; beyond a corner of the core it is the larger of the radial and
    axial gaps, below the exact corner distance by up to (√2 - 1) of it."""

    R = model.par("core.diameter") / 2
    fwd, aft = model.par("core.forward_length"), model.par("core.aft_length")
    core = bodies[0]
    out = []
    for j in range(1, model.n + 1):
        row = []
        for k in range(len(model.problem.clearance.tips)):
            s_tip, _ = tip_points(model, bodies, j, k)
            z, rho = point_in_cylinder_frame(s_tip, core.x, core.R[:, 0])
            gaps = [rho - R, z - fwd, -aft - z]
            row.append(smooth_max(gaps) - ca.log(3.0) / SHARPNESS)
        out.append(row)
    return out
