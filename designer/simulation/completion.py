"""Whether a separation is over when its window ends (docs/conventions.md,
§3 "When a separation is complete").

A clearance verdict over the window [0, T] says nothing of what happens
after T: a strap-on still closing on the core at T may strike it later.
A separating strap-on's separation is *complete* at T when the same model,
continued past T, shows that

1. the strap-on's solid passes wholly aft of the vehicle's aft end (the
   core's aft face and the ring's aft faces, in core body axes) within the
   continuation limit, and
2. until it does, none of its clearances (each evaluated criterion) falls
   below its least value over the window.

Then the window holds the separation's least clearance and its verdict is
the separation's. Otherwise the verdict is ``inconclusive``, with the
reason and, when the continuation saw the strap-on pass, the window that
would hold the whole separation (``suggested_duration``).

A core with an infinite aft length has no aft end to pass: the strap-on
must instead *escape*, its bounding sphere (radius √(l² + d²/4), l the
longer of its two lengths) outside the core's cylinder by the margin.
That route is weaker than passage (a strap-on pushed back
by its own thrust could return) and is documented as such.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.optimize import brentq

from designer.criteria import history, passage
from designer.simulation.trajectory import integrate

CONTINUATION_FACTOR = 10.0
"""The continuation runs to at most T + max(factor x duration, MIN_CONTINUATION)."""
MIN_CONTINUATION = 10.0
"""s, least continuation limit past the window's end."""
FIRST_CONTINUATION = 1.0
"""s, least first continuation (doubled until every strap-on has passed, up to the limit)."""
CLEARANCE_TOL = 1e-7
"""m; a continued clearance this little below the window's least value is the
same value (the two integrations agree to about 1e-9 m)."""
TIME_TOL = 1e-7
"""s, location accuracy of the passage times."""

NOT_NEEDED: dict[str, Any] = {"complete": None, "route": None, "checked_until": None, "suggested_duration": None,
              "strapons": [], "reason": "not checked: a contact in the window decides the outcome"}
"""``completion`` of a run with a contact in its window (a collision whatever follows)."""


def continuation_limit(traj) -> float:
    """Latest time the continuation may reach [s]."""
    duration = traj.model.value(traj.p, "problem.duration")
    return traj.end + max(CONTINUATION_FACTOR * duration, MIN_CONTINUATION)


def passage_values(traj, times) -> np.ndarray:
    """:mod:`designer.criteria.passage` at ``times`` (K, N) [m]: how far each
    strap-on is past the vehicle's aft end (or, for an infinite core, its
    escape room); positive once it has passed."""
    passage.function(traj.compiled)
    return traj.evaluate(passage.NAME, np.atleast_1d(np.asarray(times, dtype=float)))[0]


def _passed_time(traj, start: float, column: int) -> float | None:
    """First time >= ``start`` at which strap-on ``column + 1`` has passed
    (:func:`passage_values` turns positive) [s], located by Brent's method;
    None when it does not within ``traj``."""
    t = traj.nodes()
    t = t[t >= start - 1e-12]
    v = passage_values(traj, t)[:, column]
    above = np.nonzero(v > 0)[0]
    if not len(above):
        return None
    i = above[0]
    if i == 0:
        return float(t[0])
    g = lambda s: float(passage_values(traj, np.array([s]))[0, column])  # noqa: E731
    return float(brentq(g, t[i - 1], t[i], xtol=TIME_TOL))


def check(problem, traj, clearances: dict, rtol: float) -> dict:
    """The completion test of one simulated separation.

    Parameters
    ----------
    problem : designer.problem.Problem
    traj : Trajectory
        The window's solution.
    clearances : dict
        Criterion name -> :class:`designer.criteria.history.CriterionHistory`
        of the window.
    rtol : float
        The window's integration tolerance (the continuation uses the same).

    Returns
    -------
    dict
        ``summary.json``'s ``completion``: ``complete``, ``reason`` (None
        when complete), ``suggested_duration`` [s] (None when complete or
        unknown), ``checked_until`` [s], ``route`` (``"aft_passage"`` or
        ``"escape"``) and per separating strap-on ``complete``,
        ``passed_time`` [s], ``least_clearance_after``,
        ``least_clearance_after_time``.
    """
    model, margin = traj.model, problem.clearance.margin
    T = traj.end
    infinite = model.value(traj.p, "core.aft_length") >= passage.INFINITE
    route = "escape" if infinite else "aft_passage"
    limit = continuation_limit(traj)
    index = model.index["problem.duration"]
    length = max(FIRST_CONTINUATION, model.value(traj.p, "problem.duration"))
    while True:
        end = min(T + length, limit)
        p = traj.p.copy()
        p[index] += end - T
        ext = integrate(traj.compiled, p, rtol)
        passed = {j: _passed_time(ext, T, j - 1) for j in model.separating}
        if all(v is not None for v in passed.values()) or end >= limit:
            break
        length *= 2.0

    entries: list[dict] = []
    reasons: dict[str, list[int]] = {}
    for j in model.separating:
        passed_j = passed[j]
        stop = float(ext.end) if passed_j is None else passed_j
        entry = {"number": j, "complete": passed[j] is not None, "passed_time": passed[j],
                 "least_clearance_after": {}, "least_clearance_after_time": {}}
        worst = None  # (continued least, criterion, time, window's least)
        for name, hist in clearances.items():
            t_min, c_min = history.least_between(ext, name, j, T, stop)
            entry["least_clearance_after"][name] = c_min
            entry["least_clearance_after_time"][name] = t_min
            window = hist.strapons[j].min_clearance
            if c_min < window - CLEARANCE_TOL:
                entry["complete"] = False
                if worst is None or c_min < worst[0]:
                    worst = (c_min, name, t_min, window)
        if worst is not None:
            c_min, name, t_min, window = worst
            text = (f"the {name} clearance falls to {c_min:.4g} m at t = {t_min:.4g} s, after the "
                    f"window's end ({T:.4g} s), below its least value in the window ({window:.4g} m)")
            if c_min < margin:
                hit = history.first_below(ext, name, j, T, t_min, margin)
                text += f"; it is below the margin ({margin:g} m) from t = {hit:.4g} s"
            reasons.setdefault(text, []).append(j)
        if passed[j] is None:
            what = ("has not escaped the infinite core's cylinder" if infinite else
                    "has not passed the vehicle's aft end")
            reasons.setdefault(f"it {what} by t = {ext.end:.4g} s (the continuation's limit)", []).append(j)
        entries.append(entry)
    reason = "; ".join(f"{_strapons(js)}: {text}" for text, js in reasons.items())

    complete = all(e["complete"] for e in entries)
    suggested = None
    times = [v for v in passed.values() if v is not None]
    if not complete and len(times) == len(passed):
        release_end = T - model.value(traj.p, "problem.duration")
        # rounded up to 0.1 s: a window that holds the passage of every strap-on
        suggested = math.ceil(10.0 * (max(times) - release_end) - 1e-9) / 10.0
    return {"complete": complete, "route": route, "checked_until": float(ext.end),
            "reason": None if complete else reason,
            "suggested_duration": suggested, "strapons": entries}


def _strapons(numbers: list[int]) -> str:
    return (f"strap-on {numbers[0]}" if len(numbers) == 1 else
            "strap-ons " + ", ".join(str(j) for j in numbers))


__all__ = ["check", "continuation_limit", "passage_values"]
