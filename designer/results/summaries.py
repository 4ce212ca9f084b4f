"""The key numbers of each result document, for a result's one-line
``repr`` and its notebook table (``_repr_html_``): ``design.json``
(with ``reliability`` or without), ``montecarlo.json``, ``envelope.json``
and ``comparison.json``. Every number carries its unit and is printed by
the console's rule (:mod:`designer.results.numbers`).
"""

from __future__ import annotations

from designer.problem.units import OBJECTIVE_UNITS
from designer.problem.units import unit as path_unit
from designer.results.display import key_values, one_line, requirements_table, table
from designer.results.numbers import number


def _unit(path: str) -> str:
    try:
        return path_unit(path)
    except KeyError:
        return ""


def _met(document: dict) -> str:
    """``3 of 4 requirements met`` (and how many failed)."""
    rows = document.get("requirements") or []
    met = sum(r["pass"] is True for r in rows)
    failed = sum(r["pass"] is False for r in rows)
    return f"{met} of {len(rows)} requirements met" + (f", {failed} FAILED" if failed else "")


# --------------------------------------------------------------------------
# design.json


def _objective(summary: dict) -> str:
    o = summary["objective"]
    value = o.get("value_sim") if o.get("value_sim") is not None else o["value"]
    return f"{o['name']} = {number(value, OBJECTIVE_UNITS.get(o['name'], ''), '.6g')}"


def _certified(summary: dict) -> str:
    return "certified" if (summary.get("optimality") or {}).get("certified") else "not certified"


def design_repr(summary: dict, kind: str = "DesignResult") -> str:
    """One line: status, verification, certificate, objective (with its
    unit), variables, scenarios and requirements."""
    s = summary
    return one_line(kind, f"{s['problem']}: {s['status']}, "
                          f"{'verified' if s['verified'] else 'not verified'}, {_certified(s)}; "
                          f"{_objective(s)}, {len(s['variables'])} variables, "
                          f"{len(s['scenarios'])} scenarios; {_met(s)}")


def design_rows(summary: dict) -> list[tuple[str, str]]:
    """(quantity, value) rows: the verdicts, the objective and each design
    variable with its unit."""
    s = summary
    rows = [("status", f"{s['status']}, {'verified' if s['verified'] else 'NOT verified'} by "
                       f"simulation, optimality {_certified(s)}"),
            ("objective", f"{_objective(s)} ({s['objective']['scenario']} scenario)"),
            ("margin", number(s.get("margin"), "m", "g"))]
    rows += [(path, number(v, _unit(path), ".6g")) for path, v in s["variables"].items()]
    return rows + [("scenarios", str(len(s["scenarios"]))), ("requirements", _met(s))]


def design_html(summary: dict) -> str:
    """A notebook's table of a design, then its requirements."""
    return key_values(f"{summary['problem']}: design", design_rows(summary)) + \
        requirements_table(summary.get("requirements") or [])


def reliability_repr(summary: dict) -> str:
    """One line of a reliability-based design: its verdict, the certified
    upper bound of P(contact) against the requirement, and the objective."""
    rel = summary["reliability"]
    cert = rel.get("certificate") or {}
    bound = f"upper bound {number(cert.get('upper_bound'))}" if cert else "no certificate"
    return one_line("ReliableDesign", f"{summary['problem']}: "
                                      f"{'CERTIFIED' if rel['certified'] else 'NOT certified'} "
                                      f"P(contact) <= {rel['max_probability']:g} at "
                                      f"{100 * rel['confidence']:.0f} % confidence ({bound}); "
                                      f"{_objective(summary)}, {summary['status']}; {_met(summary)}")


def reliability_html(summary: dict) -> str:
    """The design's table with the reliability requirement's rows."""
    rel = summary["reliability"]
    cert = rel.get("certificate") or {}
    price = rel.get("price") or {}
    unit = OBJECTIVE_UNITS.get(summary["objective"]["name"], "")
    rows = design_rows(summary) + [
        ("reliability", f"P(contact) <= {rel['max_probability']:g} at {100 * rel['confidence']:.0f} % "
                        f"confidence: {'CERTIFIED' if rel['certified'] else 'NOT certified'}"),
        ("certificate", f"{cert.get('failures')} contacts in {cert.get('samples')} fresh samples, upper "
                        f"bound {number(cert.get('upper_bound'))}" if cert else "none"),
        ("price of reliability", f"{number(price.get('objective'), unit, '.6g')} against "
                                 f"{number(price.get('scenario_robust'), unit, '.6g')} scenario-robust")]
    return key_values(f"{summary['problem']}: reliability-based design", rows) + \
        requirements_table(summary.get("requirements") or [])


# --------------------------------------------------------------------------
# montecarlo.json


def montecarlo_repr(doc: dict) -> str:
    """One line: samples, P(collision) and its 95 % interval, inconclusive."""
    lo, hi = doc["ci95"]
    return one_line("MonteCarloResult", f"{doc['problem']}: {doc['samples']} samples, P(collision) = "
                                        f"{doc['p_collision']:.4g} [{lo:.3g}, {hi:.3g}] (95 %), "
                                        f"{doc.get('inconclusive', 0)} inconclusive")


def montecarlo_html(doc: dict) -> str:
    """Samples, P(collision), per criterion, clearance quantiles and the
    peak core moment, then the requirements."""
    lo, hi = doc["ci95"]
    q = doc.get("min_clearance_quantiles") or {}
    m = doc.get("core_moment_peak") or {}
    rows = [("samples", f"{doc['samples']} (seed {doc['seed']})"),
            ("criteria", f"{', '.join(doc['criteria'])}; margin {number(doc['margin'], 'm', 'g')}"),
            ("P(collision)", f"{doc['p_collision']:.4g} ({doc['collisions']} of {doc['samples']}), "
                             f"95 % [{lo:.3g}, {hi:.3g}]"),
            ("inconclusive", str(doc.get("inconclusive", 0)))]
    rows += [(f"collisions ({c})", f"{v['collisions']}, 95 % [{v['ci95'][0]:.3g}, {v['ci95'][1]:.3g}]")
             for c, v in (doc.get("per_criterion") or {}).items()]
    rows += [(f"least clearance, quantile {k}", number(q[k], "m", ".4f"))
             for k in ("0.001", "0.01", "0.5") if k in q]
    if m:
        rows.append(("peak core moment, max", number(m.get("max"), "N m")))
    return key_values(f"{doc['problem']}: Monte Carlo", rows) + \
        requirements_table(doc.get("requirements") or [])


# --------------------------------------------------------------------------
# envelope.json


def envelope_repr(doc: dict) -> str:
    """One line: the grid, scenarios, common safe share, specification."""
    spec = doc["specification"]
    return one_line("EnvelopeResult", f"{doc['problem']}: {len(doc['axes'][0]['values'])} x "
                                      f"{len(doc['axes'][1]['values'])} points, {len(doc['scenarios'])} "
                                      f"scenarios, common safe {100 * doc['common_safe_fraction']:.1f} %, "
                                      f"specification {'verified' if spec.get('verified') else 'not verified'}")


def envelope_html(doc: dict) -> str:
    """The grid, each scenario's safe share and the specification box."""
    axes = doc["axes"]
    rows = [(f"axis {k + 1}", f"{ax['path']}: {len(ax['values'])} points, "
                              f"{number(ax['values'][0], _unit(ax['path']), '.6g')} to "
                              f"{number(ax['values'][-1], _unit(ax['path']), '.6g')}")
            for k, ax in enumerate(axes)]
    rows += [(f"safe: {sc['label']}", f"{100 * sc['safe_fraction']:.1f} % of the grid")
             for sc in doc["scenarios"]]
    rows.append(("safe in every scenario", f"{100 * doc['common_safe_fraction']:.1f} %"))
    spec = doc["specification"]
    if "box" in spec:
        box = spec["box"]
        rows += [(f"box: {ax['path']}", f"{number(box['center'][k], _unit(ax['path']), '.6g')} +/- "
                                        f"{number(box['half_width'][k], _unit(ax['path']))}")
                 for k, ax in enumerate(axes)]
        rows.append(("specification", f"{'VERIFIED' if spec.get('verified') else 'NOT verified'}, worst "
                                      f"clearance {number(spec.get('worst_clearance'), 'm', '.4f')}"))
    else:
        rows.append(("specification", str(spec.get("status"))))
    return key_values(f"{doc['problem']}: envelope (margin {number(doc['margin'], 'm', 'g')})", rows)


# --------------------------------------------------------------------------
# comparison.json


def comparison_repr(doc: dict) -> str:
    """One line: designs, runs, how many miss their margin and the most
    robust (its robustness margin)."""
    designs = doc["designs"]
    runs = sum(len(d["scenarios"]) for d in designs)
    best = max(designs, key=lambda d: d["robustness"]["robustness_margin"])
    miss = sum(d["robustness"]["robustness_margin"] < 0 for d in designs)
    return one_line("ComparisonResult", f"of {len(designs)} designs, {runs} runs; {miss} miss their margin; "
                                        f"most robust {best['name']} "
                                        f"({best['robustness']['robustness_margin']:+.3g} m)")


def comparison_html(doc: dict) -> str:
    """One row per design: file, mechanism, scenarios, worst clearance and
    robustness margin, then the requirements."""
    unit = "m"
    rows = [[d["name"], d["file"], d["mechanism"], str(len(d["scenarios"])),
             number(d["robustness"]["worst_min_clearance"], unit, ".4f"),
             number(d["margin"], unit, "g"), number(d["robustness"]["robustness_margin"], unit, "+.3g")]
            for d in doc["designs"]]
    return (f"<p><b>comparison of {len(doc['designs'])} designs</b></p>"
            + table(["design", "file", "mechanism", "scenarios", "worst min clearance", "margin",
                     "robustness margin"], rows)
            + requirements_table(doc.get("requirements") or []))


__all__ = ["comparison_html", "comparison_repr", "design_html", "design_repr", "envelope_html",
           "envelope_repr", "montecarlo_html", "montecarlo_repr", "reliability_html", "reliability_repr"]
