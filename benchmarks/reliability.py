"""Reliability benchmark (issue 12): designer's reliability-based design
against what an engineer does today, in one run, and the rare-event
estimate at P <= 1e-6.

1. designer: ``reliable_solve`` of ``problems/config-a-thruster-reliability.toml``
   (P(contact) <= 1.35e-3 at 90 %), certificate included.
2. Baseline: raise the design margin of the scenario-robust problem step by
   step (5 mm), re-solve and re-run the Monte Carlo (the same sample count
   as designer's certificate) until the one-sided bound holds or the NLP
   has no verified optimum.
3. Subset simulation of ``problems/config-a-thruster-rare.toml``: its
   estimate, CoV, separations and time (goal: P <= 1e-6 to CoV <= 0.3 in
   <= 60 s).

Separations are the Monte Carlo samples plus the single-case simulations
of each solve's verification. Run: ``python benchmarks/reliability.py``.
"""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import designer  # noqa: E402  (after the path insert)
from designer.problem.load import problem_from_dict  # noqa: E402
from designer.problem.paths import editable_data, set_path  # noqa: E402
from designer.studies import reliability  # noqa: E402
from designer.studies.rare_events import rare_event  # noqa: E402

PROBLEMS = HERE.parent / "problems"
STEP = 0.005  # m, the baseline's margin step
TARGET_S = 30.0  # s, the bound on designer's whole reliability solve, certificate included


def _designer():
    problem = designer.load_problem(PROBLEMS / "config-a-thruster-reliability.toml")
    start = time.perf_counter()
    result = reliability.reliable_solve(problem)
    wall = time.perf_counter() - start
    rel = result.summary["reliability"]
    # every iteration's Monte Carlo and certificate (when run), and its verification
    seps = sum(h.get("samples", 0) + (h.get("certificate") or {}).get("samples", 0)
               + len(h.get("design_points", [])) + 3 for h in rel["history"])
    return {"objective": result.summary["objective"]["value"], "certified": rel["certified"],
            "bound": rel["certificate"]["upper_bound"] if rel["certificate"] else rel["best_upper_bound"],
            "separations": seps, "wall_s": wall, "designs": len(rel["history"])}


def _baseline():
    problem = designer.load_problem(PROBLEMS / "config-a-thruster-reliability.toml")
    req = problem.design.reliability
    n = max(req.samples or problem.dispersion_spec().samples,
            reliability.zero_failure_samples(req.max_probability, req.confidence))
    margin = problem.design.margin
    start = time.perf_counter()
    seps, designs, best, certified, objective = 0, 0, None, False, None
    while True:
        data = set_path(editable_data(problem), "design.margin", margin)
        data["design"].pop("reliability")
        result = designer.solve(problem_from_dict(data, source=problem.source))
        designs += 1
        seps += 3
        if result.summary["status"] != "optimal" or not result.summary["verified"]:
            break
        a = reliability.assess(result.optimum, req, n, problem.dispersion_spec().seed)
        seps += n
        best = a.upper_bound if best is None else min(best, a.upper_bound)
        if a.upper_bound <= req.max_probability:
            certified, objective = True, result.summary["objective"]["value"]
            break
        margin += STEP
    return {"objective": objective, "certified": certified, "bound": best, "separations": seps,
            "wall_s": time.perf_counter() - start, "designs": designs, "last_margin": margin}


def main() -> None:
    ours, base = _designer(), _baseline()
    print("reliability-based design of config-a-thruster-reliability (P(contact) <= 1.35e-3 at 90 %)")
    print(f"  {'':<28} {'certified':>9} {'objective N s':>14} {'bound':>10} {'designs':>8} "
          f"{'separations':>12} {'wall s':>8}")
    for name, r in (("designer (design points)", ours), ("baseline (margin + 5 mm)", base)):
        obj = f"{r['objective']:.6g}" if r["objective"] is not None else "-"
        bound = f"{r['bound']:.3g}" if r["bound"] is not None else "-"
        print(f"  {name:<28} {str(r['certified']):>9} {obj:>14} {bound:>10} {r['designs']:>8} "
              f"{r['separations']:>12} {r['wall_s']:>8.1f}")
    print(f"  designer: {ours['wall_s']:.1f} s, {ours['wall_s'] / TARGET_S:.2f} x the issue's "
          f"{TARGET_S:.0f} s target ({'met' if ours['wall_s'] <= TARGET_S else 'NOT met'}), "
          f"{ours['wall_s'] / base['wall_s']:.2f} x the baseline's time, "
          f"{ours['separations'] / base['separations']:.2f} x its separations "
          f"(load average {os.getloadavg()[0]:.1f} at the end)")
    if not base["certified"]:
        print(f"  baseline: no verified optimum at margin {base['last_margin']:.3f} m before the bound "
              "held (the strap-ons start 0.1 m from the core)")
    problem = designer.load_problem(PROBLEMS / "config-a-thruster-rare.toml")
    doc = rare_event(problem, "subset")
    print(f"rare event (config-a-thruster-rare, subset): P = {doc['probability']:.3g}, CoV "
          f"{doc['cov']:.3f}, {doc['separations']} separations, {doc['wall_time_s']:.1f} s "
          f"(goal P <= 1e-6 to CoV <= 0.3 in <= 60 s)")


if __name__ == "__main__":
    main()
