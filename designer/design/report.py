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
from designer.problem.units import OBJECTIVE_UNITS

ACTIVE_TOL = 1e-4
"""A condition within this of its bound (m, or relative to the bound) is
active when the NLP gives it no multiplier (a design the simulator's polish
found)."""
MULTIPLIER_TOL = 1e-6
"""A multiplier is nonzero when moving the bound by 1 % of itself (at least
by 0.01 of its unit) would change the objective by more than this fraction
of it: the condition binds, whatever its slack (a back-off can lift a
clearance above its margin while the margin still drives the design)."""

_UNITS = {"clearance_margin": "m", "window_end": "m", "final_radial_gap": "m", "max_final_rate": "rad/s",
          "max_core_moment": "N m", "min_excursion_deg": "deg",
          "max_core_attitude_error_deg": "deg", "max_core_rate_error_deg_s": "deg/s"}


def binds(multiplier: float | None, slack: float, bound: float, objective: float) -> bool:
    """Whether a condition is active: its NLP multiplier is nonzero
    (:data:`MULTIPLIER_TOL`), or, without one, it is within
    :data:`ACTIVE_TOL` of its bound."""
    if multiplier is None:
        return bool(slack <= ACTIVE_TOL)
    change = abs(multiplier) * max(0.01 * abs(bound), 0.01)
    return bool(change > MULTIPLIER_TOL * max(abs(objective), 1e-12))


def multiplier_unit(objective: str, unit: str) -> str:
    """Unit of d(objective)/d(bound): the objective's per the bound's."""
    top = OBJECTIVE_UNITS.get(objective, "")
    return f"{top} per {unit}" if unit != "relative" else f"{top} per unit of the relative bound"


def conditions_report(problem, scenarios: list[dict], values: dict, multipliers: dict,
                      objective: float = 0.0) -> list:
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
        ``multiplier`` (objective units per unit of the bound, or None),
        ``multiplier_unit``. ``objective`` is the design's objective value,
        the scale against which a multiplier is nonzero (:func:`binds`).
    """
    spec = problem.design
    ev = Evaluator(problem, scenarios)
    conditions = ev.evaluate(values).conditions
    bounds = {"clearance_margin": ev.margin, "window_end": ev.margin,
              **spec.constraints.model_dump()}
    out = []
    for c, (s, name, j, _) in zip(conditions, ev.labels):
        bound = bounds[name]
        # the evaluator's rows are >= 0 when kept: metres, or relative to the bound
        if name in ("clearance_margin", "window_end", "final_radial_gap"):
            value = bound + c
        elif name == "min_excursion_deg":
            value = bound * (1 + c)
        else:
            value = bound * (1 - c)
        mult = multipliers.get((s, name, j))
        out.append({"condition": name, "scenario": s, "strapon": j, "bound": bound,
                    "value": float(value), "unit": _UNITS[name],
                    "active": binds(mult, c, bound, objective),
                    "multiplier": mult,
                    "multiplier_unit": multiplier_unit(spec.objective, _UNITS[name])})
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
            unit = OBJECTIVE_UNITS.get(str((summary.get("objective") or {}).get("name")), "")
            for flat in opt.get("flat_directions") or []:
                step = ", ".join(f"{name} {v:+.4g}" for name, v in flat["direction"].items() if v)
                within = f"{max(abs(x) for x in flat['objective_change']):.1e} {unit}".rstrip()
                out.append(f"  NOT UNIQUE: the objective and the active conditions are flat along "
                           f"({step}) per scaled unit (objective within {within} over "
                           f"+/-{flat['step_scaled']:g}); this design is one of a family")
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
        unit = active[0].get("multiplier_unit", "") if active else ""
        m = f", d(objective)/d(bound) = {sum(mult):.4g} {unit}".rstrip() if mult else ""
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


__all__ = ["conditions_report", "lines", "binds", "multiplier_unit", "ACTIVE_TOL", "MULTIPLIER_TOL"]
