"""Exact 3-D distance between the bodies (beyond the paper, docs/conventions.md §3).

Every strap-on is a solid cylinder of diameter d spanning -l_a .. +l_f
along its body X1 about its centre of mass; the core a solid cylinder of
diameter D spanning -aft_length .. +forward_length along its X1. A core
length given as ``"inf"`` is replaced by :data:`INFINITE_LENGTH` (1 km):
at the accuracy below this is the infinite core for any strap-on within a
few hundred metres of the core's centre of mass.

The clearance of strap-on j against a body is their *signed* distance [m]:
the least distance between the two solids when they are apart, minus the
penetration depth (the shortest translation that separates them) when they
overlap. Strap-on j's clearance is the least over the core and every other
strap-on, attached or separating; the auxiliary outputs ``body<b>`` hold
the clearance against each body b = 0..N (:data:`FAR` against itself), so
:func:`location` names the body that is hit.

Numbers come from coal (GJK for apart bodies, EPA for overlapping ones;
``coal.Cylinder`` lies along its local z axis, mapped here to body X1; a
long cylinder such as the core is cut to its :func:`local_piece`). What
coal 3.0.3 gives on cylinders, with the tolerances set here (GJK 1e-9,
EPA 1e-9), measured against closed forms and the support bound below:

* apart, gap >= 1 mm: exact to ~1e-8 m (mostly ~1e-9 m);
* near contact coal's GJK stops early: errors of 6e-8 m at a 0.1 mm gap,
  6e-7 m at 10 um and ~2.4e-6 m from 1 um down to touching (a touching
  pair, or one overlapping by 1 um, can come back as 2e-6 m apart);
  tighter GJK tolerances (1e-10, 1e-11) make it worse, not better;
* overlapping: the EPA value *is* the penetration depth (the shortest
  translation that separates the solids), to ~1e-8 m; but a few percent
  of deep random overlaps come back wrong at this tolerance (metres too
  deep, or -DBL_MAX); at EPA's default 1e-6 none did, to ~7e-6 m;
* on a 1 km cylinder instead of the piece: EPA to only ~5e-7 m (5e-4 m
  at 1e-6) and normals too poor to check.

So no coal answer is taken unchecked. For convex bodies and any unit
normal n (pointing from a to b),

    -(h_a(n) + h_b(-n)) <= signed distance,     h the support function,

with equality at the best n; for a cylinder h(n) = c.n + H|u.n| +
r sqrt(1 - (u.n)^2) exactly. An apart answer is accepted when this bound
at coal's normal (or its snap onto a side or face, :func:`best_bound`)
meets it within :data:`CERTIFY` = 1e-8 m: coal's distance is between two
points of the bodies, so the two bracket the truth. An overlap answer is
accepted when, in addition, EPA at 1e-6 agrees within 1e-4 m (catching
the wrong-but-self-consistent EPA answers). Otherwise the bound is
maximised over n from coal's and a few geometric normals (Nelder-Mead on
the sphere, ~20 ms): a lower bound always, and the exact value once the
maximum is found (where the bound is positive its super-level sets are
convex cones, so for apart bodies there is one maximum, reached from any
start where the bound is positive; for overlaps the starts are coal's two
EPA normals and the geometric ones). In ``tests/test_distance.py`` every
answer, certified or maximised, is within 2e-8 m of the closed forms
(gaps and depths from 0.3 m down to touching) and 1e-7 m of an
independent numerical maximisation on random poses; near contact the
maximisation is what gives it. Cost: ~30 us per pair, ~20 ms for the
(rare, near-contact) maximised ones.

The module also gives a *smooth* version for the optimiser
(:func:`smooth_clearances`, :func:`build_smooth`, and :func:`smooth` for
``designer.criteria.build_smooth``): capsules about the axis segments,
never above the exact distance; see :func:`smooth_pair_clearance` for
where and by how much it is below.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.optimize import minimize

from designer.criteria.smooth import SHARPNESS, smooth_clamp, smooth_min

NAME = "distance"
INFINITE_LENGTH = 1e3  # m, stands for an "inf" core length (each side)
FAR = 1e6  # m, a strap-on's clearance against itself (never the least)

GJK_TOLERANCE = 1e-9
EPA_TOLERANCE = 1e-9
EPA_CHECK_TOLERANCE = 1e-6  # second EPA run, robust, to cross-check the first
EPA_AGREE = 1e-4  # m, how far the two EPA runs may differ to be trusted
CERTIFY = 1e-8  # m, coal's value and the support bound must meet this close

# body X1 -> local z of coal.Cylinder: columns are the images of local x, y, z
_LOCAL_TO_BODY = np.array([[0.0, 0.0, 1.0],
                           [1.0, 0.0, 0.0],
                           [0.0, 1.0, 0.0]])

# --------------------------------------------------------------------------
# Exact geometry (numeric)


@dataclass(frozen=True)
class Cylinder:
    """A solid cylinder.

    Attributes
    ----------
    centre : ndarray (3,)
        Midpoint of the axis [m].
    rotation : ndarray (3, 3)
        Local-to-world rotation whose third column is the (unit) axis.
    half_length : float
        Half the length along the axis [m].
    radius : float
        [m].
    """

    centre: np.ndarray
    rotation: np.ndarray
    half_length: float
    radius: float

    @property
    def axis(self) -> np.ndarray:
        return self.rotation[:, 2]

def _finite(length: float) -> float:
    return INFINITE_LENGTH if math.isinf(length) else float(length)

def body_cylinder(x, R, diameter, forward, aft) -> Cylinder:
    """The cylinder of a body: centre of mass ``x`` [m], ``R`` body-to-world,
    spanning ``-aft .. +forward`` along body X1 (``inf`` -> 1 km)."""
    forward, aft = _finite(forward), _finite(aft)
    R = np.asarray(R, dtype=float)
    axis = R[:, 0]
    centre = np.asarray(x, dtype=float) + axis * (forward - aft) / 2
    return Cylinder(centre, R @ _LOCAL_TO_BODY, (forward + aft) / 2, diameter / 2)

def cylinder(centre, axis, length, diameter) -> Cylinder:
    """A cylinder from its centre, axis direction, length and diameter [m]."""
    a = np.asarray(axis, dtype=float)
    a = a / np.linalg.norm(a)
    t = np.array([1.0, 0.0, 0.0]) if abs(a[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    e1 = np.cross(t, a)
    e1 /= np.linalg.norm(e1)
    return Cylinder(np.asarray(centre, dtype=float), np.column_stack([e1, np.cross(a, e1), a]),
                    length / 2, diameter / 2)

def support(c: Cylinder, n) -> float:
    """Support function h(n) = max over the cylinder of n.p (n unit)."""
    un = float(np.dot(c.axis, n))
    return float(np.dot(c.centre, n)) + c.half_length * abs(un) + \
        c.radius * math.sqrt(max(1.0 - un * un, 0.0))

def _bound_function(a: Cylinder, b: Cylinder):
    """The support bound as a fast scalar function of a (not necessarily
    unit) normal: -(h_a(n) + h_b(-n)) / |n|."""
    wx, wy, wz = (float(v) for v in b.centre - a.centre)
    ax, ay, az = (float(v) for v in a.axis)
    bx, by, bz = (float(v) for v in b.axis)
    Ha, ra, Hb, rb = a.half_length, a.radius, b.half_length, b.radius
    sqrt = math.sqrt

    def g(nx, ny, nz):
        inv = 1.0 / sqrt(nx * nx + ny * ny + nz * nz)
        nx, ny, nz = nx * inv, ny * inv, nz * inv
        an = ax * nx + ay * ny + az * nz
        bn = bx * nx + by * ny + bz * nz
        return (wx * nx + wy * ny + wz * nz
                - Ha * abs(an) - ra * sqrt(max(1.0 - an * an, 0.0))
                - Hb * abs(bn) - rb * sqrt(max(1.0 - bn * bn, 0.0)))

    return g

SNAP = 1e-4  # |u.n| below this (or above 1 - this): try n snapped onto the feature


def _snapped(a: Cylinder, b: Cylinder, n) -> list:
    """``n`` and its snaps onto the kinks of the bound (n normal to an axis
    for a side, along an axis for an end face). The bound is V-shaped
    across a kink with slope up to the half-length, so coal's normal, right
    to ~1e-9, can make it 1e-6 low on a 1 km core; every direction gives a
    valid bound, so the best of these is taken."""
    n = np.asarray(n, dtype=float)
    out = [n]
    normal_to = []
    for u in (a.axis, b.axis):
        un = float(np.dot(u, n))
        if abs(un) < SNAP:
            m = n - un * u
            out.append(m / np.linalg.norm(m))
            normal_to.append(u)
        elif abs(un) > 1 - SNAP:
            out.append(math.copysign(1.0, un) * u)
    if len(normal_to) == 2:
        u, w = normal_to
        w = w - np.dot(w, u) * u
        if np.linalg.norm(w) > 1e-9:
            w /= np.linalg.norm(w)
            m = n - np.dot(n, u) * u - np.dot(n, w) * w
            if np.linalg.norm(m) > 1e-9:
                out.append(m / np.linalg.norm(m))
    return out

def best_bound(a: Cylinder, b: Cylinder, n) -> float:
    """The support bound at ``n`` and its snaps (:func:`_snapped`)."""
    g = _bound_function(a, b)
    return max(g(*m) for m in _snapped(a, b, n))

def _geometric_normals(a: Cylinder, b: Cylinder) -> list:
    """Likely contact normals (from a to b) for the maximisation: centre to
    centre, the common normal of the axes, each axis, and from each end
    centre of one body square off the other's axis."""
    out = [b.centre - a.centre, np.cross(a.axis, b.axis), a.axis, -a.axis, b.axis, -b.axis]
    for c, other, sign in ((a, b, 1.0), (b, a, -1.0)):
        for end in (c.centre + c.half_length * c.axis, c.centre - c.half_length * c.axis):
            v = other.centre - end
            out.append(sign * (v - np.dot(v, other.axis) * other.axis))
    return out

def _maximise_bound(a: Cylinder, b: Cylinder, starts) -> float:
    """The support bound maximised over unit normals: Nelder-Mead in the
    tangent plane of the best two starts, restarted at shrinking scales."""

    g = _bound_function(a, b)
    cands = []
    for n0 in starts:
        n0 = np.asarray(n0, dtype=float)
        if np.all(np.isfinite(n0)) and np.linalg.norm(n0) > 1e-12:
            cands += [(g(*m), m) for m in _snapped(a, b, n0 / np.linalg.norm(n0))]
    cands.sort(key=lambda c: -c[0])
    best = -math.inf
    for val, n in cands[:2]:
        for scale in (3e-2, 1e-3, 3e-5, 1e-6):
            t = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
            e1 = np.cross(n, t)
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(n, e1)
            (nx, ny, nz), (px, py, pz), (qx, qy, qz) = n, e1, e2

            def f(u):
                return -g(nx + u[0] * px + u[1] * qx, ny + u[0] * py + u[1] * qy,
                          nz + u[0] * pz + u[1] * qz)

            res = minimize(f, np.zeros(2), method="Nelder-Mead",
                           options={"initial_simplex": np.array([[0, 0], [scale, 0], [0, scale]]),
                                    "xatol": 1e-13, "fatol": 1e-15, "maxiter": 2000})
            if -res.fun > val:
                val = -res.fun
                n = n + res.x[0] * e1 + res.x[1] * e2
                n /= np.linalg.norm(n)
        best = max(best, val)
    return best

def local_piece(long: Cylinder, short: Cylinder) -> Cylinder:
    """The part of ``long`` that matters for its signed distance from ``short``.

    With e = 2 sqrt(H^2 + r^2) the diameter of ``short`` (its extent along
    any direction) and s = e + r_long + r_short, a piece of ``long`` of
    length e + 2 s covering ``short``'s axial range with s to spare on each
    side, kept inside ``long`` (a real end face stays where it is). The
    nearest points of apart bodies lie in that range, so their distance is
    the same; overlapping ones are separated at least as cheaply sideways
    (by at most r_long + e <= s) as through an artificial end, and the
    support bound of the whole cylinder checks it anyway. Returns ``long``
    itself when it is no longer than that. The length depends on the
    dimensions only, so one coal shape serves every pose.

    Coal is much more accurate on the piece than on a 1 km core: EPA to
    ~1e-8 m instead of ~5e-7 m (tolerance 1e-9) or 5e-4 m (1e-6), and its
    normals good enough for the bound's check.
    """
    u = long.axis
    e = 2 * math.hypot(short.half_length, short.radius)
    spare = e + long.radius + short.radius
    half = e / 2 + spare
    if half >= long.half_length:
        return long
    mid = float(np.dot(short.centre - long.centre, u))
    limit = long.half_length - half
    mid = min(max(mid, -limit), limit)
    return Cylinder(long.centre + mid * u, long.rotation, half, long.radius)

class DistanceSolver:
    """Signed distance of two cylinders by coal, checked (module docstring).

    Coal runs on the two cylinders, a long one replaced by its
    :func:`local_piece`; the support bound is that of the whole cylinders.
    Coal shapes (one per radius and length), distance functors, requests,
    the result and the transforms are made once and reused.

    Attributes
    ----------
    fallbacks : int
        How many answers needed the support-bound maximisation.
    """

    def __init__(self):
        import coal

        self._shapes = {}
        self._functors = {}
        self.request = self._request(EPA_TOLERANCE)
        self.check_request = self._request(EPA_CHECK_TOLERANCE)
        self._result = coal.DistanceResult()
        self._tf = (coal.Transform3s(), coal.Transform3s())
        self.fallbacks = 0

    @staticmethod
    def _request(epa_tolerance):
        import coal

        req = coal.DistanceRequest()
        req.enable_signed_distance = True
        req.gjk_tolerance = GJK_TOLERANCE
        req.gjk_max_iterations = 1000
        req.epa_tolerance = epa_tolerance
        req.epa_max_iterations = 1000
        return req

    def _shape(self, c: Cylinder):
        import coal

        key = (c.radius, c.half_length)
        if key not in self._shapes:
            self._shapes[key] = coal.Cylinder(c.radius, 2 * c.half_length)
        return self._shapes[key]

    def coal_distance(self, a: Cylinder, b: Cylinder, request=None):
        """coal's answer alone for exactly these cylinders: (signed distance
        [m], unit normal from a to b)."""
        import coal

        sa, sb = self._shape(a), self._shape(b)
        key = (id(sa), id(sb))
        if key not in self._functors:
            self._functors[key] = coal.ComputeDistance(sa, sb)
        ta, tb = self._tf
        ta.setRotation(a.rotation)
        ta.setTranslation(a.centre)
        tb.setRotation(b.rotation)
        tb.setTranslation(b.centre)
        res = self._result
        res.clear()
        d = self._functors[key](ta, tb, request or self.request, res)
        return float(d), np.array(res.normal, dtype=float)

    def __call__(self, a: Cylinder, b: Cylinder) -> float:
        """Signed distance [m] of two solid cylinders."""
        pa, pb = local_piece(a, b), local_piece(b, a)
        d, n = self.coal_distance(pa, pb)
        good = math.isfinite(d) and abs(d) < 1e300 and bool(np.all(np.isfinite(n))) \
            and abs(np.linalg.norm(n) - 1) < 1e-6
        if good and abs(d - best_bound(a, b, n)) <= CERTIFY:
            if d > 0:
                return d  # GJK: witness distance and bound bracket the truth
            d2, n2 = self.coal_distance(pa, pb, self.check_request)
            if abs(d2 - d) <= EPA_AGREE:
                return d
            starts = [n, n2]
        elif good and d > 0:
            starts = [n]
        else:
            starts = ([n] if good else []) + [self.coal_distance(pa, pb, self.check_request)[1]]
        self.fallbacks += 1
        return _maximise_bound(a, b, starts + _geometric_normals(a, b))

_SOLVER = None


def signed_distance(a: Cylinder, b: Cylinder) -> float:
    """Signed distance [m] of two solid cylinders: the gap when apart,
    minus the penetration depth when they overlap."""
    global _SOLVER
    if _SOLVER is None:
        _SOLVER = DistanceSolver()
    return _SOLVER(a, b)

# --------------------------------------------------------------------------
# The criterion over a trajectory


def _dimensions(model, p):
    v = lambda path: model.value(p, path)  # noqa: E731
    return (v("core.diameter"), v("core.forward_length"), v("core.aft_length"),
            v("strapons.diameter"), v("strapons.forward_length"), v("strapons.aft_length"))

def pose_cylinders(poses: np.ndarray, dims) -> list[list[Cylinder]]:
    """Cylinders of every body at every time from ``poses`` (K, N+1, 12):
    centre of mass and R_CB flattened column by column."""
    D, cf, ca_, d, lf, la = dims
    poses = np.asarray(poses, dtype=float)
    K, nb, _ = poses.shape
    x = poses[:, :, 0:3]
    R = poses[:, :, 3:12].reshape(K, nb, 3, 3).transpose(0, 1, 3, 2)  # column-major
    axis = R[:, :, :, 0]
    lengths = [(_finite(cf), _finite(ca_))] + [(lf, la)] * (nb - 1)
    fwd = np.array([f for f, _ in lengths])
    aft = np.array([a for _, a in lengths])
    centre = x + axis * ((fwd - aft) / 2)[None, :, None]
    rot = R @ _LOCAL_TO_BODY  # (K, nb, 3, 3)
    half = (fwd + aft) / 2
    radius = np.array([D / 2] + [d / 2] * (nb - 1))
    return [[Cylinder(centre[k, b], rot[k, b], float(half[b]), float(radius[b]))
             for b in range(nb)] for k in range(K)]

_MEMO: dict = {}  # id(trajectory) -> (weak reference, {time: [cylinders, (N+1, N) clearances]})
_MEMO_SIZE = 20000  # times kept per trajectory


def _memo(traj) -> dict:
    """Per-trajectory store of evaluated times: the history refines every
    strap-on and every body at the same trial times, ~6 times over."""
    key = id(traj)
    entry = _MEMO.get(key)
    if entry is None or entry[0]() is not traj:
        entry = (weakref.ref(traj, lambda _ref, key=key: _MEMO.pop(key, None)), {})
        _MEMO[key] = entry
    if len(entry[1]) > _MEMO_SIZE:
        entry[1].clear()
    return entry[1]


def _entries(traj, times: np.ndarray) -> list:
    """The memo's entry of every time: ``[cylinders, block]``, block
    (N+1, N) NaN where a pair is not computed yet (:data:`FAR` for a
    strap-on against itself); the poses of new times in one call."""
    memo = _memo(traj)
    n = traj.model.n
    todo = [k for k in range(len(times)) if float(times[k]) not in memo]
    if todo:
        poses = traj.evaluate("poses", times[todo])[0]
        cyls = pose_cylinders(poses, _dimensions(traj.model, traj.p))
        for c, k in zip(cyls, todo):
            block = np.full((n + 1, n), np.nan)
            block[np.arange(1, n + 1), np.arange(n)] = FAR
            memo[float(times[k])] = [c, block]
    return [memo[float(t)] for t in times]


def _fill(entry, j: int, b: int) -> float:
    """Strap-on j's signed distance from body b at an entry's time,
    computed once (a pair of strap-ons j < i as ``signed_distance(c[j],
    c[i])``, against the core as ``signed_distance(c[j], c[0])``)."""
    c, block = entry
    d = block[b, j - 1]
    if d != d:  # NaN: not computed yet
        if b == 0:
            d = signed_distance(c[j], c[0])
        else:
            lo, hi = min(j, b), max(j, b)
            d = signed_distance(c[lo], c[hi])
            block[j, b - 1] = d
        block[b, j - 1] = d
    return float(d)


def values(traj, times) -> tuple[np.ndarray, dict]:
    """Clearances (K, N) [m] at ``times`` and ``body<b>`` (K, N): each
    strap-on's signed distance from body b (:data:`FAR` for itself).

    Poses come from the trajectory's compiled ``poses`` function, for all
    the times at once; the pairs then go to coal one by one (each pair
    once: strap-on j against k is k against j)."""
    times = np.atleast_1d(np.asarray(times, dtype=float))
    n = traj.model.n
    entries = _entries(traj, times)
    per_body = np.empty((n + 1, len(times), n))
    for k, entry in enumerate(entries):
        for j in range(1, n + 1):
            for b in range(n + 1):
                if b != j:
                    _fill(entry, j, b)
        per_body[:, k, :] = entry[1]
    return per_body.min(axis=0), {f"body{b}": per_body[b] for b in range(n + 1)}


def value_at(traj, t: float, j: int, key: str | None = None) -> float:
    """Strap-on j's clearance at one time [m] (``key`` None), or its
    distance from one body (``key`` = ``body<b>``), computing only the
    pairs it needs (the refinement searches of the history)."""
    entry = _entries(traj, np.array([float(t)]))[0]
    if key is not None:
        b = int(key[4:])
        return FAR if b == j else _fill(entry, j, b)
    return min(_fill(entry, j, b) for b in range(traj.model.n + 1) if b != j)

def body_name(b: int) -> str:
    return "core" if b == 0 else f"strap-on {b}"

def location(aux: dict, j: int, model=None) -> str:
    """The body strap-on j is closest to (hits): ``core`` or ``strap-on k``."""
    bodies = sorted(int(k[4:]) for k in aux if k.startswith("body"))
    b = min(bodies, key=lambda i: float(np.asarray(aux[f"body{i}"])[j - 1]))
    return body_name(b)

def parts(model) -> dict:
    """Bodies reported one by one: body name -> aux output."""
    return {body_name(b): f"body{b}" for b in range(model.n + 1)}

# --------------------------------------------------------------------------
# Smooth form (for the optimiser)

NORM_EPS = 1e-6  # m, regularisation of the norm at zero distance
PARALLEL_EPS = 1e-24  # regularisation of 1/sin^4 of the axes' angle
SMOOTH_ROWS = 5  # candidates in the smooth minimum
CLAMP_ERROR = math.log(2.0) / SHARPNESS  # m, of one smooth clamp
# how far below the capsule distance the smooth form may lie [m] (3.0 mm)
SMOOTHING_BOUND = 2 * CLAMP_ERROR + math.log(SMOOTH_ROWS) / SHARPNESS + NORM_EPS


def _norm(v):
    return ca.sqrt(ca.dot(v, v) + NORM_EPS**2) - NORM_EPS

def smooth_segment_distance(p, u, u_lo, u_hi, q, w, w_lo, w_hi, k: float = SHARPNESS):
    """Smooth lower bound of the distance [m] between the segments
    p + s u, s in [u_lo, u_hi] and q + t w, t in [w_lo, w_hi] (u, w unit;
    lengths in metres).

    The exact distance is the least of five candidates, each the distance
    between two points of the segments: each end point of either segment to
    (the clamped projection on) the other segment, and the closest points
    of the two lines with both parameters clamped (it is the answer when the
    common perpendicular meets both segments inside; otherwise the minimum
    lies on the edge of the parameter box, i.e. at an end point). Here every
    clamp is :func:`smooth_clamp` (error <= log(2)/k in metres, and a
    parameter error moves the distance by no more, the axes being unit
    vectors), the least candidate a log-sum-exp, and the norm regularised.
    With the end-point candidates lowered by one clamp error and the line
    candidate by two, the result is never above the exact distance and at
    most SMOOTHING_BOUND = 2 log(2)/k + log(5)/k + 1e-6 m = 3.0 mm below it
    (typically log(2)/k = 0.7 mm below, one candidate dominating).

    Parallel axes: the line candidate uses 1/sin^2 regularised
    (sin^2/(sin^4 + 1e-24)); it still is a distance between two points of
    the segments, so never below the exact one, and the end-point
    candidates are exact there.
    """
    r = p - q
    c = ca.dot(u, w)
    cr = ca.cross(u, w)
    s2 = ca.dot(cr, cr)  # sin^2 of the angle, without cancellation
    inv = s2 / (s2 * s2 + PARALLEL_EPS)
    s_line = (-ca.dot(u, r) + c * ca.dot(w, r)) * inv
    t_line = (ca.dot(w, r) - c * ca.dot(u, r)) * inv
    err = math.log(2.0) / k
    rows = []
    for s_end in (u_lo, u_hi):  # end points of the first segment
        pt = p + s_end * u
        t = smooth_clamp(ca.dot(w, pt - q), w_lo, w_hi, k)
        rows.append(_norm(pt - q - t * w) - err)
    for t_end in (w_lo, w_hi):  # end points of the second segment
        pt = q + t_end * w
        s = smooth_clamp(ca.dot(u, pt - p), u_lo, u_hi, k)
        rows.append(_norm(pt - p - s * u) - err)
    s = smooth_clamp(s_line, u_lo, u_hi, k)
    t = smooth_clamp(t_line, w_lo, w_hi, k)
    rows.append(_norm(r + s * u - t * w) - 2 * err)
    return smooth_min(rows, k)

def smooth_pair_clearance(a, a_fwd, a_aft, a_radius, b, b_fwd, b_aft, b_radius,
                          k: float = SHARPNESS):
    """Smooth, conservative clearance [m] of two bodies (``Body``, symbolic):
    the distance of their capsules (axis segments from -aft to +forward
    along body X1, swept by their radii).

    Capsules contain the cylinders, so this never exceeds the exact
    cylinder distance (apart bodies; with :func:`smooth_segment_distance`
    up to SMOOTHING_BOUND = 3.0 mm lower still). Where the capsule is
    conservative: the hemispherical caps stand proud of the flat end faces.

    * side against side (parallel, overlapping in length): exact;
    * an end's rim against the other body's side, the axes at angle θ
      (in a common plane): conservative by r_end (1 - cos θ), r_end the
      radius of the body whose end it is: (d/2)(1 - cos θ3) for a strap-on
      tip against the core, 1.9 mm at θ3 = 5°, 7.6 mm at 10°, for d = 1 m
      (out of the common plane about the same);
    * end face against end face or side (θ up to 90°): up to the sum of the
      two radii, d/2 + D/2, at most.

    Overlapping bodies: the capsule value is the distance of the axes less
    the radii, below the cylinders' signed distance while the axes do not
    cross (a capsule's penetration exceeds the cylinder's).
    """
    return smooth_segment_distance(a.x, a.R[:, 0], -a_aft, a_fwd,
                                   b.x, b.R[:, 0], -b_aft, b_fwd, k) - a_radius - b_radius

def _core_lengths(model):
    return (ca.fmin(model.par("core.forward_length"), INFINITE_LENGTH),
            ca.fmin(model.par("core.aft_length"), INFINITE_LENGTH))

def smooth_clearances(model, bodies) -> list:
    """Smooth clearance of every strap-on against the core, list of SX
    (strap-ons 1..N); see :func:`smooth_pair_clearance` (an ``inf`` core
    length is 1 km). Never above the exact ``distance`` against the core;
    below it by the capsule ends' (d/2)(1 - cos θ) beside the core's side
    plus at most 3.0 mm."""
    cf, caft = _core_lengths(model)
    D = model.par("core.diameter")
    d = model.par("strapons.diameter")
    lf, la = model.par("strapons.forward_length"), model.par("strapons.aft_length")
    return [smooth_pair_clearance(bodies[j], lf, la, d / 2, bodies[0], cf, caft, D / 2)
            for j in range(1, model.n + 1)]

def smooth(model, bodies) -> list[list]:
    """Smooth constraints per strap-on (for ``designer.criteria.build_smooth``):
    against the core, then against every other strap-on (same capsule form)."""
    d = model.par("strapons.diameter")
    lf, la = model.par("strapons.forward_length"), model.par("strapons.aft_length")
    core = smooth_clearances(model, bodies)
    out = []
    for j in range(1, model.n + 1):
        row = [core[j - 1]]
        for i in range(1, model.n + 1):
            if i != j:
                row.append(smooth_pair_clearance(bodies[j], lf, la, d / 2,
                                                 bodies[i], lf, la, d / 2))
        out.append(row)
    return out

def build_smooth(model) -> ca.Function:
    """``distance_smooth(x, t, p, mode) -> clearance[N]``: the smooth
    clearance of every strap-on against the core."""
    x, t, mode = model.x, model.t, model.mode
    bodies = model.bodies(model.effective_state(x, t, mode), t, mode)
    return ca.Function("distance_smooth", [x, t, model.p, mode],
                       [ca.vertcat(*smooth_clearances(model, bodies))],
                       ["x", "t", "p", "mode"], ["clearance"])
