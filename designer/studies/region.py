"""Plane regions of a specification envelope, as numbers: boundaries
refined beyond the grid, a convex inner approximation, and the largest
axis-aligned box and inscribed ellipse in it (cvxpy).

Everything here works on a grid ``a`` (n1,) x ``b`` (n2,) and a field
``F[i, j]`` whose superlevel set ``F >= 0`` is the region (the minimum
clearance minus the margin). Coordinates are normalised to the unit square
(``u = (a - a0) / (a[-1] - a0)``) for the convex programs, so that axes of
different units weigh alike; results are mapped back.

Inner approximation
-------------------
The refined boundary is a set of polylines whose vertices lie on the true
boundary (to the bisection tolerance) on the grid lines. A convex polygon
free of every boundary segment and containing a seed point of the region
lies inside the region (it is connected and never crosses the boundary).
It is grown by the IRIS iteration (Deits & Tedrake, 2014): alternately,
separating lines tangent to the current ellipse at the nearest boundary
segment (greedily, until every segment is excluded), then the largest
ellipse in the resulting polygon (cvxpy), until the ellipse stops growing.
Each line is then moved inward by an offset that bounds how far the true
boundary can bulge past a chord between two refined vertices (the
sagitta, estimated from the curvature of the refined polylines, times 2,
plus the bisection tolerance), so the polygon is inner with respect to
the true boundary, not only to its chords. Features smaller than the grid
spacing cannot be seen by any grid; the verification re-simulation and
the interior batch check guard against them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import distance_transform_edt

from designer.errors import SolverError

# --------------------------------------------------------------------------
# Boundaries


def contour_lines(a: np.ndarray, b: np.ndarray, F: np.ndarray) -> list[np.ndarray]:
    """Polylines (m, 2) of ``F = 0`` by marching squares, vertices on grid
    edges (linear interpolation of ``F`` along the edge)."""
    import contourpy

    gen = contourpy.contour_generator(x=a, y=b, z=np.asarray(F, dtype=float).T,
                                      line_type="Separate")
    return [np.asarray(line, dtype=float) for line in gen.lines(0.0) if len(line) >= 2]

@dataclass(frozen=True)
class Edge:
    """A grid edge crossed by the boundary: from node (i0, j0) to (i1, j1)."""

    i0: int
    j0: int
    i1: int
    j1: int

def vertex_edges(a, b, line: np.ndarray) -> list[Edge | None]:
    """The grid edge each contour vertex lies on (None for a grid node)."""
    da, db = a[1] - a[0], b[1] - b[0]
    out = []
    for x, y in line:
        fi, fj = (x - a[0]) / da, (y - b[0]) / db
        on_i = abs(fi - round(fi)) < 1e-7
        on_j = abs(fj - round(fj)) < 1e-7
        if on_i and on_j:
            out.append(None)
        elif on_i:
            i = int(round(fi))
            j = min(max(int(math.floor(fj)), 0), len(b) - 2)
            out.append(Edge(i, j, i, j + 1))
        else:
            j = int(round(fj))
            i = min(max(int(math.floor(fi)), 0), len(a) - 2)
            out.append(Edge(i, j, i + 1, j))
    return out

def refine_edges(edges: list[Edge], a, b, F, evaluate, iterations: int) -> dict:
    """Locate the crossing ``F = 0`` on every edge by bisection.

    Parameters
    ----------
    edges : list of Edge
    a, b, F : the grid and its field.
    evaluate : callable
        ``evaluate(points (k, 2)) -> F values (k,)`` at arbitrary points
        (one call per iteration for all edges).
    iterations : int
        Bisection steps; the final point is the chord root of the last
        bracket.

    Returns
    -------
    dict Edge -> (x, y)
    """
    edges = list(dict.fromkeys(edges))
    if not edges:
        return {}
    p0 = np.array([[a[e.i0], b[e.j0]] for e in edges])
    p1 = np.array([[a[e.i1], b[e.j1]] for e in edges])
    f0 = np.array([F[e.i0, e.j0] for e in edges], dtype=float)
    f1 = np.array([F[e.i1, e.j1] for e in edges], dtype=float)
    lo = np.zeros(len(edges))
    hi = np.ones(len(edges))
    flo, fhi = f0.copy(), f1.copy()
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        fm = np.asarray(evaluate(p0 + mid[:, None] * (p1 - p0)), dtype=float)
        same = np.sign(fm) == np.sign(flo)
        lo = np.where(same, mid, lo)
        flo = np.where(same, fm, flo)
        hi = np.where(same, hi, mid)
        fhi = np.where(same, fhi, fm)
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(flo != fhi, lo + (hi - lo) * flo / (flo - fhi), 0.5 * (lo + hi))
    s = np.clip(np.nan_to_num(s, nan=0.5), lo, hi)
    pts = p0 + s[:, None] * (p1 - p0)
    return {e: (float(x), float(y)) for e, (x, y) in zip(edges, pts)}

def refined_boundary(a, b, F, evaluate, iterations: int) -> list[np.ndarray]:
    """Polylines of ``F = 0`` whose vertices are refined crossings on the
    grid lines (see :func:`refine_edges`)."""
    lines = contour_lines(a, b, F)
    per_line = [vertex_edges(a, b, ln) for ln in lines]
    found = refine_edges([e for edges in per_line for e in edges if e is not None],
                         a, b, F, evaluate, iterations)
    out = []
    for ln, edges in zip(lines, per_line):
        pts = np.array([found[e] if e is not None else tuple(v) for v, e in zip(ln, edges)])
        out.append(pts)
    return out

def sagitta(lines: list[np.ndarray], scale: np.ndarray) -> float:
    """Estimated largest distance between the true boundary and a chord of
    a refined polyline, in normalised units: a quarter of the deviation of
    each vertex from the chord of its two neighbours (the deviation grows
    with the square of the chord, which is twice a segment)."""
    worst = 0.0
    for ln in lines:
        p = ln / scale
        if len(p) < 3:
            continue
        p0, p1, p2 = p[:-2], p[1:-1], p[2:]
        chord = p2 - p0
        length = np.linalg.norm(chord, axis=1)
        cross = np.abs(chord[:, 0] * (p1 - p0)[:, 1] - chord[:, 1] * (p1 - p0)[:, 0])
        with np.errstate(divide="ignore", invalid="ignore"):
            dev = np.where(length > 0, cross / length, 0.0)
        worst = max(worst, float(np.max(dev)) / 4)
    return worst

# --------------------------------------------------------------------------
# Convex inner approximation and the specification


@dataclass
class Polygon:
    """Convex polygon ``{x : A x <= c}`` in normalised coordinates."""

    A: np.ndarray  # (m, 2), unit rows
    c: np.ndarray  # (m,)

    def contains(self, pts: np.ndarray, tol: float = 1e-9) -> np.ndarray:
        return np.all(pts @ self.A.T <= self.c + tol, axis=1)

    def shrunk(self, offset: float) -> "Polygon":
        return Polygon(self.A, self.c - offset)

    def vertices(self) -> np.ndarray:
        """Corners, counter-clockwise (by intersecting adjacent lines)."""
        A, c = self.A, self.c
        pts = []
        for i in range(len(A)):
            for j in range(i + 1, len(A)):
                M = np.array([A[i], A[j]])
                if abs(np.linalg.det(M)) < 1e-12:
                    continue
                x = np.linalg.solve(M, [c[i], c[j]])
                if np.all(A @ x <= c + 1e-9):
                    pts.append(x)
        if not pts:
            return np.zeros((0, 2))
        pts = np.unique(np.round(np.array(pts), 12), axis=0)
        centre = pts.mean(axis=0)
        order = np.argsort(np.arctan2(pts[:, 1] - centre[1], pts[:, 0] - centre[0]))
        return pts[order]

UNIT_SQUARE = Polygon(np.array([[1.0, 0], [-1, 0], [0, 1], [0, -1]]), np.array([1.0, 0, 1, 0]))


def seed(mask: np.ndarray) -> tuple[int, int]:
    """Grid node of ``mask`` farthest from its complement and from the
    grid's border (normalised distances)."""

    n1, n2 = mask.shape
    padded = np.pad(mask, 1, constant_values=False)
    dist = distance_transform_edt(padded, sampling=(1.0 / (n1 - 1), 1.0 / (n2 - 1)))[1:-1, 1:-1]
    i, j = np.unravel_index(np.argmax(dist), dist.shape)
    return int(i), int(j)

def separating_lines(C: np.ndarray, d: np.ndarray, segments: np.ndarray) -> Polygon:
    """IRIS separating lines: tangent to the ellipse ``{C u + d}`` scaled
    to the nearest remaining segment, until every segment is excluded.

    Parameters
    ----------
    segments : ndarray (k, 2, 2)
        Obstacle segments (end points), normalised coordinates.
    """
    Ci = np.linalg.inv(C)
    P0 = (segments[:, 0] - d) @ Ci.T
    P1 = (segments[:, 1] - d) @ Ci.T
    D = P1 - P0
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.clip(-np.sum(P0 * D, axis=1) / np.sum(D * D, axis=1), 0.0, 1.0)
    t = np.nan_to_num(t)
    Q = P0 + t[:, None] * D
    dist = np.linalg.norm(Q, axis=1)
    remaining = np.ones(len(segments), dtype=bool)
    A, c = [], []
    while remaining.any():
        k = np.flatnonzero(remaining)[np.argmin(dist[remaining])]
        if dist[k] <= 1e-12:
            raise SolverError("the seed lies on the boundary")
        n = Q[k] / dist[k]
        a = Ci.T @ n
        b = dist[k] + a @ d
        norm = np.linalg.norm(a)
        a, b = a / norm, b / norm
        A.append(a)
        c.append(b)
        beyond = (segments[:, 0] @ a >= b - 1e-12) & (segments[:, 1] @ a >= b - 1e-12)
        remaining &= ~beyond
        remaining[k] = False
    return Polygon(np.array(A).reshape(-1, 2), np.array(c))

def _intersect(p: Polygon, q: Polygon) -> Polygon:
    return Polygon(np.vstack([p.A, q.A]), np.concatenate([p.c, q.c]))

def largest_ellipse(poly: Polygon) -> tuple[np.ndarray, np.ndarray]:
    """Largest-area ellipse ``{C u + d : |u| <= 1}`` in a polygon (cvxpy:
    maximise log det C subject to |C a_i| + a_i·d <= c_i)."""
    import cvxpy as cp

    C = cp.Variable((2, 2), PSD=True)
    d = cp.Variable(2)
    cons = [cp.norm(C @ poly.A[i]) + poly.A[i] @ d <= poly.c[i] for i in range(len(poly.c))]
    prob = cp.Problem(cp.Maximize(cp.log_det(C)), cons)
    _solve(prob)
    return np.array(C.value), np.array(d.value)

def largest_box(poly: Polygon, center: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Largest-area axis-aligned box ``center ± half`` in a polygon (cvxpy:
    maximise the sum of log half-widths subject to a_i·c + |a_i|·w <= c_i
    for every line: the box's farthest corner stays inside)."""
    import cvxpy as cp

    w = cp.Variable(2)
    c = cp.Variable(2) if center is None else np.asarray(center, dtype=float)
    cons = [poly.A @ c + np.abs(poly.A) @ w <= poly.c]
    prob = cp.Problem(cp.Maximize(cp.sum(cp.log(w))), cons)
    _solve(prob)
    return (np.array(c.value) if center is None else c), np.array(w.value)

def within_unit_square(box_c, box_w, ell_C, ell_d) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The box and the ellipse inside the swept square [0, 1]²: the convex
    programs keep them in only to their solvers' tolerance (a box found
    1.7e-4 Pa below q = 0, a value no problem file may hold), so the box
    is cut to the square and the ellipse shrunk about its centre until its
    extent fits (changes of the order of the tolerance)."""
    lower, upper = box_c - box_w, box_c + box_w
    if np.any(lower < 0.0) or np.any(upper > 1.0):  # (else untouched, to the last bit)
        lower, upper = np.clip(lower, 0.0, 1.0), np.clip(upper, 0.0, 1.0)
        box_c, box_w = (lower + upper) / 2, (upper - lower) / 2
    extent = np.sqrt(np.sum(ell_C ** 2, axis=1))  # half-extent along each axis
    room = np.clip(np.minimum(ell_d, 1.0 - ell_d), 0.0, None)
    if np.any(extent > room):
        ell_C = ell_C * float(np.min(np.where(extent > 0, room / np.maximum(extent, 1e-300), 1.0)))
    return box_c, box_w, ell_C

def _solve(prob) -> None:
    import cvxpy as cp

    for solver in ("CLARABEL", "SCS"):
        if solver not in cp.installed_solvers():
            continue
        try:
            prob.solve(solver=solver)
        except cp.SolverError:
            continue
        if prob.status in ("optimal", "optimal_inaccurate"):
            return
    raise SolverError(f"convex program failed ({prob.status})")

def inner_polygon(segments: np.ndarray, start: np.ndarray, offset: float,
                  max_iterations: int = 30) -> tuple[Polygon, int]:
    """Convex polygon in the region by the IRIS iteration (module notes),
    shrunk by ``offset``, intersected with the unit square.

    Returns
    -------
    polygon : Polygon
    iterations : int
    """
    C = np.eye(2) * 1e-3
    d = np.asarray(start, dtype=float)
    poly = UNIT_SQUARE
    area = 0.0
    for it in range(1, max_iterations + 1):
        lines = separating_lines(C, d, segments) if len(segments) else \
            Polygon(np.zeros((0, 2)), np.zeros(0))
        poly = _intersect(lines, UNIT_SQUARE)
        C_new, d_new = largest_ellipse(poly)
        new_area = float(np.linalg.det(C_new))
        if new_area <= area * (1 + 1e-4):
            break
        C, d, area = C_new, d_new, new_area
    inner = Polygon(poly.A, poly.c - offset * (np.arange(len(poly.c)) < len(poly.c) - 4))
    return inner, it
