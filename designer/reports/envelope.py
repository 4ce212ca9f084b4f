"""The envelope section of the report (``envelope.json``): its numbers
shaped as text for ``envelope.html.j2``."""

from __future__ import annotations

from pathlib import Path

from designer.reports.text import fmt, is_number, pairs, settings, timing_pairs, values_text, verdict


def _axis_names(doc: dict) -> list[str]:
    return [str(a.get("path", f"axis {k + 1}")) if isinstance(a, dict) else f"axis {k + 1}"
            for k, a in enumerate(doc.get("axes") or [])]


def _verdict(doc: dict) -> dict:
    spec = doc.get("specification") or {}
    names = _axis_names(doc)
    box, ell = spec.get("box"), spec.get("ellipse")
    if not isinstance(box, dict) and not isinstance(ell, dict):
        return verdict(f"No specification ({spec.get('status', 'none')})", False)
    bits = []
    if isinstance(box, dict) and box.get("center") is not None:
        bits.append("box " + ", ".join(
            f"{n} = {fmt(c, '.4g')} ± {fmt(w, '.4g')}"
            for n, c, w in zip(names, box["center"], box.get("half_width") or [])))
    if isinstance(ell, dict) and ell.get("center") is not None:
        bits.append("ellipse centre (" + ", ".join(fmt(c, ".4g") for c in ell["center"]) + ")"
                    + (", half-extent " + ", ".join(f"± {fmt(h, '.4g')}" for h in ell["half_extent"])
                       if ell.get("half_extent") else ""))
    verified = spec.get("verified")
    statuses: dict[object, str] = {True: "Specification verified", False: "Specification NOT verified"}
    status = statuses.get(verified, "Specification")
    worst = spec.get("worst_clearance")
    tail = f" (worst re-simulated clearance {fmt(worst, '.4f')} m)" if is_number(worst) else ""
    return verdict(f"{status}: " + "; ".join(bits) + tail, verified)


def _axes(doc: dict) -> list[list[str]]:
    rows = []
    for a in doc.get("axes") or []:
        if isinstance(a, dict):
            values = a.get("values") or []
            rng = f"{fmt(min(values), 'g')} to {fmt(max(values), 'g')}" if values else "—"
            rows.append([fmt(a.get("path")), fmt(a.get("label", "")), rng, fmt(len(values))])
    return rows


def _scenarios(doc: dict) -> list[list[str]]:
    rows = [[fmt(s.get("label") or values_text(s.get("values"))),
             fmt(100 * s["safe_fraction"], ".1f") if is_number(s.get("safe_fraction")) else "—"]
            for s in doc.get("scenarios") or [] if isinstance(s, dict)]
    if is_number(doc.get("common_safe_fraction")):
        rows.append(["safe in every scenario", fmt(100 * doc["common_safe_fraction"], ".1f")])
    return rows


def _specification(doc: dict) -> dict:
    """The box and the ellipse with their verification by re-simulation."""
    spec = doc.get("specification") or {}
    names = _axis_names(doc)
    rows = []
    for name in ("box", "ellipse"):
        shape_ = spec.get(name)
        if not isinstance(shape_, dict):
            continue
        check = (spec.get("verification") or {}).get(name) or {}
        half = shape_.get("half_width") if name == "box" else shape_.get("half_extent")
        cells = [f"{fmt(c, '.4g')} ± {fmt(h, '.4g')}" for c, h in
                 zip(shape_.get("center") or [], half or [])]
        cells += [""] * (len(names) - len(cells))
        rows.append([name, *cells[:len(names)], fmt(check.get("verified", shape_.get("verified"))),
                     fmt(check.get("worst_clearance"), ".4f"),
                     fmt(check.get("worst_interior_batch"), ".4f"), fmt(check.get("simulations")),
                     fmt(check.get("scale"), ".3g")])
    headers = ["shape", *[f"{n} (centre ± half-width)" for n in names], "verified",
               "worst re-simulated clearance (m)", "worst inside, batch (m)", "re-simulations",
               "scale of the optimum"]
    return {"headers": headers, "rows": rows}


def shape(folder: Path, doc: dict) -> dict:
    """The envelope section's context (``envelope.html.j2``).

    Parameters
    ----------
    folder : Path
        The results folder.
    doc : dict
        ``envelope.json``.

    Returns
    -------
    dict
        The ``verdict``, the ``settings`` line and the tables as text.
    """
    batch = doc.get("batch") or {}
    return {"verdict": _verdict(doc), "settings": settings(doc), "axes": _axes(doc),
            "scenarios": _scenarios(doc), "specification": _specification(doc),
            "run": pairs([("cases", doc.get("cases")), ("batch step (s)", batch.get("max_step_s")),
                          ("threads", batch.get("threads")),
                          *timing_pairs(doc.get("timing_s") or {})])}
