"""What the air did in a simulated separation (issue 26, phase 2a;
docs/aerodynamics.md): the free stream and, per body, the peak magnitudes
of its aerodynamic force and moment, located in continuous time between
the history's nodes as the disturbance peaks are
(:func:`designer.criteria.history.refined_peaks`).

The loads are the model's ``aerodynamics`` function
(:data:`designer.model.aerodynamics.LOAD_COLUMNS`): each body's force [N]
and moment about its centre of mass [N m], body axes, isolated load plus
the proximity increments. A strap-on takes its load from its release
only, so its peaks are sought from its release time on; a strap-on that
does not separate takes none.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from designer.criteria.history import refined_peaks
from designer.errors import ProblemError
from designer.simulation.trajectory import event_time

FORCE = slice(3, 6)
"""Columns of the force [N] in a row of ``aerodynamics``."""
MOMENT = slice(6, 9)
"""Columns of the moment about the centre of mass [N m]."""


def free_stream(model, p: np.ndarray) -> dict:
    """``summary.json``'s ``aerodynamics``: the free stream at separation.

    Returns
    -------
    dict
        ``q`` [Pa], ``speed`` V∞ [m/s], ``density`` ρ = 2 q / V∞² [kg/m³],
        ``alpha_deg``, ``beta_deg`` [deg] (the vehicle's incidence) and
        ``mach`` (None when the file gives none).
    """
    q = model.value(p, "aerodynamics.q")
    speed = model.value(p, "aerodynamics.speed")
    mach = model.index.get("aerodynamics.mach")
    return {"q": q, "speed": speed, "density": 2.0 * q / speed ** 2,
            "alpha_deg": model.value(p, "aerodynamics.alpha_deg"),
            "beta_deg": model.value(p, "aerodynamics.beta_deg"),
            "mach": None if mach is None else float(p[mach])}


def rows(traj, t) -> np.ndarray:
    """The ``aerodynamics`` rows (K, N+1, 9) at times ``t`` [s]."""
    return traj.evaluate("aerodynamics", t)[0]


def proximity_rows(traj, t) -> np.ndarray:
    """Every strap-on's proximity coordinates (K, N, axes) at times ``t``
    [s], in the table's units (m, deg)."""
    out = traj.evaluate("proximity", t)[0]
    return out.reshape(len(np.atleast_1d(t)), traj.model.n, -1)


def magnitudes(block: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """|F| [N] and |M| [N m] of rows (..., 9) of one body."""
    return np.linalg.norm(block[..., FORCE], axis=-1), np.linalg.norm(block[..., MOMENT], axis=-1)


def load_window(traj, j: int) -> float | None:
    """Time [s] from which body ``j`` (0: the core) takes its load: 0 for
    the core, the release time of a separating strap-on, None for one
    that does not separate."""
    if j == 0:
        return 0.0
    if j not in traj.model.separating:
        return None
    return float(event_time(traj.model, traj.p, ("release", j, None)))


def _rows_at(traj) -> Callable[[float], np.ndarray]:
    """``at(s)``: the rows (N+1, 9) at one time [s], each time evaluated
    once (the bodies' and the force's and moment's refinements share
    times: a symmetric ring's strap-ons peak together)."""
    memo: dict[float, np.ndarray] = {}

    def at(s: float) -> np.ndarray:
        if s not in memo:
            memo[s] = rows(traj, [s])[0]
        return memo[s]
    return at


def body_peaks(traj, nodes: np.ndarray, j: int, start: float,
               at: Callable[[float], np.ndarray] | None = None) -> dict:
    """Peak |F| [N] and |M| [N m] of body ``j`` over [start, end] with their
    times [s], each refined between the nodes (``at``: :func:`_rows_at`)."""
    at = at or _rows_at(traj)
    t = nodes[nodes >= start]
    if len(t) == 0 or t[0] > start:
        t = np.concatenate([[start], t])
    block = rows(traj, t)[:, j, :]
    out: dict = {"load_from": float(start)}
    for name, cols in (("force", FORCE), ("moment", MOMENT)):
        series = np.linalg.norm(block[:, cols], axis=1)
        fun = lambda s, cols=cols: float(np.linalg.norm(at(float(s))[j, cols]))  # noqa: E731
        if series.max() == 0.0:  # no load at all (q = 0, or zero coefficients)
            t_peak, peak = float(t[0]), 0.0
        else:
            t_peak, peak = refined_peaks(t, series, fun)[0]
        out[f"peak_{name}_magnitude"] = float(peak)
        out[f"peak_{name}_time"] = float(t_peak)
    return out


def summary(traj, nodes: np.ndarray) -> dict:
    """Each body's aerodynamic peaks.

    Returns
    -------
    dict
        ``"core"``: the core's entry (None without ``[aerodynamics.core]``)
        and ``"strapons"``: strap-on number -> entry (None when it takes no
        load: no ``[aerodynamics.strapons]`` or not separating). An entry
        holds ``peak_force_magnitude`` [N], ``peak_force_time`` [s],
        ``peak_moment_magnitude`` [N m] (about the centre of mass),
        ``peak_moment_time`` [s], and ``load_from`` [s]: when the body
        starts taking its load (0 for the core, a strap-on's release).
    """
    aero = traj.model.aero
    at = _rows_at(traj)
    out: dict = {"core": None, "strapons": {}}
    if aero.core is not None or aero.proximity is not None:
        out["core"] = body_peaks(traj, nodes, 0, 0.0, at)
    for j in range(1, traj.model.n + 1):
        start = load_window(traj, j)
        has = aero.strapons is not None
        out["strapons"][j] = body_peaks(traj, nodes, j, start, at) if has and start is not None else None
        if out["strapons"][j] is not None and aero.proximity is not None and start is not None:
            out["strapons"][j]["proximity"] = proximity_ranges(traj, nodes, j, start)
    return out


def proximity_ranges(traj, nodes: np.ndarray, j: int, start: float) -> dict:
    """Strap-on j's range on each axis of the proximity table from its
    release to the window's end, located between the nodes, and whether it
    leaves the table.

    Returns
    -------
    dict
        axis -> ``{"min", "min_time", "max", "max_time", "table": [lo, hi],
        "outside": bool}`` (m or deg, s), ``outside`` when the range
        reaches beyond the table's first or last breakpoint (by more than
        1e-9 of the axis' span, or 1e-12).
    """
    model = traj.model
    table = model.aero.proximity
    t = nodes[nodes >= start]
    if len(t) == 0 or t[0] > start:
        t = np.concatenate([[start], t])
    coords = proximity_rows(traj, t)[:, j - 1, :]
    out = {}
    for k, axis in enumerate(table.axes):
        n = len(getattr(table, axis))
        lo = model.value(traj.p, f"aerodynamics.proximity.{axis}.0")
        hi = model.value(traj.p, f"aerodynamics.proximity.{axis}.{n - 1}")
        value = lambda s, k=k: float(proximity_rows(traj, [s])[0, j - 1, k])  # noqa: E731
        t_max, v_max = refined_peaks(t, coords[:, k], value)[0]
        t_min, v_min = refined_peaks(t, -coords[:, k], lambda s, value=value: -value(s))[0]
        tol = max(1e-9 * (hi - lo), 1e-12)
        out[axis] = {"min": float(-v_min), "min_time": float(t_min), "max": float(v_max),
                     "max_time": float(t_max), "table": [lo, hi],
                     "outside": bool(-v_min < lo - tol or v_max > hi + tol)}
    return out


def refuse_outside(summary: dict, model) -> None:
    """Under ``outside = "refuse"``: raise :class:`ProblemError` (exit 2)
    naming the axis' key path when a separating strap-on leaves the
    proximity table (:func:`proximity_ranges`)."""
    table = model.aero.proximity if model.aero is not None else None
    if table is None or table.outside != "refuse":
        return
    for entry in summary["strapons"]:
        ranges = (entry.get("aerodynamics") or {}).get("proximity") or {}
        for axis, r in ranges.items():
            if not r["outside"]:
                continue
            lo, hi = r["table"]
            below = r["min"] < lo
            v, at = (r["min"], r["min_time"]) if below else (r["max"], r["max_time"])
            unit = "deg" if axis.startswith("theta") else "m"
            raise ProblemError(f"aerodynamics.proximity.{axis}",
                               f"strap-on {entry['number']} reaches {axis} = {v:.6g} {unit} at {at:.6g} s, "
                               f"{'below' if below else 'beyond'} the table's [{lo:g}, {hi:g}] {unit} "
                               f'(outside = "refuse"): extend the axis, shorten problem.duration or '
                               f'set outside = "hold"')
