"""The design section of the report (``design.json``, ``design.toml``):
its numbers shaped as text for ``design.html.j2``."""

from __future__ import annotations

from pathlib import Path

from designer.model.metrics import ZERO_MOMENT
from designer.problem.units import OBJECTIVE_UNITS
from designer.reports.folder import read_text, regular
from designer.reports.text import fmt, given, is_number, pairs, records, settings, values_text, verdict


def _verdict(doc: dict) -> dict:
    status = str(doc.get("status", "unknown"))
    verified = doc.get("verified")
    checked: dict[object, str] = {True: "verified by simulation", False: "NOT verified by simulation"}
    text = f"{status.upper()}, " + checked.get(verified, "verification unknown")
    obj = doc.get("objective")
    if isinstance(obj, dict):
        unit = OBJECTIVE_UNITS.get(str(obj.get("name")))
        text += (f": objective {obj.get('name', '?')}"
                 + (f" ({obj['scenario']} scenario)" if obj.get("scenario") else "")
                 + f" = {fmt(obj.get('value'), '.6g')}" + (f" {unit}" if unit else ""))
    if doc.get("violated"):
        text += "; violated: " + fmt(doc["violated"])
    return verdict(text, status == "optimal" and verified is True)


def _reliability(doc: dict) -> dict | None:
    """The probabilistic requirement, its certificate and the loop's history."""
    rel = doc.get("reliability")
    if not isinstance(rel, dict):
        return None
    cert = rel.get("certificate") or {}
    head = verdict(
        f"P(contact) <= {fmt(rel.get('max_probability'), '.3g')} at "
        f"{fmt(100 * rel.get('confidence', 0), '.0f')} % confidence: "
        + ("CERTIFIED" if rel.get("certified") else "NOT CERTIFIED")
        + (f" by {cert.get('failures')} contacts in {cert.get('samples')} fresh samples, upper bound "
           f"{fmt(cert.get('upper_bound'), '.3g')}" if cert else ""), bool(rel.get("certified")))
    price = rel.get("price") or {}
    history = [{"iteration": h.get("iteration"), "beta": h.get("beta"), "objective": h.get("objective"),
                "samples": h.get("samples"), "contacts": h.get("failures"), "estimate": h.get("estimate"),
                "upper bound": h.get("upper_bound")} for h in rel.get("history") or [] if isinstance(h, dict)]
    return {"verdict": head,
            "price": pairs([("objective", fmt(price.get("objective"), ".6g")),
                            ("scenario-robust objective", fmt(price.get("scenario_robust"), ".6g")),
                            ("price of reliability (relative)", fmt(price.get("relative"), "+.2%"))]),
            "history": records(history, {"beta": ".4g", "objective": ".6g", "estimate": ".3g",
                                         "upper bound": ".3g"})}


def _variables(doc: dict) -> list[list[str]]:
    variables = doc.get("variables")
    if not isinstance(variables, dict) or not variables:
        return []
    bounds = doc.get("bounds") or {}
    active = ((doc.get("sensitivity") or {}).get("bounds")) or {}
    rows = []
    for path, value in variables.items():
        lo, hi = (bounds.get(path) or [None, None])[:2]
        side = (active.get(path) or {}).get("active")
        rows.append([path, fmt(value, ".6g"), fmt(lo, "g"), fmt(hi, "g"), side or ""])
    return rows


def _scenarios(doc: dict) -> dict | None:
    """Least clearance of the optimum per scenario, by the NLP and re-simulated."""
    scenarios = [s for s in doc.get("scenarios") or [] if isinstance(s, dict)]
    if not scenarios:
        return None
    crits = list(doc.get("criteria") or scenarios[0].get("min_clearance_nlp", {}))
    headers = ["scenario"]
    for c in crits:
        headers += [f"{c} NLP (m)", f"{c} re-simulated (m)"]
    # a thruster design's moment on the core is zero in every scenario: no column of zeros
    moment = any(is_number(s.get("peak_core_moment_sim")) and s["peak_core_moment_sim"] >= ZERO_MOMENT
                 for s in scenarios)
    headers += ["margin kept"] + (["peak core moment (N m)"] if moment else [])
    rows = []
    for s in scenarios:
        row = [values_text(s.get("values"))]
        for c in crits:
            row += [fmt((s.get("min_clearance_nlp") or {}).get(c), ".6f"),
                    fmt((s.get("min_clearance_sim") or {}).get(c), ".6f")]
        row += [fmt(s.get("margin_kept_sim"))]
        if moment:
            row += [fmt(s.get("peak_core_moment_sim"), ".4g")]
        rows.append(row)
    return {"headers": headers, "rows": rows, "zero_moment": not moment}


def _solver(doc: dict) -> list[list[str]]:
    solver = doc.get("solver") or {}
    tr = solver.get("transcription") or {}
    sens = doc.get("sensitivity") or {}
    obj = doc.get("objective") or {}
    unit = OBJECTIVE_UNITS.get(str(obj.get("name")), "objective unit")
    scheme = (f"{tr.get('scheme', '?')}, degree {tr.get('degree', '?')}, "
              f"{tr.get('intervals', '?')} intervals") if tr else None
    return pairs([
        (f"d(objective)/d(margin) ({unit} per m)", given(sens.get("objective_per_margin"), ".5g")),
        ("solver", solver.get("name")),
        ("return status", solver.get("return_status")),
        ("iterations", solver.get("iterations")),
        ("wall time (s)", solver.get("wall_time_s")),
        ("transcription", scheme),
    ])


def shape(folder: Path, doc: dict) -> dict:
    """The design section's context (``design.html.j2``).

    Parameters
    ----------
    folder : Path
        The results folder (its ``design.toml`` is shown folded away).
    doc : dict
        ``design.json`` ({} when the folder has only ``design.toml``).

    Returns
    -------
    dict
        The ``verdict`` and ``settings`` (None without a document), the
        tables as text and the text of ``design.toml`` (None if absent).
    """
    history = doc.get("mesh_history")
    toml = folder / "design.toml"
    return {"verdict": _verdict(doc) if doc else None, "settings": settings(doc),
            "reliability": _reliability(doc), "variables": _variables(doc),
            "scenarios": _scenarios(doc), "solver": _solver(doc),
            "mesh": records(history, {"objective": ".6g", "worst_clearance_sim": ".6f"},
                            {"worst_clearance_sim": "worst re-simulated clearance (m)"})
            if isinstance(history, list) and history else None,
            "toml": read_text(toml) if regular(toml) else None}
