"""Benchmark: designer's collocation solves, and single shooting with SLSQP.

Run ``python benchmarks/solve.py``. Prints each bundled design problem's
solve time (NLP build and IPOPT, verification included), and for the two
Configuration A problems the time of what a user would otherwise write:
single shooting — designer's forward simulator inside
``scipy.optimize.minimize(method="SLSQP")``, the zone clearance (and the
end gap) at every output sample of every scenario as constraints, the peak
moment in epigraph form, finite-difference gradients — and the objective
it reaches beside the collocation's (re-simulated for the peak moment).
Then, for every bundled design (``--quick``: the two Configuration A
ones), side by side in the same run: designer's wall time, verified
objective, certificate and starts used, against a derivative-free peer —
scipy's COBYLA over the forward simulator with the exact criteria
(designer.design.evaluate.Evaluator: the same bounds, margins and
``[design.constraints]``), a fixed budget of :data:`PEER_BUDGET`
evaluations, started from the problem's values — and the ratio of their
times. Timings are printed, never asserted.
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
from designer.design.nlp import expand_linked, surface_gap  # noqa: E402
from designer.problem.scenarios import expand  # noqa: E402
from designer.simulation.trajectory import compiled_model, integrate  # noqa: E402

DESIGNS = ["config-a-thruster-design", "config-a-spring-design"]
ALL_DESIGNS = DESIGNS + ["six-strapon-spring-design", "eight-strapon-spring-design"]
PEER_BUDGET = 400
"""Evaluations (each simulates every scenario) COBYLA may spend."""


def cobyla_peer(problem, budget: int = PEER_BUDGET):
    """COBYLA over the simulator: the objective and every condition of
    the Evaluator (>= 0 when kept) and the bounds, in scaled variables.
    Returns (best feasible objective or None, time [s], evaluations)."""
    from designer.design.evaluate import Evaluator
    from designer.problem.paths import numeric_leaves, problem_data

    spec = problem.design
    leaves = numeric_leaves(problem_data(problem))
    names = [v.name for v in spec.variables]
    x0 = np.array([v.initial if v.initial is not None else leaves[v.name] for v in spec.variables])
    scale = np.array([v.scale or max(abs(v.lower), abs(v.upper), abs(x), 1e-9)
                      for v, x in zip(spec.variables, x0)])
    lo = np.array([v.lower for v in spec.variables]) / scale
    up = np.array([v.upper for v in spec.variables]) / scale
    ev = Evaluator(problem, expand(problem))
    best = [None]
    cache = {}

    def run(z):
        key = tuple(np.round(z, 15))
        if key not in cache:
            J, c = ev(dict(zip(names, np.clip(z, lo, up) * scale)))
            cache[key] = (J, c)
            if (not len(c) or c.min() >= 0) and (best[0] is None or J < best[0]):
                best[0] = J
        return cache[key]

    J0 = abs(run(x0 / scale)[0]) or 1.0
    cons = [{"type": "ineq", "fun": lambda z: run(z)[1]},
            {"type": "ineq", "fun": lambda z: np.concatenate([z - lo, up - z])}]
    tic = time.perf_counter()
    minimize(lambda z: run(z)[0] / J0, x0 / scale, method="COBYLA", constraints=cons,
             options={"maxiter": budget, "rhobeg": 0.1, "tol": 1e-6})
    return best[0], time.perf_counter() - tic, len(cache)


def peer_table(names):
    """designer against COBYLA on each design, one row each."""
    print(f"\n{'design problem':<28}{'designer':>12}{'certified':>10}{'starts':>7}{'time [s]':>10}"
          f"{'COBYLA':>12}{'evals':>7}{'time [s]':>10}{'time ratio':>11}")
    for name in names:
        problem = designer.load_problem(HERE.parent / "problems" / f"{name}.toml")
        tic = time.perf_counter()
        s = designer.solve(problem).summary
        wall = time.perf_counter() - tic
        J = s["objective"]["value_sim"] if s["objective"]["value_sim"] is not None else s["objective"]["value"]
        peer, t_peer, evals = cobyla_peer(problem)
        ok = "yes" if s["optimality"]["certified"] else "no"
        print(f"{name:<28}{J:>12.6g}{ok:>10}{len(s.get('starts', [None])):>7}{wall:>10.1f}"
              f"{(peer if peer is not None else float('nan')):>12.6g}{evals:>7}{t_peer:>10.1f}"
              f"{t_peer / wall:>10.1f}x")


def single_shooting(problem):
    """SLSQP over forward simulations.

    Returns (objective, variables, time [s], simulations). Constraints: the
    zone clearance at every output sample of every scenario >= margin and,
    with ``final_radial_gap``, each strap-on's end gap; ``total_impulse``
    is the objective as it is, ``core_moment_peak`` in epigraph form (an
    extra variable above |M| at every output sample).
    """
    spec = problem.design
    cm = compiled_model(problem)
    model = cm.model
    scen = expand(problem)
    names = [v.name for v in spec.variables]
    scale = np.array([v.scale or max(abs(v.lower), abs(v.upper)) for v in spec.variables])
    bounds = [(v.lower / s, v.upper / s) for v, s in zip(spec.variables, scale)]
    margin = spec.margin if spec.margin is not None else problem.clearance.margin
    gap = spec.constraints.final_radial_gap
    peak = spec.objective == "core_moment_peak"
    count = [0]
    cache = {}

    def values(z):
        return expand_linked(spec.variables, dict(zip(names, z * scale)))

    def simulate(z):
        key = z.tobytes()
        if key not in cache:
            out = []
            for sv in scen:
                p = model.parameter_vector({**values(z), **sv})
                traj = integrate(cm, p)
                count[0] += 1
                c = traj.evaluate("clearance_zone", traj.samples)
                g = [c[0][:, [j - 1 for j in model.separating]].min(axis=1) - margin]
                if gap is not None:
                    g.append(surface_gap(model, p, c[2][-1, [j - 1 for j in model.separating]]) - gap)
                M = traj.core_moment(traj.samples)
                out.append((np.concatenate(g), M))
            cache.clear()
            cache[key] = out
        return cache[key]

    def impulse(z):
        p = model.parameter_vector(values(z))
        return len(model.separating) * sum(
            model.value(p, f"mechanism.thrusters.{k}.thrust")
            * (model.value(p, f"mechanism.thrusters.{k}.burn.1") - model.value(p, f"mechanism.thrusters.{k}.burn.0"))
            for k in range(len(model.thrusters)))

    z0 = np.array([problem.design.variables[i].initial if problem.design.variables[i].initial is not None
                   else model.value(model.p_nominal, n) for i, n in enumerate(names)]) / scale
    tic = time.perf_counter()
    if peak:  # x = (z, gamma), gamma = (peak / M_ref)^2 as the collocation's epigraph
        M_ref = max(float(M.max()) for _, M in simulate(z0))

        def cons(x):
            out = simulate(x[:-1])
            return np.concatenate([g for g, _ in out] + [x[-1] - (M / M_ref) ** 2 for _, M in out])

        x0 = np.append(z0, 1.0)
        res = minimize(lambda x: x[-1], x0, method="SLSQP", bounds=bounds + [(0, None)],
                       constraints=[{"type": "ineq", "fun": cons}],
                       options={"maxiter": 500, "ftol": 1e-10})
        z = res.x[:-1]
        J = max(float(M.max()) for _, M in simulate(z))  # at the output samples
    else:
        ref = impulse(z0)
        res = minimize(lambda z: impulse(z) / ref, z0, method="SLSQP", bounds=bounds,
                       constraints=[{"type": "ineq", "fun": lambda z: np.concatenate(
                           [g for g, _ in simulate(z)])}],
                       options={"maxiter": 200, "ftol": 1e-10})
        z = res.x
        J = impulse(z)
    wall = time.perf_counter() - tic
    return J, dict(zip(names, z * scale)), wall, count[0], res.message


def resimulated(problem, variables):
    """The peak core moment [N m] and least zone clearance [m] of a design
    over its scenarios, by designer.simulate (exact minima and peaks, not
    the output samples)."""
    peak, least = 0.0, np.inf
    for sv in expand(problem):
        r = designer.simulate(problem, values={**expand_linked(problem.design.variables, variables), **sv},
                              estimate_error=False)
        peak = max(peak, r.summary["core"]["peak_disturbance_moment_magnitude"])
        least = min([least] + [e["min_clearance"]["zone"] for e in r.summary["strapons"] if e["separating"]])
    return peak, least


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
    print()
    for name in DESIGNS:
        s, wall = results[name]
        J, variables, t_ss, sims, message = single_shooting(
            designer.load_problem(HERE.parent / "problems" / f"{name}.toml"))
        problem = designer.load_problem(HERE.parent / "problems" / f"{name}.toml")
        peak, least = resimulated(problem, variables)
        ref = s["objective"]["value_sim"] or s["objective"]["value"]
        print(f"single shooting + SLSQP on {name}: objective {J:.6g} at the output samples "
              f"({(J - ref) / ref:+.1e} relative to collocation), {t_ss:.2f} s, {sims} simulations "
              f"({message})")
        print(f"  re-simulated: peak core moment {peak:.4g} N m (collocation {s['objective']['value_sim'] or 0:.4g}),"
              f" least zone clearance {(least - s['margin']) * 1e6:+.1f} um from the margin")
        print(f"  ratio shooting time / collocation solve time = {t_ss / wall:.2f}x (target >= 20x)")
    print(f"thruster design solved in {results['config-a-thruster-design'][1]:.2f} s (target <= 3 s)")


if __name__ == "__main__":
    if "--peers-only" not in sys.argv:
        main()
    peer_table(DESIGNS if "--quick" in sys.argv else ALL_DESIGNS)
