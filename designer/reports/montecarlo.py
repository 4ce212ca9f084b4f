"""The Monte Carlo section of the report (``montecarlo.json``,
``worst/``): its numbers shaped as text for ``montecarlo.html.j2``."""

from __future__ import annotations

from pathlib import Path

from designer.model.metrics import ZERO_MOMENT
from designer.problem.units import path_text
from designer.reports.folder import regular
from designer.reports.text import fmt, interval, is_number, pairs, quantile_rows, settings, timing_pairs, verdict


def _verdict(doc: dict) -> dict:
    p = doc.get("p_collision")
    text = f"P(collision) = {fmt(p, '.4g')}"
    ci = interval(doc.get("ci95"))
    if ci:
        text += f", 95 % interval {ci}"
    counts = []
    if is_number(doc.get("collisions")):
        counts.append(f"{doc['collisions']} collisions")
    if is_number(doc.get("samples")):
        counts.append(f"in {doc['samples']} samples")
    if counts:
        text += ": " + " ".join(counts)
    return verdict(text, None if not is_number(p) else p == 0)


def _per_criterion(doc: dict) -> list[list[str]] | None:
    per = doc.get("per_criterion")
    if not isinstance(per, dict) or not per:
        return None
    return [[c, fmt(v.get("collisions")), fmt(v.get("p_collision"), ".4g"), interval(v.get("ci95")) or "—"]
            for c, v in per.items() if isinstance(v, dict)]


def _core_moment(doc: dict) -> dict | None:
    """The peak mechanism moment on the core over the samples: ``zero``
    when it is none in every sample, else its statistics."""
    peak = doc.get("core_moment_peak")
    if not isinstance(peak, dict):
        return None
    if is_number(peak.get("max")) and peak["max"] < ZERO_MOMENT:  # thrusters: none on the core
        return {"zero": True, "rows": []}
    rows = [["mean", fmt(peak.get("mean"), ".4g")], ["standard deviation", fmt(peak.get("std"), ".4g")]]
    rows = [r for r in rows if r[1] != "—"]
    rows += [[f"quantile {q}", v] for q, v in quantile_rows(peak.get("quantiles"), ".4g")]
    return {"zero": False, "rows": rows}


def _dispersions(doc: dict) -> list[list[str]]:
    rows = []
    for d in doc.get("dispersions") or []:
        if isinstance(d, dict):
            params = {k: v for k, v in d.items() if k not in ("path", "distribution")}
            rows.append([fmt(path_text(str(d.get("path")))), fmt(d.get("distribution")), fmt(params, "g")])
    return rows


def _worst(folder: Path, doc: dict) -> list[list[str]]:
    rows = []
    for w in doc.get("worst_cases") or []:
        if isinstance(w, dict):
            file = w.get("file")
            missing = bool(file) and not regular(folder / str(file))
            rows.append([fmt(w.get("sample")), fmt(file) + (" (missing)" if missing else ""),
                         fmt(w.get("batch_min_clearance"), ".4f"),
                         fmt(w.get("simulated_min_clearance"), ".4f"), fmt(w.get("outcome"))])
    return rows


def shape(folder: Path, doc: dict) -> dict:
    """The Monte Carlo section's context (``montecarlo.html.j2``).

    Parameters
    ----------
    folder : Path
        The results folder (its ``worst/`` problem files).
    doc : dict
        ``montecarlo.json``.

    Returns
    -------
    dict
        The ``verdict``, the ``settings`` line and the tables as text.
    """
    return {"verdict": _verdict(doc), "settings": settings(doc), "per_criterion": _per_criterion(doc),
            "quantiles": quantile_rows(doc.get("min_clearance_quantiles"), ".4f"),
            "core_moment": _core_moment(doc), "dispersions": _dispersions(doc),
            "worst": _worst(folder, doc),
            "run": pairs([("seed", doc.get("seed")), *timing_pairs(doc.get("timing_s"))])}
