"""Benchmark: designer against a plain SLSQP multistart on design problems
it was not tuned for (issue 24 item 7).

Run ``python benchmarks/design_suite.py [--count 20] [--seed 0] [--only I,J]
[--json FILE]``. It generates a seeded family of design problems
(:func:`generate`):

- 2 to 8 strap-ons, released together or staggered (per-strap-on delays);
- two linear springs per strap-on, two tabulated springs, or two side
  thrusters;
- objectives: the peak core moment and the stored spring energy (springs),
  the total impulse (thrusters);
- zone margins of 0.02 or 0.05 m, end gaps of none, 0.3 or 0.5 m, and
  scenarios of one strap-on's weaker springs or of the tail-off thrust.

The problem files of ``benchmarks/problems/`` run first: issue 24's
four-strap-on spring design (four strap-ons released 20 ms apart, both
springs' stiffness and compression and the aft spring's position, 0.05 m
margin, 0.4 m end gap, tail-off thrusts of 15, 20 and 25 kN).

Each is solved by ``designer.solve`` and by the peer a user would write: a
plain SLSQP multistart over the forward simulator with the exact criteria
(:class:`designer.design.evaluate.Evaluator`: the same bounds, margins and
``[design.constraints]``), scipy's finite differences, from the problem's
start and :data:`PEER_STARTS` Latin-hypercube starts, keeping the best
design it evaluates that keeps every condition. Both run on a warm compile
cache (one simulation first). Prints per problem both values, both times,
designer's verified/certified flags and the failures; then how many
problems designer's value is within the certificate's 0.1 % of the peer's
or better, and the median ratio of their times. Timings are printed,
never asserted. ``tests/integration/test_design_suite.py`` runs two of
these problems.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
from scipy.optimize import minimize
from scipy.stats import qmc

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import designer  # noqa: E402
from designer.design.certificate import IMPROVEMENT  # noqa: E402
from designer.design.evaluate import Evaluator  # noqa: E402
from designer.design.local_search import scaling  # noqa: E402
from designer.problem.load import problem_from_dict  # noqa: E402
from designer.problem.paths import numeric_leaves, problem_data  # noqa: E402
from designer.problem.scenarios import expand  # noqa: E402

PEER_STARTS = 3
"""Latin-hypercube starts of the SLSQP peer, besides the problem's own."""
PEER_ITERATIONS = 60
"""SLSQP's iteration limit per start."""


def _vehicle(n: int) -> dict:
    """Configuration A's core and strap-ons for up to 4 strap-ons, a
    PSLV-like ring beyond (the paper's two vehicles)."""
    if n <= 4:
        return {"core": {"mass": 2.0e4, "inertia": [1.0e4, 4.0e5, 4.0e5], "diameter": 1.0,
                         "forward_length": 10.0, "aft_length": 10.0, "thrust": 4.0e5,
                         "rates": [0.0, 0.0, 0.0]},
                "strapons": {"count": n, "radius": 1.1, "height": 0.0, "azimuth_deg": 0.0,
                             "separating": "all", "release_time": 0.0, "mass": 2000.0,
                             "inertia": [500.0, 25000.0, 25000.0], "diameter": 1.0,
                             "forward_length": 6.0, "aft_length": 4.0},
                "core_y": 0.5, "fwd": (3.5, 5.5), "aft": (-3.0, -1.0), "tail": -4.0}
    return {"core": {"mass": 2.0e5, "inertia": [1.5e5, 2.5e7, 2.5e7], "diameter": 2.8,
                     "forward_length": 25.0, "aft_length": 12.0, "thrust": 4.8e6,
                     "rates": [0.0, 0.0, 0.0]},
            "strapons": {"count": n, "radius": 2.0, "height": 0.0, "azimuth_deg": 0.0,
                         "separating": "all", "release_time": 0.0, "mass": 2500.0,
                         "inertia": [300.0, 22000.0, 22000.0], "diameter": 1.0,
                         "forward_length": 6.5, "aft_length": 3.5},
            "core_y": 1.4, "fwd": (2.0, 5.0), "aft": (-2.5, -0.5), "tail": -3.5}


def generate(seed: int, count: int) -> list[dict]:
    """``count`` design problems (problem-file dictionaries), problem i
    drawn from ``numpy.random.default_rng([seed, i])``."""
    out = []
    for i in range(count):
        rng = np.random.default_rng([seed, i])
        n = int(rng.choice([2, 3, 4, 5, 6, 8]))
        v = _vehicle(n)
        kind = str(rng.choice(["linear", "linear", "table", "thrusters", "thrusters"]))
        staggered = bool(rng.random() < 0.5)
        margin = float(rng.choice([0.02, 0.05]))
        end_gap = [None, 0.3, 0.5][int(rng.integers(3))]
        strapons = dict(v["strapons"])
        if staggered:
            strapons["release_delay"] = [round(float(x), 3) for x in rng.uniform(0.0, 0.05, n)]
        tail = float(rng.uniform(10e3, 25e3)) if kind != "thrusters" else float(rng.uniform(20e3, 35e3))
        strapons["thrust"] = {"magnitude": round(tail, -2), "point": [v["tail"], 0.0, 0.0],
                              "cant_deg": 0.0 if kind != "thrusters" else 10.0,
                              "cant_azimuth_deg": 0.0 if kind != "thrusters" else 180.0}
        y = v["core_y"]
        fwd_x = round(float(rng.uniform(*v["fwd"])), 2)
        aft_x = round(float(rng.uniform(*v["aft"])), 2)
        data: dict = {"problem": {"name": f"suite-{seed}-{i:02d}", "duration": 1.5,
                                  "output_step": 0.005},
                      "core": v["core"], "strapons": strapons,
                      "clearance": {"criteria": ["zone"], "margin": margin}}
        variables: list = []
        if kind == "thrusters":
            data["mechanism"] = {"type": "thrusters", "thrusters": [
                {"point": [1.5, 0.0, 0.0], "thrust": 4.0e3, "cant_deg": 90.0, "cant_azimuth_deg": 0.0,
                 "burn": [0.0, 1.5]},
                {"point": [aft_x, 0.0, 0.0], "thrust": 5.0e3, "cant_deg": 90.0, "cant_azimuth_deg": 0.0,
                 "burn": [0.0, 1.5]}]}
            data["scenarios"] = {"strapons.thrust.magnitude": [0.0, round(tail / 2, -2), round(tail, -2)]}
            objective = "total_impulse"
            variables = [{"path": "mechanism.thrusters.0.thrust", "lower": 0.0, "upper": 20.0e3,
                          "scale": 1.0e4},
                         {"path": "mechanism.thrusters.1.thrust", "lower": 0.0, "upper": 20.0e3,
                          "scale": 1.0e4},
                         {"path": "mechanism.thrusters.1.point.0", "lower": v["aft"][0] - 1.0,
                          "upper": 0.0, "scale": 1.0}]
        else:
            springs = []
            for x in (fwd_x, aft_x):
                spring: dict = {"core_point": [x, y, 0.0], "strapon_point": [x, -0.5, 0.0],
                                "compression": 0.05}
                if kind == "linear":
                    spring["stiffness"] = 2.0e5
                else:
                    spring["force_table"] = {"deflection": [0.0, 0.1], "force": [0.0, 2.0e4]}
                springs.append(spring)
            data["mechanism"] = {"type": "springs", "springs": springs}
            weak = int(rng.integers(n))
            data["scenarios"] = {f"strapons.spring_force_factor.{weak}": [1.0, 0.9]}
            objective = "core_moment_peak" if rng.random() < 0.7 else "spring_energy"
            for k in range(2):
                if kind == "linear":
                    variables.append({"path": f"mechanism.springs.{k}.stiffness", "lower": 2.0e4,
                                      "upper": 1.0e6, "scale": 1.0e5})
                else:
                    variables.append({"path": f"mechanism.springs.{k}.force_table.force.1",
                                      "lower": 2.0e3, "upper": 1.0e5, "scale": 1.0e4})
                variables.append({"path": f"mechanism.springs.{k}.compression", "lower": 0.01,
                                  "upper": 0.09, "scale": 0.05})
            if rng.random() < 0.5:  # the aft spring's axial position
                variables.append({"path": ["mechanism.springs.1.core_point.0",
                                           "mechanism.springs.1.strapon_point.0"],
                                  "lower": v["aft"][0], "upper": v["aft"][1]})
        design: dict = {"objective": objective, "criteria": ["zone"], "margin": margin,
                        "variables": variables,
                        "transcription": {"degree": 3, "intervals": 20, "hessian": "limited-memory"}}
        if end_gap is not None:
            design["constraints"] = {"final_radial_gap": end_gap}
        data["design"] = design
        data["problem"]["description"] = (
            f"{n} strap-ons, {'staggered' if staggered else 'simultaneous'} release, "
            f"{kind} mechanism, {objective}, margin {margin} m, end gap {end_gap} m")
        out.append(data)
    return out


def slsqp_multistart(problem, starts: int = PEER_STARTS, seed: int = 0) -> dict:
    """The plain peer: SLSQP on the objective itself (not its pieces) with
    every condition as an inequality, finite differences, from the
    problem's start and ``starts`` Latin-hypercube ones. Returns the best
    feasible objective seen (None when none), its time and simulations."""
    spec = problem.design
    leaves = numeric_leaves(problem_data(problem))
    names = [v.name for v in spec.variables]
    x0 = np.array([v.initial if v.initial is not None else leaves[v.name] for v in spec.variables])
    scale, lo, up = scaling(spec, dict(zip(names, x0)))  # the certificate's scaling
    tic = time.perf_counter()
    ev = Evaluator(problem, expand(problem))
    cache: dict = {}
    best = {"J": np.inf}

    def run(z):
        z = np.clip(z, lo, up)
        key = z.tobytes()
        if key not in cache:
            e = ev.evaluate(dict(zip(names, (z * scale).tolist())))
            cache[key] = e
            if (not len(e.conditions) or e.conditions.min() >= 0.0) and e.objective < best["J"]:
                best["J"] = e.objective
        return cache[key]

    J_ref = max(abs(run(x0 / scale).objective), 1e-9)
    lhs = qmc.LatinHypercube(d=len(names), seed=seed).random(starts)
    for z in [x0 / scale] + [lo + u * (up - lo) for u in lhs]:
        minimize(lambda z: run(z).objective / J_ref, z, method="SLSQP", bounds=list(zip(lo, up)),
                 constraints=[{"type": "ineq", "fun": lambda z: run(z).conditions}],
                 options={"maxiter": PEER_ITERATIONS})
    return {"objective": best["J"] if np.isfinite(best["J"]) else None,
            "wall_time_s": time.perf_counter() - tic, "simulations": ev.calls}


def run_one(data: dict) -> dict:
    """Designer and the peer on one generated problem (warm cache first)."""
    problem = problem_from_dict(data, source=data["problem"]["name"])
    designer.simulate(problem)  # compiles the model's step once, for both
    tic = time.perf_counter()
    failure = None
    try:
        s = designer.solve(problem).summary
        ours = {"objective": s["objective"].get("value_sim") or s["objective"]["value"],
                "status": s["status"], "verified": s["verified"],
                "certified": bool(s.get("optimality", {}).get("certified"))}
    except Exception as exc:  # reported, not hidden
        ours = {"objective": None, "status": "error", "verified": False, "certified": False}
        failure = repr(exc)
    ours["wall_time_s"] = time.perf_counter() - tic
    peer = slsqp_multistart(problem)
    row = {"name": data["problem"]["name"], "description": data["problem"]["description"],
           "designer": ours, "slsqp": peer, "failure": failure}
    a, b = ours["objective"], peer["objective"]
    row["no_worse"] = bool(ours["verified"] and a is not None and
                           (b is None or a <= b + IMPROVEMENT * max(abs(b), 1e-9)))
    return row


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--only", default=None, help="comma-separated problem indices")
    ap.add_argument("--json", default=None, help="write the rows to this file")
    ap.add_argument("--no-files", action="store_true",
                    help="skip the problem files of benchmarks/problems/ (run before the generated ones)")
    args = ap.parse_args(argv)
    problems = generate(args.seed, args.count)
    pick = range(args.count) if args.only is None else [int(i) for i in args.only.split(",")]
    files = [] if args.no_files else sorted((HERE / "problems").glob("*.toml"))
    queue = [tomllib.loads(f.read_text()) for f in files] + [problems[i] for i in pick]
    rows = []
    print(f"{'problem':<26} {'designer':>12} {'s':>7} {'V':>2}{'C':>2} {'SLSQP x4':>12} {'s':>7}  "
          "verdict    what")
    for data in queue:
        row = run_one(data)
        rows.append(row)
        d, p = row["designer"], row["slsqp"]
        fmt = lambda x: f"{x:12.6g}" if x is not None else f"{'none':>12}"  # noqa: E731
        verdict = "no worse" if row["no_worse"] else "WORSE" if d["verified"] else "FAILED"
        print(f"{row['name']:<26} {fmt(d['objective'])} {d['wall_time_s']:7.1f} "
              f"{'y' if d['verified'] else 'n':>2}{'y' if d['certified'] else 'n':>2} "
              f"{fmt(p['objective'])} {p['wall_time_s']:7.1f}  {verdict:<10} {row['description']}"
              + (f"\n    error: {row['failure']}" if row["failure"] else ""), flush=True)
    ratios = [r["designer"]["wall_time_s"] / r["slsqp"]["wall_time_s"] for r in rows]
    verified = sum(r["designer"]["verified"] for r in rows)
    certified = sum(r["designer"]["certified"] for r in rows)
    print(f"\ndesigner no worse than the SLSQP multistart (within {IMPROVEMENT:.1%}) on "
          f"{sum(r['no_worse'] for r in rows)} of {len(rows)}; verified {verified}, "
          f"certified {certified}; median time ratio "
          f"designer / SLSQP {np.median(ratios):.2f} (min {min(ratios):.2f}, max {max(ratios):.2f})")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
