"""What the core's control loop did in a simulated separation (issue 27):
its error peaks located in continuous time, the intervals in which it
saturated, and the verdict against the permissible excursion
(docs/conventions.md, "The core's control loop")."""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq

from designer.criteria.history import refined_peaks
from designer.model.control import ANGLE, APPLIED, COMMAND, ERROR, RATE, RATE_MAGNITUDE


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


def error_peak_deg(traj, nodes=None) -> float:
    """The core's peak attitude error angle φ over the window [deg], located
    between the nodes (the design objective ``core_attitude_error_peak``)."""
    nodes = traj.nodes() if nodes is None else nodes
    return math.degrees(_peak(traj, nodes, history(traj, nodes), ANGLE)[1])


def rate_error_peak_deg_s(traj, nodes=None) -> float:
    """The core's peak rate error |ė| over the window [deg/s]."""
    nodes = traj.nodes() if nodes is None else nodes
    return math.degrees(_peak(traj, nodes, history(traj, nodes), RATE_MAGNITUDE)[1])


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
        ``error_rising_at_end`` (the peak is the window's end and the error
        still grows there: a later peak may be larger),
        ``permissible_excursion_min_deg``, ``excursion_margin_deg`` (the
        least permissible excursion minus the peak error) and
        ``excursion_verdict``: ``"within"`` or ``"exceeded"`` (or
        ``"unlimited"``).
    """
    model = traj.model
    rows = history(traj, nodes)
    t_err, err = _peak(traj, nodes, rows, ANGLE)
    # the window ends on a rising error: its peak lies beyond the window
    end = float(traj.end)
    rising = bool(t_err >= end - 1e-9 and
                  history(traj, [end])[0, ANGLE] > history(traj, [end - 1e-6])[0, ANGLE])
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
        "error_rising_at_end": rising,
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


CSV_COLUMNS = ["e1_deg", "e2_deg", "e3_deg", "rate_error1_deg_s", "rate_error2_deg_s",
               "rate_error3_deg_s", "M1", "M2", "M3", "u1", "u2", "u3", "error_angle_deg"]
"""Columns of ``control.csv`` after ``t``: attitude error per axis [deg],
rate error per axis [deg/s], applied moment and unsaturated command per
axis [N m], error angle φ [deg] (core body axes)."""


def csv_text(times, rows) -> str:
    """``control.csv``: one row per output sample (docs/control.md)."""
    deg = np.degrees
    table = np.column_stack([times, deg(rows[:, ERROR]), deg(rows[:, RATE]), rows[:, APPLIED],
                             rows[:, COMMAND], deg(rows[:, ANGLE])])
    lines = [",".join(["t", *CSV_COLUMNS])]
    lines += [",".join(f"{v:.12g}" for v in row) for row in table]
    return "\n".join(lines) + "\n"
