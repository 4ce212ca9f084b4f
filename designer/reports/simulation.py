"""The simulation section of the report (``summary.json``): its numbers
shaped as text for ``simulation.html.j2``."""

from __future__ import annotations

from pathlib import Path

from designer.model.metrics import ZERO_FORCE, ZERO_MOMENT
from designer.reports.text import fmt, given, is_number, pairs, records, settings, verdict, zero_or


def _separating(doc: dict) -> list[dict]:
    return [s for s in doc.get("strapons", []) if isinstance(s, dict) and s.get("separating", True)]


def _first_contact(doc: dict) -> tuple[dict, dict] | None:
    """(strap-on, contact) of the earliest contact of a simulation, or None."""
    found = [(s["contact"]["time"], i, s, s["contact"]) for i, s in enumerate(_separating(doc))
             if isinstance(s.get("contact"), dict) and is_number(s["contact"].get("time"))]
    if not found:
        return None
    # times equal to round-off (symmetric strap-ons): the lower-numbered one
    _, _, strapon, contact = min(found, key=lambda f: (round(f[0], 9), f[1]))
    return strapon, contact


def _least_clearance(doc: dict) -> tuple[float, str, dict] | None:
    """(clearance, criterion, strap-on) of the least minimum clearance."""
    found = [(v, c, s) for s in _separating(doc) for c, v in (s.get("min_clearance") or {}).items()
             if is_number(v)]
    return min(found, key=lambda f: f[0]) if found else None


def _verdict(doc: dict) -> dict:
    outcome = str(doc.get("outcome", "unknown"))
    first = _first_contact(doc)
    if first is not None:
        strapon, c = first
        return verdict(f"{outcome.upper()}: first contact at t = {fmt(c['time'], '.4f')} s, "
                       f"strap-on {strapon.get('number', '?')}, {c.get('location', '?')} "
                       f"({c.get('criterion', '?')} criterion)", False)
    least = _least_clearance(doc)
    text = outcome.upper()
    if least is not None:
        v, crit, s = least
        t = (s.get("min_clearance_time") or {}).get(crit)
        text += (f": least clearance {fmt(v, '.4f')} m ({crit} criterion, strap-on "
                 f"{s.get('number', '?')}" + (f", t = {fmt(t, '.4f')} s" if is_number(t) else "")
                 + f"), margin {fmt(doc.get('margin'), 'g')} m")
    return verdict(text, {"clear": True, "collision": False}.get(outcome))


def _strapons(doc: dict) -> dict:
    """Least clearance per criterion and first contact of each separating strap-on."""
    strapons = _separating(doc)
    crits = list(doc.get("criteria") or (strapons[0].get("min_clearance", {}) if strapons else []))
    headers = ["strap-on", "azimuth (deg)"]
    for c in crits:
        headers += [f"{c} min (m)", f"{c} at t (s)"]
    headers.append("first contact")
    rows = []
    for s in strapons:
        row = [fmt(s.get("number")), fmt(s.get("azimuth_deg"), "g")]
        for c in crits:
            row += [fmt((s.get("min_clearance") or {}).get(c), ".4f"),
                    fmt((s.get("min_clearance_time") or {}).get(c), ".4f")]
        c = s.get("contact")
        row.append(f"{c.get('location', '?')} at {fmt(c.get('time'), '.4f')} s ({c.get('criterion', '?')})"
                   if isinstance(c, dict) else "none")
        rows.append(row)
    return {"headers": headers, "rows": rows}


def _contacts(doc: dict) -> list[list[str]]:
    return [[fmt(s.get("number")), crit, fmt(c.get("time"), ".4f"), fmt(c.get("location"))]
            for s in _separating(doc) for crit, c in (s.get("contacts") or {}).items()
            if isinstance(c, dict)]


def _final(doc: dict) -> list[list[str]]:
    rows = []
    for s in _separating(doc):
        f = s.get("final")
        if isinstance(f, dict):
            rows.append([fmt(s.get("number")), fmt(f.get("radial_velocity"), ".4g"),
                         fmt(f.get("velocity_relative_S"), ".4g"), fmt(f.get("rates"), ".4g"),
                         fmt(f.get("angles_deg"), ".4g"),
                         fmt(s.get("permissible_excursion_min_deg"), ".4g"),
                         fmt(s.get("permissible_excursion_min_time"), ".4f")])
    return rows


def _core(doc: dict) -> list[list[str]]:
    core = doc.get("core") or {}
    integ = doc.get("integration") or {}
    return pairs([
        ("peak mechanism moment on the core (N m)",
         zero_or(core.get("peak_disturbance_moment_magnitude"), ZERO_MOMENT)),
        ("peak mechanism force on the core (N)",
         zero_or(core.get("peak_disturbance_force_magnitude"), ZERO_FORCE)),
        ("least permissible core excursion (deg)", core.get("permissible_excursion_min_deg")),
        ("least permissible core excursion at t (s)",
         given(core.get("permissible_excursion_min_time"), ".4f")),
        ("least permissible core excursion set by strap-on", core.get("permissible_excursion_strapon")),
        *_control(core.get("control")),
        ("integration steps", integ.get("steps")),
        ("position error bound (m)", integ.get("position_error_estimate_m")),
        ("integration method", integ.get("method")),
    ])


def _control(c: dict | None) -> list[tuple]:
    """The core's control loop rows (docs/control.md), none under ideal control."""
    if c is None:
        return []
    saturated = ", ".join(f"axis {s['axis']} {s['start']:.3f}-{s['end']:.3f} s" for s in c["saturation"])
    return [
        ("core attitude error, peak (deg)", given(c["attitude_error_peak_deg"], ".4g")),
        ("core attitude error peak at t (s)",
         fmt(c["attitude_error_peak_time"], ".4f") + (" (still rising when the window ends)"
                                                      if c.get("error_rising_at_end") else "")),
        ("core rate error, peak (deg/s)", given(c["rate_error_peak_deg_s"], ".4g")),
        ("control moment, peak per axis (N m)",
         ", ".join("0" if abs(v) < ZERO_MOMENT else format(v, ".4g") for v in c["control_moment_peak"])),
        ("actuator saturation", saturated or "none"),
        ("peak error against the least permissible excursion",
         f"{c['excursion_verdict']}" + (f" (margin {c['excursion_margin_deg']:.4g} deg)"
                                        if c.get("excursion_margin_deg") is not None else "")),
    ]


def shape(folder: Path, doc: dict) -> dict:
    """The simulation section's context (``simulation.html.j2``).

    Parameters
    ----------
    folder : Path
        The results folder.
    doc : dict
        ``summary.json`` ({} when the folder has only the trajectory).

    Returns
    -------
    dict
        ``missing`` when there is no summary; else the ``verdict``, the
        ``settings`` line and the tables as text.
    """
    if not doc:
        return {"missing": True}
    attached = [str(s.get("number")) for s in doc.get("strapons", [])
                if isinstance(s, dict) and not s.get("separating", True)]
    events = doc.get("events")
    return {"missing": False, "verdict": _verdict(doc),
            "settings": settings(doc, (f"attached strap-ons {', '.join(attached)}",) if attached else ()),
            "strapons": _strapons(doc), "contacts": _contacts(doc), "final": _final(doc),
            "core": _core(doc),
            "events": records(events, {"time": ".4f"}, {"time": "time (s)"})
            if isinstance(events, list) and events else None}
