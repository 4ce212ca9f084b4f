"""Benchmark: Monte Carlo samples per second, local and on Dask workers.

Run ``python benchmarks/montecarlo.py [--samples N]``. The problem is the
bundled 3-D two-strap-on thruster Monte Carlo
(``problems/config-a-thruster-montecarlo.toml``: both side-thruster levels,
tail-off thrust, each strap-on's thrust level, cant and cant-azimuth error
and release delay, and the strap-on mass dispersed — every sample is a
full-state 3-D separation). In one run it prints, for N samples (default
100,000):

1. the wall time of the whole ``designer.montecarlo`` (setup, step choice,
   samples, statistics, worst-case re-simulation) and the samples/s of the
   sampling phase, for: this process on 2 cores (the default), a local
   Dask cluster of 1 worker, and of 2 workers;
2. the parallel efficiency from 1 to 2 Dask workers,
   T(1 worker) / (2 T(2 workers)), of the sampling phase (the part that
   is distributed), and of the whole run;
3. whether the results of the three runs are identical (they must be).

Targets (issue 6, this 2-core machine): 100,000 samples in <= 60 s, and
>= 80 % efficiency from 1 to 2 workers. Timings are printed, never asserted.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

import designer  # noqa: E402  (after the path insert)

PROBLEM = HERE.parent / "problems" / "config-a-thruster-montecarlo.toml"


def run(problem, samples, **engine):
    t = time.perf_counter()
    res = designer.montecarlo(problem, samples=samples, progress=False, worst=5, **engine)
    return res, time.perf_counter() - t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=100_000)
    args = parser.parse_args()
    n = args.samples
    problem = designer.load_problem(PROBLEM)
    print(f"{PROBLEM.name}: {n} samples, {len(problem.dispersion_spec().quantities)} dispersed "
          f"quantities, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f}")
    designer.montecarlo(problem, samples=64, progress=False, worst=1)  # compile once (disk cache)

    runs = {}
    for label, engine in (("local, 2 threads", {"threads": 2}),
                          ("Dask, 1 worker", {"workers": 1}),
                          ("Dask, 2 workers", {"workers": 2})):
        res, wall = run(problem, n, **engine)
        t = res.document["timing_s"]
        runs[label] = (res, wall, t["samples"])
        print(f"  {label:<18} total {wall:6.1f} s   sampling {t['samples']:6.1f} s = "
              f"{n / t['samples']:8.0f} samples/s   P(collision) {res.document['p_collision']:.4g}")
    (_, w1, s1), (_, w2, s2) = runs["Dask, 1 worker"], runs["Dask, 2 workers"]
    print(f"  efficiency 1 -> 2 workers: sampling {s1 / (2 * s2):.1%}, whole run {w1 / (2 * w2):.1%}"
          "   (target >= 80 %)")
    best = min(w for _, w, _ in runs.values())
    print(f"  fastest whole run: {best:.1f} s for {n} samples = {best * 100_000 / n:.1f} s per "
          "100,000   (target <= 60 s)")
    first = next(iter(runs.values()))[0]
    same = all(all(np.array_equal(first.arrays[k], r.arrays[k], equal_nan=True) for k in first.arrays)
               for r, _, _ in runs.values())
    print(f"  identical results in all three runs: {same}")


if __name__ == "__main__":
    main()
