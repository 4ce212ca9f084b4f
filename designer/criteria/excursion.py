"""Permissible attitude excursion of the core (paper Eqs. 20-23, Fig. 5).

How far may the core turn about its centre of mass, in the radial plane of
strap-on j, before it touches strap-on j? The paper answers it for one
corner of the core: the corner Q at distance ρ0 = sqrt(D²/4 + l0²) from
the core's centre of mass O¹ travels on a circle, and ζ is the angle the
line O¹Q turns until Q meets the strap-on's inner face at Q1 (Eqs. 20-23).
This module solves the complete planar problem of which that is one case.

Geometry (the radial plane of strap-on j, as :func:`zone.radial_plane`)
----------------------------------------------------------------------
Coordinates (r, h): r radial from the core's current axis, h along it
(forward positive), origin at the core's centre of mass O¹.

* Core: the rectangle |r| <= D/2, -L_a <= h <= L_f (``core.aft_length``,
  ``core.forward_length``), turning rigidly about O¹ by a signed angle ψ:
  ψ > 0 (counter-clockwise in (r, h)) swings its **aft** end toward the
  strap-on (nose away), ψ < 0 swings its **forward** end toward it.
* Strap-on: the rectangle of width d about its axis a = (sin θ3, cos θ3)
  through its centre of mass (r, h), from -l_a to +l_f along a (outward
  normal n = (cos θ3, -sin θ3)); fixed while the core turns. Its
  out-of-plane rotation θ2 is ignored, as in the zone criterion.

Two convex polygons first touch vertex-on-edge, so the first contact is
one of two kinds of event:

1. a core corner V (|V| = ρ_V) reaches a strap-on edge at X, |X| = ρ_V:
   ψ = angle from V to X (this is the paper's event: V = Q, X = Q1; for the
   aft corner and the inner face it is exactly Eqs. 20-23, see
   :func:`paper_excursion`);
2. a strap-on corner W reaches a core edge: the core point X (core frame,
   |X| = |W|) arrives at W, ψ = angle from X to W.

Each event is a circle meeting a segment. With the segment's unit
direction t, its foot F (the point of its line nearest O¹) and its ends at
s0 < s1 along t, the meeting points are X = F + s t with

    s = ± sqrt(ρ² - |F|²),   valid when ρ >= |F| and s0 <= s <= s1,     (*)

(for the inner face this is the paper's quadratic Eq. 20 with Eq. 21,
written about the foot of the perpendicular, which is well conditioned),
and ψ = atan2(V × X, V · X) (resp. atan2(X × W, X · W)) in (-π, π].
Then

    ζ_aft     = min of the valid ψ in (0, π],
    ζ_forward = min of the valid -ψ for ψ in [-π, 0),
    ζ         = min(ζ_aft, ζ_forward),

the permissible excursion whatever the sign of the attitude error. A
direction with no event within half a turn is **unlimited**; ζ is
unlimited only when no rotation at all brings the core onto the strap-on
(the strap-on lies outside the disc swept by the core). When the bodies
already overlap or touch (separating-axis gap <= 0) ζ = 0.

Relation to the paper. The paper keeps only event 1 with the aft corner
(l0 = core aft length, "the lower solution h*") and the inner face, and
calls the excursion unlimited when Eq. 20 has no real root or when Q1
lies beyond the strap-on's end (O^j Q1 > sqrt(d²/4 + l²)). That is
complete only while the core's end lies alongside the strap-on (its
corner meets the inner face). When the core reaches beyond the strap-on's
end (Configuration A: core -10..+10 m, strap-on -4..+6 m) the core's side
meets the strap-on's inner corner first (event 2), at a finite angle,
where the literal paper says "unlimited". The forward end is the mirror
image (l0 = core forward length, upper solution).

Infinite core lengths ("inf") are capped at :data:`CORE_LENGTH_CAP`: the
end of such a core cannot reach a strap-on, and its sides give the same
events as an infinite core's.

Outputs use the sentinel :data:`UNLIMITED` [rad] for "unlimited" inside
the symbolic functions (finite, so that maps and derivatives stay finite);
:func:`to_numeric` turns it into ``inf``. ζ is piecewise smooth (atan2,
sqrt of smooth expressions); it has kinks where the binding event changes
and where an event appears or disappears (the min and the validity tests
are hard ``fmin``/``if_else``): do not use it as a smooth constraint
without smoothing.
"""

from __future__ import annotations

import functools
import math

import casadi as ca
import numpy as np
from scipy.optimize import minimize_scalar

from designer.criteria.zone import radial_plane

NAME = "excursion"
UNLIMITED = 1.0e3  # rad: the symbolic functions' stand-in for "unlimited"
CORE_LENGTH_CAP = 1.0e5  # m: an "inf" core length is treated as this long
TIME_TOL = 1e-7  # s, location accuracy of the minima
OUTPUTS = ["zeta", "zeta_aft", "zeta_forward", "direction", "kind",
           "contact_r", "contact_h", "r", "h", "theta3"]

# event kinds (output "kind")
KIND_NONE = 0  # unlimited, or the bodies already overlap
KIND_CORE_CORNER = 1  # a core corner meets a strap-on edge (the paper's event)
KIND_STRAPON_CORNER = 2  # a strap-on corner meets a core edge


# --------------------------------------------------------------------------
# planar geometry (symbolic; accepts SX and floats)


def _cross(u, v):
    return u[0] * v[1] - u[1] * v[0]


def _dot(u, v):
    return u[0] * v[0] + u[1] * v[1]


def _circle_segment(rho, p0, p1):
    """Points where the circle |X| = rho meets the segment p0-p1.

    Returns two ``(valid, X)`` pairs (eq. (*) of the module docstring).
    """
    e = (p1[0] - p0[0], p1[1] - p0[1])
    length = ca.sqrt(_dot(e, e))
    t = (e[0] / length, e[1] / length)
    s0 = _dot(p0, t)
    s1 = _dot(p1, t)
    foot = (p0[0] - s0 * t[0], p0[1] - s0 * t[1])
    q = rho * rho - _dot(foot, foot)
    # floored just above 0 (1e-9 m in s): the derivative of the root stays
    # finite where the circle misses the line, which the design NLP needs
    root = ca.sqrt(ca.fmax(q, 1e-18))
    out = []
    for s in (-root, root):
        valid = ca.logic_and(q >= 0, ca.logic_and(s >= s0, s <= s1))
        out.append((valid, (foot[0] + s * t[0], foot[1] + s * t[1])))
    return out


def _rectangles(r, h, theta3, D, d, lf, la, core_fwd, core_aft):
    """Corners (counter-clockwise) of the core (in its own frame, i.e. at
    ψ = 0) and of the strap-on in the radial plane."""
    Lf = ca.fmin(core_fwd, CORE_LENGTH_CAP)
    La = ca.fmin(core_aft, CORE_LENGTH_CAP)
    core = [(D / 2, -La), (D / 2, Lf), (-D / 2, Lf), (-D / 2, -La)]
    a = (ca.sin(theta3), ca.cos(theta3))
    n = (ca.cos(theta3), -ca.sin(theta3))

    def pt(s, w):
        return (r + s * a[0] + w * n[0], h + s * a[1] + w * n[1])

    # aft-inner, nose-inner, nose-outer, aft-outer: inner face first
    strapon = [pt(-la, -d / 2), pt(lf, -d / 2), pt(lf, d / 2), pt(-la, d / 2)]
    return core, strapon, a, n


def _separation(core, strapon, a, n):
    """Separating-axis gap [m] of two rectangles: > 0 disjoint, <= 0
    touching or overlapping (the largest gap over the four edge normals)."""
    gaps = []
    for axis in ((1.0, 0.0), (0.0, 1.0), a, n):
        pc = [_dot(v, axis) for v in core]
        ps = [_dot(v, axis) for v in strapon]
        cmin, cmax = ca.mmin(ca.vertcat(*pc)), ca.mmax(ca.vertcat(*pc))
        smin, smax = ca.mmin(ca.vertcat(*ps)), ca.mmax(ca.vertcat(*ps))
        gaps.append(ca.fmax(smin - cmax, cmin - smax))
    return ca.mmax(ca.vertcat(*gaps))


def _events(core, strapon):
    """Every vertex-on-edge event: ``(valid, ψ, kind, contact point)``,
    ψ the core rotation [rad] in (-π, π] (> 0 aft end toward the strap-on)
    and the contact point in the radial plane (fixed in space)."""
    out = []
    edges = lambda poly: [(poly[i], poly[(i + 1) % 4]) for i in range(4)]  # noqa: E731
    for V in core:  # 1. core corner onto strap-on edge, at X (in space)
        rho = ca.sqrt(_dot(V, V))
        for p0, p1 in edges(strapon):
            for valid, X in _circle_segment(rho, p0, p1):
                out.append((valid, ca.atan2(_cross(V, X), _dot(V, X)), KIND_CORE_CORNER, X))
    for W in strapon:  # 2. core edge point X (core frame) onto strap-on corner W
        rho = ca.sqrt(_dot(W, W))
        for p0, p1 in edges(core):
            for valid, X in _circle_segment(rho, p0, p1):
                out.append((valid, ca.atan2(_cross(X, W), _dot(X, W)), KIND_STRAPON_CORNER, W))
    return out


def planar_excursion(r, h, theta3, D, d, lf, la, core_fwd, core_aft) -> dict:
    """Permissible excursion of the core for one strap-on in its radial plane.

    Parameters
    ----------
    r, h, theta3 : SX or float
        The strap-on's centre of mass: distance from the core's axis [m],
        height above the core's centre of mass [m]; its tilt [rad],
        positive nose outward (as :func:`zone.radial_plane`).
    D, d : SX or float
        Core and strap-on diameters [m].
    lf, la : SX or float
        Strap-on forward and aft lengths from its centre of mass [m].
    core_fwd, core_aft : SX or float
        Core forward and aft lengths from its centre of mass [m] (may be
        inf).

    Returns
    -------
    dict of SX
        ``zeta`` [rad] = min(``zeta_aft``, ``zeta_forward``): excursions
        with the aft / forward end of the core swinging toward the strap-on
        (:data:`UNLIMITED` where unlimited, 0 where the bodies already
        touch or overlap); ``direction`` +1 (aft), -1 (forward), 0 (none)
        of the binding one; ``kind`` of its event (``KIND_*``);
        ``contact_r``, ``contact_h`` [m] the contact point Q1 in the radial
        plane (0 where there is none).
    """
    core, strapon, a, n = _rectangles(r, h, theta3, D, d, lf, la, core_fwd, core_aft)
    best = {+1: [UNLIMITED, KIND_NONE, 0, 0], -1: [UNLIMITED, KIND_NONE, 0, 0]}
    for valid, psi, kind, X in _events(core, strapon):
        for sign in (+1, -1):
            angle = sign * psi
            cur = best[sign]
            take = ca.logic_and(ca.logic_and(valid, angle > 0), angle < cur[0])
            best[sign] = [ca.if_else(take, angle, cur[0]), ca.if_else(take, kind, cur[1]),
                          ca.if_else(take, X[0], cur[2]), ca.if_else(take, X[1], cur[3])]
    apart = _separation(core, strapon, a, n) > 0
    z_aft = ca.if_else(apart, best[+1][0], 0)
    z_fwd = ca.if_else(apart, best[-1][0], 0)
    aft_binds = z_aft <= z_fwd
    some = ca.logic_and(apart, ca.fmin(z_aft, z_fwd) < UNLIMITED)
    pick = lambda i: ca.if_else(some, ca.if_else(aft_binds, best[+1][i], best[-1][i]), 0)  # noqa: E731
    return {
        "zeta": ca.fmin(z_aft, z_fwd),
        "zeta_aft": z_aft,
        "zeta_forward": z_fwd,
        "direction": ca.if_else(some, ca.if_else(aft_binds, 1, -1), 0),
        "kind": pick(1),
        "contact_r": pick(2),
        "contact_h": pick(3),
    }


@functools.lru_cache(maxsize=1)
def planar_function() -> ca.Function:
    """:func:`planar_excursion` as a function of numbers:
    ``(r, h, theta3, D, d, lf, la, core_fwd, core_aft) -> OUTPUTS[:7]``."""
    names = ["r", "h", "theta3", "D", "d", "lf", "la", "core_fwd", "core_aft"]
    args = [ca.SX.sym(k) for k in names]
    res = planar_excursion(*args)
    return ca.Function("excursion_planar", args, [res[k] for k in OUTPUTS[:7]], names, OUTPUTS[:7])


def paper_excursion(r, h, theta3, D, d, lf, la, l0, end: str = "aft") -> float:
    """The paper's Eqs. 20-23, literally (numbers; for comparison).

    The core corner at distance l0 along the axis (``end`` "aft": the
    lower solution h*, l0 the core's aft length; "forward": the mirror
    image) meets the strap-on's inner face at Q1 = (r*, h*):

        h*² sec²θ3 + 2 h* tanθ3 c + c² - (D²/4 + l0²) = 0,   (20)
        c = r - (d/2) secθ3 - h tanθ3,   r* = h* tanθ3 + c,   (21)
        ζ0 = arctan(D/(2 l0)),   ζ = arctan(r*/|h*|) - ζ0     (22, 23)

    with h* the lower root. Returns inf where Eq. 20 has no real root or
    Q1 lies beyond the strap-on's end (O^j Q1 > sqrt(d²/4 + l²), l the
    strap-on length on Q1's side of its centre of mass).
    """
    if end == "forward":  # mirror h -> -h: the forward end becomes the aft one
        h, theta3, lf, la = -h, -theta3, la, lf
    sec, tan = 1 / math.cos(theta3), math.tan(theta3)
    c = r - d / 2 * sec - h * tan
    rho2 = D * D / 4 + l0 * l0
    disc = rho2 * sec * sec - c * c  # discriminant of Eq. 20 / 4
    if disc < 0:
        return math.inf
    hs = (-c * tan - math.sqrt(disc)) / (sec * sec)
    rs = hs * tan + c
    s = (hs - h) / math.cos(theta3)  # position of Q1 along the strap-on's axis
    l = lf if s > 0 else la
    if math.hypot(s, d / 2) > math.hypot(l, d / 2):
        return math.inf
    return math.atan2(rs, abs(hs)) - math.atan(D / (2 * l0))


# --------------------------------------------------------------------------
# the model


def _parameters(model):
    return (model.par("core.diameter"), model.par("strapons.diameter"),
            model.par("strapons.forward_length"), model.par("strapons.aft_length"),
            model.par("core.forward_length"), model.par("core.aft_length"))


def _all(model, bodies) -> list[dict]:
    D, d, lf, la, cf, ca_ = _parameters(model)
    out = []
    for j in range(1, model.n + 1):
        r, h, theta3 = radial_plane(bodies[0], bodies[j])
        res = planar_excursion(r, h, theta3, D, d, lf, la, cf, ca_)
        res.update(r=r, h=h, theta3=theta3)
        out.append(res)
    return out


def permissible_excursion(model, bodies) -> list:
    """Permissible core attitude excursion ζ [rad] for every strap-on 1..N
    (symbolic; :data:`UNLIMITED` where unlimited, 0 where the bodies
    already touch). See the module docstring for the geometry."""
    return [res["zeta"] for res in _all(model, bodies)]


def build(model) -> ca.Function:
    """``excursion(x, t, p, mode) -> (zeta[N], zeta_aft[N], zeta_forward[N],
    direction[N], kind[N], contact_r[N], contact_h[N], r[N], h[N],
    theta3[N])`` (rad, m; :data:`UNLIMITED` for unlimited)."""
    x, t, mode = model.x, model.t, model.mode
    bodies = model.bodies(model.effective_state(x, t, mode), t, mode)
    res = _all(model, bodies)
    outs = [ca.vertcat(*[r[k] for r in res]) for k in OUTPUTS]
    return ca.Function("excursion", [x, t, model.p, mode], outs, ["x", "t", "p", "mode"], OUTPUTS)


def to_numeric(z):
    """Angles [rad] with the :data:`UNLIMITED` sentinel replaced by inf."""
    z = np.asarray(z, dtype=float)
    return np.where(z >= UNLIMITED / 2, np.inf, z)


# --------------------------------------------------------------------------
# over a trajectory


def _function(traj) -> str:
    """The name of the excursion function, built once per compiled model
    (cached in ``traj.compiled.functions``)."""
    functions = traj.compiled.functions
    if NAME not in functions:
        functions[NAME] = build(traj.model)
    return NAME


def _values(traj, times) -> dict:
    """All outputs at ``times``, each (K, N) (sentinels not converted)."""
    outs = traj.evaluate(_function(traj), np.atleast_1d(np.asarray(times, dtype=float)))
    return dict(zip(OUTPUTS, outs))


def excursion_history(traj) -> dict:
    """Permissible core attitude excursion over a trajectory.

    Parameters
    ----------
    traj : designer.simulation.trajectory.Trajectory

    Returns
    -------
    dict
        ``times`` (K,) [s]: the trajectory's nodes; ``zeta``,
        ``zeta_aft``, ``zeta_forward`` (K, N) [rad], inf where unlimited;
        ``direction``, ``kind``, ``contact_r``, ``contact_h`` [m], ``r``,
        ``h`` [m], ``theta3`` [rad] (K, N) as :func:`planar_excursion`;
        ``strapons``: number -> {``separating``, ``min`` [rad] (inf if
        unlimited throughout), ``min_time`` [s] (None if unlimited), ``at_min``:
        every output at that time}, the minimum located between the nodes
        (to :data:`TIME_TOL`; where ζ reaches 0, the first time it does);
        ``min``, ``min_time``, ``min_strapon``: the minimum over the
        separating strap-ons (inf / None / None if none is limited);
        ``geometry``: the diameters and lengths [m] (for plots);
        ``problem``: the problem's name.
    """
    model = traj.model
    t = traj.nodes()
    raw = _values(traj, t)
    hist = {"times": t}
    for k, v in raw.items():
        hist[k] = to_numeric(v) if k.startswith("zeta") else v
    strapons = {}
    memo: dict = {}  # time -> zeta (N,): a symmetric ring's strap-ons are refined at the same times

    def zeta(s: float) -> np.ndarray:
        if s not in memo:
            memo[s] = _values(traj, [s])["zeta"][0]
        return memo[s]

    for j in range(1, model.n + 1):
        def fun(s, j=j):
            return float(zeta(float(s))[j - 1])

        tmin, zmin = _minimum(t, raw["zeta"][:, j - 1], fun)
        entry = {"separating": j in model.separating, "min": math.inf, "min_time": None, "at_min": None}
        if zmin < UNLIMITED / 2:
            at = _values(traj, [tmin])
            entry.update(min=zmin, min_time=tmin,
                         at_min={k: float(to_numeric(v[0, j - 1]) if k.startswith("zeta") else v[0, j - 1])
                                 for k, v in at.items()})
        strapons[j] = entry
    hist["strapons"] = strapons
    sep = [j for j in model.separating if strapons[j]["min_time"] is not None]
    best = min(sep, key=lambda j: strapons[j]["min"], default=None)
    hist["min"] = strapons[best]["min"] if best else math.inf
    hist["min_time"] = strapons[best]["min_time"] if best else None
    hist["min_strapon"] = best
    v = lambda path: model.value(traj.p, path)  # noqa: E731
    hist["geometry"] = {
        "core_diameter": v("core.diameter"),
        "core_forward_length": v("core.forward_length"),
        "core_aft_length": v("core.aft_length"),
        "strapon_diameter": v("strapons.diameter"),
        "strapon_forward_length": v("strapons.forward_length"),
        "strapon_aft_length": v("strapons.aft_length"),
    }
    hist["problem"] = model.problem.name
    return hist


def _minimum(t, series, fun) -> tuple[float, float]:
    """Minimum of a ζ history (sentinel values, finite): the best sampled
    local minima refined between their neighbouring nodes; where ζ reaches
    0 (contact), the first time it does, located by bisection."""
    zero = np.nonzero(series <= 0)[0]
    if len(zero):
        i = zero[0]
        if i == 0:
            return float(t[0]), 0.0
        lo, hi = float(t[i - 1]), float(t[i])
        while hi - lo > TIME_TOL:
            mid = 0.5 * (lo + hi)
            lo, hi = (lo, mid) if fun(mid) <= 0 else (mid, hi)
        return hi, 0.0
    n = len(series)
    minima = [i for i in range(n) if (i == 0 or series[i] < series[i - 1])
              and (i == n - 1 or series[i] <= series[i + 1])]
    best = (float(t[0]), float(series[0]))
    for i in sorted(minima, key=lambda i: series[i])[:3]:
        cand = (float(t[i]), float(series[i]))
        lo, hi = t[max(i - 1, 0)], t[min(i + 1, n - 1)]
        if hi - lo > TIME_TOL and series[i] < UNLIMITED / 2:
            res = minimize_scalar(fun, bounds=(lo, hi), method="bounded",
                                  options={"xatol": TIME_TOL})
            if res.fun < cand[1]:
                cand = (float(res.x), float(res.fun))
        if cand[1] < best[1]:
            best = cand
    return best


def _deg(z):
    return None if z is None or not math.isfinite(z) else math.degrees(z)


_END = {1: "aft", -1: "forward"}
_KIND = {KIND_CORE_CORNER: "core_corner", KIND_STRAPON_CORNER: "strapon_corner"}


def summary_entries(hist: dict) -> dict:
    """What :func:`excursion_history` adds to ``summary.json``.

    JSON-safe: an unlimited excursion is ``null`` (degrees and time) with
    ``permissible_excursion_limit`` = ``"unlimited"``; no inf or nan.

    Returns
    -------
    dict
        ``{"core": {...}, "strapons": {number: {...}}}``. ``core``:
        ``permissible_excursion_min_deg`` (minimum over the separating
        strap-ons and the window, deg, or null), ``..._min_time`` [s] or
        null, ``..._strapon`` (its number, or null). Per strap-on:
        ``permissible_excursion_min_deg``, ``permissible_excursion_min_time``
        and ``permissible_excursion_limit``: which end of the core swings
        toward the strap-on at the minimum (``"aft"``, ``"forward"``),
        ``"contact"`` (ζ = 0: the bodies touch) or ``"unlimited"``; and
        ``permissible_excursion_event``: ``"core_corner"`` (a core corner
        meets the strap-on, the paper's Eqs. 20-23), ``"strapon_corner"``
        (a strap-on corner meets the core's side or end) or null.
    """
    strapons = {}
    for j, e in hist["strapons"].items():
        at = e["at_min"]
        if e["min_time"] is None:
            limit, event = "unlimited", None
        elif e["min"] <= 0:
            limit, event = "contact", None
        else:
            limit, event = _END.get(int(at["direction"])), _KIND.get(int(at["kind"]))
        strapons[j] = {"permissible_excursion_min_deg": _deg(e["min"]),
                       "permissible_excursion_min_time": e["min_time"],
                       "permissible_excursion_limit": limit,
                       "permissible_excursion_event": event}
    core = {"permissible_excursion_min_deg": _deg(hist["min"]),
            "permissible_excursion_min_time": hist["min_time"],
            "permissible_excursion_strapon": hist["min_strapon"]}
    return {"core": core, "strapons": strapons}
