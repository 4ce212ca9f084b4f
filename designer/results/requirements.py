"""The requirements table an engineer signs: every requirement the problem
file states, against the value the run achieved (docs/conventions.md §5,
"requirements").

Each row is a dict with ``name`` (what is required), ``value`` (what the
run achieved), ``limit`` (the bound), ``unit``, ``margin`` (how far the
value is on the right side of the limit, in ``unit``; negative when it
fails), ``pass`` (true, false, or null when the run cannot tell) and
``where`` (the strap-on, scenario or time that sets the value). A failed
requirement comes first, then the undecided, then the met. Only what the
file states is listed: the clearance margin of each criterion (and of the
design's), the separation's completion, the ``[design.constraints]``
entries and a reliability requirement's probability of contact.
"""

from __future__ import annotations

import math

from designer.problem.scenarios import label
from designer.results.numbers import ROUNDING, denoise, denoise_margin

# A value within ROUNDING of its limit (relative, above 1) is on it: it
# passes, and its margin prints as 0. The design verification holds every
# [design.constraints] entry to 1e-6 of its bound (docs/design.md): a design
# on its bound is met, not failed by rounding.

_CONSTRAINTS = {  # [design.constraints] key -> (name, unit, sense)
    "final_radial_gap": ("radial gap at the window's end", "m", ">="),
    "max_final_rate": ("body rate at the window's end", "rad/s", "<="),
    "max_core_moment": ("peak core moment", "N m", "<="),
    "min_excursion_deg": ("permissible core excursion", "deg", ">="),
    "max_core_attitude_error_deg": ("peak core attitude error", "deg", "<="),
    "max_core_rate_error_deg_s": ("peak core rate error", "deg/s", "<="),
}


def requirement(name: str, value, limit, unit: str, sense: str, where: str | None = None) -> dict:
    """One row: ``value`` against ``limit`` (``sense`` ">=" or "<=")."""
    if value is None or limit is None or (isinstance(value, float) and math.isnan(value)):
        margin, ok = None, None
    else:
        margin = float(value - limit) if sense == ">=" else float(limit - value)
        ok = bool(margin >= -ROUNDING * max(1.0, abs(float(limit))))
    return {"name": f"{name} {'≥' if sense == '>=' else '≤'} {_number(limit)} {unit}".rstrip(),
            "value": value, "limit": limit, "unit": unit, "margin": margin, "pass": ok,
            "where": where}


def ordered(rows: list[dict]) -> list[dict]:
    """Failed first, then undecided, then met (each group in file order)."""
    rank = {False: 0, None: 1, True: 2}
    return sorted(rows, key=lambda r: rank[r["pass"]])


def of_simulation(summary: dict) -> list[dict]:
    """A simulation's requirements: each criterion's least clearance of the
    separating strap-ons over the window against the margin, and the
    separation complete (docs/conventions.md §3)."""
    rows = []
    margin = summary["margin"]
    for c in summary["criteria"]:
        values = [(e["min_clearance"].get(c), e["number"], (e.get("min_clearance_time") or {}).get(c))
                  for e in summary["strapons"] if e["separating"]]
        values = [v for v in values if v[0] is not None]
        if not values:
            rows.append(requirement(f"clearance ({c})", None, margin, "m", ">="))
            continue
        least, j, t = min(values, key=lambda v: v[0])
        rows.append(requirement(f"clearance ({c})", float(least), margin, "m", ">=",
                                f"strap-on {j}" + (f" at {t:.4f} s" if t is not None else "")))
    control = (summary.get("core") or {}).get("control")
    if control is not None and control.get("permissible_excursion_min_deg") is not None:
        # docs/control.md: the core's peak error within its least permissible excursion
        rising = "; the error still rises when the window ends" if control.get("error_rising_at_end") else ""
        rows.append(requirement("core attitude error within the permissible excursion",
                                float(control["attitude_error_peak_deg"]),
                                float(control["permissible_excursion_min_deg"]), "deg", "<=",
                                f"peak at {control['attitude_error_peak_time']:.4f} s{rising}"))
    rows.append(_completion(summary.get("outcome"), (summary.get("completion") or {}).get("reason")))
    return ordered(rows)


def _completion(outcome: str | None, reason: str | None = None) -> dict:
    verdicts: dict[str | None, bool] = {"clear": True, "collision": False, "inconclusive": False}
    ok = verdicts.get(outcome)
    return {"name": "separation complete without contact", "value": outcome, "limit": "clear",
            "unit": "", "margin": None, "pass": ok, "where": reason}


def of_design(summary: dict) -> list[dict]:
    """A design's requirements, from ``design.json``: the tightest
    re-simulated value of each condition the file states (the design
    margin of its criteria, each ``[design.constraints]`` entry) over the
    scenarios and strap-ons, the separation complete in every scenario, and
    a reliability requirement's certified probability of contact."""
    rows = []
    labels = [s.get("label") or label(s.get("values") or {}) for s in summary.get("scenarios") or []]
    worst: dict = {}
    for c in summary.get("conditions") or []:
        name = c["condition"]
        if name != "clearance_margin" and name not in _CONSTRAINTS:
            continue  # a condition of the method (window_end), not of the file
        sense = ">=" if name in ("clearance_margin", "final_radial_gap", "min_excursion_deg") else "<="
        slack = (c["value"] - c["bound"]) if sense == ">=" else (c["bound"] - c["value"])
        if name not in worst or slack < worst[name][0]:
            worst[name] = (slack, c, sense)
    for name, (_, c, sense) in worst.items():
        where = ", ".join(x for x in (f"strap-on {c['strapon']}" if c.get("strapon") else None,
                                      labels[c["scenario"]] if c.get("scenario") is not None
                                      and c["scenario"] < len(labels) else None) if x)
        if name == "clearance_margin":
            title, unit = f"clearance ({', '.join(summary.get('criteria') or [])})", "m"
        else:
            title, unit = _CONSTRAINTS[name][0], c.get("unit") or _CONSTRAINTS[name][1]
            if unit == "relative":
                unit = _CONSTRAINTS[name][1]
        rows.append(requirement(title, float(c["value"]), float(c["bound"]), unit, sense, where or None))
    complete = [s.get("separation_complete_sim") for s in summary.get("scenarios") or []]
    if complete:
        bad = [labels[i] for i, ok in enumerate(complete) if ok is False]
        ok = None if any(v is None for v in complete) else not bad
        rows.append({"name": "separation complete in every scenario",
                     "value": f"{sum(v is True for v in complete)} of {len(complete)}",
                     "limit": f"{len(complete)} of {len(complete)}", "unit": "", "margin": None,
                     "pass": ok, "where": ", ".join(bad) or None})
    rel = summary.get("reliability")
    if rel:
        cert = rel.get("certificate") or {}
        conf = rel.get("confidence")  # the loop's: each certificate is at a split share of it
        rows.append(requirement(f"P(contact) at {100 * conf:.0f} % confidence" if conf else "P(contact)",
                                cert.get("upper_bound"), rel["max_probability"], "", "<=",
                                f"{cert.get('failures')} contacts in {cert.get('samples')} fresh samples"
                                if cert else None))
        rows[-1]["pass"] = bool(rel.get("certified")) if cert else None
    return ordered(rows)


def of_montecarlo(doc: dict, max_probability: float | None = None) -> list[dict]:
    """A Monte Carlo run's requirement: P(contact) (the upper end of its
    95 % interval) against the file's ``max_probability`` when it states
    one (``[design.reliability]``); without one the row has no limit."""
    hi = (doc.get("ci95") or [None, None])[1]
    crit = ", ".join(doc.get("criteria") or [])
    row = requirement(f"P(contact, {crit}) upper 95 %", hi, max_probability, "", "<=",
                      f"{doc.get('collisions')} contacts in {doc.get('samples')} samples")
    if max_probability is None:
        row["name"] = f"P(contact, {crit}) upper 95 % (no limit stated)"
    return [row]


def of_comparison(doc: dict) -> list[dict]:
    """Each design's requirements in a comparison: its least clearance of
    each criterion over its scenarios against its margin, and every
    scenario's separation complete without contact."""
    rows = []
    for d in doc.get("designs") or []:
        for c in d.get("criteria") or doc.get("criteria") or []:
            vals = [(s["min_clearance"][c]["value"], s["label"]) for s in d["scenarios"]
                    if (s.get("min_clearance") or {}).get(c) and s["min_clearance"][c].get("value") is not None]
            if vals:
                least, where = min(vals)
                rows.append(requirement(f"{d['name']}: clearance ({c})", float(least), d["margin"], "m",
                                        ">=", where))
        outcomes = [s.get("outcome") for s in d["scenarios"]]
        bad = [s["label"] for s in d["scenarios"] if s.get("outcome") != "clear"]
        rows.append({"name": f"{d['name']}: separation complete without contact",
                     "value": f"{outcomes.count('clear')} of {len(outcomes)} clear",
                     "limit": f"{len(outcomes)} of {len(outcomes)}", "unit": "", "margin": None,
                     "pass": not bad, "where": ", ".join(bad) or None})
    return ordered(rows)


def lines(rows: list[dict]) -> list[str]:
    """The console table: one line per requirement, failed first."""
    if not rows:
        return []
    out = ["  requirements (failed first):"]
    for r in rows:
        mark, name, value, margin, where = cells(r)
        out.append(f"    {mark}  {name}: {value}" + (f"  margin {margin}" if margin else "")
                   + (f"  ({where})" if where else ""))
    return out


def cells(row: dict) -> list[str]:
    """A requirement as text: verdict (PASS, FAIL, ----), name, value and
    margin with their unit (below its noise, or within :data:`ROUNDING` of
    the limit, as 0), and where; "" for a missing margin or place."""
    mark = {True: "PASS", False: "FAIL", None: "----"}[row["pass"]]
    value = f"{_number(row['value'], row['unit'])} {row['unit']}".rstrip()
    margin = "" if row["margin"] is None else f"{_number(_margin(row), row['unit'])} {row['unit']}".rstrip()
    return [mark, row["name"], value, margin, row.get("where") or ""]


def _margin(row: dict) -> float:
    """A row's margin as printed: 0 within :data:`ROUNDING` of the limit."""
    limit = row["limit"] if isinstance(row["limit"], (int, float)) else 0.0
    return denoise_margin(row["margin"], limit)


def _number(v, unit: str = "") -> str:
    """A number as the table prints it, below its unit's noise as 0
    (:func:`designer.results.numbers.denoise`)."""
    if v is None:
        return "n/a"
    if isinstance(v, str):
        return v
    v = denoise(v, unit)
    return f"{v:.4g}" if abs(v) >= 1e-3 or v == 0 else f"{v:.3e}"


__all__ = ["cells", "lines", "of_comparison", "of_design", "of_montecarlo", "of_simulation", "ordered",
           "requirement"]
