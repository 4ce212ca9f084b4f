"""Command line: ``designer check | simulate | solve | envelope | compare |
montecarlo | report`` (docs/conventions.md §5).

Only parses arguments and calls the public functions a notebook user
would call. Exit codes: 0 ran (a collision is a result), 2 invalid problem
file (nothing written), 1 anything else.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

from designer.errors import ProblemError
from designer.problem import limits
from designer.problem.load import problem_from_dict
from designer.problem.paths import editable_data, set_path
from designer.problem.scenarios import label
from designer.problem.units import OBJECTIVE_UNITS
from designer.problem.units import unit as unit_of
from designer.results.files import remove_stale_report, save_document, to_json
from designer.results.numbers import number, plain
from designer.version import __version__


class UsageError(Exception):
    """A command line that cannot run (exit code 2, like argparse's own)."""


def _count(least: int, most: float | None = None):
    """An argparse type: an integer in ``[least, most]``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if value < least or (most is not None and value > most):
            upper = f" and at most {limits.number(most)}" if most is not None else ""
            raise argparse.ArgumentTypeError(f"must be at least {least}{upper} (got {value})")
        return value

    return parse


def _power_of_two(least: int, most: int):
    """An argparse type: a power of two in ``[least, most]`` (Saltelli's
    design of Sobol' points keeps its balance only then)."""
    count = _count(least, most)

    def parse(text: str) -> int:
        value = count(text)
        if value & (value - 1):
            raise argparse.ArgumentTypeError(
                f"must be a power of 2 (got {value}; nearest {2 ** round(math.log2(value))})")
        return value

    return parse


def _output_folder(out: Path | None, default: Path) -> Path:
    """The folder a command writes into, checked before any work: a folder
    or nothing yet (not a file), and one this user may create or write."""
    path = Path(out) if out is not None else default
    if path.exists() and not path.is_dir():
        raise UsageError(f"--out {path}: is a file, not a folder")
    parent = path
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise UsageError(f"--out {path}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"--out {path}: {parent} is not writable")
    return path


def _output_file(out: Path | None, default: Path) -> Path:
    """A file a command writes (``report --out``), checked like a folder."""
    path = Path(out) if out is not None else default
    if path.is_dir():
        raise UsageError(f"--out {path}: is a folder, not a file")
    _output_folder(path.parent, path.parent)
    return path


def _require_section(problem, section: str, command: str) -> None:
    """A missing section is an invalid problem for this command (exit 2)."""
    if getattr(problem, section) is None:
        raise ProblemError(section, f"the problem has no [{section}] section; 'designer {command}' "
                                    f"needs one (docs/problem-files.md)", problem.source)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="designer",
        description="Design and verify strap-on booster separation systems.")
    parser.add_argument("--version", action="version", version=f"designer {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    check = sub.add_parser("check", help="validate a problem file")
    check.add_argument("file", type=Path, help="the problem file (TOML) to validate")

    sim = sub.add_parser("simulate", help="forward simulation and clearances")
    sim.add_argument("file", type=Path, help="the problem file (TOML) to simulate")
    sim.add_argument("--out", type=Path, default=None,
                     help="output folder (default results/<problem name>/)")
    sim.add_argument("--json", action="store_true", help="print summary.json to standard output")
    sim.add_argument("--no-figures", action="store_true", help="skip the figures")
    sim.add_argument("--animate", action="store_true",
                     help="also write the animation separation.gif (several seconds)")

    sol = sub.add_parser("solve", help="design optimisation and re-verification")
    sol.add_argument("file", type=Path, help="the problem file (TOML) to solve")
    sol.add_argument("--out", type=Path, default=None,
                     help="output folder (default results/<problem name>/)")
    sol.add_argument("--json", action="store_true", help="print design.json to standard output")
    sol.add_argument("--no-figures", action="store_true", help="skip the figures")
    sol.add_argument("--verbose", action="store_true", help="show IPOPT's iterations")
    sol.add_argument("--no-progress", action="store_true", help="no stage messages on stderr")
    sol.add_argument("--multistart", type=_count(0, 64), default=None, metavar="N",
                     help="also N seeded Latin-hypercube starts in the bounds (overrides [design] multistart)")
    where = sol.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_count(1, 64), default=1, metavar="K",
                       help="the multistart's starts on a local Dask cluster of K single-threaded "
                            "workers (default 1: in this process), or with [design.reliability] "
                            "its Monte Carlo runs (K > 1); the result does not depend on K")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="the same on a running Dask cluster: its scheduler's address "
                            "(e.g. tcp://host:8786; docs/cluster.md)")

    env = sub.add_parser("envelope", help="specification envelope (no-collision domain, "
                                          "verified tolerance box and ellipse)")
    env.add_argument("file", type=Path, help="the problem file (TOML) to sweep")
    env.add_argument("--out", type=Path, default=None,
                     help="output folder (default results/<problem name>/); holds the "
                          "checkpoint of an interrupted sweep")
    env.add_argument("--json", action="store_true", help="print envelope.json to standard output")
    env.add_argument("--no-figures", action="store_true", help="skip the figures")
    env.add_argument("--threads", type=_count(1, 1024), default=2,
                     help="cores of the batch evaluator in this process (default 2; the whole "
                          "sweep without Dask)")
    where = env.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_count(1, 1024), default=None, metavar="K",
                       help="run the sweep on a local Dask cluster of K single-threaded workers "
                            "(the result does not depend on K)")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="run the sweep on a running Dask cluster: its scheduler's address "
                            "(e.g. tcp://host:8786; docs/cluster.md)")
    env.add_argument("--no-progress", action="store_true", help="no progress bar")

    cmp_ = sub.add_parser("compare", help="designs side by side (problem files or design.toml)")
    cmp_.add_argument("files", type=Path, nargs="+", metavar="FILE",
                      help="the designs: problem files (TOML) or design.toml files of 'designer solve'")
    cmp_.add_argument("--out", type=Path, default=None,
                      help="output folder (default results/comparison/)")
    cmp_.add_argument("--json", action="store_true", help="print comparison.json to standard output")
    cmp_.add_argument("--no-figures", action="store_true", help="skip the figures")
    cmp_.add_argument("--samples", type=_count(1, limits.SAMPLES.value), default=None, metavar="N",
                      help="also P(contact) of each design with [dispersions], by N Monte Carlo samples")

    mc = sub.add_parser("montecarlo", help="Monte Carlo dispersions ([dispersions] section)")
    mc.add_argument("file", type=Path, help="the problem file (TOML) to disperse")
    mc.add_argument("--samples", type=_count(1, limits.SAMPLES.value), default=None,
                    help="number of samples (default [dispersions] samples)")
    mc.add_argument("--seed", type=_count(0, 2 ** 63 - 1), default=None,
                    help="random seed (default [dispersions] seed)")
    where = mc.add_mutually_exclusive_group()  # both given: argparse's usage error, exit 2
    where.add_argument("--workers", type=_count(1, 1024), default=None, metavar="K",
                       help="start a local Dask cluster of K single-threaded workers")
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="address of a running Dask scheduler (e.g. tcp://host:8786)")
    mc.add_argument("--threads", type=_count(1, 1024), default=2,
                    help="cores of a local run without Dask (default 2)")
    mc.add_argument("--out", type=Path, default=None,
                    help="output folder (default results/<problem name>/); holds the "
                         "checkpoint of an interrupted run")
    mc.add_argument("--json", action="store_true", help="print montecarlo.json to standard output")
    mc.add_argument("--no-figures", action="store_true", help="skip the figures")
    mc.add_argument("--no-progress", action="store_true", help="no progress bar")
    mc.add_argument("--method", choices=("plain", "form", "importance", "subset"), default="plain",
                    help="plain sampling (default), or a rare-event estimator (OpenTURNS) writing "
                         "rare_event.json (docs/reliability.md)")
    mc.add_argument("--sobol", type=_power_of_two(16, 2 ** 16), default=None, metavar="N",
                    help="also Sobol indices of the clearance and of contact from N (Q + 2) "
                         "separations (SALib; N a power of 2)")

    for command in (sim, sol, env, cmp_, mc):
        command.add_argument("--no-report", action="store_true",
                             help="write no report.html (a stale one is removed all the same)")

    cch = sub.add_parser("cache", help="the compile cache: where it is and its size, or empty it")
    cch.add_argument("action", choices=["info", "clear"])

    rep = sub.add_parser("report", help="one self-contained HTML page of a results folder")
    rep.add_argument("folder", type=Path, metavar="RESULTS_DIR",
                     help="a folder of results (summary.json, design.json, envelope.json, "
                          "montecarlo.json or comparison.json)")
    rep.add_argument("--out", type=Path, default=None,
                     help="HTML file to write (default RESULTS_DIR/report.html)")
    return parser


def _print_envelope(doc: dict, out: Path) -> None:
    axes = doc["axes"]
    print(f"{doc['problem']}: envelope over {axes[0]['path']} x {axes[1]['path']} "
          f"({len(axes[0]['values'])} x {len(axes[1]['values'])} points, "
          f"{len(doc['scenarios'])} scenarios, {doc['cases']} cases; criteria "
          f"{', '.join(doc['criteria'])}; margin {doc['margin']:g} m)")
    for sc in doc["scenarios"]:
        print(f"  {sc['label']:<40} safe {100 * sc['safe_fraction']:5.1f} % of the grid")
    print(f"  {'safe in every scenario':<40} safe {100 * doc['common_safe_fraction']:5.1f} %")
    spec = doc["specification"]
    if spec.get("status", "ok") != "ok" or "box" not in spec:
        print(f"  specification: {spec.get('status')}")
    else:
        box, ell = spec["box"], spec["ellipse"]
        units = [_unit(ax["path"]) for ax in axes]
        for k, ax in enumerate(axes):
            print(f"  box: {ax['path']} = {number(box['center'][k], units[k], '.6g')} "
                  f"+/- {number(box['half_width'][k], units[k])}")
        print(f"  ellipse: centre ({number(ell['center'][0], units[0], '.6g')}, "
              f"{number(ell['center'][1], units[1], '.6g')}), half-extent "
              f"+/- {number(ell['half_extent'][0], units[0])}, +/- {number(ell['half_extent'][1], units[1])}")
        for name in ("box", "ellipse"):
            v = spec["verification"][name]
            print(f"  {name} {'VERIFIED' if v['verified'] else 'NOT VERIFIED'}: worst clearance "
                  f"{v['worst_clearance']:.4f} m at {v['simulations']} re-simulated boundary points, "
                  f"{v['worst_interior_batch']:.4f} m inside (batch)"
                  + (f"; shrunk to {v['scale']:.3g} of the optimum" if v["shrink_steps"] else ""))
    t = doc.get("timing_s")  # absent from a saved envelope.json (it is in timing.json)
    times = "" if t is None else (
        f"; sweep {t['sweep']:.2f} s, boundaries {t['boundaries']:.2f} s, specification "
        f"{t['specification_and_verification']:.2f} s, total {t['total']:.2f} s")
    print(f"  batch step {doc['batch']['max_step_s']:g} s{times}")
    print(f"  written to {out}/")


def _stage_printer():
    """``progress(message)`` printing each stage of a solve to stderr with
    the seconds since the first (stdout stays the summary or the JSON)."""
    t0 = time.perf_counter()

    def say(message: str) -> None:
        print(f"[{time.perf_counter() - t0:6.1f} s] {message}", file=sys.stderr, flush=True)

    return say


def _print_design(summary: dict, out: Path) -> None:
    """``designer solve``'s summary: every number with its unit, below its
    noise as 0 (docs/conventions.md §5)."""
    obj = summary["objective"]
    print(f"{summary['problem']}: {summary['status'].upper()}, "
          f"{'verified' if summary['verified'] else 'NOT VERIFIED'} by simulation")
    sim = obj.get("value_sim")
    unit = OBJECTIVE_UNITS.get(obj["name"], "")
    resim = f" (re-simulated {number(sim, unit, '.6g')})" if sim is not None else ""
    print(f"  objective {obj['name']} ({obj['scenario']} scenario) = {number(obj['value'], unit, '.6g')}{resim}")
    for path, value in summary["variables"].items():
        lo, hi = summary["bounds"][path]
        side = summary["sensitivity"]["bounds"][path]["active"]
        u = _unit(path)
        print(f"  {path:<40} {plain(value, u, '.6g'):>12} {u:<6} [{lo:g}, {hi:g}]"
              + (f"  at {side} bound" if side else ""))
    from designer.design.report import lines  # the certificate and what binds

    for line in lines(summary):
        print(line)
    print(f"  margin {summary['margin']:g} m; d(objective)/d(margin) = {_per_margin(summary, unit)}")
    for sc in summary["scenarios"]:
        nlp = ", ".join(f"{k} {v:.4f}" for k, v in sc["min_clearance_nlp"].items())
        sim = ", ".join(f"{k} {v:.4f}" for k, v in sc.get("min_clearance_sim", {}).items())
        nlp = f"NLP {nlp} m, " if nlp else ""
        print(f"  scenario {label(sc['values'] or {})}: min clearance {nlp}simulation {sim} m")
        if sc.get("separation_complete_sim") is False:
            print(f"    INCONCLUSIVE window (not verified): {sc['completion_reason']}")
    s = summary["solver"]
    solves = len(summary.get("mesh_history", [])) or 1
    # the time is absent from a saved design.json (it is in timing.json)
    took = f"{s['wall_time_s']:.2f} s in all, " if "wall_time_s" in s else ""
    print(f"  ipopt: {s['return_status']}, {s['iterations']} iterations"
          f"{f' (last of {solves} solves)' if solves > 1 else ''}, {took}"
          f"{s['transcription']['intervals']} intervals of degree {s['transcription']['degree']}")
    _print_requirements(summary)
    print(f"  written to {out}/")


def _unit(path: str) -> str:
    """The unit of a key path ("" for a factor or a path of no field)."""
    try:
        return unit_of(path)
    except KeyError:
        return ""


def _per_margin(summary: dict, objective_unit: str) -> str:
    """d(objective)/d(margin) with its unit; 0 when no clearance condition
    binds (an inactive condition's multiplier is the interior point's
    residue, not a sensitivity: docs/conventions.md §5)."""
    per_margin = summary["sensitivity"]["objective_per_margin"]
    if per_margin is None:
        return "not known (a design of the simulator's polish: no NLP multipliers)"
    unit = f"{objective_unit} per m".strip()
    margins = [c for c in summary.get("conditions") or [] if c["condition"] == "clearance_margin"]
    if margins and not any(c["active"] for c in margins):
        return f"0 {unit} (no clearance condition binds)"
    return f"{per_margin:.4g} {unit}"


def _print_simulation(summary: dict, out: Path) -> None:
    from designer.model.metrics import ZERO_MOMENT  # the simulate command's own subsystem

    crit = summary["criteria"]
    print(f"{summary['problem']}: {summary['outcome'].upper()} "
          f"(criteria {', '.join(crit)}; margin {summary['margin']:g} m)")
    print(f"  {'strap-on':>8}  " + "  ".join(f"{c + ' min (m) @ t (s)':>24}" for c in crit)
          + "  contact")
    for s in summary["strapons"]:
        if not s["separating"]:
            continue
        cells = "  ".join(f"{s['min_clearance'][c]:>12.4f} @ {s['min_clearance_time'][c]:>8.4f}"
                          for c in crit)
        c = s["contact"]
        contact = f"{c['location']} at {c['time']:.4f} s ({c['criterion']})" if c else "none"
        print(f"  {s['number']:>8}  {cells:>24}  {contact}")
    done = summary.get("completion") or {}
    if done.get("complete") is False:
        print(f"  INCONCLUSIVE: the separation was not over when the window ended at "
              f"{summary['duration']:g} s: {done['reason']}")
        if done.get("suggested_duration") is not None:
            print(f"  a window that holds it: [problem] duration = {done['suggested_duration']:g} "
                  f"(every strap-on past the vehicle's aft end)")
    elif done.get("complete"):
        print(f"  separation complete: every strap-on past the vehicle's aft end by "
              f"{max(e['passed_time'] for e in done['strapons']):.3f} s, no closer after the window "
              f"(continued to {done['checked_until']:g} s)")
    core = summary["core"]
    peak = core["peak_disturbance_moment_magnitude"]
    print("  peak mechanism moment on the core: "
          + (f"{peak:.4g} N m at {core['peak_disturbance_moment_time']:.4f} s" if peak >= ZERO_MOMENT else
             "0 N m" if peak == 0.0 else
             f"0 N m (below {ZERO_MOMENT:g} N m: the ring's reactions cancel to rounding)"))
    if core.get("control") is not None:
        _print_control(core["control"])
    if summary.get("aerodynamics") is not None:
        _print_aerodynamics(summary)
    integ = summary["integration"]
    if integ.get("position_error_estimate_m") is not None:
        print(f"  integration: {integ['steps']} steps, position error <= "
              f"{integ['position_error_estimate_m']:.2g} m")
    _print_requirements(summary)
    print(f"  written to {out}/")


def _print_control(c: dict) -> None:
    """The core's control loop in a simulation summary (docs/control.md)."""
    from designer.model.metrics import ZERO_MOMENT

    moments = ", ".join("0" if abs(v) < ZERO_MOMENT else f"{v:.4g}" for v in c["control_moment_peak"])
    print(f"  core under its control loop: peak attitude error {c['attitude_error_peak_deg']:.4g} deg "
          f"at {c['attitude_error_peak_time']:.4f} s, peak rate error {c['rate_error_peak_deg_s']:.4g} "
          f"deg/s, peak control moment [{moments}] N m")
    if c.get("error_rising_at_end"):
        print("  the core's error still rises when the window ends: a later peak may be larger "
              "(lengthen problem.duration to see it)")
    for sat in c["saturation"]:
        print(f"  actuator saturated on axis {sat['axis']} from {sat['start']:.4f} to {sat['end']:.4f} s")
    if c.get("excursion_margin_deg") is not None:
        print(f"  peak error against the least permissible excursion "
              f"{c['permissible_excursion_min_deg']:.4g} deg: {c['excursion_verdict'].upper()} "
              f"(margin {c['excursion_margin_deg']:.4g} deg)")


def _print_aerodynamics(summary: dict) -> None:
    """The free stream and the peak aerodynamic loads in a simulation
    summary (docs/aerodynamics.md)."""
    a = summary["aerodynamics"]
    print(f"  free stream: q = {a['q']:.6g} Pa, V = {a['speed']:.6g} m/s, rho = {a['density']:.4g} kg/m^3, "
          f"alpha = {a['alpha_deg']:g} deg, beta = {a['beta_deg']:g} deg")
    bodies = [("core", summary["core"].get("aerodynamics"))]
    bodies += [(f"strap-on {s['number']}", s.get("aerodynamics")) for s in summary["strapons"]]
    for name, e in bodies:
        if e is not None:
            print(f"  peak aerodynamic load on the {name}: {e['peak_force_magnitude']:.4g} N at "
                  f"{e['peak_force_time']:.4f} s, {e['peak_moment_magnitude']:.4g} N m at "
                  f"{e['peak_moment_time']:.4f} s")


def _print_requirements(document: dict) -> None:
    """The requirements table of a result (docs/conventions.md §5), failed first."""
    from designer.results.requirements import lines

    for line in lines(document.get("requirements") or []):
        print(line)


def _save_and_report(result, document: dict, args, out: Path, printer) -> None:
    """Write a result's files, then print its JSON (``--json``) or summary."""

    result.save(out, figures=not args.no_figures)
    if args.json:
        sys.stdout.write(to_json(document))
    else:
        printer(document, out)


def _write_report(args, out: Path) -> None:
    """``report.html`` of the results just written to ``out`` (after every
    file, the animation included), unless ``--no-report``; saving them
    removed any stale one, so a report never describes other results."""
    if args.no_report:
        return
    import designer

    path = designer.report(out)
    if not args.json:
        print(f"  report written to {path}")


def _with_multistart(problem, n: int):
    """The problem with ``[design] multistart = n`` (validated like the file)."""

    return problem_from_dict(set_path(editable_data(problem), "design.multistart", n), source=problem.source)


def _solve_reliable(problem, args, out: Path) -> int:
    """``designer solve`` of a problem with ``[design.reliability]``: exit 0
    only when the design is optimal, verified and certified."""
    from designer.studies.reliability import reliability_lines, reliable_solve

    result = reliable_solve(problem, verbose=args.verbose,
                            progress=None if args.no_progress else _stage_printer(),
                            workers=args.workers if args.workers > 1 else None,
                            scheduler=args.scheduler)
    _save_and_report(result, result.summary, args, out, _print_design)
    if not args.json:
        print("\n".join(reliability_lines(result.summary)))
    _write_report(args, out)
    s = result.summary
    if s["status"] != "optimal" or not s["verified"] or not s["reliability"]["certified"]:
        last = s["reliability"]["last_upper_bound"]
        print(f"error: the requirement P(contact) <= {s['reliability']['max_probability']:g} at "
              f"{s['reliability']['confidence']:.0%} confidence is not certified"
              + (f" (upper bound of the last design assessed, iteration {last['iteration']}: "
                 f"{last['upper_bound']:.3g})" if last is not None else "")
              + "; see design.json", file=sys.stderr)
        return 1
    return 0


def _compare(args) -> int:
    import designer
    from designer.studies.compare import print_comparison

    problems = [designer.load_problem(f) for f in args.files]  # all valid before any work
    out = _output_folder(args.out, Path("results") / "comparison")
    result = designer.compare(problems, samples=args.samples)
    _save_and_report(result, result.document, args, out, print_comparison)
    _write_report(args, out)
    return 0


def _report(args) -> int:
    import designer

    if not args.folder.is_dir():
        print(f"error: {args.folder}: not a results folder", file=sys.stderr)
        return 2
    out = _output_file(args.out, args.folder / "report.html")
    try:
        path = designer.report(args.folder, out=out)
    except FileNotFoundError as exc:
        why = str(exc.strerror or exc)
        prefix = f"{args.folder}: "
        print(f"error: {args.folder}: {why[len(prefix):] if why.startswith(prefix) else why}",
              file=sys.stderr)
        return 2
    print(f"report written to {path}")
    return 0


def _rare_event(problem, args) -> int:
    """``designer montecarlo --method form|importance|subset``."""
    from designer.studies.rare_events import print_rare_event, rare_event

    out = _output_folder(args.out, Path("results") / problem.name)
    doc = rare_event(problem, args.method, seed=args.seed)
    remove_stale_report(out)  # the page has no rare-event section: no report, and no stale one
    save_document(out, "rare_event.json", doc)
    if args.json:
        sys.stdout.write(to_json(doc))
    else:
        print_rare_event(doc, out)
    return 0


def _cache(args) -> int:
    """``designer cache info|clear``: the compile cache's folder, entries
    and bound, or remove every entry."""
    from designer.native import cache

    if args.action == "clear":
        print(f"removed {cache.clear()} entries from {cache.cache_dir()}")
        return 0
    info = cache.info()
    print(f"compile cache {info['folder']}: {info['entries']} entries, "
          f"{info['bytes'] / 2 ** 20:.1f} MB of at most {info['max_bytes'] / 2 ** 20:.0f} MB "
          f"(DESIGNER_CACHE_MAX_MB; least recently used removed first)")
    return 0


def _animate(result, out: Path) -> None:
    """``designer simulate --animate``: the animated GIF of both projected
    views, after the still figures (it costs several seconds)."""
    from designer.plots.projection import animate_separation

    path = animate_separation(result, filename=out / "separation.gif")
    print(f"  animation written to {path}")


def _montecarlo(problem, args) -> int:
    import designer
    from designer.studies.montecarlo import print_montecarlo

    _require_section(problem, "dispersions", "montecarlo")
    if args.method != "plain":
        return _rare_event(problem, args)
    out = _output_folder(args.out, Path("results") / problem.name)
    result = designer.montecarlo(problem, samples=args.samples, seed=args.seed,
                                 workers=args.workers, scheduler=args.scheduler,
                                 threads=args.threads, checkpoint=out,
                                 progress=False if args.no_progress else None)
    if args.sobol:
        from designer.studies.sensitivity import sobol_indices

        result.document["sensitivity"] = sobol_indices(problem, args.sobol, seed=result.document["seed"])

    def printer(doc: dict, folder: Path) -> None:
        print_montecarlo(doc, folder)
        if doc.get("sensitivity"):
            from designer.studies.sensitivity import sensitivity_lines

            print("\n".join(sensitivity_lines(doc["sensitivity"])))

    _save_and_report(result, result.document, args, out, printer)
    _write_report(args, out)
    return 0


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    import designer

    try:
        if args.command == "compare":
            return _compare(args)
        if args.command == "report":
            return _report(args)
        if args.command == "cache":
            return _cache(args)
        problem = designer.load_problem(args.file)
        if args.command == "check":
            print(f"{args.file}: valid ({problem.name}: {problem.strapons.count} strap-ons, "
                  f"mechanism {problem.mechanism.type})")
            return 0
        if args.command in ("solve", "envelope"):
            _require_section(problem, "design" if args.command == "solve" else "envelope",
                             args.command)
        if args.command != "montecarlo":
            out = _output_folder(args.out, Path("results") / problem.name)
        if args.command == "simulate":
            result = designer.simulate(problem)
            _save_and_report(result, result.summary, args, out, _print_simulation)
            if args.animate:
                _animate(result, out)
            _write_report(args, out)
            return 0
        if args.command == "solve":
            if problem.design is not None and problem.design.reliability is not None:
                return _solve_reliable(problem, args, out)
            if args.multistart is not None:
                problem = _with_multistart(problem, args.multistart)
            result = designer.solve(problem, verbose=args.verbose, workers=args.workers,
                                    scheduler=args.scheduler,
                                    progress=None if args.no_progress else _stage_printer())
            _save_and_report(result, result.summary, args, out, _print_design)
            _write_report(args, out)
            if result.summary["status"] != "optimal" or not result.summary["verified"]:
                print(f"error: the design is {result.summary['status']} and "
                      f"{'verified' if result.summary['verified'] else 'not verified'}; "
                      "see design.json", file=sys.stderr)
                return 1
            return 0
        if args.command == "envelope":
            result = designer.envelope(problem, checkpoint=out, threads=args.threads,
                                       workers=args.workers, scheduler=args.scheduler,
                                       progress=False if args.no_progress else None)
            result.save(out, figures=not args.no_figures)
            if args.json:
                sys.stdout.write(result.json())
            else:
                _print_envelope(result.document, out)
            _write_report(args, out)
            return 0
        if args.command == "montecarlo":
            return _montecarlo(problem, args)
    except (ProblemError, UsageError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 1
    except Exception as exc:  # reported, not a traceback: exit 1 (docs/conventions.md §5)
        print(f"error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    return 1


if __name__ == "__main__":
    sys.exit(main())
