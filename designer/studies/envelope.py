"""``designer.envelope``: specification envelopes (paper Example 2, Fig. 7).

For a problem with an ``[envelope]`` section (two swept parameters) and
optionally ``[scenarios]`` (uncertain conditions), :func:`envelope`

1. sweeps the grid in every scenario with the batch evaluator
   (:mod:`designer.batch.evaluator`): the field of the separation's least
   clearance (over the window, and after it up to the strap-ons' passage
   past the vehicle's aft end: :mod:`designer.batch.completion`), the safe
   mask (clearance >= margin) and the common safe region (safe in every
   scenario); the cases run in blocks cut by case index, in this process
   or on Dask workers (:mod:`designer.studies.engine`), so the results do
   not depend on where they ran; long sweeps show a progress bar and
   checkpoint finished blocks, so an interrupted sweep resumes where it
   stopped, on any engine;
2. refines the boundary of every scenario's region and of the common region
   beyond the grid: bisection along the grid lines with the batch evaluator
   (:func:`designer.studies.region.refined_boundary`);
3. computes the specification: a convex polygon inside the common region
   (:func:`designer.studies.region.inner_polygon`), the largest axis-aligned box
   (nominal ± tolerance) and the largest inscribed ellipse in it (cvxpy);
4. verifies both with the single-case simulator (adaptive DOP853,
   continuous-time minima and the same continuation:
   :func:`designer.simulation.trajectory.integrate`,
   :mod:`designer.criteria.history` and :mod:`designer.simulation.completion`,
   the code behind :func:`designer.simulate`) at points along their boundaries in every
   scenario, and with the batch evaluator on a lattice inside them; a shape
   that fails is shrunk about its centre until it passes.
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from tqdm import tqdm

from designer.batch.completion import NOT_PASSED, inconclusive, separation_worst
from designer.batch.evaluator import BatchEvaluator
from designer.criteria import history
from designer.errors import NonFiniteError, ProblemError
from designer.problem import scenarios as scenario_module
from designer.problem.load import as_problem, problem_from_dict
from designer.problem.paths import editable_data, numeric_leaves, problem_data
from designer.problem.scenarios import label as scenario_label
from designer.problem.schema import Problem
from designer.results import summaries
from designer.results.files import remove_stale_report, save_document, to_json
from designer.simulation import completion
from designer.simulation.trajectory import RTOL, compiled_model, integrate, schedule
from designer.studies import memory, region
from designer.studies.checkpoint import Checkpoint, fingerprint
from designer.studies.engine import Engine, run_blocks

BLOCK = 16384
"""Most cases per checkpointed block of the sweep (fewer when cases are
expensive: see :func:`block_size`)."""
BLOCK_WORK = 2_000_000
"""RK4 steps per block, about a second or two of work."""
CHECKPOINT_NAME = "envelope-checkpoint.npz"
INTERIOR_LATTICE = 21
"""Points per axis of the lattice checked inside each shape by the batch evaluator."""
VERSION = 3
"""Of the checkpoint's layout (3: a done flag per block, blocks finished in any order)."""


@dataclass(repr=False)
class EnvelopeResult:
    """Everything an envelope produced, as numbers.

    Attributes
    ----------
    problem : designer.problem.Problem
    document : dict
        The document written as ``envelope.json``.
    axes : list of dict
        ``{"path", "label", "values" (ndarray)}`` per axis.
    scenarios : list of dict
        Parameter values of each scenario.
    min_clearance : ndarray (S, n1, n2)
        Least minimum clearance over the criteria and separating strap-ons
        per scenario and grid point [m].
    by_criterion : dict of ndarray (S, n1, n2)
    safe : ndarray (S, n1, n2) of bool
    common_safe : ndarray (n1, n2) of bool
    boundaries : list of list of ndarray (m, 2)
        Refined boundary polylines per scenario (axis units).
    common_boundary : list of ndarray (m, 2)
    specification : dict or None
        ``box``, ``ellipse``, ``polygon`` (axis units), verification.
    margin : float
    """

    problem: object
    document: dict
    axes: list
    scenarios: list
    min_clearance: np.ndarray
    by_criterion: dict
    safe: np.ndarray
    common_safe: np.ndarray
    boundaries: list
    common_boundary: list
    specification: dict | None
    margin: float
    labels: list = field(default_factory=list)
    checkpoint: Checkpoint | None = None
    """The sweep's checkpoint, removed once :meth:`save` has written everything."""

    def __repr__(self) -> str:
        return summaries.envelope_repr(self.document)

    def _repr_html_(self) -> str:
        """A notebook's table: grid, safe shares, specification box."""
        return summaries.envelope_html(self.document)

    def json(self) -> str:
        """``envelope.json``'s text: compact (the grids are large), one line."""
        return to_json(self.document, compact=True)

    def save(self, directory: str | Path, figures: bool = True) -> list[Path]:
        """Write ``envelope.json`` and the figures into ``directory``."""

        directory = Path(directory)
        remove_stale_report(directory)
        written = save_document(directory, "envelope.json", self.document, compact=True)
        if figures:
            from designer.plots.envelope import envelope_figures

            written += envelope_figures(self, directory)
        if self.checkpoint is not None:  # only now is nothing of the run left to lose
            self.checkpoint.remove()
        return written

def envelope(problem: Problem, *, checkpoint: str | Path | None = None, progress: bool | None = None,
             threads: int = 2, workers: int | None = None,
             scheduler: str | None = None) -> EnvelopeResult:
    """Compute a problem's specification envelope (module notes).

    Parameters
    ----------
    problem : designer.problem.Problem
        With an ``[envelope]`` section.
    checkpoint : str or Path, optional
        Folder of the sweep's checkpoint file (the output folder); a
        checkpoint of the same sweep found there is resumed (a damaged one
        is set aside with a warning and redone), and kept until the
        result's :meth:`EnvelopeResult.save` has written every file. None:
        no checkpoint.
    progress : bool, optional
        Show a progress bar (default: when standard error is a terminal).
    threads : int
        Cores of the batch evaluator in this process (the whole sweep
        without Dask; the boundaries and the verification always).
    workers : int, optional
        Run the sweep's blocks on a local Dask cluster of this many
        single-threaded workers.
    scheduler : str, optional
        Run them on the running Dask cluster of this scheduler
        (``tcp://host:8786``). The result is the same on every engine.

    Returns
    -------
    EnvelopeResult

    Raises
    ------
    ProblemError
        The problem has no ``[envelope]`` section.
    """
    problem = as_problem(problem)

    env = problem.envelope
    if env is None:
        raise ProblemError("envelope", "the problem has no [envelope] section", problem.source)
    engine = Engine.choose(workers, scheduler, threads)  # a conflict is refused before any work
    t_start = time.perf_counter()
    criteria = list(env.criteria or problem.clearance.criteria)
    margin = float(problem.clearance.margin if env.margin is None else env.margin)
    scenarios = scenario_module.expand(problem)

    leaves = numeric_leaves(problem_data(problem))
    axes: list[dict] = [{"path": ax.path, "label": ax.label or ax.path,
             "values": np.linspace(ax.range[0], ax.range[1], ax.points),
             "linked": {p: leaves[p] - leaves[ax.path] for p in ax.linked}} for ax in env.axes]
    a, b = axes[0]["values"], axes[1]["values"]
    timing = {}

    # min, time and first contact per criterion, per case: 8 bytes each
    memory.require(8.0 * 3 * len(criteria) * len(scenarios) * len(a) * len(b),
                   f"{len(scenarios)} scenario(s) of {len(a)} x {len(b)} points", "envelope.axes",
                   problem.source)
    evaluator = BatchEvaluator(problem, criteria, margin=margin, step=env.step, threads=threads,
                               passage=True)
    t0 = time.perf_counter()
    if env.step is None:
        evaluator.choose_step(_sample(axes, scenarios))
    evaluator.compile()
    timing["step_choice_and_compile"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    sweep, resumed, ck = _sweep(evaluator, axes, scenarios, problem, criteria, margin, checkpoint,
                                progress, engine)
    timing["sweep"] = time.perf_counter() - t0
    S, n1, n2 = len(scenarios), len(a), len(b)
    by_criterion = {c: sweep[f"min_{c}"].reshape(S, n1, n2) for c in criteria}
    field_min = np.min(np.stack(list(by_criterion.values())), axis=0)
    bad = ~np.isfinite(field_min)
    if bad.any():  # NaN >= margin is False: an unsafe point that is no verdict
        k, i, j = (int(x) for x in np.unravel_index(int(np.argmax(bad)), bad.shape))
        raise NonFiniteError("minimum clearance", int(bad.sum()), bad.size,
                             f"{axes[0]['path']} = {a[i]:g}, {axes[1]['path']} = {b[j]:g}, "
                             f"scenario {k + 1}")
    safe = field_min >= margin
    common = np.all(safe, axis=0)

    t0 = time.perf_counter()
    its = env.boundary_iterations
    boundaries = []
    for s in range(S):
        F = field_min[s] - margin
        boundaries.append(region.refined_boundary(
            a, b, F, lambda pts, s=s: _worst(evaluator, axes, [scenarios[s]], pts) - margin, its))
    common_F = np.min(field_min, axis=0) - margin
    common_boundary = region.refined_boundary(
        a, b, common_F, lambda pts: _worst(evaluator, axes, scenarios, pts) - margin, its)
    timing["boundaries"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    spec = _specification(problem, evaluator, axes, scenarios, common, common_boundary, criteria,
                          margin, env)
    timing["specification_and_verification"] = time.perf_counter() - t0
    timing["total"] = time.perf_counter() - t_start

    labels = [scenario_label(v) for v in scenarios]
    tol = [float((ax["values"][1] - ax["values"][0]) / 2 ** its) for ax in axes]
    doc = {
        "problem": problem.name,
        "criteria": criteria,
        "margin": margin,
        "axes": [{"path": ax["path"], "label": ax["label"], "values": ax["values"],
                  **({"linked": ax["linked"]} if ax["linked"] else {})} for ax in axes],
        "scenarios": [
            {"values": scenarios[s], "label": labels[s],
             "min_clearance": np.round(field_min[s], 6),
             "safe": safe[s],
             **({"min_clearance_by_criterion": {c: np.round(by_criterion[c][s], 6) for c in criteria}}
                if len(criteria) > 1 else {}),
             "safe_fraction": float(safe[s].mean()),
             "boundary": [ln for ln in boundaries[s]]}
            for s in range(S)],
        "common_safe": common,
        "common_safe_fraction": float(common.mean()),
        "common_boundary": common_boundary,
        "specification": _spec_document(spec),
        "boundary_refinement": {
            "method": "bisection along the grid lines (batch evaluator), chord root of the last "
                      "bracket; polylines join the refined crossings",
            "iterations": its, "tolerance": tol},
        "batch": evaluator.describe(),
        "cases": int(S * n1 * n2),
        "resumed_blocks": resumed,
        "timing_s": timing,
    }
    return EnvelopeResult(problem, doc, axes, scenarios, field_min, by_criterion, safe, common,
                          boundaries, common_boundary, spec, margin, labels, checkpoint=ck)

# --------------------------------------------------------------------------
# sweep


def _case_values(axes, scenarios, index: np.ndarray) -> dict:
    """Parameter values of the flat case indices (scenario-major, then i, then j)."""
    a, b = axes[0]["values"], axes[1]["values"]
    n1, n2 = len(a), len(b)
    s, rest = np.divmod(index, n1 * n2)
    i, j = np.divmod(rest, n2)
    values = {**_axis_values(axes[0], a[i]), **_axis_values(axes[1], b[j])}
    for path in {k for sc in scenarios for k in sc}:
        values[path] = np.array([scenarios[k].get(path, np.nan) for k in range(len(scenarios))])[s]
    return values

def _sweep(evaluator, axes, scenarios, problem, criteria, margin, folder, progress, engine):
    """Minimum clearance and its time per criterion for every case, by
    checkpointed blocks of consecutive case indices (the same blocks on
    every engine) run on ``engine``. Returns (arrays, number of blocks
    resumed, the checkpoint or None)."""

    S, n1, n2 = len(scenarios), len(axes[0]["values"]), len(axes[1]["values"])
    total = S * n1 * n2
    names = [f"{kind}_{c}" for c in criteria for kind in ("min", "time", "first")]
    arrays = {k: np.full(total, np.nan) for k in names}
    block = block_size(evaluator)
    nblocks = math.ceil(total / block)
    # what a block needs; its key (the checkpoint's) holds what the results
    # depend on: not the engine, nor the threads
    job = {"problem": editable_data(problem), "source": problem.source, "criteria": criteria,
           "margin": margin, "step": evaluator.step, "block": block, "total": total,
           "axes": axes, "scenarios": scenarios, "threads": engine.threads}
    job["key"] = fingerprint(VERSION, problem_data(problem), criteria, margin,
                             [ax["values"] for ax in axes], [ax["path"] for ax in axes], scenarios,
                             evaluator.step, block)
    done = np.zeros(nblocks, dtype=bool)
    ck = None
    if folder is not None:
        ck = Checkpoint(Path(folder) / CHECKPOINT_NAME, job["key"],
                        check=lambda count, saved: _check_saved(count, saved, names, total, block))
        loaded = ck.load()
        if loaded is not None:
            _, saved = loaded
            done = saved.pop("__done__").astype(bool)
            arrays.update(saved)
    resumed = int(done.sum())
    bar = _progress_bar(total, sum(_block_length(b, block, total) for b in range(nblocks) if done[b]),
                        progress)
    # envelope.json's batch record (describe(): the last call's symmetry and
    # event passes) is left as the sweep found it, whichever engine ran it
    last_call = (evaluator.reduction, evaluator.passes)
    if engine.kind == "local":
        _EVALUATORS[job["key"]] = evaluator
    try:
        run_blocks(engine, _block_task, job, nblocks,
                   lambda arrays, b, result: _store_block(arrays, b * block, result),
                   ck, arrays, done,
                   progress=None if bar is None else
                   (lambda b: bar.update(_block_length(b, block, total))))
    finally:
        _EVALUATORS.pop(job["key"], None)
        evaluator.reduction, evaluator.passes = last_call
        if bar is not None:
            bar.close()
    return arrays, resumed, ck


_EVALUATORS: dict = {}
"""Job key -> batch evaluator of this process (built once per Dask worker;
a local sweep's is the envelope's own)."""


def _block_task(job: dict, b: int) -> dict:
    """The results of sweep block ``b`` of a job (a pure function of both):
    per criterion the least clearance up to the passage, its time in the
    window and the first time below the margin."""
    ev = _worker_evaluator(job)
    idx = np.arange(b * job["block"], min(job["total"], (b + 1) * job["block"]))
    values = _case_values(job["axes"], job["scenarios"], idx)
    res = ev.evaluate(values)
    separation: dict = {}  # the least clearances up to the passage (docs/envelope.md)
    inconclusive(ev, ev.parameter_matrix(values), res, separation)
    out = {}
    for c in job["criteria"]:
        m = res.min_clearance[c]
        col = np.argmin(m, axis=1)
        rows = np.arange(len(idx))
        out[f"min_{c}"] = separation[c]
        out[f"time_{c}"] = res.min_time[c][rows, col]
        fb = res.first_below[c]
        with np.errstate(invalid="ignore"):
            out[f"first_{c}"] = np.where(np.all(np.isnan(fb), axis=1), np.nan,
                                         np.nanmin(np.where(np.isnan(fb), np.inf, fb), axis=1))
    return out


def _worker_evaluator(job: dict) -> BatchEvaluator:
    ev = _EVALUATORS.get(job["key"])
    if ev is None:
        problem = problem_from_dict(job["problem"], source=job["source"])
        ev = BatchEvaluator(problem, job["criteria"], margin=job["margin"], step=job["step"],
                            threads=job["threads"], passage=True)
        _EVALUATORS.clear()  # one job at a time per process
        _EVALUATORS[job["key"]] = ev
    return ev


def _store_block(arrays: dict, start: int, result: dict) -> None:
    """Copy a block's results into the sweep's arrays from case ``start`` on."""
    for key, v in result.items():
        arrays[key][start:start + len(v)] = v


def _block_length(b: int, block: int, total: int) -> int:
    return max(0, min(total, (b + 1) * block) - b * block)


def _check_saved(count: int, saved: dict, names: list, total: int, block: int) -> str | None:
    """Why a checkpoint's arrays do not fit this sweep (None when they do):
    the same arrays of ``total`` cases, a done flag per block matching the
    count, finite clearances and non-negative times in the finished blocks."""
    blocks = math.ceil(total / block)
    done = saved.get("__done__")
    if done is None or done.shape != (blocks,) or done.dtype != bool:
        return f"its block flags do not fit the sweep's {blocks} blocks"
    if not 0 <= count <= blocks or int(done.sum()) != count:
        return f"a count of {count} finished blocks for {int(done.sum())} flags"
    arrays = {k: a for k, a in saved.items() if k != "__done__"}
    if set(arrays) != set(names):
        return f"arrays {sorted(arrays)}, not the sweep's {sorted(names)}"
    rows = np.repeat(done, block)[:total]
    for name, a in arrays.items():
        if a.shape != (total,) or a.dtype != np.float64:
            return f"'{name}' has shape {a.shape} and type {a.dtype}, not ({total},) float64"
        finished = a[rows]
        if name.startswith("min_") and not np.all(np.isfinite(finished)):
            return f"'{name}' holds NaN or inf in finished blocks"
        if name.startswith("time_") and not np.all(finished >= 0):
            return f"'{name}' holds negative times in finished blocks"
    return None

def block_size(evaluator) -> int:
    """Cases per checkpointed block: about :data:`BLOCK_WORK` RK4 steps (a
    deterministic function of the problem and the step, so that a resumed
    sweep cuts the same blocks), at most :data:`BLOCK`."""

    model = evaluator.model
    end = schedule(model, model.p_nominal).end
    steps = math.ceil(end / evaluator.step) * (4 if model.springs else 1)
    return int(min(BLOCK, max(256, BLOCK_WORK // max(steps, 1))))

def _progress_bar(total, initial, progress):
    if progress is None:
        progress = sys.stderr.isatty()
    if not progress:
        return None

    return tqdm(total=total, initial=min(initial, total), unit="case", unit_scale=True,
                desc="envelope sweep", file=sys.stderr, leave=False)

def _sample(axes, scenarios, k: int = 5) -> dict:
    """A k x k sub-grid of the axes in every scenario (the step choice's sample)."""
    a = np.linspace(axes[0]["values"][0], axes[0]["values"][-1], k)
    b = np.linspace(axes[1]["values"][0], axes[1]["values"][-1], k)
    A, B = np.meshgrid(a, b, indexing="ij")
    pts = np.column_stack([A.ravel(), B.ravel()])
    return _point_values(axes, scenarios, pts)[0]

def _point_values(axes, scenarios, pts: np.ndarray):
    """Values of every point (k, 2) in every scenario, scenario-major."""
    k = len(pts)
    values = {**_axis_values(axes[0], np.tile(pts[:, 0], len(scenarios))),
              **_axis_values(axes[1], np.tile(pts[:, 1], len(scenarios)))}
    for path in {p for sc in scenarios for p in sc}:
        values[path] = np.repeat([sc.get(path, np.nan) for sc in scenarios], k)
    return values, k

def _axis_values(axis: dict, v) -> dict:
    """An axis's value and those of the paths linked to it."""
    return {axis["path"]: v, **{p: v + offset for p, offset in axis["linked"].items()}}

def _worst(evaluator, axes, scenarios, pts: np.ndarray) -> np.ndarray:
    """Least minimum clearance over the scenarios at points (k, 2) [m] (batch)."""
    pts = np.atleast_2d(pts)
    if len(pts) == 0:
        return np.zeros(0)
    values, k = _point_values(axes, scenarios, pts)
    worst = separation_worst(evaluator, values)
    return worst.reshape(len(scenarios), k).min(axis=0)

# --------------------------------------------------------------------------
# specification


def _normaliser(axes):
    lo = np.array([ax["values"][0] for ax in axes])
    span = np.array([ax["values"][-1] - ax["values"][0] for ax in axes])
    return lo, span

def _specification(problem, evaluator, axes, scenarios, common, common_boundary, criteria,
                   margin, env):
    """Inner polygon, box, ellipse and their verification (module notes)."""
    if not common.any():
        return {"status": "no common safe region on the grid"}
    lo, span = _normaliser(axes)
    n1, n2 = common.shape
    i, j = region.seed(common)
    start = np.array([i / (n1 - 1), j / (n2 - 1)])
    lines = [(ln - lo) / span for ln in common_boundary]
    segments = np.concatenate([np.stack([ln[:-1], ln[1:]], axis=1) for ln in lines if len(ln) > 1]) \
        if any(len(ln) > 1 for ln in lines) else np.zeros((0, 2, 2))
    its = env.boundary_iterations
    bisect_tol = float(np.max(1.0 / (np.array([n1, n2]) - 1)) / 2 ** its)
    sag = region.sagitta(lines, np.ones(2))
    offset = 2 * sag + bisect_tol
    center = None if env.center is None else (np.asarray(env.center) - lo) / span
    try:
        poly, iris_its = region.inner_polygon(segments, start, offset)
        box_c, box_w = region.largest_box(poly, center)
        ell_C, ell_d = region.largest_ellipse(poly)
    except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
        return {"status": f"no convex inner region found ({exc})"}
    box_c, box_w, ell_C = region.within_unit_square(box_c, box_w, ell_C, ell_d)
    verify_problem = _verification_problem(problem, criteria, margin)

    def box_points(scale):
        return _box_perimeter(box_c, box_w * scale, env.verify_points)

    def ellipse_points(scale):
        u = np.linspace(0, 2 * np.pi, env.verify_points, endpoint=False)
        return ell_d + np.column_stack([np.cos(u), np.sin(u)]) @ (ell_C * scale).T

    box_check = _verify(verify_problem, evaluator, axes, scenarios, criteria, margin, env,
                        box_points, lambda s: _box_lattice(box_c, box_w * s), lo, span)
    ell_check = _verify(verify_problem, evaluator, axes, scenarios, criteria, margin, env,
                        ellipse_points,
                        lambda s: _ellipse_lattice(ell_C * s, ell_d), lo, span)
    box = {"center": lo + span * box_c, "half_width": span * box_w * box_check["scale"]}
    box["lower"] = box["center"] - box["half_width"]
    box["upper"] = box["center"] + box["half_width"]
    shape = np.diag(span) @ ell_C * ell_check["scale"]
    ellipse = {"center": lo + span * ell_d, "shape": shape}
    ellipse["half_extent"] = np.sqrt(np.diag(shape @ shape.T))  # along each axis
    evals, evecs = np.linalg.eigh(shape @ shape.T)
    ellipse["semi_axes"] = np.sqrt(np.maximum(evals, 0.0))
    ellipse["axis_directions"] = evecs.T
    verts = poly.vertices()
    return {
        "status": "ok",
        "box": box, "ellipse": ellipse,
        "polygon": {"vertices": lo + span * verts if len(verts) else verts,
                    "offset": offset, "sagitta": sag, "iterations": iris_its,
                    "seed": lo + span * start},
        "verification": {"box": box_check, "ellipse": ell_check},
        "verified": bool(box_check["verified"] and ell_check["verified"]),
        "worst_clearance": float(min(box_check["worst_clearance"], ell_check["worst_clearance"])),
    }

def _box_perimeter(c, w, k: int) -> np.ndarray:
    """``k`` points along a box's perimeter, its four corners included (normalised)."""
    corners = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]], dtype=float) * w + c
    sides = np.linalg.norm(np.diff(corners, axis=0), axis=1)
    total = sides.sum()
    if total == 0:
        return np.tile(c, (k, 1))
    extra = max(k - 4, 0)
    counts = np.floor(extra * sides / total).astype(int)
    counts[np.argsort(-(extra * sides / total - counts))[:extra - counts.sum()]] += 1
    pts = []
    for s in range(4):
        for f in np.arange(counts[s] + 1) / (counts[s] + 1):
            pts.append(corners[s] + f * (corners[s + 1] - corners[s]))
    return np.array(pts)

def _box_lattice(c, w) -> np.ndarray:
    g = np.linspace(-1, 1, INTERIOR_LATTICE)
    U, V = np.meshgrid(g, g, indexing="ij")
    return c + np.column_stack([U.ravel(), V.ravel()]) * w

def _ellipse_lattice(C, d) -> np.ndarray:
    g = np.linspace(-1, 1, INTERIOR_LATTICE)
    U, V = np.meshgrid(g, g, indexing="ij")
    u = np.column_stack([U.ravel(), V.ravel()])
    u = u[np.sum(u * u, axis=1) <= 1.0]
    return d + u @ C.T

def _verification_problem(problem, criteria, margin):
    """The problem with the envelope's criteria and margin (for the single-case simulator)."""

    if list(problem.clearance.criteria) == list(criteria) and problem.clearance.margin == margin:
        return problem
    data = editable_data(problem)
    data["clearance"]["criteria"] = list(criteria)
    data["clearance"]["margin"] = margin
    return problem_from_dict(data, source=problem.source)

def simulated_worst(problem, values: dict, criteria, margin: float) -> float:
    """Least clearance [m] over the criteria and separating strap-ons of
    one case's separation, by the single-case simulator: over the window,
    and after it up to each strap-on's passage (the completion test,
    :mod:`designer.simulation.completion`); :data:`NOT_PASSED` when a
    strap-on has not passed by the continuation's limit."""

    compiled = compiled_model(problem)
    traj = integrate(compiled, compiled.model.parameter_vector(values))
    clearances = {name: history.evaluate(traj, name, margin) for name in criteria}
    worst = min(h.strapons[j].min_clearance for h in clearances.values() for j in traj.model.separating)
    if worst < margin:
        return float(worst)  # a contact in the window: no continuation needed
    done = completion.check(problem, traj, clearances, RTOL)
    for entry in done["strapons"]:
        if entry["passed_time"] is None:
            return NOT_PASSED
        worst = min(worst, *entry["least_clearance_after"].values())
    return float(worst)

def _verify(problem, evaluator, axes, scenarios, criteria, margin, env, boundary, lattice, lo, span):
    """Re-simulate a shape's boundary points (single-case simulator) and
    check a lattice inside it (batch) in every scenario; shrink about the
    centre until both keep the margin.

    Returns a dict: ``verified``, ``scale`` (1 when not shrunk),
    ``shrink_steps``, ``worst_clearance`` (boundary, simulator),
    ``worst_interior_batch``, the points and their clearances.
    """
    scale = 1.0
    history = []
    for step in range(env.max_shrink + 1):
        pts = lo + span * np.atleast_2d(boundary(scale))
        sims = np.array([[simulated_worst(problem, {**_axis_values(axes[0], x),
                                                     **_axis_values(axes[1], y), **sc},
                                          criteria, margin)
                          for sc in scenarios] for x, y in pts])
        inner = lo + span * np.atleast_2d(lattice(scale))
        interior = float(np.min(_worst(evaluator, axes, scenarios, inner))) if len(inner) else math.inf
        worst = float(sims.min())
        history.append({"scale": scale, "worst_clearance": worst, "worst_interior_batch": interior})
        if worst >= margin and interior >= margin:
            return {"verified": True, "scale": scale, "shrink_steps": step,
                    "worst_clearance": worst, "worst_interior_batch": interior,
                    "points": pts, "clearance": sims.min(axis=1), "history": history,
                    "simulations": int(sims.size)}
        scale *= env.shrink_factor
    return {"verified": False, "scale": scale / env.shrink_factor, "shrink_steps": env.max_shrink,
            "worst_clearance": worst, "worst_interior_batch": interior, "points": pts,
            "clearance": sims.min(axis=1), "history": history, "simulations": int(sims.size)}

def _spec_document(spec: dict | None) -> dict:
    if spec is None or spec.get("status") != "ok":
        return {"status": (spec or {}).get("status", "none"), "verified": False}
    out = {k: spec[k] for k in ("box", "ellipse", "verified", "worst_clearance", "polygon")}
    out["verification"] = {
        name: {k: v for k, v in check.items()} for name, check in spec["verification"].items()}
    for name in ("box", "ellipse"):
        check = spec["verification"][name]
        out[name]["verified"] = check["verified"]
        out[name]["shrunk"] = check["shrink_steps"] > 0
    return out
