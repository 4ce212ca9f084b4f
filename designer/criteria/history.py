"""Clearance histories over a trajectory, with minima and first contacts
located in continuous time (not only at the output samples)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize_scalar

from designer.criteria import criterion

TIME_TOL = 1e-7  # s, location accuracy of minima and contacts
FAR_PART = 1e5  # m, a part this far is no part (a body against itself)


@dataclass
class StraponClearance:
    """One criterion's verdict for one strap-on.

    Attributes
    ----------
    min_clearance : float
        Minimum over the window [m].
    min_time : float
        When it occurs [s].
    contact : dict or None
        ``{"time", "criterion", "location"}`` of the first time the
        clearance falls below the margin.
    parts : dict
        For criteria made of parts (tip pairs, bodies hit): label ->
        ``{"min_clearance", "min_clearance_time", "contact_time"}``.
    """

    min_clearance: float
    min_time: float
    contact: dict | None
    parts: dict


@dataclass
class CriterionHistory:
    """One criterion over a trajectory.

    Attributes
    ----------
    name : str
    times : ndarray (K,)
        Node times [s].
    clearance : ndarray (K, N)
        Clearance of every strap-on at the nodes [m].
    aux : dict of ndarray (K, N)
        The criterion's auxiliary outputs (e.g. ``theta3``, ``r``).
    strapons : dict
        Strap-on number -> :class:`StraponClearance` (separating strap-ons
        and attached ones alike; only separating ones decide the outcome).
    """

    name: str
    times: np.ndarray
    clearance: np.ndarray
    aux: dict
    strapons: dict


def symbolic_values(traj, name: str, times) -> tuple[np.ndarray, dict]:
    """Clearances (K, N) [m] and auxiliary outputs of a criterion whose
    ``build`` gives a CasADi function (compiled as ``clearance_<name>``)."""
    fname = f"clearance_{name}"
    f = traj.compiled.functions[fname]
    outs = traj.evaluate(fname, times)
    return outs[0], {f.name_out(k): outs[k] for k in range(1, f.n_out())}


def evaluate(traj, name: str, margin: float) -> CriterionHistory:
    """Evaluate criterion ``name`` over trajectory ``traj``.

    A criterion module may define ``values(traj, times) -> (clearance,
    aux)`` (numeric criteria, e.g. a collision library), and
    ``value_at(traj, t, j, key)`` for one strap-on's clearance or one aux
    entry at one time; otherwise its symbolic function is evaluated.
    """
    module = criterion(name)
    values = getattr(module, "values", None) or (lambda tr, ts: symbolic_values(tr, name, ts))
    t = traj.nodes()
    c, aux = values(traj, t)
    # every strap-on and part is refined at the same trial times when the
    # ring is symmetric (and the minimum and crossing searches meet again):
    # each time is evaluated once, for all of them
    memo: dict = {}

    def sample(s: float) -> tuple:
        key = float(s)
        if key not in memo:
            memo[key] = values(traj, np.array([key]))
        return memo[key]

    value_at = getattr(module, "value_at", None)  # a numeric criterion's one-pair evaluation

    def at(s: float, j: int, key: str | None = None) -> float:
        if value_at is not None:
            return value_at(traj, s, j, key)
        c_s, aux_s = sample(s)
        return float((c_s if key is None else aux_s[key])[0, j - 1])

    def aux_at(s: float) -> dict:
        return {k: v[0] for k, v in sample(s)[1].items()}

    parts_of = getattr(module, "parts", lambda model: {})(traj.model)
    result = {}
    for j in range(1, traj.model.n + 1):
        series = c[:, j - 1]
        tmin, cmin = _refined_minimum(t, series, lambda s: at(s, j))
        contact = None
        t_hit = _first_crossing(t, series, margin, lambda s: at(s, j))
        if t_hit is not None:
            contact = {"time": t_hit, "criterion": name,
                       "location": module.location(aux_at(t_hit + TIME_TOL), j, traj.model)}
        parts = {}
        for label, key in parts_of.items():
            ps = aux[key][:, j - 1]
            if np.all(ps >= FAR_PART):
                continue
            f = lambda s, key=key: at(s, j, key)  # noqa: E731
            pt, pc = _refined_minimum(t, ps, f)
            parts[label] = {"min_clearance": pc, "min_clearance_time": pt,
                            "contact_time": _first_crossing(t, ps, margin, f)}
        result[j] = StraponClearance(cmin, tmin, contact, parts)
    return CriterionHistory(name, t, c, aux, result)


def least_clearance(traj, criteria, margin: float) -> float:
    """Least minimum clearance [m] over ``criteria`` and the separating
    strap-ons of one trajectory (the refined minima of :func:`evaluate`)."""
    worst = np.inf
    for name in criteria:
        hist = evaluate(traj, name, margin)
        worst = min(worst, min(hist.strapons[j].min_clearance for j in traj.model.separating))
    return float(worst)


def _between(traj, name: str, j: int, start: float, stop: float):
    """Criterion ``name``'s clearance of strap-on ``j`` at the nodes of
    [``start``, ``stop``] (both ends included), and at any one time."""
    module = criterion(name)
    values = getattr(module, "values", None) or (lambda tr, ts: symbolic_values(tr, name, ts))
    t = traj.nodes()
    t = np.unique(np.concatenate([[start, stop], t[(t > start) & (t < stop)]]))
    series = values(traj, t)[0][:, j - 1]
    value_at = getattr(module, "value_at", None)
    fun = ((lambda s: value_at(traj, s, j, None)) if value_at is not None else
           (lambda s: float(values(traj, np.array([s]))[0][0, j - 1])))
    return t, series, fun


def least_between(traj, name: str, j: int, start: float, stop: float) -> tuple[float, float]:
    """Least clearance of criterion ``name`` for strap-on ``j`` over
    [``start``, ``stop``] of ``traj``, located between the nodes as
    :func:`evaluate` locates a window's minimum: (time [s], clearance [m])."""
    return _refined_minimum(*_between(traj, name, j, start, stop))


def first_below(traj, name: str, j: int, start: float, stop: float, margin: float) -> float | None:
    """First time in [``start``, ``stop``] that criterion ``name``'s
    clearance of strap-on ``j`` falls below ``margin`` [s], or None."""
    t, series, fun = _between(traj, name, j, start, stop)
    return _first_crossing(t, series, margin, fun)


def _bracket_min(t, series, i, fun):
    lo = t[max(i - 1, 0)]
    hi = t[min(i + 1, len(t) - 1)]
    if hi - lo <= TIME_TOL:
        return t[i], series[i]
    if i in (0, len(t) - 1):
        # a minimum at an end of the window (the strap-ons are closest at
        # release, and one not yet released stays where it is): when the
        # history rises from it, or stays flat, both next to it and midway
        # to the neighbouring node, the search would end where it started
        # (every one of the six-strap-on certificate's 540 searches did, at
        # about 24 evaluations each); two evaluations say so instead
        inward = (lambda d: t[i] + d) if i == 0 else (lambda d: t[i] - d)
        if fun(inward(TIME_TOL)) >= series[i] and fun(inward(0.5 * (hi - lo))) >= series[i]:
            return t[i], series[i]
    res = minimize_scalar(fun, bounds=(lo, hi), method="bounded", options={"xatol": TIME_TOL})
    if res.fun < series[i]:
        return float(res.x), float(res.fun)
    return t[i], float(series[i])


def _local_minima(series):
    n = len(series)
    # strict on the left, so that a constant history has one minimum only
    return [i for i in range(n)
            if (i == 0 or series[i] < series[i - 1]) and (i == n - 1 or series[i] <= series[i + 1])]


def _refined_minimum(t, series, fun):
    """Minimum over the window: the best sampled local minima, refined
    between their neighbouring nodes."""
    cands = sorted(_local_minima(series), key=lambda i: series[i])[:3]
    best = min((_bracket_min(t, series, i, fun) for i in cands), key=lambda r: r[1])
    return float(best[0]), float(best[1])


PEAK_CANDIDATES = 0.2
"""Sampled local maxima within this fraction of the sampled maximum are
each refined between their neighbouring nodes (a lower sampled peak can be
the higher one between samples)."""


def refined_peaks(t, series, fun) -> list[tuple[float, float]]:
    """The history's peaks located between its nodes, as the minima are.

    Every sampled local maximum within :data:`PEAK_CANDIDATES` of the
    sampled maximum is refined by a bounded search between its neighbouring
    nodes (``fun(s)`` the value at one time); a refined value never falls
    below its sample.

    Returns
    -------
    list of (time [s], value)
        One per candidate, the highest first.
    """
    series = np.asarray(series, dtype=float)
    top = float(series.max())
    floor = top - PEAK_CANDIDATES * abs(top)
    cands = [i for i in _local_minima(-series) if series[i] >= floor]
    out = []
    for i in cands:
        tm, v = _bracket_min(t, -series, i, lambda s: -fun(s))
        out.append((float(tm), -float(v)))
    return sorted(out, key=lambda r: -r[1])


def refined_maximum(t, series, fun) -> tuple[float, float]:
    """Maximum of a history over its window, located between the nodes:
    (time [s], value) (:func:`refined_peaks`)."""
    return refined_peaks(t, series, fun)[0]


def _first_crossing(t, series, margin, fun):
    """First time the clearance drops below ``margin`` [s], or None.

    Looks at the first sampled node below the margin and also at every
    earlier sampled local minimum (a dip between two nodes above the
    margin), then locates the crossing by Brent's method.
    """
    g = lambda s: fun(s) - margin  # noqa: E731
    below = np.nonzero(series < margin)[0]
    first = below[0] if len(below) else len(series)
    if first == 0:
        return float(t[0])
    for i in _local_minima(series[:first]):
        if i == 0:
            continue
        tm, cm = _bracket_min(t, series, i, fun)
        if cm < margin:
            lo = t[i - 1]
            return float(brentq(g, lo, tm, xtol=TIME_TOL))
    if first < len(series):
        return float(brentq(g, t[first - 1], t[first], xtol=TIME_TOL))
    return None
