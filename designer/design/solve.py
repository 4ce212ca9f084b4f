"""``designer.solve``: design optimisation, re-verified by simulation.

1. Start from the problem's own values (or each variable's ``initial``)
   and simulate every scenario: the phase structure and the initial guess.
2. Solve the collocation NLP (:mod:`designer.design.nlp`) with IPOPT.
3. Write the optimum into the problem (``design.toml``) and re-simulate
   every scenario with the exact criteria. A margin violated by more than
   1 mm refines the mesh (doubles the intervals) and solves again, up to
   ``transcription.max_refinements`` times. A margin missed by less (the
   clearance dipping between collocation points, typically micrometres)
   is closed by a back-off: the NLP's margin is raised by 1.25 times the
   shortfall and the problem solved again from the optimum, at most
   :data:`BACKOFF_TRIES` times. ``verified`` means every margin is kept
   exactly; a design that is not is reported as such — never as a silent
   success.
4. An optimum whose simulation separates in another event sequence than
   the NLP's phases is transcribed again from that simulation (re-phased).
   A large NLP's verified optimum is meanwhile polished on the simulator
   in a second process (:mod:`designer.design.side_polish`).
5. The simulator certifies the optimum (:mod:`designer.design.certificate`),
   or finds a better design: the solve continues from it, by a new NLP or
   by the polish on the simulator alone (or keeps the second process's
   polish, when that is certified and better).
6. Every verified design met is kept (a failed NLP's iterate is simulated
   too), and so are the designs of the simulator starts
   (:func:`search_from_starts`, local searches from seeded starts in a
   second process beside the first NLP). The best kept design is polished
   when it beats the solve's own by more than the certificate's threshold,
   and an NLP optimum the simulator cannot verify is recovered on it
   (:func:`polish_start`). ``[design] max_seconds`` stops new solves and
   certificates and returns the best verified design.
"""

from __future__ import annotations

import functools
import importlib
import threading
import time
import weakref
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import tomlkit

from designer.design import side_polish
from designer.design.certificate import IMPROVEMENT, certify, polish
from designer.design.convex_start import convex_start
from designer.design.evaluate import Evaluator
from designer.design.local_search import epigraph_search
from designer.design.multistart import best_start, latin_hypercube_starts, run_starts
from designer.design.nlp import DesignNLP, NLPSolution, expand_linked
from designer.design.phases import phases_of
from designer.design.report import conditions_report
from designer.errors import ProblemError
from designer.problem import scenarios as scenario_mod
from designer.problem.load import as_problem, problem_from_dict
from designer.problem.paths import editable_data, numeric_leaves, problem_data, set_path
from designer.problem.schema import Problem
from designer.problem.units import OBJECTIVE_UNITS
from designer.results import requirements, summaries
from designer.results.files import atomic_write_text, remove_stale_report, save_document
from designer.simulation.metrics import moment_rms
from designer.simulation.run import simulate

VERIFY_TOL = 1e-3
"""m: a shortfall below this is closed by a back-off, beyond it by mesh refinement."""
BACKOFF_TRIES = 3
EXCURSION_TOL_DEG = 0.05
"""deg: an excursion shortfall below this is closed by a back-off too."""
MAX_ROUNDS = 4
"""Most continuations from a better design the certificate found."""
RESOLVE_GAIN = 0.02
"""The NLP is solved again from the certificate's better design only when
that design is at least 2 % better; a smaller step is finished by the
polish on the simulator, which takes seconds where a new transcription
takes tens of them (the eight-strap-on design: a 0.39 % step, a re-phased
NLP that stalled for 44 s, a polish of 4 s; the six-strap-on design: a
1.7 % step, a re-solve of 14 s that gained 1.3 %, then the polish
anyway)."""
MAX_REPHASES = 4
"""Most re-phasings (a transcription rebuilt from the optimum's simulation)."""
REPHASE_ITERATIONS = 1
"""An NLP transcribed again after the first converged one (re-phased or
refined) may take this many times that one's iterations (at least
:data:`MIN_REPHASE_ITERATIONS`). Its start can have events microseconds
apart; from such a start IPOPT either converges in about as many
iterations as the first solve or stalls (a re-phased six-strap-on
transcription ran for minutes without converging). A stalled solve counts
as failed, and the simulator's certificate and polish take over from the
verified design before it."""
MIN_REPHASE_ITERATIONS = 30
FIRST_ITERATIONS = {"exact": 3000, "limited-memory": 500}
"""IPOPT iterations of the first NLP. A quasi-Newton solve that needs more
is creeping: a generated three-strap-on thruster design's first NLP took
tiny full steps (2e-3) for more than 650 iterations, 100 s, its objective
falling 1e-4 per iteration. The bundled ones converge in 20 to 74. A
stopped solve's last iterate is simulated, kept if verified, and the
simulator's recovery goes on from the NLP's point."""
BACKOFF_FACTOR = 1.25
"""The back-off adds this times the shortfall (+1 µm): the dip between
collocation points barely changes with it, so a little over one suffices."""


@dataclass(repr=False)
class DesignResult:
    """A solved design with its verification.

    Attributes
    ----------
    problem : Problem
        The design problem as given.
    optimum : Problem
        The problem with the optimal values filled in (``design.toml``).
    nlp : NLPSolution
    verification : list of SimulationResult
        One forward simulation of the optimum per scenario.
    start : list of SimulationResult
        The starting design simulated, per scenario.
    summary : dict
        The ``design.json`` document.
    """

    problem: object
    optimum: object
    nlp: NLPSolution
    verification: list
    start: list
    scenarios: list
    summary: dict
    design_toml: str
    history: list = field(default_factory=list)

    def __repr__(self) -> str:
        return summaries.design_repr(self.summary)

    def _repr_html_(self) -> str:
        """A notebook's table: verdicts, objective, variables with their
        units, requirements."""
        return summaries.design_html(self.summary)

    def save(self, directory, figures: bool = True) -> list[Path]:
        """Write design.json, design.toml and the figures."""

        directory = Path(directory)
        remove_stale_report(directory)
        out = [*save_document(directory, "design.json", self.summary),
               atomic_write_text(directory / "design.toml", self.design_toml)]
        if figures:
            from designer.plots.design import design_figures

            out += design_figures(self, directory)
        return out

def design_toml(problem, variables: dict) -> str:
    """The problem file with the design variables set to ``variables``,
    keeping the user's comments and layout (tomlkit)."""

    try:
        doc = tomlkit.parse(Path(problem.source).read_text(encoding="utf-8"))
    except OSError:
        doc = tomlkit.document()
        doc.update(editable_data(problem))
    data = editable_data(problem) if problem.csv_tables else {}
    for path, file in problem.csv_tables.items():
        # the design file lives elsewhere: its tables are written out, not named
        node, value = doc, data
        for part in path.split("."):
            node = node[int(part)] if part.isdigit() else node[part]
            value = value[int(part)] if part.isdigit() else value[part]
        node.clear()
        node.update(value)
        node.comment(f"from {Path(file).name}")
    for path, value in variables.items():
        node = doc
        parts = path.split(".")
        for part in parts[:-1]:
            node = node[int(part)] if part.isdigit() else node[part]
        last = parts[-1]
        if last.isdigit():
            node[int(last)] = float(value)
        else:
            node[last] = float(value)
    return tomlkit.dumps(doc)

def _verify(optimum, scenarios, criteria):
    data = editable_data(optimum)
    data = set_path(data, "clearance.criteria",
                    list(dict.fromkeys([*optimum.clearance.criteria, *criteria])))
    checked = problem_from_dict(data, source=optimum.source)
    return [simulate(checked, values=values) for values in scenarios]

def simulated_objective(spec, verification) -> float | None:
    """The peak (or RMS) moment objective of the re-simulations [N m], or
    the core's peak attitude error [deg] (worst or nominal scenario as the
    objective says); None for the other objectives, which the NLP computes
    exactly from the parameters."""
    if spec.objective not in ("core_moment_peak", "core_moment_rms", "core_attitude_error_peak") \
            or not verification:
        return None
    use = verification if spec.objective_scenario == "worst" else verification[:1]
    if spec.objective == "core_attitude_error_peak":
        return max(r.summary["core"]["control"]["attitude_error_peak_deg"] for r in use)
    if spec.objective == "core_moment_peak":
        return max(r.summary["core"]["peak_disturbance_moment_magnitude"] for r in use)

    return max(moment_rms(r.trajectory_solution, r.disturbance_times) for r in use)

def simulated_or_exact(spec, sol, verification) -> float:
    """The objective as the simulator measures it: the re-simulated moment,
    or the NLP's exact value for the others (parameters only)."""
    sim = simulated_objective(spec, verification)
    return sol.objective if sim is None else sim


def _kept(result, spec, margin) -> bool:
    """Whether a re-simulation keeps every margin of the design's criteria,
    over a separation that is over when its window ends (an inconclusive
    window verifies nothing, docs/conventions.md §3)."""
    done = result.summary.get("completion") or {}
    return min(_min_clearances(result)[c] for c in spec.criteria) >= margin and \
        done.get("complete") is not False


CONSTRAINT_TOL = 1e-6
"""A ``[design.constraints]`` entry is kept when the re-simulation holds it
to this fraction of its bound (a 0.5 m end gap to 0.5 um)."""


def _constraints_kept(problem, verification) -> bool:
    """Whether the re-simulations hold every ``[design.constraints]`` entry
    (end gap, end rates, core moment, least excursion) to
    :data:`CONSTRAINT_TOL` of its bound, as the margins are held."""
    if not verification:
        return False
    ev = Evaluator(problem, [])
    bounds = problem.design.constraints.model_dump()
    for r in verification:
        traj = r.trajectory_solution
        rows, labels = ev.constraint_conditions(traj, traj.p)
        for c, (name, _, unit) in zip(rows, labels):
            scale = abs(bounds[name]) if unit == "m" else 1.0
            if c < -CONSTRAINT_TOL * scale:
                return False
    return True


def _excursion_shortfall(verification, spec) -> float:
    """deg by which the re-simulations' least permissible core excursion
    falls short of ``min_excursion_deg`` (0 when kept or not asked for)."""
    need = spec.constraints.min_excursion_deg
    if need is None:
        return 0.0
    short = 0.0
    for r in verification:
        got = r.summary["core"]["permissible_excursion_min_deg"]  # None: unlimited
        if got is not None:
            short = max(short, need - got)
    return short

def _min_clearances(result) -> dict:
    out = {}
    for entry in result.summary["strapons"]:
        if not entry["separating"]:
            continue
        for name, value in entry["min_clearance"].items():
            out[name] = min(out.get(name, np.inf), value)
    return out

def solve(problem: Problem, *, verbose: bool = False, progress=None, workers: int = 1,
          scheduler: str | None = None, start: dict | None = None) -> DesignResult:
    """Solve the problem's ``[design]`` and verify the optimum.

    With ``[design] multistart = N`` also from N seeded Latin-hypercube
    starts (:mod:`designer.design.multistart`), solved in this process or
    each as one Dask task; the best verified and certified optimum is kept
    and re-solved here from its values, so the result does not depend on
    ``workers`` or ``scheduler``; ``summary["multistart"]`` lists every
    start.

    Parameters
    ----------
    problem : designer.problem.Problem
        A problem with a ``[design]`` section.
    verbose : bool
        Print IPOPT's iterations.
    progress : callable, optional
        ``progress(message)`` at each stage (start, NLP build and solve,
        verification), for a long solve's progress display.
    workers : int
        The multistart's starts in this process (1), or on a local Dask
        cluster of this many single-threaded workers.
    scheduler : str, optional
        The multistart's starts on the running Dask cluster of this
        scheduler (``tcp://host:8786``) instead.
    start : dict, optional
        Variable name -> starting value, instead of the problem's (no
        convex start, no multistart).

    Returns
    -------
    DesignResult
        ``result.summary["status"]`` is "optimal", "infeasible" or "failed";
        ``result.summary["verified"]`` is true only when every scenario's
        re-simulation keeps every margin.
    """
    problem = as_problem(problem)
    spec = problem.design
    if spec is None:
        raise ProblemError("design", "the problem has no [design] section to solve "
                                     "(docs/design.md)", problem.source)
    if spec.multistart > 0 and start is None:
        return _multistart(problem, verbose, progress, workers, scheduler)
    return _solve_single(problem, verbose, progress, start)


def _multistart(problem, verbose, progress, workers, scheduler) -> DesignResult:
    """The problem's own start here, the Latin-hypercube ones here or as
    Dask tasks (:func:`run_starts`), and the best re-solved here from its
    optimum."""
    spec = problem.design
    say = progress or (lambda message: None)
    starts = latin_hypercube_starts(spec, spec.multistart, spec.multistart_seed)
    where = (f"on the Dask cluster at {scheduler}" if scheduler is not None else
             "in this process" if workers <= 1 or len(starts) <= 1 else
             f"on a local Dask cluster of {min(workers, len(starts))} workers")
    say(f"multistart: the problem's start and {len(starts)} Latin-hypercube starts "
        f"(seed {spec.multistart_seed}) {where}")
    tic = time.perf_counter()
    own = _solve_single(problem, verbose, progress, None)
    outcomes = [_outcome(None, own.summary, time.perf_counter() - tic)]
    outcomes += run_starts(start_outcome, problem, starts, workers, scheduler)
    best = best_start(outcomes)
    result = own
    if best is not None and best > 0:
        value = f"{outcomes[best]['objective']:.6g} {OBJECTIVE_UNITS.get(spec.objective, '')}".rstrip()
        say(f"multistart: start {best} is best ({value}); re-solving from its optimum")
        result = _solve_single(problem, verbose, progress, outcomes[best]["variables"])
    result.summary["multistart"] = {
        "starts": outcomes, "best": best, "seed": spec.multistart_seed,
        "method": "seeded Latin hypercube in the bounds (scipy.stats.qmc), start 0 the "
                  "problem's own; the best verified and certified optimum re-solved from its "
                  "values", "wall_time_s": time.perf_counter() - tic}
    return result


def start_outcome(problem, start: dict) -> dict:
    """One multistart start solved (a top-level function: it runs in a worker process)."""
    tic = time.perf_counter()
    result = _solve_single(problem, False, None, start)
    return _outcome(start, result.summary, time.perf_counter() - tic)


def _outcome(start, summary, wall) -> dict:
    obj = summary["objective"]
    value = obj["value_sim"] if obj.get("value_sim") is not None else obj["value"]
    return {"start": start, "objective": value if summary["status"] != "failed" else None,
            "status": summary["status"], "verified": summary["verified"],
            "certified": bool(summary.get("optimality", {}).get("certified")),
            "variables": summary["variables"], "wall_time_s": wall}


def _solve_single(problem, verbose, progress, given) -> DesignResult:
    """One local solve from ``given`` (name -> value) or the problem's start."""
    spec = problem.design
    leaves = numeric_leaves(problem_data(problem))
    start = {v.name: (v.initial if v.initial is not None else leaves[v.name]) for v in spec.variables}
    if given is not None:
        start = dict(given)
    scenarios = scenario_mod.expand(problem)
    margin = spec.margin if spec.margin is not None else problem.clearance.margin
    say = progress or (lambda message: None)
    say(f"simulating the starting design in {len(scenarios)} scenario(s)")
    start_sims = [simulate(problem, values={**expand_linked(spec.variables, start), **values},
                                    estimate_error=False)
                  for values in scenarios]
    start_report = {"method": "the problem's own values, simulated"}
    if given is not None:
        start_report = {"method": "a given start (multistart), simulated", "values": start}
    elif spec.start == "convex":  # a better start by convex subproblems on the simulator

        say("improving the start by convex subproblems (cvxpy)")
        improved = convex_start(problem, scenarios, start)
        start, start_report = improved.values, improved.report
    history: list = []
    kept: list = []  # every verified design met: {"objective", "values", "source"}
    deadline = time.perf_counter() + spec.max_seconds if spec.max_seconds is not None else None
    side_starts = None  # the simulator starts, beside the first NLP
    if given is None and spec.simulator_start_count:
        say(f"starting {spec.simulator_start_count} local searches on the simulator beside the NLP")
        side_starts = side_polish.Beside(search_from_starts, problem, scenarios, spec.max_seconds)
    mesh = _Mesh(spec.transcription.intervals)
    warm = None
    certificate = None
    better = None  # a feasible design the certificate found better than the NLP's
    converged = None  # the last NLP solution that converged (mesh.converged)
    polish_from = None  # the design the polish starts from, if not the certificate's
    rounds = 0
    while True:
        mesh.start = start
        sol, verification, verified = _solve_verified(problem, scenarios, warm, mesh, history,
                                                      margin, say, verbose, kept, deadline)
        converged = mesh.converged or converged
        if not verified:
            break
        if better is not None:
            reached = simulated_or_exact(spec, sol, verification)
            gain = (better.best_objective - reached) / max(abs(better.best_objective), 1e-300)
            if gain < better.best_improvement_found:
                # the re-solve gained less than the certificate's own step: the
                # NLP follows the simulator instead of leading it, and the
                # polish on the simulator alone (seconds) goes on from the
                # better of the two designs
                if reached < better.best_objective:
                    polish_from = (sol.variables, reached)
                break
        better = None
        if _past(deadline):
            say("max_seconds reached: the verified optimum is not certified")
            break
        say("certifying the optimum on the simulator (first-order check)")
        certificate = certify(problem, scenarios, sol.variables)
        history[-1]["certificate"] = {k: certificate.report()[k] for k in
                                      ("certified", "best_improvement_found", "evaluations")}
        say(f"certificate: {'certified' if certificate.certified else 'improvable'}, best "
            f"improvement found {certificate.best_improvement_found:.3%} in "
            f"{certificate.evaluations} simulations, {certificate.wall_time_s:.1f} s")
        step = after_certificate(certificate.certified, certificate.best_improvement_found,
                                 rounds, mesh.rephase_failed)
        if step == "certified":
            break
        if step == "polish":
            better = certificate  # polished on the simulator below
            break
        # the simulator found a better design: continue from it (re-phased if it must be)
        rounds += 1
        better = certificate
        start = certificate.values
        if _sequence_changed(mesh.nlp, _simulate_design(problem, scenarios, start)):
            say("the better design separates in another sequence: re-phasing")
            warm = None
            mesh.rebuild()
        else:
            warm = certificate.values
    searches = None
    if side_starts is not None:
        searches = _simulator_starts(problem, scenarios, margin, kept, side_starts, say)
    source, polished, recovery = "nlp", None, None
    start_polish = polish_start(spec, sol, verification, verified, better, polish_from, kept,
                                 converged)
    if start_polish is not None:
        from_values, from_objective, origin = start_polish
        if not verified:
            recovery = {"from": origin, "start_objective": from_objective}
        fallback = (sol, verification, verified, certificate)
        side = mesh.side.result() if mesh.side is not None else None
        if mesh.side is not None and side is None:
            say(f"the polish beside the re-phased NLP FAILED in its second process "
                f"({mesh.side.error}); polishing here instead")
        if side is not None and side[1] and side[1][-1].certified and \
                side[1][-1].objective < (from_objective if from_objective is not None else np.inf):
            say("keeping the polish of the first optimum, run beside the re-phased NLP: "
                "certified and better than the design this polish would start from")
            values, passes = side
            origin = "the first verified optimum, polished in a second process beside the re-phased NLP"
            from_objective = mesh.side.start_objective
        else:
            say(f"polishing {origin} on the simulator (local search and certificates)")
            values, passes = polish(problem, scenarios, from_values, deadline=deadline)
        certificate = passes[-1] if passes else None
        polished = {"from": origin, "start_objective": from_objective,
                    "objective": certificate.objective if certificate is not None else None,
                    "rounds": len(passes),
                    "improvements": [c.best_improvement_found for c in passes],
                    "evaluations": sum(c.evaluations + (c.preceded_by or {}).get("evaluations", 0)
                                       for c in passes),
                    "wall_time_s": sum(c.wall_time_s + (c.preceded_by or {}).get("wall_time_s", 0.0)
                                       for c in passes)}
        empty = (np.zeros(0), np.zeros(0))  # no collocation points of this design to show
        # the NLP's multipliers, sensitivities and collocation values belong
        # to its own optimum, not to this design: none are reported for it
        polished_sol = replace(
            converged or sol, variables=values,
            objective=certificate.objective if certificate is not None else np.nan,
            status="optimal", moment_history=[empty for _ in scenarios],
            condition_multipliers={}, margin_sensitivity=None, constraint_report=[],
            min_clearance=[{} for _ in scenarios],
            bound_multipliers={v.name: (None, None, _bound_side(v, values[v.name]))
                               for v in spec.variables},
            clearance_history=[{c: empty for c in spec.criteria} for _ in scenarios])
        polished_verification = _verify(spec_optimum(problem, polished_sol), scenarios, spec.criteria)
        polished_verified = _verified(spec, polished_verification, margin, problem)
        kept_before = fallback[2] and (simulated_or_exact(spec, fallback[0], fallback[1]) <=
                                       simulated_or_exact(spec, polished_sol, polished_verification))
        if polished_verified and certificate is not None and not kept_before:
            sol, verification, verified = polished_sol, polished_verification, True
            source = "polish"
        else:  # the design before the polish stands (verified or not), and says what was tried
            sol, verification, verified, certificate = fallback
            polished["kept"] = ("the design before the polish: the polish's is not verified"
                                if not polished_verified else
                                "the design before the polish: verified and no worse than the polish's")
        if recovery is not None:
            recovery["verified"] = bool(verified)
    certified = bool(verified and certificate is not None and certificate.certified)
    summary = _summary(problem, spec, sol, scenarios, verification, verified, margin, history)
    summary["solution_source"] = (
        "nlp" if source == "nlp" else
        "simulator polish of a design better than the NLP's optimum (the NLP fields: "
        "min_clearance_nlp, multipliers, solver, are those of the last converged NLP)")
    if polished is not None:
        summary["polish"] = polished
    if recovery is not None:
        summary["recovery"] = recovery
    summary["verified_designs_met"] = len(kept)
    if searches is not None:
        summary["simulator_starts"] = searches
    if deadline is not None:
        summary["max_seconds"] = {"limit_s": spec.max_seconds,
                                  "reached": bool(time.perf_counter() >= deadline)}
    if sol.status == "optimal" and verified and not certified:
        summary["status"] = "uncertified"  # optimal for the NLP only: not claimed
    summary["objective"]["value_sim"] = simulated_objective(spec, verification)
    summary["optimality"] = (certificate.report() if certificate is not None and verified else
                             {"certified": False, "method": "not checked: the design is not "
                              "verified", "best_improvement_found": None, "evaluations": 0})
    summary["start"] = start_report
    if verification:
        summary["conditions"] = conditions_report(problem, scenarios, sol.variables,
                                                  sol.condition_multipliers, objective=sol.objective)
    if mesh.side is not None:
        mesh.side.close()  # done, or not wanted
    summary["requirements"] = requirements.of_design(summary)
    text = design_toml(problem, expand_linked(spec.variables, sol.variables))
    return DesignResult(problem, spec_optimum(problem, sol), sol, verification, start_sims,
                        scenarios, summary, text, history)


REPHASE_NOTES = {
    "cycle": "cycle: the optimum's sequence was solved before",
    "defer": "deferred to the certificate (re-phased once already)",
}
"""What ``mesh_history[].rephase`` says when the solve does not re-phase
although the sequence changed."""


def rephase_step(changed: bool, seen: bool, verified: bool, rephased_from_verified: bool,
                 rephases: int) -> str:
    """What the solve does after an NLP whose optimum was re-simulated.

    Parameters
    ----------
    changed : bool
        The re-simulated optimum separates in another event sequence than
        the NLP's phases.
    seen : bool
        That sequence was transcribed before in this solve.
    verified : bool
        The re-simulation keeps every margin.
    rephased_from_verified : bool
        This NLP was itself re-phased from a verified optimum.
    rephases : int
        Re-phasings so far.

    Returns
    -------
    str
        ``"keep"`` (the sequence holds, or re-phasing is spent: verify, back
        off or refine as usual), ``"cycle"`` (back to a sequence solved
        before: the optimum sits where the two meet, a phase of zero length,
        and the certificate judges it), ``"defer"`` (re-phased once from a
        verified optimum and again the optimum separates otherwise: it is
        chasing the meeting points of sequences, where a new transcription
        starts with events microseconds apart and IPOPT stalls — the
        six-strap-on design's third ran 41 iterations, 38 s, without
        converging — so the certificate on the simulator, which sees every
        sequence, decides), or ``"rephase"`` (transcribe the optimum's own
        sequence).
    """
    if not changed:
        return "keep"
    if seen:
        return "cycle"
    if verified and rephased_from_verified:
        return "defer"
    return "rephase" if rephases < MAX_REPHASES else "keep"


def after_certificate(certified: bool, improvement: float, rounds: int, rephase_failed: bool) -> str:
    """What the solve does after the certificate: ``"certified"`` (done),
    ``"resolve"`` (solve the NLP again from the better design the
    certificate found, re-phased if it separates otherwise) or ``"polish"``
    (finish on the simulator alone: the step is below
    :data:`RESOLVE_GAIN`, the continuations are spent, or a re-phased NLP
    has failed already)."""
    if certified:
        return "certified"
    if rounds >= MAX_ROUNDS or rephase_failed or improvement < RESOLVE_GAIN:
        return "polish"
    return "resolve"


class _Mesh:
    """The NLP of the current mesh: its intervals and, once built, the
    transcription (rebuilt when the mesh or the phases change)."""

    def __init__(self, intervals: int):
        self.intervals = intervals
        self.start: dict = {}  # the design whose simulation gives the phases
        self.rephases = 0
        self.tried: set = set()  # mode sequences transcribed so far
        self.rephase_failed = False  # a re-phased transcription did not converge
        self.first_iterations = 0  # IPOPT iterations of the first converged solve
        self.nlp = None
        self.nlp_solves = 0  # solves of the current transcription
        self.converged = None  # the last NLP solution that converged
        self.refinements = 0
        self.backoff = 0.0
        self.excursion_backoff = 0.0
        self.backoffs = 0
        self.side: side_polish.SidePolish | None = None  # the first optimum's polish, beside the re-phased NLP

    def rebuild(self) -> None:
        """Transcribe again at the next solve (new phases or a finer mesh)."""
        self.nlp = None
        self.backoff = self.excursion_backoff = 0.0
        self.backoffs = 0


@functools.cache
def preload_cvxpy() -> None:
    """Import cvxpy (the certificate's QPs) in a background thread, once.

    Its import takes 0.4 s; started as IPOPT starts, it runs while CasADi
    holds no Python lock, and the certificate finds it loaded.
    """
    threading.Thread(target=importlib.import_module, args=("cvxpy",), daemon=True).start()


def _solve_verified(problem, scenarios, warm, mesh, history, margin, say, verbose, kept, deadline):
    """Solve the NLP of ``mesh`` and re-verify it: re-phase when the
    optimum separates in another sequence than the NLP's phases, back off
    or refine the mesh until the re-simulation keeps every margin (module
    docstring). Appends each solve to ``history``, and each design whose
    re-simulation keeps every condition to ``kept``; stops re-solving at
    ``deadline``; returns (solution, verification, verified)."""
    spec = problem.design
    previous = None  # the verified solve before a re-phasing, kept should the new one fail
    solved = None  # this call's last (solution, verification, verified)
    while True:
        if solved is not None and _past(deadline):
            say("max_seconds reached: no further NLP solve")
            return previous or solved
        if mesh.nlp is None:  # a new mesh or new phases: transcribe; a back-off only re-solves
            say(f"building the NLP on {mesh.intervals} intervals and solving it (IPOPT)")
            budget = (FIRST_ITERATIONS[spec.transcription.hessian] if not mesh.first_iterations
                      else _rephase_budget(mesh))
            mesh.nlp_solves = 0
            mesh.nlp = DesignNLP(problem, scenarios, mesh.start, mesh.intervals, verbose=verbose,
                                 max_iter=budget, max_wall_time=_remaining(deadline))
        elif mesh.backoff or mesh.excursion_backoff:
            say(f"re-solving with the margin backed off by {mesh.backoff * 1e6:.1f} um"
                + (f" and the excursion by {mesh.excursion_backoff:.2g} deg"
                   if mesh.excursion_backoff else ""))
        else:
            say("re-solving from the simulator's better design")
        preload_cvxpy()
        # a re-solve of a built NLP (a back-off, or from the certificate's
        # design) gets the re-phasing budget: from a warm design and the
        # start's states IPOPT either converges in about the first solve's
        # iterations or wanders (a generated three-strap-on thruster design's
        # 13.8 um back-off: 439 iterations where the first solve took 11);
        # a stopped re-solve's iterate is simulated and kept if verified
        again = mesh.nlp_solves > 0 and mesh.first_iterations > 0
        sol = mesh.nlp.solve(warm=warm, backoff=mesh.backoff,
                             excursion_backoff=mesh.excursion_backoff,
                             max_iter=_rephase_budget(mesh) if again else None)
        mesh.nlp_solves += 1
        say(f"IPOPT: {sol.ipopt_status}, {sol.iterations} iterations, {sol.wall_time_s:.1f} s")
        if sol.status == "optimal":
            mesh.converged = sol
            if not mesh.first_iterations:
                mesh.first_iterations = sol.iterations
        # a failed NLP's last iterate is simulated too: it can be a design
        # better than any converged one (issue 24: a re-phased NLP stopped at
        # 41.77 N m, marked failed and dropped, where the solve ended at 53.58)
        say("verifying the optimum by simulation" if sol.status != "failed" else
            "simulating the failed NLP's last iterate")
        finite = all(np.isfinite(v) for v in sol.variables.values())
        verification = _verify(spec_optimum(problem, sol), scenarios, spec.criteria) if finite else []
        worst = min((min(_min_clearances(r)[c] for c in spec.criteria) for r in verification),
                    default=-np.inf)
        excursion_short = _excursion_shortfall(verification, spec)
        feasible = _verified(spec, verification, margin, problem)
        verified = sol.status == "optimal" and worst >= margin and feasible
        solved = (sol, verification, verified)
        if feasible:
            kept.append({"objective": simulated_or_exact(spec, sol, verification),
                         "values": dict(sol.variables),
                         "source": f"NLP solve {len(history) + 1}, {sol.ipopt_status}"})
        history.append({"intervals": mesh.intervals, "status": sol.status,
                        "iterations": sol.iterations, "wall_time_s": sol.wall_time_s,
                        "objective": sol.objective,
                        "objective_sim": simulated_objective(spec, verification),
                        "worst_clearance_sim": worst,
                        "margin_backoff": mesh.backoff,
                        "excursion_backoff_deg": mesh.excursion_backoff})
        if sol.status != "optimal":
            if mesh.rephases:
                mesh.rephase_failed = True
            if previous is not None:  # the re-phased NLP failed: keep the verified optimum
                say("the re-phased NLP failed; keeping the verified optimum before it")
                history[-1]["kept_previous"] = True
                return previous
            return sol, verification, verified
        trajs = [r.trajectory_solution for r in verification]
        changed = _sequence_changed(mesh.nlp, trajs)
        history[-1]["event_sequence_agrees"] = not changed
        mesh.tried.add(_sequence(mesh.nlp))
        step = rephase_step(changed, _sequence_of(trajs) in mesh.tried, verified,
                            previous is not None, mesh.rephases)
        if step in REPHASE_NOTES:
            history[-1]["rephase"] = REPHASE_NOTES[step]
        if step == "defer":
            return sol, verification, verified
        if step == "rephase":
            # phases (and their intervals) from the optimum's own simulation
            say("the optimum's event sequence differs from the NLP's phases: re-phasing")
            if verified:
                previous = (sol, verification, verified)
                if mesh.side is None and mesh.nlp.opti.nx >= side_polish.MIN_VARIABLES:
                    say("polishing this optimum on the simulator beside it (second process)")
                    mesh.side = side_polish.SidePolish(
                        problem, scenarios, sol.variables, simulated_or_exact(spec, sol, verification))
                    weakref.finalize(mesh, mesh.side.close)  # stopped if the solve ends otherwise
            mesh.start, warm = sol.variables, None
            mesh.rephases += 1
            mesh.rebuild()
            continue
        if verified:
            return sol, verification, verified
        warm = sol.variables
        small = worst >= margin - VERIFY_TOL and excursion_short <= EXCURSION_TOL_DEG
        if small and mesh.backoffs < BACKOFF_TRIES:  # dips between collocation points
            if worst < margin:
                mesh.backoff += BACKOFF_FACTOR * (margin - worst) + 1e-6
            if excursion_short > 0:
                mesh.excursion_backoff += BACKOFF_FACTOR * excursion_short + 1e-6
            mesh.backoffs += 1
        elif mesh.refinements < spec.transcription.max_refinements:
            # a finer mesh, its intervals shared by the optimum's simulation
            # (the start's phase durations can be far from the optimum's)
            mesh.intervals *= 2
            mesh.refinements += 1
            mesh.start, warm = sol.variables, None
            mesh.rebuild()
        else:
            return sol, verification, verified


SEARCH_ITERATIONS = 60
"""A simulator start's local search may spend this many iterations' simulations."""


def search_from_starts(problem, scenarios: list[dict], seconds: float | None) -> list:
    """The simulator starts' local searches (:func:`_simulator_starts`), a
    module-level function so that a second process can run it: one
    (start, search) per seeded Latin-hypercube start, within ``seconds``
    (None: no time limit)."""
    spec = problem.design
    deadline = time.perf_counter() + seconds if seconds is not None else None
    budget = SEARCH_ITERATIONS * (len(spec.variables) + 1) * len(scenarios)
    out = []
    for values in latin_hypercube_starts(spec, spec.simulator_start_count, spec.multistart_seed):
        out.append((values, epigraph_search(problem, scenarios, values, max_simulations=budget,
                                            deadline=deadline)))
        if _past(deadline):
            break
    return out


def _simulator_starts(problem, scenarios, margin, kept, searches, say) -> dict:
    """Local searches on the simulator from seeded Latin-hypercube starts
    (issue 24 item 4: a user's problem has local optima the NLP's one start
    does not reach; a plain SLSQP multistart found a design 28 % better
    than designer's on a generated three-strap-on spring design). They run
    in a second process beside the first NLP (``searches``, a
    :class:`side_polish.Beside` of :func:`search_from_starts`). Each
    search's best design is verified here and, when verified, kept: the
    solve polishes the best kept design if it beats its own by more than
    the certificate's threshold. The simulation budget makes the result the
    same on any machine; only ``max_seconds`` cuts it short."""
    spec = problem.design
    n = spec.simulator_start_count
    say(f"local searches on the simulator from {n} Latin-hypercube starts "
        f"(seed {spec.multistart_seed}): waiting for them")
    out = []
    found = searches.result()
    if found is None:  # said, and recorded: a silent gap would read as "no better design"
        say(f"the simulator starts FAILED in their second process ({searches.error}); none kept")
    for i, (values, search) in enumerate(found or []):
        entry = {"start": values, **search.report(), "verified": False}
        if search.values is not None:
            verification = _verify(spec_optimum_of(problem, search.values), scenarios, spec.criteria)
            if _verified(spec, verification, margin, problem):
                value = simulated_objective(spec, verification)
                value = search.objective if value is None else value
                entry.update(verified=True, objective=value, values=search.values)
                kept.append({"objective": value, "values": dict(search.values),
                             "source": f"simulator start {i + 1}"})
        out.append(entry)
    return {"count": n, "seed": spec.multistart_seed, "searches": out,
            **({"failed": searches.error} if found is None else {}),
            "method": "the local search of the certificate over the whole bounds, from "
                      "seeded Latin-hypercube starts (scipy.stats.qmc), in a second process "
                      "beside the first NLP",
            "wall_time_s": sum(e["wall_time_s"] for e in out)}


def _rephase_budget(mesh) -> int:
    """IPOPT iterations of an NLP solved after the first converged one."""
    return max(MIN_REPHASE_ITERATIONS, REPHASE_ITERATIONS * mesh.first_iterations)


def _past(deadline: float | None) -> bool:
    return deadline is not None and time.perf_counter() >= deadline


def _remaining(deadline: float | None) -> float | None:
    """Seconds left before ``deadline`` (at least 1: IPOPT's own stop), or None."""
    return None if deadline is None else max(deadline - time.perf_counter(), 1.0)


def _verified(spec, verification, margin, problem) -> bool:
    """Every scenario's re-simulation keeps every margin, the excursion
    and every ``[design.constraints]`` entry, and its separation is complete."""
    return bool(verification) and all(_kept(r, spec, margin) for r in verification) and \
        _excursion_shortfall(verification, spec) == 0.0 and _constraints_kept(problem, verification)


def polish_start(spec, sol, verification, verified, better, polish_from, kept, converged):
    """Where the simulator's polish starts, as (values, objective, origin),
    or None when the solve's design stands (issue 24 items 2 and 3):

    - the certificate found a better design the NLP did not reach: that
      one (or the last NLP's optimum, if better still);
    - a verified design met on the way (an NLP's optimum or a failed NLP's
      iterate, re-simulated) beats the design the solve ends with by more
      than the certificate's threshold: that one;
    - nothing the solve ends with is verified: the best verified design met,
      else the last converged NLP's optimum (else the last NLP's point),
      its feasibility restored on the simulator.
    """
    best = min(kept, key=lambda k: k["objective"]) if kept else None
    if better is not None:
        values, objective = polish_from or (better.values, better.best_objective)
        origin = ("the best design the last certificate found" if polish_from is None else
                  "the last NLP's optimum, better than the design its certificate found")
    elif verified:
        values, objective, origin = None, simulated_or_exact(spec, sol, verification), None
    else:
        values, objective, origin = None, np.inf, None
    if best is not None and (not np.isfinite(objective) or
                             best["objective"] < objective - IMPROVEMENT * abs(objective)):
        return best["values"], best["objective"], f"the best verified design met ({best['source']})"
    if values is not None:
        return values, objective, origin
    if not verified:
        last = converged or sol
        what = "optimum" if last.status == "optimal" else f"point ({last.status})"
        return last.variables, None, f"the last NLP's {what}, not verified, its feasibility restored"
    return None


def _bound_side(variable, value: float) -> str | None:
    """"lower" or "upper" when ``value`` sits on that bound (to 1e-9 of the range)."""
    tol = 1e-9 * max(variable.upper - variable.lower, 1e-300)
    if value <= variable.lower + tol:
        return "lower"
    if value >= variable.upper - tol:
        return "upper"
    return None


def spec_optimum(problem, sol):
    """The problem with the NLP's design values filled in."""
    return spec_optimum_of(problem, sol.variables)


def spec_optimum_of(problem, values: dict):
    """The problem with the design ``values`` (variable name -> value) filled in."""
    data = editable_data(problem)
    for path, value in expand_linked(problem.design.variables, values).items():
        data = set_path(data, path, value)
    return problem_from_dict(data, source=problem.source)


def _simulate_design(problem, scenarios, values: dict) -> list:
    """Trajectories of the design ``values`` (name -> value), one per scenario."""
    paths = expand_linked(problem.design.variables, values)
    return [simulate(problem, values={**paths, **sc}, estimate_error=False,
                     check_completion=False).trajectory_solution for sc in scenarios]


def _sequence(nlp) -> tuple:
    """The NLP's phases as mode sequences, one per scenario."""
    return tuple(tuple(tuple(ph.mode) for ph in grid.phases) for grid in nlp.grids)


def _sequence_of(trajectories) -> tuple:
    """The simulated mode sequences, one per scenario."""
    return tuple(tuple(tuple(ph.mode) for ph in phases_of(t)) for t in trajectories)


def _sequence_changed(nlp, trajectories) -> bool:
    """Whether any scenario separates in another sequence of modes than the
    phases the NLP was transcribed with (its starting simulation's)."""
    return _sequence(nlp) != _sequence_of(trajectories)


def _summary(problem, spec, sol: NLPSolution, scenarios, verification, verified, margin,
             history) -> dict:
    scen = []
    for i, values in enumerate(scenarios):
        entry = {"values": values, "min_clearance_nlp": sol.min_clearance[i]}
        if verification:
            sim = _min_clearances(verification[i])
            entry["min_clearance_sim"] = {c: sim[c] for c in spec.criteria}
            entry["margin_kept_sim"] = bool(min(sim[c] for c in spec.criteria) >= margin)
            entry["peak_core_moment_sim"] = verification[i].summary["core"][
                "peak_disturbance_moment_magnitude"]
            done = verification[i].summary.get("completion") or {}
            entry["separation_complete_sim"] = done.get("complete")
            if done.get("complete") is False:
                entry["completion_reason"] = done["reason"]
        scen.append(entry)
    bounds = {}
    for path, (lo, up, side) in sol.bound_multipliers.items():
        bounds[path] = {"active": side, "multiplier_lower": lo, "multiplier_upper": up}
    violated = []
    if sol.status != "optimal":
        # at the solver's last point: the NLP's own values, and the simulation's
        # (an infeasible NLP's last point can keep the margin at the collocation
        # points and miss the continuity of the phases instead)
        for i, per in enumerate(sol.min_clearance):
            sim = _min_clearances(verification[i]) if i < len(verification) else {}
            for crit, value in per.items():
                if min(value, sim.get(crit, value)) < margin - 1e-6:
                    violated.append({"constraint": f"{crit} clearance >= margin {margin:g} m",
                                     "scenario": scenarios[i], "least_value_m": value,
                                     "least_value_sim_m": sim.get(crit)})
    return {
        "problem": problem.name,
        "status": sol.status,
        "violated": violated,
        "verified": bool(verified),
        "objective": {"name": spec.objective, "value": sol.objective,
                      "scenario": spec.objective_scenario},
        "variables": sol.variables,
        "bounds": {v.name: [v.lower, v.upper] for v in spec.variables},
        "linked_paths": {v.name: v.paths for v in spec.variables if len(v.paths) > 1},
        "margin": margin,
        "criteria": list(spec.criteria),
        "scenarios": scen,
        "sensitivity": {
            "objective_per_margin": sol.margin_sensitivity,
            "bounds": bounds,
            "active_clearance": sol.constraint_report,
        },
        "solver": {"name": "ipopt", "return_status": sol.ipopt_status,
                   "iterations": sol.iterations,
                   # every solve of this result; a mesh's first includes building its derivatives
                   "wall_time_s": sum(h["wall_time_s"] for h in history),
                   "hessian_evaluations": sol.hessian_evaluations,
                   "transcription": {"scheme": spec.transcription.scheme,
                                     "degree": spec.transcription.degree,
                                     "hessian": spec.transcription.hessian,
                                     "intervals": history[-1]["intervals"],
                                     # each phase gets at least 2, so these can exceed it
                                     "intervals_per_scenario": sol.intervals}},
        "mesh_history": history,
    }
