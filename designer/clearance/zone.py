"""Method 1, the no-collision zone (paper Eq. 18, SPEC section 3).

The core is an infinite cylinder of diameter D; the strap-on a cylinder of
diameter d reaching l_f forward and l_a aft of its centre of mass; its
out-of-plane rotation θ2 is ignored. Clearance [m]:

    c = r - D/2 - (l sin|θ3| + (d/2) cos θ3),  l = l_a if θ3 > 0 else l_f

with r the distance of the strap-on's centre of mass from the core's
current axis and θ3 the tilt of the strap-on's axis from the core's axis in
the radial plane through that centre of mass (positive: nose outward).
This expression is exact but not smooth at θ3 = 0 (|θ3| and the switch of l);
the optimiser uses its smooth version (later issue).
"""

from __future__ import annotations

import casadi as ca

NAME = "zone"


def radial_tilt(core, strapon):
    """Radial distance r [m] and in-plane tilt θ3 [rad] of a strap-on.

    Parameters
    ----------
    core, strapon : designer.model.dynamics.Body
    """
    axis = core.R[:, 0]
    d = strapon.x - core.x
    d_perp = d - ca.dot(d, axis) * axis
    r = ca.norm_2(d_perp)
    e_r = d_perp / r
    s = strapon.R[:, 0]
    theta3 = ca.atan2(ca.dot(s, e_r), ca.dot(s, axis))
    return r, theta3


def zone_profile(theta3, D, d, l_forward, l_aft):
    """Radial distance [m] the strap-on needs at tilt θ3 to clear the core
    (the boundary of the no-collision zone, paper Fig. 2)."""
    l = ca.if_else(theta3 > 0, l_aft, l_forward)
    return D / 2 + l * ca.sin(ca.fabs(theta3)) + d / 2 * ca.cos(theta3)


def clearances(model, bodies):
    """Zone clearance of every strap-on, and the auxiliary θ3 (for the
    contact location) and r (for the zone figure).

    Returns
    -------
    clearance, theta3, r : list of SX, one per strap-on 1..N
    """
    D = model.par("core.diameter")
    d = model.par("strapons.diameter")
    lf = model.par("strapons.forward_length")
    la = model.par("strapons.aft_length")
    c_out, th_out, r_out = [], [], []
    for j in range(1, model.n + 1):
        r, theta3 = radial_tilt(bodies[0], bodies[j])
        c_out.append(r - zone_profile(theta3, D, d, lf, la))
        th_out.append(theta3)
        r_out.append(r)
    return c_out, th_out, r_out


def build(model) -> ca.Function:
    """``zone(x, t, p, mode) -> (clearance[N], theta3[N], r[N])``."""
    x, t, mode = model.x, model.t, model.mode
    bodies = model.bodies(model.effective_state(x, t, mode), t, mode)
    c, th, r = clearances(model, bodies)
    return ca.Function("zone", [x, t, model.p, mode],
                       [ca.vertcat(*c), ca.vertcat(*th), ca.vertcat(*r)],
                       ["x", "t", "p", "mode"], ["clearance", "theta3", "r"])


def location(aux: dict, j: int) -> str:
    """Where a zone contact happens: ``aft`` for θ3 > 0, else ``nose``."""
    return "aft" if aux["theta3"][j - 1] > 0 else "nose"
