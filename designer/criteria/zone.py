"""Method 1, the no-collision zone (paper Eq. 18, docs/conventions.md §3).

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
import numpy as np

from designer.model.geometry import radial_plane  # noqa: F401  (re-exported: criteria use it from here)

NAME = "zone"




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
    clearance, theta3, r, h : list of SX, one per strap-on 1..N
    """
    D = model.par("core.diameter")
    d = model.par("strapons.diameter")
    lf = model.par("strapons.forward_length")
    la = model.par("strapons.aft_length")
    out = ([], [], [], [])
    for j in range(1, model.n + 1):
        r, h, theta3 = radial_plane(bodies[0], bodies[j])
        for lst, v in zip(out, (r - zone_profile(theta3, D, d, lf, la), theta3, r, h)):
            lst.append(v)
    return out


def build(model) -> ca.Function:
    """``zone(x, t, p, mode) -> (clearance[N], theta3[N], r[N], h[N])``."""
    x, t, mode = model.x, model.t, model.mode
    bodies = model.bodies(model.effective_state(x, t, mode), t, mode)
    outs = [ca.vertcat(*v) for v in clearances(model, bodies)]
    return ca.Function("zone", [x, t, model.p, mode], outs,
                       ["x", "t", "p", "mode"], ["clearance", "theta3", "r", "h"])


def boundary(model, p, theta3):
    """The zone boundary r(θ3) [m] at tilts ``theta3`` [rad] (paper Fig. 2)."""
    keys = ("core.diameter", "strapons.diameter", "strapons.forward_length", "strapons.aft_length")
    th, *dims = (ca.SX.sym(name) for name in ("theta3", "D", "d", "lf", "la"))
    f = ca.Function("zone_boundary", [th, *dims], [zone_profile(th, *dims)])
    # one call over all tilts (map broadcasts the four dimensions): the same
    # operations as a call per tilt
    values = np.asarray(theta3, dtype=float).reshape(1, -1)
    out = f.map(values.shape[1])(values, *(model.value(p, key) for key in keys))
    return [float(v) for v in np.asarray(out).ravel()]


def location(aux: dict, j: int, model=None) -> str:
    """Where a zone contact happens: ``aft`` for θ3 > 0, else ``nose``."""
    return "aft" if aux["theta3"][j - 1] > 0 else "nose"


def smooth(model, bodies) -> list[list]:
    """Smooth constraints of the zone criterion, per strap-on.

    The exact clearance is r - D/2 - (d/2) cos θ3 - max(l_a sin θ3,
    -l_f sin θ3), so it is at least the margin exactly when both branches
    are: two smooth expressions whose minimum *is* the exact clearance (no
    conservatism; smooth wherever r > 0)."""
    D = model.par("core.diameter")
    d = model.par("strapons.diameter")
    lf = model.par("strapons.forward_length")
    la = model.par("strapons.aft_length")
    out = []
    for j in range(1, model.n + 1):
        r, _, theta3 = radial_plane(bodies[0], bodies[j])
        base = r - D / 2 - d / 2 * ca.cos(theta3)
        out.append([base - la * ca.sin(theta3), base + lf * ca.sin(theta3)])
    return out
