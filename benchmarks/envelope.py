"""Benchmark: the batch evaluator and the Example 2 envelope.

Run ``python benchmarks/envelope.py``. In one run it prints

1. cases per second of the batch evaluator (:class:`designer.batch.evaluator.BatchEvaluator`)
   for the planar black box (``problems/config-a-example2.toml``: Δv2, Δω3,
   tail-off thrust random in the envelope's ranges) and for a 3-D thruster
   problem (``problems/config-a-thrusters-3d.toml``: both side-thruster
   levels and the tail-off thrust random), on 1 core and on 2;
2. the ratio against looping the scipy baseline of ``benchmarks/simulate.py``
   (``scipy_baseline.simulate_baseline``: DOP853 at the loosest tolerance
   whose positions are within 1e-5 m of a 1e-13 reference) over a sample of
   the same cases. The baseline handles side thrusters only, so the ratio is
   given for the 3-D thruster problem and for the planar thruster problem of
   Example 1 (case 1); the baseline computes positions only, the batch
   evaluator positions and every clearance criterion with its minimum;
3. the time of the full Example 2 at 4 x 201 x 201 (the sweep alone, and the
   whole ``designer.envelope``: sweep, boundaries, specification and its
   single-case verification), compilation reported separately.

Targets (issue 5, this 2-core machine): >= 150,000 planar and >= 20,000 3-D
cases/s on 2 cores; Example 2 at 4 x 201 x 201 in <= 2 s after compilation.
Timings are printed, never asserted. Wall-clock numbers depend on what else
runs on the machine: the load average is printed, and the CPU time of the
1-core runs gives the throughput of one free core.
"""
from __future__ import annotations

import argparse
import copy
import os
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))
import scipy_baseline  # noqa: E402

PROBLEMS = HERE.parent / "problems"
BASELINE_ACCURACY = 1e-5  # m
TOLERANCES = 10.0 ** -np.arange(5.0, 12.01, 0.25)


def _time(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def symbolic_only(problem):
    """The problem with the criteria the batch evaluator runs (not coal's
    numeric distance, which the single-case simulator evaluates)."""
    import designer
    from designer.problem.paths import editable_data, set_path

    keep = [c for c in problem.clearance.criteria if c != "distance"]
    return designer.problem_from_dict(set_path(editable_data(problem), "clearance.criteria", keep),
                                      source=problem.source)


def batch_rate(problem, values, threads):
    """(cases/s wall, cases/s per CPU second, compile s, evaluator)."""
    from designer.batch.evaluator import BatchEvaluator

    ev = BatchEvaluator(problem, threads=threads)
    n = len(next(iter(values.values())))
    t0 = time.perf_counter()
    ev.choose_step({k: v[:64] for k, v in values.items()})
    ev.compile()
    ev.evaluate({k: v[:256] for k, v in values.items()})  # every mapped size warmed
    compile_s = time.perf_counter() - t0
    _, wall, cpu = _time(lambda: ev.evaluate(values))
    return n / wall, n / cpu, compile_s, ev


def baseline_case(base: dict, problem_path, values: dict):
    """The baseline's model dict of one case (thrust levels replaced)."""
    import tomllib

    with open(problem_path, "rb") as fh:
        data = tomllib.load(fh)
    m = copy.deepcopy(base)
    t = data["strapons"]["thrust"]
    m["main_force"] = scipy_baseline.thrust_vector(
        values.get("strapons.thrust.magnitude", t["magnitude"]), t["cant_deg"], t["cant_azimuth_deg"])
    for k, th in enumerate(data["mechanism"]["thrusters"]):
        m["thrusters"][k]["force"] = scipy_baseline.thrust_vector(
            values.get(f"mechanism.thrusters.{k}.thrust", th["thrust"]), th["cant_deg"],
            th["cant_azimuth_deg"])
    return m


def baseline_rate(problem_path, values: dict, sample: int):
    """Cases/s of the scipy baseline looped over ``sample`` of the cases, at
    the loosest tolerance within BASELINE_ACCURACY of the reference."""
    base = scipy_baseline.load(problem_path)
    original = scipy_baseline.load
    cases = [{k: float(v[i]) for k, v in values.items()} for i in range(sample)]

    def run(case, tol):
        scipy_baseline.load = lambda path: baseline_case(base, problem_path, case)  # noqa: E731
        try:
            return scipy_baseline.simulate_baseline(problem_path, tol, tol)
        finally:
            scipy_baseline.load = original

    ref = run(cases[0], 1e-13)
    tol = next((t for t in TOLERANCES if np.abs(run(cases[0], t) - ref).max() <= BASELINE_ACCURACY),
               TOLERANCES[-1])
    _, wall, _ = _time(lambda: [run(c, tol) for c in cases])
    return sample / wall, tol


def random_values(kind: str, n: int, rng) -> dict:
    if kind == "planar":
        return {"mechanism.delta_velocity.1": rng.uniform(0.0, 4.0, n),
                "mechanism.delta_rate.2": rng.uniform(-0.8, 0.4, n),
                "strapons.thrust.magnitude": rng.choice([0.0, 10e3, 20e3, 30e3], n)}
    return {"mechanism.thrusters.0.thrust": rng.uniform(2e3, 8e3, n),
            "mechanism.thrusters.1.thrust": rng.uniform(3e3, 15e3, n),
            "strapons.thrust.magnitude": rng.uniform(0.0, 40e3, n)}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--planar-cases", type=int, default=200_000)
    ap.add_argument("--cases-3d", type=int, default=40_000)
    ap.add_argument("--baseline-sample", type=int, default=20)
    args = ap.parse_args()
    import designer

    rng = np.random.default_rng(0)
    print(f"machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} "
          f"(other processes share the cores)")
    rows = []
    problems = {"planar black box (config-a-example2)": ("planar", PROBLEMS / "config-a-example2.toml",
                                                          args.planar_cases, 150_000),
                "3-D thrusters (config-a-thrusters-3d)": ("3d", PROBLEMS / "config-a-thrusters-3d.toml",
                                                          args.cases_3d, 20_000)}
    evaluators = {}
    for name, (kind, path, n, target) in problems.items():
        problem = designer.load_problem(path)
        values = random_values(kind, n, rng)
        for threads in (1, 2):
            rate, cpu_rate, compile_s, ev = batch_rate(problem, values, threads)
            rows.append((name, threads, rate, cpu_rate, compile_s, ev.step, target))
            evaluators[name, threads] = (ev, values, path)
    print()
    print(f"{'batch evaluator':<40}{'cores':>6}{'cases/s':>12}{'per CPU-s':>12}"
          f"{'compile s':>11}{'step s':>8}{'target':>10}")
    for name, threads, rate, cpu_rate, compile_s, step, target in rows:
        print(f"{name:<40}{threads:>6}{rate:>12,.0f}{cpu_rate:>12,.0f}{compile_s:>11.2f}{step:>8g}"
              f"{(f'>= {target:,}' if threads == 2 else ''):>10}")

    print()
    print(f"ratio against looping the scipy baseline (positions within {BASELINE_ACCURACY:g} m "
          f"of a 1e-13 reference), sample of {args.baseline_sample} cases:")
    thr_cases = {"3-D thrusters (config-a-thrusters-3d)": PROBLEMS / "config-a-thrusters-3d.toml",
                 "planar thrusters (config-a-example1-case1)": PROBLEMS / "config-a-example1-case1.toml"}
    for name, path in thr_cases.items():
        problem = symbolic_only(designer.load_problem(path))
        values = random_values("3d", 20_000, rng)
        rate2, _, _, _ = batch_rate(problem, values, 2)
        base_rate, tol = baseline_rate(path, values, args.baseline_sample)
        print(f"  {name:<44} batch (2 cores) {rate2:>10,.0f} cases/s, baseline {base_rate:>7.1f} "
              f"cases/s (rtol=atol={tol:.2g}): {rate2 / base_rate:>9,.0f}x")

    print()
    problem = designer.load_problem(PROBLEMS / "config-a-example2.toml")
    t0 = time.perf_counter()
    designer.envelope(problem, progress=False)  # compiles (or loads the cache) and warms up
    first = time.perf_counter() - t0
    result, wall, _ = _time(lambda: designer.envelope(problem, progress=False))
    t = result.document["timing_s"]
    n = result.document["cases"]
    print(f"Example 2 at 4 x 201 x 201 = {n:,} cases (target <= 2 s after compilation):")
    print(f"  first run (compilation or cache load included): {first:.2f} s")
    print(f"  sweep (batch evaluation of every case): {t['sweep']:.2f} s = {n / t['sweep']:,.0f} cases/s")
    print(f"  boundaries refined: {t['boundaries']:.2f} s; specification and its verification "
          f"({sum(v['simulations'] for v in result.document['specification']['verification'].values())}"
          f" single-case re-simulations): {t['specification_and_verification']:.2f} s")
    print(f"  whole envelope: {wall:.2f} s")


if __name__ == "__main__":
    main()
