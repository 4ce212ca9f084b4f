"""Benchmark: time to first result, whole processes, warm and empty compile cache.

Run ``python benchmarks/startup.py [--repeats N] [--warm-only] [--only NAME]``.
Each command runs as its own process (``python -m designer ...``, outputs
into a temporary folder), several times, and the script prints the median
wall time and CPU time (user + system of the child) per command:

* with a **warm** cache (one untimed run first fills it), ``--repeats``
  times;
* with an **empty** cache (``DESIGNER_CACHE`` set to a new folder for each
  run), once per command unless ``--empty-repeats`` says otherwise.

Where there is one, the hand-written baseline (``benchmarks/scipy_baseline.py``
run as a script: numpy + ``solve_ivp`` DOP853, rtol = atol = 1e-8) runs
side by side, and the ratio baseline / designer is printed (> 1: designer
is faster). Finally ``designer.simulate()`` in this process (summary
complete, error bound included) against the baseline's
``simulate_baseline``, medians of repeated calls.

Timings are printed, never asserted (the machine's other load moves them:
compare the ratios of one run).
"""
from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
HERE = Path(__file__).resolve().parent
PROBLEMS = ROOT / "problems"
EX1 = PROBLEMS / "config-a-example1-case1.toml"
SIX = PROBLEMS / "six-strapons-fig4.toml"

# name, designer arguments, baseline problem (or None)
COMMANDS = [
    ("check Example 1", ["check", EX1], None),
    ("check six strap-ons", ["check", SIX], None),
    ("simulate --no-figures Example 1", ["simulate", EX1, "--no-figures"], EX1),
    ("simulate --no-figures six strap-ons", ["simulate", SIX, "--no-figures"], SIX),
    ("simulate (figures) Example 1", ["simulate", EX1], None),
    ("simulate (figures) six strap-ons", ["simulate", SIX], None),
    ("solve thruster design --no-figures",
     ["solve", PROBLEMS / "config-a-thruster-design.toml", "--no-figures", "--no-progress"], None),
    ("envelope Example 2 --no-figures",
     ["envelope", PROBLEMS / "config-a-example2.toml", "--no-figures", "--no-progress"], None),
    ("montecarlo 20,000 --no-figures",
     ["montecarlo", PROBLEMS / "config-a-thruster-montecarlo.toml", "--samples", "20000",
      "--no-figures", "--no-progress"], None),
]


def run(argv: list, env: dict) -> tuple[float, float]:
    """Wall and CPU time [s] of one child process (it must exit 0 or 1:
    solve exits 1 when its design does not verify, which is a result)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run([str(a) for a in argv], env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode not in (0, 1) or "Traceback" in proc.stderr:
        raise RuntimeError(f"{argv} failed ({proc.returncode}):\n{proc.stderr[-2000:]}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def designer_argv(args: list, out: Path) -> list:
    argv = [sys.executable, "-m", "designer", *args]
    if args[0] != "check":
        argv += ["--out", out]
    return argv


def medians(times: list[tuple[float, float]]) -> tuple[float, float]:
    return statistics.median(w for w, _ in times), statistics.median(c for _, c in times)


def in_process(repeats: int) -> list[str]:
    """designer.simulate() against the baseline's function, in this process."""
    sys.path.insert(0, str(HERE))
    sys.path.insert(0, str(ROOT))
    from scipy_baseline import simulate_baseline

    import designer

    lines = []
    for label, path in (("Example 1", EX1), ("six strap-ons", SIX)):
        problem = designer.load_problem(path)
        designer.simulate(problem)  # warm: model loaded, functions compiled
        simulate_baseline(path, 1e-8, 1e-8)

        def median(fn):
            ts = []
            for _ in range(repeats):
                t0 = time.perf_counter()
                fn()
                ts.append(time.perf_counter() - t0)
            return statistics.median(ts)

        d = median(lambda: designer.simulate(problem))
        b = median(lambda: simulate_baseline(path, 1e-8, 1e-8))
        lines.append(f"| `designer.simulate()` in-process, {label} | warm | {d * 1e3:.1f} ms | "
                     f"{b * 1e3:.1f} ms | {b / d:.2f}x | |")
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="runs per command, warm cache")
    parser.add_argument("--empty-repeats", type=int, default=1, help="runs per command, empty cache")
    parser.add_argument("--warm-only", action="store_true", help="skip the empty-cache runs")
    parser.add_argument("--only", default=None, help="only commands whose name contains this")
    args = parser.parse_args(argv)

    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]),
           "DESIGNER_PROGRESS": "0"}
    rows = ["| command | cache | designer wall (CPU) | baseline wall (CPU) | baseline / designer "
            "| cache entries it makes |", "|---|---|---|---|---|---|"]
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp, "out")
        for name, cmd, base in COMMANDS:
            if args.only and args.only not in name:
                continue
            dargv = designer_argv(cmd, out)
            bargv = [sys.executable, HERE / "scipy_baseline.py", base] if base else None
            run(dargv, env)  # fills the cache
            warm = medians([run(dargv, env) for _ in range(args.repeats)])
            cases = [("warm", warm)]
            entries = ""
            if not args.warm_only:
                empty = []
                for k in range(args.empty_repeats):
                    cache = Path(tmp, f"cache-{name.replace(' ', '_')}-{k}")
                    empty.append(run(dargv, {**env, "DESIGNER_CACHE": str(cache)}))
                    files = list(cache.glob("*.so")) + list(cache.glob("*.casadi"))
                    entries = f"{sum(f.suffix == '.so' for f in files)} libraries + " \
                              f"{sum(f.suffix == '.casadi' for f in files)} serialized"
                cases.append(("empty", medians(empty)))
            bl = medians([run(bargv, env) for _ in range(args.repeats)]) if bargv else None
            first = len(rows)
            for which, (w, c) in cases:
                b = f"{bl[0]:.2f} s ({bl[1]:.2f} s)" if bl else "—"
                ratio = f"{bl[0] / w:.2f}x" if bl else "—"
                made = entries if which == "empty" else ""
                rows.append(f"| `designer {name}` | {which} | {w:.2f} s ({c:.2f} s) | {b} | {ratio} "
                            f"| {made} |")
            print("\n".join(rows[first:]), flush=True)
    if not args.only:
        rows += in_process(max(args.repeats, 5))
    print()
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
