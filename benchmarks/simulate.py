"""Benchmark: designer's forward simulation against a hand-written scipy baseline.

Run ``python benchmarks/simulate.py [problem.toml]`` (default
problems/config-a-example1-case1.toml).  The script

1. computes a reference trajectory with the baseline (DOP853, rtol = atol = 1e-13);
2. finds the loosest baseline tolerance (rtol = atol) whose centre-of-mass
   positions are within 1e-6 m of the reference at every sample;
3. times the baseline at that tolerance (median of several runs);
4. times ``designer.simulate`` through the public API: the first call (model
   build / compilation included) separately from the per-simulation time
   (median of repeated calls on the same problem), checks that designer's
   positions agree with the reference to <= 1e-6 m, and prints the speed-up
   baseline_time / designer_time (target >= 50x).

Timings are printed, never asserted.  Times in seconds, positions in metres.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
import traceback
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))
from scipy_baseline import simulate_baseline  # noqa: E402

ACCURACY = 1e-6          # m, required max position error
REF_TOL = 1e-13          # rtol = atol of the reference run
TOLERANCES = 10.0 ** -np.arange(5.0, 12.01, 0.25)   # candidate rtol = atol, loose to tight


def median_time(fn, repeats):
    """Median wall time [s] of ``repeats`` calls of ``fn()``."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def find_tolerance(path, ref, t_eval):
    """Loosest rtol = atol in TOLERANCES whose max position error vs ``ref`` is <= ACCURACY."""
    for tol in TOLERANCES:
        err = np.abs(simulate_baseline(path, tol, tol, t_eval) - ref).max()
        if err <= ACCURACY:
            return tol, err
    raise RuntimeError("no candidate tolerance reaches the required accuracy")


def run_designer(path, repeats):
    """Time designer. Returns (first-call s, per-trajectory s, per-simulate s,
    times, positions).

    The like-for-like figure is the trajectory: integration over the window
    and the centre-of-mass positions at the samples, the baseline's work.
    ``designer.simulate`` does more (a second run at 100x tighter tolerance
    for its error bound, the clearance criteria with minima and contacts
    located in time, the summary): timed and printed separately.
    """
    t0 = time.perf_counter()
    import designer
    from designer.simulation.run import sample_positions
    from designer.simulation.trajectory import RTOL, compiled_model, integrate

    problem = designer.load_problem(path)
    result = designer.simulate(problem)
    first = time.perf_counter() - t0
    compiled = compiled_model(problem)
    p = compiled.model.p_nominal

    def trajectory(rtol=RTOL):
        return sample_positions(integrate(compiled, p, rtol))

    per_traj = median_time(trajectory, repeats)
    per_sim = median_time(lambda: designer.simulate(problem), repeats)
    return first, per_traj, per_sim, np.asarray(result.times), trajectory(), trajectory


def designer_equal_accuracy(trajectory, ref, repeats):
    """Loosest designer tolerance in TOLERANCES within ACCURACY of ``ref``,
    and its median time per trajectory."""
    for tol in TOLERANCES:
        err = np.abs(trajectory(tol) - ref).max()
        if err <= ACCURACY:
            return tol, err, median_time(lambda: trajectory(tol), repeats)
    raise RuntimeError("no designer tolerance reaches the required accuracy")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problem", nargs="?", default=str(HERE.parent / "problems/config-a-example1-case1.toml"))
    ap.add_argument("--repeats", type=int, default=7, help="runs per median (default 7)")
    args = ap.parse_args()
    path = args.problem

    designer_out, designer_error = None, None
    try:
        designer_out = run_designer(path, 3 * args.repeats)
    except Exception:                                    # designer under construction
        designer_error = traceback.format_exc(limit=3)

    # Sample times: designer's if it ran, else 0, output_step, ..., duration.
    t_eval = designer_out[3] if designer_out else None
    ref = simulate_baseline(path, REF_TOL, REF_TOL, t_eval)
    if t_eval is None:
        import tomllib
        with open(path, "rb") as f:
            pr = tomllib.load(f)["problem"]
        t_eval = np.arange(0.0, pr["duration"] + 0.5 * pr["output_step"], pr["output_step"])

    ref_check = np.abs(simulate_baseline(path, 10 * REF_TOL, 10 * REF_TOL, t_eval) - ref).max()
    tol, tol_err = find_tolerance(path, ref, t_eval)
    t_base = median_time(lambda: simulate_baseline(path, tol, tol, t_eval), args.repeats)

    print(f"problem: {path}")
    print(f"samples: {len(t_eval)} in [{t_eval[0]:g}, {t_eval[-1]:g}] s, bodies: {ref.shape[1]}")
    print(f"reference: baseline DOP853 rtol=atol={REF_TOL:g} (vs {10 * REF_TOL:g}: {ref_check:.2e} m)")
    print(f"baseline tolerance for {ACCURACY:g} m: rtol=atol={tol:.3g} (max position error {tol_err:.2e} m)")
    print()
    rows = [("scipy baseline (DOP853)", "-", t_base, tol_err)]
    if designer_out:
        one_time, per_traj, per_sim, times, pos, trajectory = designer_out
        if pos.shape != ref.shape:
            raise SystemExit(f"designer trajectory shape {pos.shape} != reference {ref.shape}")
        d_err = np.abs(pos - ref).max()
        eq_tol, eq_err, eq_time = designer_equal_accuracy(trajectory, ref, 3 * args.repeats)
        rows.append(("designer trajectory", one_time, per_traj, d_err))
        rows.append((f"  same, rtol={eq_tol:.2g}", "-", eq_time, eq_err))
        rows.append(("designer.simulate (full)", "-", per_sim, float("nan")))
    print(f"{'implementation':<26}{'first call [s]':>16}{'per sim [s]':>14}{'max pos err [m]':>17}{'speed-up':>10}")
    for name, first, per_sim, err in rows:
        first_s = first if isinstance(first, str) else f"{first:.4f}"
        print(f"{name:<26}{first_s:>16}{per_sim:>14.6f}{err:>17.2e}{t_base / per_sim:>9.1f}x")
    print()
    if designer_out:
        ok = "OK" if d_err <= ACCURACY else "FAIL"
        print(f"designer accuracy vs reference: {d_err:.2e} m  [{ok}, limit {ACCURACY:g} m]")
        print(f"ratio baseline_time / designer trajectory time, both at <= {ACCURACY:g} m: "
              f"{t_base / eq_time:.1f}x  (target >= 50x)")
        print(f"ratio at designer's default tolerance (error {d_err:.1e} m): {t_base / per_traj:.1f}x")
        print(f"ratio baseline_time / full designer.simulate = {t_base / per_sim:.1f}x "
              "(error bound run, clearances, summary included)")
        print(f"one-time cost (import, model build, native compilation or cache load): {one_time:.2f} s")
    else:
        print("designer.simulate did not run; baseline numbers only. Error:")
        print(designer_error)


if __name__ == "__main__":
    main()
