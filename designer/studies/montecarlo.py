"""``designer.montecarlo``: a design under its tolerances — probability of
collision with its confidence interval, clearance quantiles, the core
moment's distribution and the worst cases as replayable problem files.

Method
------
1. The samples are drawn from ``[dispersions]``
   (:mod:`designer.problem.dispersions`): sample ``i``'s values depend only on the
   seed, the quantity and ``i``.
2. Every sample is one case of the batch evaluator
   (:class:`designer.batch.evaluator.BatchEvaluator`, the one symbolic model as
   compiled fixed-step RK4): the minimum clearance per criterion over the
   separating strap-ons and the window, when it occurs, and the peak
   mechanism moment on the core. Its step is chosen once, by step
   doubling on the first samples, before any block runs, and is the same
   on every worker; its results for a case do not depend on the other
   cases of a block. So the results are identical whatever the number of
   workers or the block size.
3. Samples run in blocks (:data:`BLOCK`) on the engine
   (:mod:`designer.studies.engine`): this process on both cores, or Dask workers.
   Finished blocks are checkpointed; an interrupted run resumes from them.
4. A sample collides under a criterion when that criterion's clearance of
   any separating strap-on falls below the margin at any time. The
   probability of collision comes with its exact (Clopper-Pearson) 95 %
   interval.
5. The worst samples are written as problem files (the problem with the
   sample's values, no ``[dispersions]``) and re-simulated by the
   single-case simulator with every criterion of the problem; replaying a
   file with ``designer simulate`` reproduces those clearances exactly.
"""

from __future__ import annotations

import math
import sys
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import tomlkit
from scipy import stats
from tqdm import tqdm

from designer import criteria as clearance
from designer.batch.completion import inconclusive
from designer.batch.evaluator import BatchEvaluator
from designer.errors import NonFiniteError, ProblemError
from designer.model.symmetry import breaks_symmetry
from designer.problem import limits
from designer.problem.load import as_problem, problem_from_dict
from designer.problem.paths import editable_data, set_path
from designer.problem.schema import Problem
from designer.results import requirements, summaries
from designer.results.files import atomic_write_text, remove_stale_report, save_document, to_json
from designer.results.numbers import number
from designer.simulation.run import simulate
from designer.studies import memory
from designer.studies.checkpoint import Checkpoint, fingerprint
from designer.studies.engine import Engine, run_blocks

BLOCK = 4096
"""Samples per block (the unit of work, checkpoint and progress)."""
QUANTILES = (0.001, 0.01, 0.05, 0.1, 0.25, 0.5, 0.75, 0.9, 0.95, 0.99)
WORST_CASES = 5
STEP_SAMPLES = 24
"""Samples the batch step is chosen on (the first ones: the same in every run)."""
CONFIDENCE = 0.95
RESERVED = ("dispersions", "scenarios", "design", "envelope")
"""Sections a worst-case file leaves out (it replays one case)."""


@dataclass(repr=False)
class MonteCarloResult:
    """A Monte Carlo run.

    Attributes
    ----------
    problem : designer.problem.Problem
    document : dict
        ``montecarlo.json``.
    values : dict of ndarray (N,)
        Dispersed path -> the samples' values.
    arrays : dict of ndarray (N,)
        Per sample: ``min_<criterion>`` [m], ``time_<criterion>`` [s],
        ``first_<criterion>`` [s] (NaN if clear), ``worst`` [m],
        ``core_moment_peak`` [N m].
    worst_files : dict
        File name under ``worst/`` -> its TOML text.
    """

    problem: object
    document: dict
    values: dict
    arrays: dict
    worst_files: dict = field(default_factory=dict)
    checkpoint: Checkpoint | None = None
    """The run's checkpoint, removed once :meth:`save` has written everything."""

    def __repr__(self) -> str:
        return summaries.montecarlo_repr(self.document)

    def _repr_html_(self) -> str:
        """A notebook's table: P(collision), quantiles, requirements."""
        return summaries.montecarlo_html(self.document)

    def json(self) -> str:

        return to_json(self.document)

    def save(self, directory: str | Path, figures: bool = True) -> list[Path]:
        """Write ``montecarlo.json``, ``samples.csv``, ``worst/*.toml`` and
        the figures into ``directory``."""

        directory = Path(directory)
        remove_stale_report(directory)
        written = [*save_document(directory, "montecarlo.json", self.document),
                   atomic_write_text(directory / "samples.csv", self.samples_csv())]
        for name, text in self.worst_files.items():
            written.append(atomic_write_text(directory / "worst" / name, text))
        if figures:
            from designer.plots.montecarlo import montecarlo_figures

            written += montecarlo_figures(self, directory)
        if self.checkpoint is not None:  # only now is nothing of the run left to lose
            self.checkpoint.remove()
        return written

    def samples_csv(self) -> str:
        """One row per sample: its values and results (10 significant digits;
        the worst-case files hold exact values)."""
        crit = self.document["criteria"]
        paths = list(self.values)
        cols = ["sample", *paths,
                *[f"min_clearance_{c}_m" for c in crit], *[f"min_clearance_time_{c}_s" for c in crit],
                "worst_clearance_m", "collision", "core_moment_peak_Nm"]
        n = self.document["samples"]
        extra = []
        if "core_error_peak" in self.arrays:  # the core's loop (docs/control.md)
            cols += ["core_error_peak_deg", "excursion_min_deg", "excursion_exceeded"]
            extra = [np.degrees(self.arrays["core_error_peak"]), np.degrees(self.arrays["excursion_min"]),
                     (self.arrays["core_error_peak"] >= self.arrays["excursion_min"]).astype(float)]
        table = np.column_stack([np.arange(n), *[self.values[p] for p in paths],
                                 *[self.arrays[f"min_{c}"] for c in crit],
                                 *[self.arrays[f"time_{c}"] for c in crit],
                                 self.arrays["worst"],
                                 (self.arrays["worst"] < self.document["margin"]).astype(float),
                                 self.arrays["core_moment_peak"], *extra])
        lines = [",".join(cols)]
        fmt = ["%d"] + ["%.10g"] * (table.shape[1] - 3 - len(extra)) + ["%d", "%.10g"] + \
            ["%.10g", "%.10g", "%d"][:len(extra)]
        for row in table:
            lines.append(",".join(f % v for f, v in zip(fmt, row)))
        return "\n".join(lines) + "\n"

def montecarlo(problem: Problem, *, samples: int | None = None, seed: int | None = None,
               workers: int | None = None, scheduler: str | None = None, threads: int = 2,
               checkpoint: str | Path | None = None, progress=None, block: int = BLOCK,
               worst: int = WORST_CASES, step: float | None = None) -> MonteCarloResult:
    """Run the problem's ``[dispersions]``.

    Parameters
    ----------
    problem : designer.problem.Problem
    samples, seed : int, optional
        Default the section's ``samples`` and ``seed``.
    workers : int, optional
        Start a local Dask cluster of this many single-threaded workers.
    scheduler : str, optional
        Address of a running Dask scheduler.
    threads : int
        Cores of a run in this process (no Dask).
    checkpoint : path, optional
        Folder of the checkpoint file (``.montecarlo-checkpoint.npz``),
        kept until the result's :meth:`MonteCarloResult.save` has written
        every file (a damaged one is set aside with a warning and redone).
    progress : bool or callable, optional
        A progress bar (default: when standard error is a terminal), or a
        callable given the number of samples of each finished block.
    block : int
        Samples per block.
    worst : int
        Worst samples written out and re-simulated.
    step : float, optional
        Batch step [s] (default chosen by step doubling).

    Raises
    ------
    ProblemError
        The problem has no ``[dispersions]`` (or it is invalid), or
        ``samples`` or ``workers`` is out of range.
    """
    problem = as_problem(problem)

    start_time = time.perf_counter()
    spec = problem.dispersion_spec()
    if spec is None:
        raise ProblemError("dispersions", "the problem has no [dispersions] section; a Monte "
                                          "Carlo run needs one (docs/montecarlo.md)", problem.source)
    n = int(spec.samples if samples is None else samples)
    seed = int(spec.seed if seed is None else seed)
    if n < 1:
        raise ProblemError("samples", f"must be at least 1 (got {n})")
    if n > limits.SAMPLES.value:
        raise ProblemError("dispersions.samples", "asks for " + limits.too_many(n, limits.SAMPLES),
                           problem.source)
    # per sample: the dispersed values, min/time/first per criterion, the
    # worst clearance and the peak moment (8 bytes each), and a line of
    # samples.csv (about 12 characters a column)
    columns = len(spec.quantities) + 3 * len(problem.clearance.criteria) + 2
    memory.require(n * columns * (8.0 + 12.0), f"{n} samples of {columns} columns",
                   "dispersions.samples", problem.source)
    engine = Engine.choose(workers, scheduler, threads)
    criteria, skipped = batch_criteria(problem)
    data = editable_data(problem)
    job = {"problem": data, "source": problem.source, "criteria": criteria,
           "margin": problem.clearance.margin, "seed": seed, "samples": n, "block": int(block),
           "reduce": _reducible(spec), "threads": engine.threads}
    if problem.core.control is not None:  # the core's loop: its error and P(excursion exceeded)
        job["control"] = True

    evaluator = BatchEvaluator(problem, criteria, core_moment=True, threads=engine.threads,
                               reduce=job["reduce"], passage=True, core_control=bool(job.get("control")))
    if step is None:
        step = evaluator.choose_step(spec.draw(seed, 0, min(n, STEP_SAMPLES)))
    evaluator.step = job["step"] = float(step)
    job["key"] = fingerprint(job)
    if engine.kind == "local":
        _EVALUATORS[job["key"]] = evaluator
    setup = time.perf_counter() - start_time

    blocks = math.ceil(n / block)
    arrays = _empty_arrays(criteria, n, bool(job.get("control")))
    done = np.zeros(blocks, dtype=bool)
    store = None
    if checkpoint is not None:
        store = Checkpoint(Path(checkpoint) / ".montecarlo-checkpoint.npz", job["key"],
                           check=lambda count, saved: _check_saved(count, saved, arrays, blocks, block))
        loaded = store.load()
        if loaded is not None:
            _, saved = loaded
            done = saved.pop("__done__").astype(bool)
            arrays.update(saved)
    resumed = int(done.sum())
    initial = sum(_block_length(b, block, n) for b in range(blocks) if done[b])
    bar, tick = _progress(progress, n, initial)
    run_start = time.perf_counter()
    try:
        run_blocks(engine, _block_task, job, blocks,
                   lambda arrays, b, result: _store_block(arrays, b * block, result),
                   store, arrays, done,
                   progress=None if tick is None else (lambda b: tick(_block_length(b, block, n))))
    finally:
        if bar is not None:
            bar.close()
    run_time = time.perf_counter() - run_start
    values = spec.draw(seed, 0, n)
    result = _result(problem, spec, job, arrays, values, skipped, worst)
    result.document["engine"] = engine.describe()
    result.document["batch"] = evaluator.describe()
    result.document["resumed_blocks"] = resumed
    result.document["timing_s"] = {
        "setup": setup, "samples": run_time,
        "samples_per_s": (n - initial) / run_time if run_time > 0 and n > initial else None,
        "total": time.perf_counter() - start_time}
    result.checkpoint = store  # removed by result.save(), once the files are written
    return result


def _check_saved(count: int, saved: dict, arrays: dict, blocks: int, block: int) -> str | None:
    """Why a checkpoint's arrays do not fit this run (None when they do):
    the same arrays and shapes, a done flag per block matching the count,
    finite clearances and moments in the finished blocks."""
    done = saved.get("__done__")
    if done is None or done.shape != (blocks,) or done.dtype != bool:
        return f"its block flags do not fit the run's {blocks} blocks"
    if not 0 <= count <= blocks or int(done.sum()) != count:
        return f"a count of {count} finished blocks for {int(done.sum())} flags"
    names = set(saved) - {"__done__"}
    if names != set(arrays):
        return f"arrays {sorted(names)}, not the run's {sorted(arrays)}"
    n = len(arrays["core_moment_peak"])
    for name, a in saved.items():
        if name != "__done__" and (a.shape != (n,) or a.dtype != np.float64):
            return f"'{name}' has shape {a.shape} and type {a.dtype}, not ({n},) float64"
    if count:
        rows = np.repeat(done, block)[:n]
        for name, a in saved.items():
            if name.startswith(("min_", "core_moment", "core_error")) and not np.all(np.isfinite(a[rows])):
                return f"'{name}' holds NaN or inf in finished blocks"
            if name.startswith("time_") and not np.all(a[rows] >= 0):
                return f"'{name}' holds negative times in finished blocks"
    return None

# --------------------------------------------------------------------------
# blocks (run wherever the engine puts them)

_EVALUATORS: dict = {}
"""Job key -> batch evaluator of this process (built once per worker)."""


def _block_task(job: dict, b: int) -> dict:
    """The results of block ``b`` of a job (a pure function of both)."""
    ev = _worker_evaluator(job)
    start, stop = b * job["block"], min(job["samples"], (b + 1) * job["block"])
    values = ev.problem.dispersion_spec().draw(job["seed"], start, stop)
    res = ev.evaluate(values, step=job["step"])
    # clear in the window is not clear until the separation is over
    out = {"core_moment_peak": res.core_moment_peak,
           "inconclusive": inconclusive(ev, ev.parameter_matrix(values), res).astype(float)}
    if res.core_error_peak is not None:
        out["core_error_peak"] = res.core_error_peak
        out["excursion_min"] = res.excursion_min
    for c in job["criteria"]:
        mins = res.min_clearance[c]
        col = np.argmin(mins, axis=1)
        rows = np.arange(len(mins))
        out[f"min_{c}"] = mins[rows, col]
        out[f"time_{c}"] = res.min_time[c][rows, col]
        first = res.first_below[c]
        out[f"first_{c}"] = np.where(np.all(np.isnan(first), axis=1), np.nan,
                                     np.nanmin(np.where(np.isnan(first), np.inf, first), axis=1))
    return out

def _worker_evaluator(job: dict):
    ev = _EVALUATORS.get(job["key"])
    if ev is None:

        problem = problem_from_dict(job["problem"], source=job["source"])
        ev = BatchEvaluator(problem, job["criteria"], core_moment=True, threads=job["threads"],
                            reduce=job["reduce"], step=job["step"], passage=True,
                            core_control=bool(job.get("control")))
        _EVALUATORS.clear()  # one job at a time per process
        _EVALUATORS[job["key"]] = ev
    return ev

def _store_block(arrays: dict, start: int, result: dict) -> None:
    """Copy a block's results into the run's arrays from sample ``start`` on."""
    n = len(result["core_moment_peak"])
    for key, v in result.items():
        arrays[key][start:start + n] = v

def _block_length(b: int, block: int, n: int) -> int:
    return max(0, min(n, (b + 1) * block) - b * block)

def _empty_arrays(criteria, n, control: bool = False) -> dict:
    out = {"core_moment_peak": np.full(n, np.nan), "inconclusive": np.full(n, np.nan)}
    if control:  # the core's peak error and least permissible excursion [rad]
        out["core_error_peak"] = np.full(n, np.nan)
        out["excursion_min"] = np.full(n, np.nan)
    for c in criteria:
        for k in ("min", "time", "first"):
            out[f"{k}_{c}"] = np.full(n, np.nan)
    return out

# --------------------------------------------------------------------------
# statistics


def clopper_pearson(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Exact two-sided interval of a binomial proportion k/n (Clopper &
    Pearson 1934): the beta quantiles, 0 below when k = 0, 1 above when k = n."""

    ci = stats.binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="exact")
    return float(ci.low), float(ci.high)

def _result(problem, spec, job, arrays, values, skipped, n_worst) -> MonteCarloResult:
    criteria, margin, n = job["criteria"], job["margin"], job["samples"]
    arrays = {k: v for k, v in arrays.items() if not k.startswith("__")}
    mins = np.stack([arrays[f"min_{c}"] for c in criteria])
    for c, m in zip(criteria, mins):  # NaN < margin is False: it would count as clear
        bad = ~np.isfinite(m)
        if bad.any():
            raise NonFiniteError(f"minimum {c} clearance", int(bad.sum()), n,
                                 f"sample {int(np.argmax(bad))}")
    arrays["worst"] = worst = mins.min(axis=0)
    per = {}
    for c in criteria:
        k = int(np.sum(arrays[f"min_{c}"] < margin))
        per[c] = {"collisions": k, "p_collision": k / n, "ci95": list(clopper_pearson(k, n)),
                  "min_clearance_quantiles": _quantiles(arrays[f"min_{c}"])}
    k_any = int(np.sum(worst < margin))
    open_ = (arrays["inconclusive"] > 0.5) & (worst >= margin)
    k_open = int(np.sum(open_))
    moment = arrays["core_moment_peak"]
    doc = {
        "problem": problem.name,
        "samples": n,
        "seed": job["seed"],
        "criteria": criteria,
        "margin": margin,
        "collisions": k_any,
        "p_collision": k_any / n,
        "ci95": list(clopper_pearson(k_any, n)),
        # counted apart: no contact in the window, but the separation was not over
        "inconclusive": k_open,
        "p_not_clear": (k_any + k_open) / n,
        "ci95_not_clear": list(clopper_pearson(k_any + k_open, n)),
        "confidence": CONFIDENCE,
        "interval": "Clopper-Pearson (exact binomial)",
        "per_criterion": per,
        "min_clearance_quantiles": _quantiles(worst),
        "min_clearance": {"min": float(worst.min()), "mean": float(worst.mean()),
                          "max": float(worst.max())},
        "core_moment_peak": {"unit": "N m", "mean": float(moment.mean()), "std": float(moment.std()),
                             "max": float(moment.max()), "quantiles": _quantiles(moment)},
        "dispersions": spec.describe()["quantities"],
        "correlation": spec.describe().get("correlation", []),
    }
    if "core_error_peak" in arrays:
        doc["core_control"] = _control_statistics(arrays, n)
    if skipped:
        doc["criteria_not_sampled"] = {
            c: "no symbolic form for the batch evaluator; evaluated on the worst cases only"
            for c in skipped}
    reliability = problem.design.reliability if problem.design is not None else None
    doc["requirements"] = requirements.of_montecarlo(
        doc, reliability.max_probability if reliability is not None else None)
    worst_doc, files = _worst_cases(problem, job, values, arrays, n_worst)
    doc["worst_cases"] = worst_doc
    return MonteCarloResult(problem, doc, values, arrays, files)

def _control_statistics(arrays: dict, n: int) -> dict:
    """``montecarlo.json``'s ``core_control``: the core's peak attitude error
    [deg] and the probability that it reaches the least permissible
    excursion (docs/control.md), beside P(collision)."""
    error = np.degrees(arrays["core_error_peak"])
    exceeded = arrays["core_error_peak"] >= arrays["excursion_min"]  # inf: unlimited, never
    k = int(exceeded.sum())
    return {"attitude_error_peak_deg": {"unit": "deg", "mean": float(error.mean()),
                                        "std": float(error.std()), "max": float(error.max()),
                                        "quantiles": _quantiles(error)},
            "excursion_exceeded": k, "p_excursion_exceeded": k / n,
            "ci95_excursion_exceeded": list(clopper_pearson(k, n))}


def _quantiles(v: np.ndarray) -> dict:
    return {f"{q:g}": float(np.quantile(v, q)) for q in QUANTILES}

# --------------------------------------------------------------------------
# worst cases


def worst_case_toml(problem, values: dict, header: str, name: str | None = None) -> str:
    """The problem with ``values`` (key path -> number) set, as a problem
    file for ``designer simulate`` (no dispersions, scenarios, design or
    envelope section), named ``name`` (default the problem's)."""

    data = editable_data(problem)
    for path, v in values.items():
        data = set_path(data, path, float(v))
    for key in RESERVED:
        data.pop(key, None)
    if name is not None:
        data["problem"]["name"] = name
    doc = tomlkit.document()
    for line in header.splitlines():
        doc.add(tomlkit.comment(line))
    doc.update(data)
    return tomlkit.dumps(doc)

def _worst_cases(problem, job, values, arrays, k) -> tuple[list, dict]:
    order = np.argsort(arrays["worst"], kind="stable")[:k]
    out, files = [], {}
    for rank, i in enumerate(order, start=1):
        case = {p: float(v[i]) for p, v in values.items()}
        name = f"worst-{rank:02d}.toml"
        header = (f"Monte Carlo worst case {rank} of {problem.name}: sample {int(i)} of "
                  f"{job['samples']}, seed {job['seed']}.\n"
                  f"Replay: designer simulate worst/{name}")
        text = worst_case_toml(problem, case, header, name=f"{problem.name}-worst-{rank:02d}")
        replay = problem_from_dict(tomllib.loads(text), source=name)
        summary = simulate(replay).summary
        sim = {}
        for entry in summary["strapons"]:
            if entry["separating"]:
                for c, v in entry["min_clearance"].items():
                    sim[c] = min(sim.get(c, math.inf), v)
        contacts = [dict(e["contact"], strapon=e["number"]) for e in summary["strapons"]
                    if e["separating"] and e["contact"]]
        out.append({"sample": int(i), "file": f"worst/{name}", "values": case,
                    "batch_min_clearance": float(arrays["worst"][i]),
                    "batch_min_clearance_per_criterion":
                        {c: float(arrays[f"min_{c}"][i]) for c in job["criteria"]},
                    "simulated_min_clearance": sim,
                    "outcome": summary["outcome"],
                    "contact": min(contacts, key=lambda c: c["time"]) if contacts else None,
                    "core_moment_peak_sim": summary["core"]["peak_disturbance_moment_magnitude"]})
        files[name] = text
    return out, files

# --------------------------------------------------------------------------
# helpers


def batch_criteria(problem) -> tuple[list, list]:
    """Criteria the batch can sample (symbolic ones) and the others."""

    ok, skipped = [], []
    for name in problem.clearance.criteria:
        (ok if clearance.is_symbolic(name) else skipped).append(name)
    if not ok:
        raise ProblemError("clearance.criteria", "a Monte Carlo run needs at least one of zone, "
                                                 "tips, projection", problem.source)
    return ok, skipped

def _reducible(spec) -> bool:
    """Whether the batch may use the ring's symmetry: only when no
    dispersion can make the strap-ons differ or the core rotate (then every
    block decides alike)."""
    return not any(breaks_symmetry(q.path) for q in spec.quantities)


def _progress(progress, total, initial):
    if callable(progress):
        return None, progress
    if progress is None:
        progress = sys.stderr.isatty()
    if not progress:
        return None, None

    bar = tqdm(total=total, initial=initial, unit="sample", unit_scale=True,
               desc="Monte Carlo", file=sys.stderr, leave=False)
    return bar, bar.update

def print_montecarlo(doc: dict, out: Path) -> None:
    """Terminal summary of ``montecarlo.json``."""
    lo, hi = doc["ci95"]
    print(f"{doc['problem']}: {doc['samples']} samples (seed {doc['seed']}), criteria "
          f"{', '.join(doc['criteria'])}, margin {doc['margin']:g} m")
    print(f"  P(collision) = {doc['p_collision']:.4g}  ({doc['collisions']} of {doc['samples']}); "
          f"95 % interval [{lo:.3g}, {hi:.3g}]")
    if doc.get("inconclusive"):
        lo2, hi2 = doc["ci95_not_clear"]
        print(f"  INCONCLUSIVE: {doc['inconclusive']} samples clear in their window but not over when it "
              f"ended (not successes): P(not clear) = {doc['p_not_clear']:.4g}, 95 % [{lo2:.3g}, {hi2:.3g}]")
    for c, v in doc["per_criterion"].items():
        print(f"    {c:<11} {v['collisions']:>7} collisions, 95 % [{v['ci95'][0]:.3g}, "
              f"{v['ci95'][1]:.3g}]")
    q = doc["min_clearance_quantiles"]
    print("  min clearance quantiles [m]: " + ", ".join(f"{k}: {q[k]:.4f}" for k in
                                                        ("0.001", "0.01", "0.5", "0.99") if k in q))
    m = doc["core_moment_peak"]
    print(f"  peak core moment: mean {number(m['mean'], 'N m')}, 99 % {number(m['quantiles']['0.99'], 'N m')}, "
          f"max {number(m['max'], 'N m')}")
    cc = doc.get("core_control")
    if cc is not None:
        e, (lo3, hi3) = cc["attitude_error_peak_deg"], cc["ci95_excursion_exceeded"]
        print(f"  core attitude error (closed loop): mean {e['mean']:.4g} deg, 99 % "
              f"{e['quantiles']['0.99']:.4g} deg, max {e['max']:.4g} deg; P(excursion exceeded) = "
              f"{cc['p_excursion_exceeded']:.4g} ({cc['excursion_exceeded']} of {doc['samples']}), "
              f"95 % [{lo3:.3g}, {hi3:.3g}]")
    for w in doc["worst_cases"][:3]:
        sim = ", ".join(f"{c} {v:.4f}" for c, v in w["simulated_min_clearance"].items())
        print(f"  worst sample {w['sample']}: {sim} m ({w['outcome']}) -> {w['file']}")
    for line in requirements.lines(doc.get("requirements") or []):
        print(line)
    t = doc["timing_s"]
    rate = f"{t['samples_per_s']:.0f} samples/s" if t.get("samples_per_s") else ""
    print(f"  engine {doc['engine']['kind']}, batch step {doc['batch']['max_step_s']:g} s; "
          f"{t['total']:.1f} s total ({rate})")
    print(f"  written to {out}/")

__all__ = ["MonteCarloResult", "clopper_pearson", "montecarlo", "print_montecarlo",
           "worst_case_toml"]
