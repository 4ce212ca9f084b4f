"""What binds a design, and the lines that say so.

:func:`conditions_report` gives every condition of the design — each
scenario's clearance margin and each ``[design.constraints]`` entry per
strap-on — with the value the re-simulation achieves, whether it is
active, and the NLP's multiplier (d objective / d bound). :func:`lines`
turns a ``design.json`` document's optimality and conditions into the
summary lines the command line prints.
"""

from __future__ import annotations

from designer.design.evaluate import Evaluator
from designer.problem.scenarios import label

ACTIVE_TOL = 1e-4
"""A condition within this of its bound (m, or relative to the bound) is active."""

_UNITS = {"clearance_margin": "m", "final_radial_gap": "m", "max_final_rate": "rad/s",
          "max_core_moment": "N m", "min_excursion_deg": "deg"}


def conditions_report(problem, scenarios: list[dict], values: dict, multipliers: dict) -> list:
    """Every condition of the design ``values`` (name -> value), simulated.

    Parameters
    ----------
    multipliers : dict
        (scenario, condition, strap-on or None) -> d(objective)/d(bound)
        from the NLP (:attr:`NLPSolution.condition_multipliers`); a
        strap-on that a ring copy stands for has none.

    Returns
    -------
    list of dict
        ``condition``, ``scenario`` (index), ``strapon`` (None for the
        core's), ``bound`` and ``value`` (in ``unit``), ``active``,
        ``multiplier`` (objective units per unit of the bound, or None).
    """
    spec = problem.design
    ev = Evaluator(problem, scenarios)
    conditions = ev.evaluate(values).conditions
    bounds = {"clearance_margin": ev.margin, **spec.constraints.model_dump()}
    out = []
    for c, (s, name, j, _) in zip(conditions, ev.labels):
        bound = bounds[name]
        # the evaluator's rows are >= 0 when kept: metres, or relative to the bound
        if name in ("clearance_margin", "final_radial_gap"):
            value = bound + c
        elif name == "min_excursion_deg":
            value = bound * (1 + c)
        else:
            value = bound * (1 - c)
        mult = multipliers.get((s, name, j))
        out.append({"condition": name, "scenario": s, "strapon": j, "bound": bound,
                    "value": float(value), "unit": _UNITS[name],
                    "active": bool(c <= ACTIVE_TOL),
                    "multiplier": mult})
    return out


def lines(summary: dict) -> list[str]:
    """The optimality and binding-condition lines of a design's summary
    (``design.json`` as a dict), for the command line."""
    out = []
    opt = summary.get("optimality")
    if opt is not None:
        if opt.get("certified"):
            out.append(f"  optimality: certified on the simulator (best improvement found "
                       f"{opt['best_improvement_found']:.3%} <= {opt['threshold']:.1%}, "
                       f"{opt['evaluations']} simulations)")
        elif opt.get("best_improvement_found") is not None:
            out.append(f"  optimality: NOT certified: the simulator found a design "
                       f"{opt['best_improvement_found']:.3%} better "
                       f"({opt['evaluations']} simulations)")
        else:
            out.append(f"  optimality: not checked ({opt['method']})")
    conditions = summary.get("conditions", [])
    scenarios = summary.get("scenarios", [])
    for name in dict.fromkeys(c["condition"] for c in conditions):
        rows = [c for c in conditions if c["condition"] == name]
        tight = min(rows, key=lambda c: _slack(c))
        active = [c for c in rows if c["active"]]
        where = _where(tight, scenarios)
        mult = [c["multiplier"] for c in active if c["multiplier"] is not None]
        m = f", d(objective)/d(bound) = {sum(mult):.4g}" if mult else ""
        state = f"active in {len(active)} of {len(rows)}" if active else "inactive"
        out.append(f"  {name} (bound {tight['bound']:g} {tight['unit']}): tightest "
                   f"{tight['value']:.4f} {tight['unit']} ({where}); {state}{m}")
    return out


def _slack(c: dict) -> float:
    sign = 1.0 if c["condition"] in ("clearance_margin", "final_radial_gap",
                                     "min_excursion_deg") else -1.0
    return sign * (c["value"] - c["bound"]) / max(abs(c["bound"]), 1e-12)


def _where(c: dict, scenarios: list) -> str:
    values = scenarios[c["scenario"]]["values"] if c["scenario"] < len(scenarios) else None
    who = f"strap-on {c['strapon']}, " if c["strapon"] is not None else ""
    return f"{who}scenario {label(values or {})}"


__all__ = ["conditions_report", "lines", "ACTIVE_TOL"]
