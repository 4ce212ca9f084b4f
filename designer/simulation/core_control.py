"""What the core's control loop did in a simulated separation (issue 27):
its error peaks located in continuous time, the intervals in which it
saturated, and the verdict against the permissible excursion
(docs/conventions.md, "The core's control loop")."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from designer.criteria.history import refined_peaks

ERROR = slice(0, 3)
RATE = slice(3, 6)
APPLIED = slice(6, 9)
COMMAND = slice(9, 12)
ANGLE = 12
RATE_MAGNITUDE = 13
"""Columns of the model's ``control`` function (:data:`designer.model.control.OUTPUTS`)."""


def history(traj, t) -> np.ndarray:
    """The loop's rows (K, 14) at times ``t`` [s]."""
    return traj.evaluate("control", t)[0]


def _peak(traj, nodes, rows, column) -> tuple[float, float]:
    """(time [s], value) of the largest value of one column, between nodes."""
    fun = lambda s: float(history(traj, [s])[0, column])  # noqa: E731
    return refined_peaks(nodes, rows[:, column], fun)[0]


def _abs_peak(traj, nodes, rows, column) -> tuple[float, float]:
    fun = lambda s: abs(float(history(traj, [s])[0, column]))  # noqa: E731
    return refined_peaks(nodes, np.abs(rows[:, column]), fun)[0]


def saturation_intervals(traj, nodes, rows, u_max) -> list[dict]:
    """Intervals where the command exceeds the actuator's limit on an axis:
    ``{"axis": 1..3, "start": s, "end": s}``, the ends located by Brent's
    method on |u_i| − u_max,i (an interval still open at the window's end
    ends there)."""
    if u_max is None:
        return []
    out = []
    for i in range(3):
        col = COMMAND.start + i
        over = np.abs(rows[:, col]) > u_max[i]
        g = lambda s, col=col, i=i: abs(float(history(traj, [s])[0, col])) - u_max[i]  # noqa: E731
        k = 0
        while k < len(over):
            if not over[k]:
                k += 1
                continue
            start = nodes[k] if k == 0 else brentq(g, nodes[k - 1], nodes[k], xtol=1e-12)
            m = k
            while m + 1 < len(over) and over[m + 1]:
                m += 1
            end = nodes[m] if m + 1 == len(over) else brentq(g, nodes[m], nodes[m + 1], xtol=1e-12)
            out.append({"axis": i + 1, "start": float(start), "end": float(end)})
            k = m + 1
    return sorted(out, key=lambda r: (r["start"], r["axis"]))


def summary(traj, nodes: np.ndarray, excursion_min: float | None) -> dict:
    """``summary.json``'s ``core.control``.

    Parameters
    ----------
    traj : designer.simulation.trajectory.Trajectory
    nodes : ndarray
        The history's nodes [s] (samples and events).
    excursion_min : float or None
        The least permissible excursion over the separation [rad]
        (:func:`designer.criteria.excursion.excursion_history`); None when
        unlimited.

    Returns
    -------
    dict
        ``attitude_error_peak_deg`` and its ``_time`` [s] (the error angle
        φ), ``attitude_error_peak_axes_deg`` (largest |e_i| per axis),
        ``rate_error_peak_deg_s`` and its ``_time``, ``control_moment_peak``
        (largest |M_i| applied per axis, N m), ``saturation`` (intervals),
        ``permissible_excursion_min_deg``, ``excursion_margin_deg`` (the
        least permissible excursion minus the peak error) and
        ``excursion_verdict``: ``"within"`` or ``"exceeded"`` (or
        ``"unlimited"``).
    """
    model = traj.model
    rows = history(traj, nodes)
    t_err, err = _peak(traj, nodes, rows, ANGLE)
    t_rate, rate = _peak(traj, nodes, rows, RATE_MAGNITUDE)
    axes = [math.degrees(_abs_peak(traj, nodes, rows, ERROR.start + i)[1]) for i in range(3)]
    moments = [_abs_peak(traj, nodes, rows, APPLIED.start + i)[1] for i in range(3)]
    c = model.problem.core.control
    u_max = None if c.max_moment is None else \
        [model.value(traj.p, f"core.control.max_moment.{i}") for i in range(3)]
    out = {
        "attitude_error_peak_deg": math.degrees(err), "attitude_error_peak_time": t_err,
        "attitude_error_peak_axes_deg": axes,
        "rate_error_peak_deg_s": math.degrees(rate), "rate_error_peak_time": t_rate,
        "control_moment_peak": moments,
        "saturation": saturation_intervals(traj, nodes, rows, u_max),
    }
    if excursion_min is None or not math.isfinite(excursion_min):
        out.update(permissible_excursion_min_deg=None, excursion_margin_deg=None,
                   excursion_verdict="unlimited")
    else:
        margin = math.degrees(excursion_min - err)
        out.update(permissible_excursion_min_deg=math.degrees(excursion_min),
                   excursion_margin_deg=margin,
                   excursion_verdict="within" if margin > 0 else "exceeded")
    return out
