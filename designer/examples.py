"""Regenerate every bundled result in ``results/`` with the commands the
README documents: ``python -m designer.examples`` from the repository root.

The results are the output of the tool as it stands, never edited by hand.
Each entry runs one command of :mod:`designer.cli` in this process, in the
order that their inputs need (the comparison reads the thruster design's
``design.toml``); then the HTML reports the README links are rewritten.
Run times are written apart, to ``results/timing.json``, which git ignores:
a rerun changes no tracked file but the ones whose physics changed.

``--only NAME`` regenerates one result (its folder name); ``--list`` prints
the commands.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

from designer import cli

PROBLEMS = Path("problems")
RESULTS = Path("results")


def _run(command: str, *files: str, out: str, extra: tuple[str, ...] = ()) -> list[str]:
    return [command, *[str(PROBLEMS / f"{f}.toml") if "/" not in f else f for f in files],
            "--out", str(RESULTS / out), *extra]


BUNDLED: list[tuple[str, list[str]]] = [
    ("config-a-thruster-design", _run("solve", "config-a-thruster-design", out="config-a-thruster-design",
                                      extra=("--no-progress",))),
    ("config-a-spring-design", _run("solve", "config-a-spring-design", out="config-a-spring-design",
                                    extra=("--no-progress",))),
    # the core under its control loop (docs/control.md)
    ("config-a-thruster-control", _run("solve", "config-a-thruster-control", out="config-a-thruster-control",
                                       extra=("--no-progress",))),
    ("config-a-thruster-control-optimum", _run("simulate", "results/config-a-thruster-control/design.toml",
                                               out="config-a-thruster-control-optimum")),
    ("config-a-thruster-control-montecarlo", _run("montecarlo", "results/config-a-thruster-control/design.toml",
                                                  out="config-a-thruster-control-montecarlo",
                                                  extra=("--no-progress",))),
    ("config-a-spring-control", _run("solve", "config-a-spring-control", out="config-a-spring-control",
                                     extra=("--no-progress",))),
    ("config-a-spring-control-montecarlo", _run("montecarlo", "results/config-a-spring-control/design.toml",
                                                out="config-a-spring-control-montecarlo",
                                                extra=("--no-progress",))),
    ("comparison-control", _run("compare", "results/config-a-thruster-design/design.toml",
                                "results/comparison-control/ideal-design-under-control.toml",
                                "results/config-a-thruster-control/design.toml", out="comparison-control")),
    ("six-strapon-spring-design", _run("solve", "six-strapon-spring-design", out="six-strapon-spring-design",
                                       extra=("--no-progress",))),
    ("eight-strapon-spring-design", _run("solve", "eight-strapon-spring-design",
                                         out="eight-strapon-spring-design", extra=("--no-progress",))),
    *[(f"config-a-example1-case{c}", _run("simulate", f"config-a-example1-case{c}",
                                          out=f"config-a-example1-case{c}")) for c in (1, 2, 3)],
    *[(name, _run("simulate", name, out=name))
      for name in ("config-a-black-box", "config-a-springs")],
    ("six-strapons-fig4", _run("simulate", "six-strapons-fig4", out="six-strapons-fig4", extra=("--animate",))),
    # in the atmosphere (docs/aerodynamics.md; illustrative slender-body coefficients)
    ("config-a-atmosphere", _run("simulate", "config-a-atmosphere", out="config-a-atmosphere")),
    ("config-a-atmosphere-envelope", _run("envelope", "config-a-atmosphere-envelope",
                                          out="config-a-atmosphere-envelope", extra=("--no-progress",))),
    ("config-a-atmosphere-design", _run("solve", "config-a-atmosphere-design", out="config-a-atmosphere-design",
                                        extra=("--no-progress",))),
    ("config-a-atmosphere-montecarlo", _run("montecarlo", "config-a-atmosphere-montecarlo",
                                            out="config-a-atmosphere-montecarlo",
                                            extra=("--no-progress", "--sobol", "512"))),
    ("comparison-atmosphere", _run("compare", "config-a-example1-case1", "config-a-atmosphere",
                                   "results/config-a-thruster-design/design.toml",
                                   "results/config-a-atmosphere-design/design.toml", out="comparison-atmosphere")),
    *[(name, _run("envelope", name, out=name, extra=("--no-progress",)))
      for name in ("config-a-example2", "config-a-springs-envelope")],
    ("comparison-example1", _run("compare", "config-a-example1-case1", "config-a-example1-case2",
                                 "config-a-example1-case3", "results/config-a-thruster-design/design.toml",
                                 out="comparison-example1")),
    ("config-a-thruster-montecarlo", _run("montecarlo", "config-a-thruster-montecarlo",
                                          out="config-a-thruster-montecarlo",
                                          extra=("--workers", "2", "--no-progress", "--sobol", "2048"))),
    ("config-a-thruster-reliability", _run("solve", "config-a-thruster-reliability",
                                           out="config-a-thruster-reliability", extra=("--no-progress",))),
    ("config-a-spring-reliability", _run("solve", "config-a-spring-reliability",
                                         out="config-a-spring-reliability", extra=("--no-progress",))),
    ("config-a-thruster-rare", _run("montecarlo", "config-a-thruster-rare", out="config-a-thruster-rare",
                                    extra=("--method", "subset"))),
]
"""(result folder, command line) of every bundled result, in running order."""

UNDER_CONTROL = RESULTS / "comparison-control" / "ideal-design-under-control.toml"
"""The ideal-control thruster optimum with the loop of config-a-thruster-control
added: how that design fares when the core is not held (written before the
comparison that reads it, :func:`write_under_control`)."""


def write_under_control() -> None:
    """Write :data:`UNDER_CONTROL`: ``results/config-a-thruster-design/design.toml``
    (the optimum under ideal control) with the ``[core.control]`` table of
    ``problems/config-a-thruster-control.toml`` and its own name."""
    import tomlkit

    design = tomlkit.parse((RESULTS / "config-a-thruster-design" / "design.toml").read_text())
    loop = tomlkit.parse((PROBLEMS / "config-a-thruster-control.toml").read_text())["core"]["control"]
    design["core"]["control"] = loop
    design["problem"]["name"] = "ideal-design-under-control"
    design["problem"]["description"] = ("The thruster optimum under ideal control "
                                        "(results/config-a-thruster-design/design.toml) with the core "
                                        "under the loop of problems/config-a-thruster-control.toml.")
    UNDER_CONTROL.parent.mkdir(parents=True, exist_ok=True)
    text = "# Written by python -m designer.examples (write_under_control); do not edit.\n" + \
        tomlkit.dumps(design)
    UNDER_CONTROL.write_text(text)


REPORTS = ["comparison-example1", "config-a-example1-case1", "config-a-spring-design",
           "config-a-thruster-design", "config-a-thruster-montecarlo", "six-strapon-spring-design"]
"""Folders whose ``report.html`` the README links."""


def _commit_time() -> str | None:
    """The time of the checked-out commit (the date the reports carry)."""
    try:
        run = subprocess.run(["git", "log", "-1", "--format=%ct"], capture_output=True, text=True,
                             check=True)
    except (OSError, subprocess.CalledProcessError):
        return None
    return run.stdout.strip() or None


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m designer.examples", description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", action="append", metavar="NAME", help="regenerate this result only")
    parser.add_argument("--list", action="store_true", help="print the commands and stop")
    args = parser.parse_args(argv)
    if not (PROBLEMS.is_dir() and RESULTS.is_dir()):
        parser.error("run it from the repository root (problems/ and results/ not found here)")
    chosen = [(n, c) for n, c in BUNDLED if not args.only or n in args.only]
    if args.list:
        for _, command in chosen:
            print("designer " + " ".join(command))
        return 0
    os.environ.setdefault("SOURCE_DATE_EPOCH", _commit_time() or str(int(time.time())))
    timing: dict[str, float] = {}
    failed = []
    for name, command in chosen:
        if name == "comparison-control":
            write_under_control()
        print(f"[examples] designer {' '.join(command)}", file=sys.stderr, flush=True)
        start = time.perf_counter()
        code = cli.main(command)
        timing[name] = round(time.perf_counter() - start, 2)
        if code not in (0, 1):  # 1: a run whose verdict is a collision or an unmet requirement
            failed.append(name)
    for name in REPORTS:
        if not args.only or name in args.only:
            cli.main(["report", str(RESULTS / name)])
    path = RESULTS / "timing.json"
    previous = json.loads(path.read_text()) if path.is_file() else {}
    path.write_text(json.dumps({**previous, **timing}, indent=2) + "\n")
    if failed:
        print(f"[examples] failed: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
