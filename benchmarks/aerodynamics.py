"""Benchmark: what aerodynamics costs ``designer simulate`` (issue 26: at most 2x).

Run ``python benchmarks/aerodynamics.py [--repeats N]``. The baseline, in
the same run, is the vacuum problem the atmospheric one is built on:
``config-a-example1-case1`` (Example 1 case 1) against
``config-a-atmosphere`` (the same vehicle at q = 20 kPa with its
illustrative tables on both bodies). For each it prints

- the whole command, ``designer simulate FILE --out DIR --no-figures``,
  in a fresh process: cold (an empty compile cache, ``DESIGNER_CACHE`` a
  new folder) and warm (the second run on that cache; median of N);
- the kernel: ``designer.simulate(problem)`` in this process, warm (median
  of N), with the integrator's accepted steps and the completion test's
  continuation;
- the ratio atmosphere / vacuum of each, the target being <= 2.

Both problems are also run with the zone criterion only (the distance
criterion's exact 3-D geometry and the completion test dominate the
full problem), so the ratio of the physics alone shows too. Timings are
printed, never asserted.
"""
from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(REPO))

PAIRS = [("config-a-example1-case1", "config-a-atmosphere")]


def _command(path: Path, cache: Path, out: Path) -> float:
    env = {**os.environ, "DESIGNER_CACHE": str(cache)}
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "designer", "simulate", str(path), "--out", str(out),
                    "--no-figures"], env=env, check=True, capture_output=True, text=True)
    return time.perf_counter() - t0


def _zone_only(name: str, folder: Path) -> Path:
    """The problem with the zone criterion only (no tips, projection, distance)."""
    import tomlkit

    data = tomlkit.parse((REPO / "problems" / f"{name}.toml").read_text())
    data["clearance"]["criteria"] = ["zone"]
    data["clearance"].pop("tips", None)
    data["problem"]["name"] = f"{name}-zone"
    path = folder / f"{name}-zone.toml"
    path.write_text(tomlkit.dumps(data))
    return path


def measure(path: Path, repeats: int) -> dict:
    """Cold and warm command times [s], the warm kernel time [s] and the steps."""
    import designer

    with tempfile.TemporaryDirectory() as tmp:
        cache, out = Path(tmp) / "cache", Path(tmp) / "out"
        cold = _command(path, cache, out)
        warm = statistics.median(_command(path, cache, out) for _ in range(repeats))
    problem = designer.load_problem(path)
    result = designer.simulate(problem)  # builds or loads the model in this process
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = designer.simulate(problem)
        times.append(time.perf_counter() - t0)
    integration = result.summary.get("integration") or {}
    return {"cold_s": cold, "warm_s": warm, "kernel_s": statistics.median(times),
            "steps": integration.get("steps"), "outcome": result.summary.get("outcome")}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5, help="runs per median (default 5)")
    args = ap.parse_args(argv)
    print(f"{'problem':<34}{'command cold [s]':>17}{'warm [s]':>10}{'kernel [s]':>12}{'steps':>8}")
    with tempfile.TemporaryDirectory() as tmp:
        for vacuum, air in PAIRS:
            for variant, make in (("all criteria", lambda n: REPO / "problems" / f"{n}.toml"),
                                  ("zone only", lambda n: _zone_only(n, Path(tmp)))):
                rows = {}
                for name in (vacuum, air):
                    rows[name] = measure(make(name), args.repeats)
                    r = rows[name]
                    print(f"{name + ' (' + variant + ')':<34}{r['cold_s']:>17.2f}{r['warm_s']:>10.2f}"
                          f"{r['kernel_s']:>12.4f}{str(r['steps']):>8}", flush=True)
                v, a = rows[vacuum], rows[air]
                print(f"  ratio atmosphere / vacuum ({variant}): command cold x{a['cold_s'] / v['cold_s']:.2f}, "
                      f"warm x{a['warm_s'] / v['warm_s']:.2f}, kernel x{a['kernel_s'] / v['kernel_s']:.2f} "
                      f"(target <= 2)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
