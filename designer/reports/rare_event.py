"""The rare-event section of the report (``rare_event.json`` of
``designer montecarlo --method form|importance|subset``): its numbers
shaped as text for ``rare_event.html.j2``."""

from __future__ import annotations

from pathlib import Path

from designer.problem.units import path_text
from designer.reports.montecarlo import _dispersions
from designer.reports.text import fmt, interval, is_number, pairs, records, settings, timing_pairs, verdict

_METHODS = {"form": "FORM (first-order reliability method)", "importance": "importance sampling (NAIS)",
            "subset": "subset simulation"}


def _verdict(doc: dict) -> dict:
    """P(contact) with its interval; an unreliable estimate says so (red):
    it certifies nothing."""
    text = f"P(contact) = {fmt(doc.get('probability'), '.4g')}"
    ci = interval(doc.get("ci95"))
    text += f", 95 % interval {ci}" if ci else " (no interval: FORM is an approximation)"
    if doc.get("status") not in (None, "ok"):
        return verdict(f"UNRELIABLE: {text}. {fmt(doc.get('reason'))}: this estimate certifies nothing",
                       False)
    return verdict(text, None)


def _estimate(doc: dict) -> list[list[str]]:
    method = str(doc.get("method"))
    return pairs([("method", _METHODS.get(method, method)),
                  ("coefficient of variation", fmt(doc["cov"], ".3f") if is_number(doc.get("cov")) else None),
                  ("reliability index beta", fmt(doc["beta"], ".4g") if is_number(doc.get("beta")) else None),
                  ("Phi(-beta)", fmt(doc["phi_minus_beta"], ".4g")
                   if is_number(doc.get("phi_minus_beta")) else None),
                  ("separations simulated", doc.get("separations", doc.get("evaluations"))),
                  ("seed", doc.get("seed"))])


def _design_point(doc: dict) -> list[list[str]]:
    """The most likely contact (FORM, importance sampling): each dispersed
    value there and its importance factor (its share of beta squared)."""
    point = doc.get("design_point")
    if not isinstance(point, dict):
        return []
    factors = doc.get("importance_factors") or {}
    return [[path_text(str(p)), fmt(v, ".6g"),
             fmt(factors.get(p), ".3f") if is_number(factors.get(p)) else "—"] for p, v in point.items()]


def shape(folder: Path, doc: dict) -> dict:
    """The rare-event section's context (``rare_event.html.j2``).

    Parameters
    ----------
    folder : Path
        The results folder (unused: the document holds everything).
    doc : dict
        ``rare_event.json``.

    Returns
    -------
    dict
        The ``verdict``, the ``settings`` line and the tables as text.
    """
    del folder
    levels = doc.get("levels")
    if not isinstance(levels, list):
        levels = []
    return {"verdict": _verdict(doc), "settings": settings(doc), "estimate": _estimate(doc),
            "design_point": _design_point(doc),
            "levels": records(levels, {"threshold": ".4g", "probability": ".4g", "cov": ".3f",
                                       "gamma": ".3g", "rho": ".3f", "acceptance": ".3f"},
                              {"threshold": "clearance threshold (m)", "probability": "conditional probability",
                               "cov": "CoV"}),
            "dispersions": _dispersions(doc),
            "run": pairs(timing_pairs(doc.get("timing_s")) + [("time: wall (s)", doc.get("wall_time_s"))])}
