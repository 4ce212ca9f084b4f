"""Benchmark: designer's collocation solves, and single shooting with SLSQP.

Run ``python benchmarks/solve.py``. Prints each bundled design problem's
solve time (NLP build and IPOPT, verification included), and for the
thruster problem the time of what a user would otherwise write: single
shooting — designer's forward simulator inside
``scipy.optimize.minimize(method="SLSQP")``, the zone clearance at every
output sample of every scenario as constraints, finite-difference
gradients — run to the same optimum (objective within 1e-3 relative).
Timings are printed, never asserted.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
from scipy.optimize import minimize

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import designer  # noqa: E402
from designer.design.nlp import expand_linked  # noqa: E402
from designer.scenarios import expand  # noqa: E402
from designer.simulation import compiled_model, integrate  # noqa: E402

DESIGNS = ["config-a-thruster-design", "config-a-spring-design"]


def single_shooting(problem):
    """SLSQP over forward simulations; returns (objective, variables, time, simulations)."""
    spec = problem.design
    cm = compiled_model(problem)
    model = cm.model
    scen = expand(problem)
    names = [v.name for v in spec.variables]
    scale = np.array([v.scale or max(abs(v.lower), abs(v.upper)) for v in spec.variables])
    bounds = [(v.lower / s, v.upper / s) for v, s in zip(spec.variables, scale)]
    margin = spec.margin if spec.margin is not None else problem.clearance.margin
    count = [0]

    def values(z):
        return expand_linked(spec.variables, dict(zip(names, z * scale)))

    def clearance(z):
        out = []
        for sv in scen:
            traj = integrate(cm, model.parameter_vector({**values(z), **sv}))
            c = traj.evaluate("clearance_zone", traj.samples)[0]
            out.append(c[:, [j - 1 for j in model.separating]].min(axis=1) - margin)
            count[0] += 1
        return np.concatenate(out)

    def impulse(z):
        v = values(z)
        p = model.parameter_vector(v)
        return len(model.separating) * sum(
            model.value(p, f"mechanism.thrusters.{k}.thrust")
            * (model.value(p, f"mechanism.thrusters.{k}.burn.1") - model.value(p, f"mechanism.thrusters.{k}.burn.0"))
            for k in range(len(model.thrusters)))

    z0 = np.array([problem.design.variables[i].initial if problem.design.variables[i].initial is not None
                   else model.value(model.p_nominal, n) for i, n in enumerate(names)]) / scale
    ref = impulse(z0)
    tic = time.perf_counter()
    res = minimize(lambda z: impulse(z) / ref, z0, method="SLSQP", bounds=bounds,
                   constraints=[{"type": "ineq", "fun": clearance}],
                   options={"maxiter": 200, "ftol": 1e-10})
    return impulse(res.x), dict(zip(names, res.x * scale)), time.perf_counter() - tic, count[0]


def main():
    print(f"{'design problem':<32}{'status':>10}{'verified':>10}{'objective':>14}{'solve [s]':>11}{'ipopt [s]':>11}")
    results = {}
    for name in DESIGNS:
        path = HERE.parent / "problems" / f"{name}.toml"
        if not path.exists():
            continue
        problem = designer.load_problem(path)
        tic = time.perf_counter()
        r = designer.solve(problem)
        wall = time.perf_counter() - tic
        s = r.summary
        results[name] = (s, wall)
        print(f"{name:<32}{s['status']:>10}{str(s['verified']):>10}{s['objective']['value']:>14.6g}"
              f"{wall:>11.2f}{s['solver']['wall_time_s']:>11.2f}")
    name = "config-a-thruster-design"
    s, wall = results[name]
    J, variables, t_ss, sims = single_shooting(designer.load_problem(HERE.parent / "problems" / f"{name}.toml"))
    rel = abs(J - s["objective"]["value"]) / s["objective"]["value"]
    print()
    print(f"single shooting + SLSQP on {name}: objective {J:.6g} ({rel:.1e} from collocation), "
          f"{t_ss:.2f} s, {sims} simulations")
    print(f"ratio shooting time / collocation solve time = {t_ss / wall:.2f}x (target >= 20x); "
          f"collocation solve {wall:.2f} s (target <= 3 s)")


if __name__ == "__main__":
    main()
