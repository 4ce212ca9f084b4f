"""Benchmark: how Monte Carlo scales with the number of strap-ons (issue 25).

Run ``python benchmarks/scale.py [--counts 2 4 6 9 12] [--samples N]
[--workers 1 2]``. For each strap-on count it generates a vehicle (the
suite's: Configuration A's core for up to 4 strap-ons, a PSLV-like ring
beyond, see ``benchmarks/design_suite.py``), released by two linear springs
per strap-on, with per-strap-on dispersions of the release delay (uniform
0 to 10 ms), the spring force (truncated normal, 3 %) and the nozzle cant
(normal, 0.25 deg): every sample has its own release order and spring
contact events. Each run is a whole ``designer.montecarlo`` in a fresh
process (what the user waits for), and the script prints per count:

- the libraries built from an empty cache (``DESIGNER_CACHE`` a new
  folder), and on the second run with that cache (warm: must be 0);
- the time to the first sample (the run's setup: model, compilation, step
  choice), cold and warm;
- samples per second of the sampling phase, in this process on 2 cores
  and on a local Dask cluster of each ``--workers`` count;
- the peak resident memory of the process (of the run in this process;
  Dask workers are other processes and not counted).

The baseline in the same run is the 2-strap-on vehicle: the ratios print
how each count's first-sample time and sampling rate compare with it.
Timings are printed, never asserted.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from benchmarks.design_suite import _vehicle  # noqa: E402  (after the path insert)


def problem(n: int, samples: int) -> dict:
    """The n-strap-on Monte Carlo problem (a problem-file dictionary)."""
    v = _vehicle(n)
    y = v["core_y"]
    # a forward and an aft spring, at the middle of the suite's ranges
    springs = [{"core_point": [x, y, 0.0], "strapon_point": [x, -0.5, 0.0],
                "compression": 0.05, "stiffness": 2.0e5}
               for x in (sum(v["fwd"]) / 2, sum(v["aft"]) / 2)]
    return {
        "problem": {"name": f"scale-{n}-strapons", "duration": 1.5, "output_step": 0.005},
        "core": v["core"],
        "strapons": {**v["strapons"], "release_delay": [0.0] * n,
                     "thrust": {"magnitude": 20.0e3, "point": [v["tail"], 0.0, 0.0],
                                "cant_deg": 0.0, "cant_azimuth_deg": 0.0}},
        "mechanism": {"type": "springs", "springs": springs},
        "clearance": {"criteria": ["zone"], "margin": 0.05},
        "dispersions": {
            "samples": samples, "seed": 7,
            "strapons.release_delay": {"distribution": "uniform", "low": 0.0, "high": 0.010,
                                       "per_strapon": True},
            "strapons.spring_force_factor": {"distribution": "truncated_normal", "sigma": 0.03,
                                             "low": 0.91, "high": 1.09, "per_strapon": True},
            "strapons.cant_error_deg": {"distribution": "normal", "sigma": 0.25,
                                        "per_strapon": True},
        },
    }


CHILD = """
import json, resource, sys, time
t0 = time.perf_counter()
import designer
from designer.problem import problem_from_dict
data = json.loads(sys.argv[1]); workers = json.loads(sys.argv[2])
r = designer.montecarlo(problem_from_dict(data), workers=workers, worst=0, progress=False)
timing = r.document.get("timing_s") or {}
print(json.dumps({"setup_s": timing.get("setup"), "samples_per_s": timing.get("samples_per_s"),
                  "wall_s": time.perf_counter() - t0, "p": r.document.get("probability"),
                  "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def libraries(folder: Path) -> int:
    return sum(1 for f in folder.glob("*") if f.suffix in (".so", ".casadi"))


def run(data: dict, cache: Path, workers: int | None) -> dict:
    env = {**os.environ, "DESIGNER_CACHE": str(cache)}
    before = libraries(cache)
    out = subprocess.run([sys.executable, "-c", CHILD, json.dumps(data), json.dumps(workers)],
                         env=env, capture_output=True, text=True, check=True)
    result = json.loads(out.stdout.strip().splitlines()[-1])
    result["built"] = libraries(cache) - before
    return result


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--counts", type=int, nargs="+", default=[2, 4, 6, 9, 12])
    ap.add_argument("--samples", type=int, default=2000)
    ap.add_argument("--workers", type=int, nargs="*", default=[1, 2],
                    help="local Dask cluster sizes to measure besides this process")
    ap.add_argument("--json", type=Path, default=None, help="also write the rows here")
    args = ap.parse_args(argv)
    rows = []
    print(f"{'strap-ons':>9} {'built cold':>10} {'warm':>5} {'first sample cold':>18} {'warm':>7} "
          f"{'samples/s':>10} " + " ".join(f"{f'{k} worker(s)':>12}" for k in args.workers)
          + f" {'peak MB':>8}", flush=True)
    for n in args.counts:
        data = problem(n, args.samples)
        with tempfile.TemporaryDirectory() as tmp:
            cache = Path(tmp) / "cache"
            tic = time.perf_counter()
            cold = run(data, cache, None)
            cold["process_s"] = time.perf_counter() - tic
            warm = run(data, cache, None)
            dask = {k: run(data, cache, k) for k in args.workers}
        row = {"strapons": n, "samples": args.samples, "cold": cold, "warm": warm,
               "dask": {str(k): v for k, v in dask.items()}}
        rows.append(row)
        print(f"{n:>9} {cold['built']:>10} {warm['built']:>5} {cold['setup_s']:>16.1f} s "
              f"{warm['setup_s']:>5.1f} s {warm['samples_per_s']:>10.0f} "
              + " ".join(f"{dask[k]['samples_per_s']:>12.0f}" for k in args.workers)
              + f" {warm['peak_mb']:>8.0f}", flush=True)
    base = rows[0]
    print(f"\nratios against {base['strapons']} strap-ons (same run):")
    for row in rows:
        print(f"  {row['strapons']:>2} strap-ons: first sample (warm) x"
              f"{row['warm']['setup_s'] / base['warm']['setup_s']:.2f}, sampling rate x"
              f"{row['warm']['samples_per_s'] / base['warm']['samples_per_s']:.3f}")
    if args.json is not None:
        args.json.write_text(json.dumps(rows, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
