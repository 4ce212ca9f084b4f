"""Batch evaluation: many separations of one problem that differ only in
their parameter values, from the one symbolic model.

A case is a parameter vector ``p`` (:class:`designer.model.dynamics.SeparationModel`);
the batch evaluator returns, per case, the minimum clearance of every
criterion over the window, when it occurs, the first time the clearance
falls below the margin, and the outcome. It is built from the model's own
functions (``rhs``, ``release_<j>``, ``deflection`` and the criteria's
``build(model)``), never from a second copy of the equations.

Scheme
------
* **Integrator.** Classical fixed-step RK4 of the model's ``rhs`` with the
  hybrid mode fixed per segment (its zeros fold away). The step grid of each
  case is aligned to its time events (release, thruster ignition and
  cut-off, end of a finite black box, attitude-table nodes): every segment
  between two events gets ``ceil(length / h)`` equal steps, so no switch is
  ever inside a step. Spring contact changes (state events) are located
  iteratively: a first pass with the contact law evaluated inside the
  right-hand side (``contact = δ > 0``), then passes whose grids are aligned
  to the contact times found by the previous pass, until those times move by
  less than :data:`EVENT_TIME_TOL`.
* **Compilation.** One RK4 step per mode is generated as C
  (:func:`designer.native.compile.native`, cached on disk) and mapped over the
  cases of a chunk on ``threads`` cores (``Function.map(n, "thread", k)``);
  the step length is an input, so one compiled step serves every step size
  and segment length.
* **Clearance samples.** Inside each step the state is interpolated by the
  cubic Hermite polynomial of its end values and derivatives (the RK4 stage
  derivatives, no extra model call) and every criterion is evaluated exactly
  on it at equally spaced times, at least :data:`MIN_SAMPLES` per step and
  at most :data:`SAMPLE_SPACING` apart (:func:`samples_per_step`).
* **Minimum and first contact.** Every sampled local minimum (within one
  segment) is refined by the vertex of the parabola through it and its two
  neighbours; the minimum over the window is the least refined value, its
  time the vertex's. The first time below the margin is the first sample
  below it (root of the same parabola, or of the chord, in the interval
  before it), or the earlier crossing of a refined dip between samples.
* **Step choice.** :meth:`BatchEvaluator.choose_step` runs a sample of the
  cases at the steps of :data:`STEP_LADDER` and at half of each, and keeps
  the largest step whose minimum clearances change by at most ``tolerance``
  (1e-5 m by default) when the step is halved (step doubling; RK4's error
  and the sampling error both shrink with the step).

Symmetry
--------
When every strap-on separates, the core's attitude is fixed (no rates, no
attitude table) in every case, the ring is one of identical strap-ons with
one mechanism (every per-strap-on parameter of :data:`PER_STRAPON` equal),
the problem is invariant under the rotation by 2π/N about
X_C1: strap-on j's motion is strap-on 1's rotated by (j − 1)·2π/N, the
core stays on the axis (the lateral spring reactions cancel) and every
criterion gives every strap-on the same clearance. The evaluator then
integrates the core and strap-on 1 only: the full state is rebuilt from
them by that rotation (positions and velocities rotated about X_C1,
quaternions and body rates unchanged) and the model's full ``rhs`` is
evaluated on it, so springs of every strap-on still push on the core.
Strap-ons that do not interact (no springs) are, in addition, never
computed at all: their derivatives are not needed and CasADi drops them.
In any other case the full state is integrated.
"""

from __future__ import annotations

import fnmatch
import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from designer import criteria as clearance
from designer.criteria import excursion
from designer.criteria import passage as passage_criterion
from designer.model.control import ANGLE
from designer.model.dynamics import CORE_STATES, STRAPON_STATES
from designer.model.rotations import rot_x
from designer.model.symmetry import Reduction, whole_ring
from designer.native.compile import is_cached, native_function
from designer.native.driver import NativeMap
from designer.native.driver import _library as _native_driver
from designer.simulation.trajectory import compiled_model, event_time, schedule, time_modes

MIN_SAMPLES = 4
"""Least clearance samples per RK4 step (at s = 0, 1/4, 1/2, 3/4 of the step)."""
SAMPLE_SPACING = 0.035
"""s, largest spacing of the clearance samples (long steps get more of them)."""
STEP_LADDER = (0.4, 0.2, 0.1, 0.05, 0.025, 0.0125, 0.00625, 0.003125, 0.0015625)
"""Candidate maximum step lengths [s], largest first."""
DEFAULT_TOLERANCE = 3e-5
"""m, change of the minimum clearance allowed when the step is halved."""
DEPTH_CUTOFF = 0.25
"""m; cases whose clearance goes deeper than this below the margin are
collisions whatever their exact depth: the step choice ignores them."""
EVENT_TIME_TOL = 1e-9
"""s, convergence of the located spring contact times."""
MAX_EVENT_PASSES = 8
CHUNK = 4096
"""Cases per call of a mapped function, at most."""
CHUNK_BYTES = 256e6
"""Bytes of a chunk's clearance and deflection samples, at most: the chunk
shrinks (by powers of two, to 32 cases) when its cases' samples would
hold more. Its temporaries (the reordered copy, the reduction's) are about
twice this again; a twelve-strap-on vehicle's 4,096 cases asked 9.5 GB."""
SCHEDULE_PATHS = ("problem.duration", "strapons.release_time", "strapons.release_delay.*",
                  "mechanism.duration",
                  "mechanism.thrusters.*.burn.*", "mechanism.thrusters.*.ignition_delay",
                  "core.attitude_table.time.*", "strapons.thrust.curve.time.*",
                  "mechanism.thrusters.*.curve.time.*", "core.thrust_curve.time.*")
"""Parameters that :func:`designer.simulation.trajectory.schedule` reads for the time events."""
MOMENT = "core_moment"
"""Internal channel name of the core moment (observed as -|M|, a minimum)."""
CORE_ERROR = "core_error"
"""Internal channel name of the core's attitude error angle φ under its
control loop (observed as -φ, a minimum; docs/control.md)."""
EXCURSION = "excursion"
"""Internal channel name of the core's permissible excursion ζ per strap-on
(:mod:`designer.criteria.excursion`; observed with a loop, a minimum)."""
PASSAGE = "aft_passage"
"""Internal channel name of :mod:`designer.criteria.passage` (positive once a
strap-on is past the vehicle's aft end): observed for the completion test."""
MASKED = np.inf
"""The clearance of a masked sample (after the strap-on's passage): never a
minimum, and no parabola through it refines one (its vertex is NaN)."""
"""Parameters with one entry per strap-on: the ring is symmetric only when
they are equal."""
_MERGE = 1e-12
_SIZES = tuple(2 ** k for k in range(20))


# --------------------------------------------------------------------------
# Results


@dataclass
class BatchResult:
    """Per-case results of a batch.

    Attributes
    ----------
    criteria : list of str
    strapons : tuple of int
        Numbers of the separating strap-ons (the ones that decide the outcome).
    min_clearance : dict of ndarray (n, S)
        Criterion -> minimum clearance over the window [m] of each separating
        strap-on (columns in the order of ``strapons``).
    min_time : dict of ndarray (n, S)
        Criterion -> when it occurs [s].
    first_below : dict of ndarray (n, S)
        Criterion -> first time the clearance falls below the margin [s]
        (NaN when it never does).
    margin : float
        m.
    final_clearance : dict of ndarray (n, S)
        Criterion -> clearance at the end of the window [m].
    core_moment_peak : ndarray (n,) or None
        Peak magnitude of the mechanism's moment on the core over the
        window (Eq. 14b) [N m], when the evaluator tracks it.
    passage_final : ndarray (n, S) or None
        :mod:`designer.criteria.passage` at the end of the window [m]
        (positive: past the vehicle's aft end), when the evaluator
        observes it.
    inconclusive : ndarray (n,) or None
        True where no criterion falls below the margin in the window but
        the separation was not over when it ended
        (:mod:`designer.batch.completion`); None when not tested.
    core_error_peak : ndarray (n,) or None
        With ``[core.control]`` and ``core_control``: the peak attitude
        error angle of the core over the window [rad].
    excursion_min : ndarray (n,) or None
        Likewise: the least permissible excursion over the separating
        strap-ons and the window [rad] (inf where unlimited).
    """

    criteria: list
    strapons: tuple
    min_clearance: dict
    min_time: dict
    first_below: dict
    margin: float
    final_clearance: dict = field(default_factory=dict)
    core_moment_peak: np.ndarray | None = None
    passage_final: np.ndarray | None = None
    inconclusive: np.ndarray | None = None
    core_error_peak: np.ndarray | None = None
    excursion_min: np.ndarray | None = None

    @property
    def excursion_exceeded(self) -> np.ndarray | None:
        """True where the core's peak error reaches its least permissible
        excursion (n,), with a loop tracked; else None."""
        if self.core_error_peak is None or self.excursion_min is None:
            return None
        return self.core_error_peak >= self.excursion_min

    @property
    def n(self) -> int:
        return len(next(iter(self.min_clearance.values())))

    @property
    def worst(self) -> np.ndarray:
        """Least minimum clearance over criteria and separating strap-ons (n,) [m]."""
        return np.min(np.stack([v.min(axis=1) for v in self.min_clearance.values()]), axis=0)

    @property
    def collision(self) -> np.ndarray:
        """True where a criterion of a separating strap-on falls below the margin (n,)."""
        return self.worst < self.margin

    @property
    def contact_time(self) -> np.ndarray:
        """Earliest first-below time over criteria and strap-ons (n,) [s], NaN if clear."""
        stack = np.stack([v for v in self.first_below.values()], axis=0)
        with np.errstate(invalid="ignore"):
            return np.where(np.all(np.isnan(stack), axis=(0, 2)), np.nan,
                            np.nanmin(np.where(np.isnan(stack), np.inf, stack), axis=(0, 2)))

    def case(self, i: int) -> dict:
        """One case as a dict like ``summary.json``'s strap-on entries."""
        out = []
        crit = self.criteria
        for col, j in enumerate(self.strapons):
            out.append({"number": j,
                        "min_clearance": {c: float(self.min_clearance[c][i, col]) for c in crit},
                        "min_clearance_time": {c: float(self.min_time[c][i, col]) for c in crit},
                        "first_below": {c: _nan_none(self.first_below[c][i, col]) for c in crit}})
        outcome = "collision" if self.collision[i] else \
            ("inconclusive" if self.inconclusive is not None and self.inconclusive[i] else "clear")
        return {"outcome": outcome, "strapons": out}

    @staticmethod
    def concatenate(parts: list["BatchResult"]) -> "BatchResult":
        first = parts[0]
        cat = lambda name: {c: np.concatenate([getattr(r, name)[c] for r in parts])  # noqa: E731
                            for c in first.criteria}
        joined = lambda name: None if getattr(first, name) is None else \
            np.concatenate([getattr(r, name) for r in parts])  # noqa: E731
        return BatchResult(first.criteria, first.strapons, cat("min_clearance"), cat("min_time"),
                           cat("first_below"), first.margin, cat("final_clearance"),
                           joined("core_moment_peak"), joined("passage_final"), joined("inconclusive"),
                           joined("core_error_peak"), joined("excursion_min"))

    def take(self, index) -> "BatchResult":
        sub = lambda d: {c: v[index] for c, v in d.items()}  # noqa: E731
        part = lambda v: None if v is None else v[index]  # noqa: E731
        return BatchResult(self.criteria, self.strapons, sub(self.min_clearance), sub(self.min_time),
                           sub(self.first_below), self.margin, sub(self.final_clearance),
                           part(self.core_moment_peak), part(self.passage_final), part(self.inconclusive),
                           part(self.core_error_peak), part(self.excursion_min))

def _nan_none(v):
    return None if np.isnan(v) else float(v)

# --------------------------------------------------------------------------
# Plans: the segments of a case


@dataclass(frozen=True)
class Segment:
    """A piece of the window with a fixed hybrid mode.

    Attributes
    ----------
    mode : tuple of float
        The mode flags (``dynamic`` contact flags are overridden by δ > 0).
    release : tuple of int
        Strap-ons released at the segment's start.
    dynamic : bool
        Spring contact evaluated from the state inside the right-hand side.
    """

    mode: tuple
    release: tuple = ()
    dynamic: bool = False

@dataclass
class _Group:
    """Cases and each case's segments as data (padded to the longest plan
    with segments of no length): one compiled step serves them all,
    whatever their modes and event orders."""

    index: np.ndarray  # case indices
    bounds: np.ndarray  # (n, S + 1) segment boundaries [s]
    modes: np.ndarray  # (n, S, mode size) the mode flags of each segment
    releases: np.ndarray  # (n, S, strap-ons) 1 where a strap-on is released at the segment's start
    dynamic: np.ndarray  # (n, S) 1 where spring contact follows the state (δ > 0)
    impulsive: np.ndarray  # (n,) 1 when a black box's jump is impulsive
    count: np.ndarray  # (n,) the case's own number of segments (the rest is padding)

    def take(self, sl) -> "_Group":
        return _Group(self.index[sl], self.bounds[sl], self.modes[sl], self.releases[sl],
                      self.dynamic[sl], self.impulsive[sl], self.count[sl])

    def padded(self, size: int) -> "_Group":
        """The group padded to ``size`` cases with copies of its last."""
        extra = size - len(self.index)
        if extra <= 0:
            return self
        def pad(a):  # noqa: E306
            return np.concatenate([a, np.repeat(a[-1:], extra, axis=0)])
        return _Group(pad(self.index), pad(self.bounds), pad(self.modes), pad(self.releases),
                      pad(self.dynamic), pad(self.impulsive), pad(self.count))


def _pack(model, plans) -> list[_Group]:
    """The one group of the per-case plans ``plans``, each ``(rows,
    (impulsive, segments), bounds (rows, S + 1))``: every case with its own
    modes, releases and boundaries, the shorter plans padded with segments
    of no length (``count`` says how many are the case's)."""
    if not plans:
        return []
    S_max = max(len(segments) for _, (_, segments), _ in plans)
    parts = []
    arrays: dict = {}  # id of a plan's segments -> their arrays (plans share them)
    for rows, (impulsive, segments), bounds in plans:
        rows = np.atleast_1d(rows)
        k, S = len(rows), len(segments)
        bounds = bounds if bounds.ndim == 2 else np.tile(bounds, (k, 1))
        if id(segments) not in arrays:
            modes = np.zeros((S_max, model.modes.size))
            modes[:S] = np.array([seg.mode for seg in segments], dtype=float).reshape(S, -1)
            rel = np.zeros((S_max, model.n))
            for i, seg in enumerate(segments):
                for j in seg.release:
                    rel[i, j - 1] = 1.0
            dyn = np.zeros(S_max)
            dyn[:S] = [1.0 if seg.dynamic else 0.0 for seg in segments]
            arrays[id(segments)] = (modes, rel, dyn)
        modes, rel, dyn = arrays[id(segments)]
        padded = np.concatenate([bounds, np.repeat(bounds[:, -1:], S_max - S, axis=1)], axis=1)
        parts.append((rows, padded, np.broadcast_to(modes, (k, *modes.shape)),
                      np.broadcast_to(rel, (k, *rel.shape)), np.broadcast_to(dyn, (k, S_max)),
                      np.full(k, float(impulsive)), np.full(k, S)))
    return [_Group(*[np.ascontiguousarray(np.concatenate([part[f] for part in parts]))
                     for f in range(7)])]


# --------------------------------------------------------------------------


class BatchEvaluator:
    """Evaluate many cases of one problem.

    Parameters
    ----------
    problem : designer.problem.Problem
    criteria : list of str, optional
        Criteria to evaluate (default the problem's); each must have a
        symbolic ``build(model)``.
    margin : float, optional
        m (default ``problem.clearance.margin``).
    step : float, optional
        Maximum RK4 step [s]; chosen by :meth:`choose_step` on the first
        batch when not given.
    tolerance : float
        m, the step-doubling criterion of :meth:`choose_step`.
    threads : int
        Cores a chunk is spread over.
    chunk : int
        Cases per call of a mapped function.
    reduce : bool
        Use the symmetry reduction when it applies exactly.
    core_moment : bool
        Also track the peak magnitude of the mechanism's moment on the core
        (sampled and refined like a clearance); zero without springs.
    core_control : bool
        With ``[core.control]``: also track the core's peak attitude error
        and its least permissible excursion (``core_error_peak``,
        ``excursion_min``; ignored without a loop).
    passage : bool
        Also observe :mod:`designer.criteria.passage`, for the completion
        test (:mod:`designer.batch.completion`); ``passage_final`` of the
        results. With ``mask_after_passage`` set, a strap-on's clearance
        samples after its passage are masked (:data:`MASKED`): the minima
        are then those of the separation up to its passage (the first
        times below the margin and the end values are those of the masked
        samples too).
    """

    def __init__(self, problem, criteria=None, *, margin: float | None = None,
                 step: float | None = None, tolerance: float = DEFAULT_TOLERANCE,
                 threads: int = 2, chunk: int = CHUNK, reduce: bool = True,
                 core_moment: bool = False, passage: bool = False, core_control: bool = False):

        self.problem = problem
        self.compiled = compiled_model(problem)
        self.model = self.compiled.model
        self.criteria = list(criteria if criteria is not None else problem.clearance.criteria)
        self.margin = float(problem.clearance.margin if margin is None else margin)
        self.step = step
        self.tolerance = tolerance
        self.threads = max(1, int(threads))
        self.chunk = int(chunk)
        self.allow_reduction = reduce
        self.core_moment = bool(core_moment)
        # observed channels: the criteria, then -|M_core| (a minimum like them)
        self.channels = self.criteria + ([MOMENT] if self.core_moment and self.model.springs else [])
        self.core_control = bool(core_control) and self.model.control is not None
        if self.core_control:
            self.channels += [CORE_ERROR, EXCURSION]
            self._excursion_function = self.compiled.functions.get(excursion.NAME) or \
                excursion.build(self.model)
        self.passage = bool(passage)
        self.mask_after_passage = False
        if self.passage:
            self.channels.append(PASSAGE)
            self._passage_function = passage_criterion.function(self.compiled)
        self.continuation: BatchEvaluator | None = None  # the completion test's own evaluator
        self.step_report: dict = {}
        self._criterion_functions = {}
        for name in self.criteria:
            if not clearance.is_symbolic(name):
                raise NotImplementedError(
                    f"criterion '{name}' has no symbolic form; the batch evaluator evaluates "
                    f"symbolic criteria only")
            fn = self.compiled.functions.get(f"clearance_{name}") or clearance.criterion(name).build(self.model)
            self._criterion_functions[name] = fn
        self._symbolic: dict = {}
        self._refine = 1
        self._samples = MIN_SAMPLES
        self._calls: dict = {}
        self._build_count: dict = {}  # function key -> its number among the planned builds
        self._builds_planned = 0
        self.reduction: Reduction | None = None
        self.passes = 0

    # ------------------------------------------------------------------
    # parameters

    def parameter_matrix(self, values) -> np.ndarray:
        """Cases as a matrix (n, n_p).

        Parameters
        ----------
        values : dict of path -> array, list of dict, or ndarray (n, n_p)
            Each path's values (scalars broadcast), one dict per case, or
            the parameter vectors themselves.

        Raises
        ------
        KeyError
            A path that is not a numeric key of the problem.
        """
        m = self.model
        if isinstance(values, np.ndarray):
            return np.atleast_2d(np.asarray(values, dtype=float))
        if isinstance(values, (list, tuple)):
            P = np.tile(m.p_nominal, (len(values), 1))
            for i, case in enumerate(values):
                for path, v in case.items():
                    if path not in m.index:
                        raise KeyError(path)
                    P[i, m.index[path]] = v
            return P
        cols = {path: np.atleast_1d(np.asarray(v, dtype=float)) for path, v in values.items()}
        n = max([len(v) for v in cols.values()] or [1])
        P = np.empty((n, len(m.p_nominal)))
        P[:] = m.p_nominal
        for path, v in cols.items():
            if path not in m.index:
                raise KeyError(path)
            P[:, m.index[path]] = v
        return P

    # ------------------------------------------------------------------
    # public

    def evaluate(self, values, *, step: float | None = None, progress=None) -> BatchResult:
        """Evaluate the cases ``values`` (see :meth:`parameter_matrix`).

        Parameters
        ----------
        step : float, optional
            Maximum step [s] for this call (default the evaluator's, chosen
            on a sample of these cases if it has none).
        progress : callable, optional
            Called with the number of cases finished (final pass).
        """
        P = self.parameter_matrix(values)
        if step is None:
            if self.step is None:
                self.choose_step(P[_spread(len(P), 24)])
            step = self.step
        return self._evaluate(P, step, progress)

    def choose_step(self, values, ladder=STEP_LADDER) -> float:
        """Choose the maximum step by step doubling on sample cases.

        The chosen step is the largest of ``ladder`` whose minimum
        clearances and clearances at the end of the window (every criterion
        and strap-on, cases not deeper than :data:`DEPTH_CUTOFF` below the
        margin) differ from those at half the step by at most ``tolerance``;
        ``step_report`` records the change. (The end value measures the
        integration error even where the minimum is at the release.)
        """
        P = self.parameter_matrix(values)
        P = np.vstack([self.model.p_nominal, P])
        history = []
        for h in ladder:
            # halve every step exactly (twice the steps of each segment)
            coarse = _matrix(self._evaluate(P, h))
            fine = _matrix(self._evaluate(P, h, refine=2))
            keep = (fine >= self.margin - DEPTH_CUTOFF) & (coarse >= self.margin - DEPTH_CUTOFF)
            if not keep.any():  # every sample is deep: judge them all
                keep[:] = True
            change = float(np.max(np.abs(coarse - fine)[keep], initial=0.0))
            history.append({"step": h, "change_on_halving_m": change})
            if change <= self.tolerance:
                self.step = h
                break
        else:
            self.step = ladder[-1]
        self.step_report = {"step": self.step, "tolerance_m": self.tolerance,
                            "sample_cases": int(len(P)), "ladder": history}
        return self.step

    def describe(self) -> dict:
        """How the batch was computed (for result documents)."""
        return {
            "method": "fixed-step RK4 of the model's rhs, step grid aligned to the time events "
                      "(and to located spring contact changes), compiled to C and mapped over cases",
            "max_step_s": self.step,
            "step_choice": self.step_report or "given",
            "samples_per_step": None if self.step is None else samples_per_step(self.step),
            "refinement": "criteria evaluated on the cubic Hermite interpolant of the state at "
                          f"{MIN_SAMPLES} or more points per step, at most {SAMPLE_SPACING} s apart; "
                          "every sampled local minimum refined "
                          "by the vertex of the parabola through it and its neighbours",
            "symmetry": None if self.reduction is None else
            {"reduced": self.reduction.symmetric, "reason": self.reduction.reason},
            "threads": self.threads,
            "event_passes": self.passes,
        }

    def compile(self) -> None:
        """Build and compile every function the nominal case needs (to time
        compilation apart from evaluation)."""
        self._evaluate(self.model.p_nominal[None, :], self.step or STEP_LADDER[0])

    # ------------------------------------------------------------------
    # driver

    def _evaluate(self, P: np.ndarray, h: float, progress=None, refine: int = 1) -> BatchResult:
        self.reduction = whole_ring(self.model, P) if self.allow_reduction else \
            Reduction(False, "reduction disabled")
        base = self._time_groups(P)
        has_springs = bool(self.model.springs)
        self._refine = refine
        self._samples = samples_per_step(h)
        self._plan_builds()
        if not has_springs:
            self.passes = 1
            return self._run_groups(base, P, h, progress)[0]
        # spring contact changes: located pass after pass, each case until
        # its own contact times stop moving (its result never depends on
        # the other cases of the batch)
        n = len(P)
        out = None
        active = np.arange(n)
        previous = None
        groups = self._dynamic_groups(base)
        self.passes = 0
        for k in range(MAX_EVENT_PASSES):
            result, samples = self._run_groups(groups, P[active], h, None, keep_deflection=True)
            events = self._locate_contacts(samples, len(active))
            if previous is None:
                done = np.zeros(len(active), dtype=bool)
            else:
                done = np.array([_events_converged([a], [b]) for a, b in zip(previous, events)])
            if k == MAX_EVENT_PASSES - 1:
                done[:] = True
            out = _store(out, result, active, done, n)
            self.passes = k + 1
            active = active[~done]
            previous = [e for e, d in zip(events, done) if not d]
            if not len(active):
                break
            groups = self._event_groups(P[active], previous, active)
        if progress is not None:
            progress(n)
        return out

    def _run_groups(self, groups, P, h, progress, keep_deflection=False):
        n = len(P)
        parts = {}
        samples = {}
        for g in groups:
            chunk = self._chunk_for(g, h)
            for start in range(0, len(g.index), chunk):
                part = g.take(slice(start, start + chunk))
                idx = part.index
                out = self._run_padded(part, P[idx], h)
                parts[start, id(g)] = (idx, self._reduce(*out[:4]))
                if keep_deflection:
                    samples[start, id(g)] = (idx, out[0], out[4], out[2])
                if progress is not None:
                    progress(len(idx))
        result = _scatter(list(parts.values()), n, self)
        return result, list(samples.values())

    # ------------------------------------------------------------------
    # plans

    def _base_mode(self) -> np.ndarray:
        return np.zeros(self.model.modes.size)

    def _schedule_columns(self) -> list[int]:
        return [i for path, i in self.model.index.items()
                if any(fnmatch.fnmatchcase(path, pat) for pat in SCHEDULE_PATHS)]

    def _time_plan(self, p: np.ndarray):
        """Segments and boundaries of one case from its time events."""
        m = self.model
        sched = schedule(m, p)
        grid = sorted(set(np.round([0.0, *sched.breakpoints(), sched.end], 12)))
        grid = [t for t in grid if t <= sched.end + _MERGE]
        segments = []
        mode = self._base_mode()
        released: set = set()
        for a, b in zip(grid[:-1], grid[1:]):
            rel = _released_at(sched, a, released)
            released.update(rel)
            mode = time_modes(m, sched, 0.5 * (a + b), mode)
            segments.append(Segment(tuple(mode), rel))
        return (bool(sched.impulsive), tuple(segments)), np.array(grid, dtype=float), sched

    def _time_groups(self, P) -> list[_Group]:
        cols = self._schedule_columns()
        if np.all(P[:, cols] == P[0, cols]):
            uniq, inverse = P[:1, cols], np.zeros(len(P), dtype=int)
        else:
            uniq, inverse = np.unique(P[:, cols], axis=0, return_inverse=True)
            inverse = np.asarray(inverse).reshape(-1)
        plans = []
        if len(uniq) > 1 and self.model.mechanism != "black_box":
            # every case its own schedule (dispersed delays): one plan per
            # order of the event times, the boundaries of each case by numpy
            plans = [(rows, key, bounds) for key, rows, bounds in self._ordered_plans(P)]
            uniq = uniq[:0]
        for u in range(len(uniq)):
            rows = np.nonzero(inverse == u)[0]
            key, bounds, _ = self._time_plan(P[rows[0]])
            plans.append((rows, key, bounds))
        # each case's time plan, for the located passes (_event_groups)
        self._plan_of = np.empty(len(P), dtype=int)
        self._grid_of: list = [None] * len(P)
        for number, (rows, key, bounds) in enumerate(plans):
            self._plan_of[rows] = number
            for r, b in zip(rows, np.broadcast_to(bounds, (len(rows), bounds.shape[-1]))):
                self._grid_of[r] = b
        return _pack(self.model, plans)

    def _ordered_plans(self, P):
        """(key, rows, boundaries (rows, segments + 1)) of the cases ``P``,
        the time events of every case at once: the candidate times of
        :meth:`_time_plan` (0, the breakpoints in [0, end], the end),
        computed by the same sums and rounded alike, then grouped by their
        order, ties and range. Cases of one group pass the same events in
        the same order, so they share the segments (planned on the first
        case); each gets its own boundaries. (Black boxes, whose duration
        decides whether they are impulsive, are planned case by case.)"""
        m = self.model
        PT = P.T
        release = [np.asarray(event_time(m, PT, ("release", j, None)), dtype=float)
                   for j in m.separating]
        duration = PT[m.index["problem.duration"]]
        end = np.max(np.stack(release), axis=0) + duration if release else duration.copy()
        points = list(release)
        for j in m.separating:
            for k in range(len(m.thrusters)):
                points += [event_time(m, PT, ("ignition", j, k)), event_time(m, PT, ("cutoff", j, k))]
        points += [event_time(m, PT, ("table", None, k)) for k in range(m.n_table)]
        points += [event_time(m, PT, ("curve", c, i)) for c, use in enumerate(m.curves)
                   for i in range(use.nodes)]
        bp = np.stack([np.broadcast_to(np.asarray(t, dtype=float), end.shape) for t in points], axis=1) \
            if points else np.zeros((len(P), 0))
        cand = np.round(np.column_stack([np.zeros(len(P)), bp, end]), 12)
        # 0: on the grid; 1: a breakpoint before 0, 2: after the end (not on it)
        where = np.zeros(cand.shape, dtype=np.int8)
        where[:, 1:-1][bp < 0] = 1
        where[:, 1:-1][bp > end[:, None]] = 2
        where[cand > (end + _MERGE)[:, None]] = 2
        on = np.where(where == 0, cand, np.inf)
        order = np.argsort(on, axis=1, kind="stable")
        ranked = np.take_along_axis(on, order, axis=1)
        new = np.ones(ranked.shape, dtype=bool)
        new[:, 1:] = ranked[:, 1:] != ranked[:, :-1]
        keep = new & np.isfinite(ranked)
        signature = np.column_stack([order, where, keep]).astype(np.int64)
        uniq, inverse = np.unique(signature, axis=0, return_inverse=True)
        inverse = np.asarray(inverse).reshape(-1)
        for u in range(len(uniq)):
            rows = np.nonzero(inverse == u)[0]
            key, bounds, _ = self._time_plan(P[rows[0]])
            grid = ranked[rows][:, keep[rows[0]]]
            if grid.shape[1] != len(bounds) or not np.array_equal(grid[0], bounds):
                for r in rows:  # not the plan's grid after all (never seen): case by case
                    k_r, b_r, _ = self._time_plan(P[r])
                    yield k_r, np.array([r]), b_r[None, :]
                continue
            yield key, rows, grid

    def _dynamic_groups(self, groups) -> list[_Group]:
        """Spring contact from the state in every segment after a release."""
        L = self.model.modes
        released = [L.released(j) for j in self.model.separating]
        for g in groups:
            g.dynamic = np.ascontiguousarray(
                (g.modes[:, :, released] > 0.5).any(axis=2).astype(float))
        return groups

    def _spring_rows(self):
        """(strap-on, spring) of each deflection row."""
        return [(j, k) for j in self._evaluated_strapons() for k in range(len(self.model.springs))]

    def _locate_contacts(self, samples, n) -> list:
        """Per case: sorted contact changes ``(time, j, k, on)`` found on the
        deflection samples (between two samples of the released part of the
        window whose δ changes sign: the root of the parabola through them
        and a neighbour, :func:`_roots`), every case and spring at once."""
        rows = self._spring_rows()
        events: list = [None] * n
        for idx, t, D, seg in samples:
            if np.isnan(D).any():  # NaN samples: bridged case by case
                for c, case in enumerate(idx):
                    events[case] = self._contacts_of(t[c], D[c], rows)
                continue
            on = D > 0
            forward = (t[:, 1:] > t[:, :-1])[:, :, None]  # not a release jump
            c, i, r = np.nonzero((on[:, 1:] != on[:, :-1]) & forward)
            tt = _roots(t, D, c, r, i)
            after = on[c, i + 1, r]
            found: list = [[] for _ in idx]
            for cc, time_, rr, state in zip(c.tolist(), tt.tolist(), r.tolist(), after.tolist()):
                found[cc].append((time_, *rows[rr], bool(state)))
            for cc, case in enumerate(idx):
                events[case] = _debounced(found[cc])
        return events

    @staticmethod
    def _contacts_of(t, D, rows) -> list:
        """:meth:`_locate_contacts` of one case whose samples hold NaN."""
        found = []
        for r, (j, k) in enumerate(rows):
            ok = ~np.isnan(D[:, r])
            d, tt = D[ok, r], t[ok]
            on = d > 0
            for i in np.nonzero((on[1:] != on[:-1]) & (tt[1:] > tt[:-1]))[0]:
                found.append((float(_roots(tt[None, :], d[None, :, None], np.array([0]), np.array([0]),
                                           np.array([i]))[0]), j, k, bool(on[i + 1])))
        return _debounced(found)

    def _event_groups(self, P, events, cases) -> list[_Group]:
        """Plans whose segments end at the contact changes found; ``P`` are
        the cases ``cases`` of the batch (their time plans are known)."""
        m = self.model
        L = m.modes
        symmetric = self.reduction.symmetric
        plans = []
        cache: dict = {}
        planned: dict = {}  # signature -> (impulsive, segments)
        cols = self._schedule_columns()
        for i in range(len(P)):
            grid = self._grid_of[cases[i]]
            ev = events[i]
            times = sorted(set([*grid.tolist(), *[e[0] for e in ev]]))
            # the segments depend on the order of the events among the time
            # events only: where each segment's start and middle fall, how
            # many contact changes precede it, and which they are
            ta = np.array(times)
            starts = ta[:-1]
            grid_a = np.asarray(grid)
            near = np.clip(np.searchsorted(grid_a, starts - _MERGE), 0, len(grid_a) - 1)
            signature = (int(self._plan_of[cases[i]]), tuple(np.searchsorted(grid_a, 0.5 * (starts + ta[1:])).tolist()),
                         tuple(np.where(np.abs(grid_a[near] - starts) <= _MERGE, near, -1).tolist()),
                         tuple(np.searchsorted(np.array([e[0] for e in ev]), starts + _MERGE,
                                               side="right").tolist()),
                         tuple(e[1:] for e in ev))
            if signature in planned:
                plans.append((np.array([i]), planned[signature], ta[None, :]))
                continue
            ck = tuple(P[i, cols])
            if ck not in cache:
                cache[ck] = self._time_plan(P[i])
            (impulsive, _), _, sched = cache[ck]
            segments = []
            contact = {}
            released: set = set()
            mode = self._base_mode()
            for a, b in zip(times[:-1], times[1:]):
                rel = _released_at(sched, a, released)
                if rel:
                    for j in rel:
                        for k in range(len(m.springs)):
                            contact[j, k] = True  # δ = compression > 0 at release
                released.update(rel)
                for te, j, k, on in ev:
                    if te <= a + _MERGE:
                        contact[j, k] = on
                mode = time_modes(m, sched, 0.5 * (a + b), mode)
                flags = mode.copy()
                for jj in m.separating:
                    for k in range(len(m.springs)):
                        src = (1 if symmetric else jj, k)
                        on = jj in released and contact.get(src, False)
                        flags[L.contact(jj, k)] = 1.0 if on else 0.0
                segments.append(Segment(tuple(flags), rel))
            planned[signature] = (impulsive, tuple(segments))
            plans.append((np.array([i]), planned[signature], ta[None, :]))
        return _pack(m, plans)

    # ------------------------------------------------------------------
    # symbolic pieces (built from the model's functions)

    def _evaluated_strapons(self) -> tuple:
        return (1,) if self.reduction.symmetric else tuple(self.model.separating)

    @property
    def n_state(self) -> int:
        return CORE_STATES + STRAPON_STATES if self.reduction.symmetric else self.model.nx

    def _embed(self, x):
        """The full state from the integrated one (module notes)."""
        m = self.model
        if not self.reduction.symmetric:
            return x
        s1 = x[CORE_STATES:CORE_STATES + STRAPON_STATES]
        parts = [x[0:CORE_STATES]]
        for j in range(1, m.n + 1):
            R = rot_x(2 * math.pi * (j - 1) / m.n)
            parts.append(ca.vertcat(ca.mtimes(R, s1[0:3]), ca.mtimes(R, s1[3:6]), s1[6:13]))
        return ca.vertcat(*parts)

    def _folded(self, p):
        """``p`` with the core rates replaced by the constant 0 when the
        reduction holds (it requires them to be 0 in every case), so that
        the core's attitude terms fold away."""
        if not self.reduction.symmetric:
            return p
        p = ca.SX(p)
        for i in range(3):
            p[self.model.index[f"core.rates.{i}"]] = 0.0
        return p

    def _project(self, xf):
        return xf[0:self.n_state]

    def _mode(self, xe, t, p, mode, dynamic):
        """The mode flags of a case: its segment's ``mode`` (data), where
        ``dynamic`` is 1 with each released strap-on's spring contact from
        its deflection (δ > 0) instead."""
        m = self.model
        if not m.springs:
            return mode
        L = m.modes
        delta = m.functions["deflection"](xe, t, p, mode)
        mode = ca.SX(mode)
        ns = len(m.springs)
        for j in m.separating:
            follows = dynamic * mode[L.released(j)] > 0.5
            for k in range(ns):
                on = ca.if_else(delta[(j - 1) * ns + k] > 0, 1.0, 0.0)
                mode[L.contact(j, k)] = ca.if_else(follows, on, mode[L.contact(j, k)])
        return mode

    def _f(self, x, t, p, mode, dynamic):
        xe = self._embed(x)
        return self._project(self.model.functions["rhs"](xe, t, p, self._mode(xe, t, p, mode, dynamic)))

    def _observe(self, x, t, p, mode, dynamic):
        """Clearance rows (criterion-major, then strap-on) and deflection rows."""
        xe = self._embed(x)
        mode = self._mode(xe, t, p, mode, dynamic)
        rows = []
        for name in self.channels:
            if name == MOMENT:
                M = self.model.functions["disturbance"](xe, t, p, mode)[3:6]
                rows += [-ca.norm_2(M)] * len(self._evaluated_strapons())
                continue
            if name == PASSAGE:
                past = self._passage_function(xe, t, p, mode)
                rows += [past[j - 1] for j in self._evaluated_strapons()]
                continue
            if name == CORE_ERROR:
                phi = self.model.functions["control"](xe, t, p, mode)[ANGLE]
                rows += [-phi] * len(self._evaluated_strapons())
                continue
            if name == EXCURSION:
                zeta = self._excursion_function(xe, t, p, mode)[0]
                rows += [zeta[j - 1] for j in self._evaluated_strapons()]
                continue
            c = self._criterion_functions[name](xe, t, p, mode)
            c = c[0] if isinstance(c, (list, tuple)) else c
            rows += [c[j - 1] for j in self._evaluated_strapons()]
        d = []
        if self.model.springs:
            delta = self.model.functions["deflection"](xe, t, p, mode)
            ns = len(self.model.springs)
            d = [delta[(j - 1) * ns + k] for j, k in self._spring_rows()]
        return ca.vertcat(*rows), (ca.vertcat(*d) if d else ca.SX.zeros(0, 1))

    def _plan_builds(self) -> None:
        """Count the compiled functions this evaluation needs that the cache
        lacks, so that each build says "compiling k of n" (n counts every
        build this evaluator has planned so far: a step choice adds one
        step per rung of its ladder)."""
        for kind in ("jump", "rhs", "observe", "step"):
            key = self._key(kind)
            if key in self._build_count or ("native",) + key in self._calls:
                continue
            if not is_cached(f"batch_{kind}", (self.compiled.key, tuple(self.channels), key)):
                self._builds_planned += 1
                self._build_count[key] = self._builds_planned

    def _key(self, kind: str) -> tuple:
        return (kind, self.reduction.symmetric, self._samples if kind == "step" else 0)

    def _function(self, kind: str):
        """The single-case function ``kind`` (``rhs``, ``observe``,
        ``jump``, ``step``) of this evaluator's structure and channels. A
        case's mode flags (and whether its spring contact follows its
        state) are inputs, as are, for ``jump``, the strap-ons it releases
        and whether a black box's jump is impulsive: one function serves
        every segment of every case (docs/architecture.md)."""
        key = self._key(kind)
        seg_samples = self._samples
        if key in self._symbolic:
            return self._symbolic[key]
        nr = self.n_state
        m = self.model
        x = ca.SX.sym("x", nr)
        t = ca.SX.sym("t")
        p_in = ca.SX.sym("p", len(m.paths))
        mode = ca.SX.sym("mode", m.modes.size)
        dynamic = ca.SX.sym("dynamic")
        p = self._folded(p_in)
        if kind == "rhs":
            f = ca.Function("batch_rhs", [x, t, p_in, mode, dynamic],
                            [self._f(x, t, p, mode, dynamic)], {"cse": True})
        elif kind == "observe":
            c, d = self._observe(x, t, p, mode, dynamic)
            f = ca.Function("batch_observe", [x, t, p_in, mode, dynamic], [c, d], {"cse": True})
        elif kind == "jump":
            release = ca.SX.sym("release", m.n)
            impulsive = ca.SX.sym("impulsive")
            xf = self._embed(x)
            for j in m.separating:
                # a symmetric ring releases every strap-on at once: strap-on
                # 1's release is its images' too. A release is idempotent
                # (the strap-on starts from its rigid motion with the core)
                flag = ca.mmax(release) if self.reduction.symmetric else release[j - 1]
                if self.reduction.symmetric and j != 1:
                    continue
                xf = ca.if_else(flag > 0.5, m.functions[f"release_{j}"](xf, t, p, mode, impulsive), xf)
            f = ca.Function("batch_jump", [x, t, p_in, mode, release, impulsive],
                            [self._project(xf)], {"cse": True})
        else:  # step
            # the step calls the right-hand side and the observation as
            # functions (each generated once in C) instead of inlining them
            # 4 + seg_samples times: the same operations, and the generated
            # source a fraction of the size (gcc took 51 s on the inlined
            # 1.3 MB step of config-a-thruster-control)
            rhs = ca.Function("batch_step_rhs", [x, t, p_in, mode, dynamic],
                              [self._f(x, t, p, mode, dynamic)], {"cse": True})
            observe = ca.Function("batch_step_observe", [x, t, p_in, mode, dynamic],
                                  list(self._observe(x, t, p, mode, dynamic)), {"cse": True})
            X, F0, P = ca.MX.sym("x", nr), ca.MX.sym("f0", nr), ca.MX.sym("p", len(m.paths))
            T, H = ca.MX.sym("t"), ca.MX.sym("h")
            MODE, DYNAMIC = ca.MX.sym("mode", m.modes.size), ca.MX.sym("dynamic")
            k1 = F0
            k2 = rhs(X + H / 2 * k1, T + H / 2, P, MODE, DYNAMIC)
            k3 = rhs(X + H / 2 * k2, T + H / 2, P, MODE, DYNAMIC)
            k4 = rhs(X + H * k3, T + H, P, MODE, DYNAMIC)
            x1 = X + H / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
            f1 = rhs(x1, T + H, P, MODE, DYNAMIC)
            cs, ds = [], []
            for i in range(seg_samples):
                s = i / seg_samples
                xs = X if i == 0 else _hermite(X, F0, x1, f1, H, s)
                c, d = observe(xs, T if i == 0 else T + s * H, P, MODE, DYNAMIC)
                cs.append(c)
                ds.append(d)
            f = ca.Function("batch_step", [X, F0, T, H, P, MODE, DYNAMIC],
                            [x1, f1, ca.horzcat(*cs), ca.horzcat(*ds)])
        self._symbolic[key] = f
        return f

    def _call(self, kind: str, n: int):
        """The function ``kind`` over ``n`` cases: the compiled single-case
        function looped over the cases in C on ``threads`` cores
        (:class:`designer.native.driver.NativeMap`), or CasADi's map of it
        without a compiler."""
        key = self._key(kind) + (n,)
        if key not in self._calls:
            base = ("native",) + key[:-1]
            if base not in self._calls:
                # keyed on the model's structure, the observed channels and
                # the piece: a cache hit builds no graph
                k = self._build_count.get(key[:-1])
                self._calls[base] = native_function(
                    f"batch_{kind}", (self.compiled.key, tuple(self.channels), key[:-1]),
                    lambda: self._function(kind),
                    what=f"the batch {kind} of {self.model.n} strap-ons",
                    count=None if k is None else (k, self._builds_planned))
            f, library = self._calls[base]
            if library is not None and _native_driver() is not None:
                self._calls[key] = NativeMap(f, library, n, self.threads, self._pool())
            else:
                mapped = f.map(n, "thread", self.threads) if (n > 1 and self.threads > 1) else \
                    (f.map(n) if n > 1 else f)
                self._calls[key] = _Bound(mapped)
        return self._calls[key]

    def _pool(self):
        """Threads that run the C loops (created once per evaluator)."""
        if self.threads > 1 and getattr(self, "_threads_pool", None) is None:

            self._threads_pool = ThreadPoolExecutor(self.threads, thread_name_prefix="batch")
        return getattr(self, "_threads_pool", None)

    # ------------------------------------------------------------------
    # numbers

    def _run_padded(self, group: _Group, P, h):
        """:meth:`_run_chunk` on a chunk padded (with copies of its last case)
        to one of a few sizes, so that few mapped functions are ever made."""
        n = len(P)
        size = next((s for s in _SIZES if s >= n and s <= self.chunk), self.chunk)
        size = max(size, n)
        if size > n:
            P = np.vstack([P, np.repeat(P[-1:], size - n, axis=0)])
            group = group.padded(size)
        t, C, seg, _, D = self._run_chunk(group, P, h)
        return t[:n], C[:n], seg[:n], None, D[:n]

    def _plan_steps(self, group: _Group, h):
        """Each case's RK4 steps per segment (n, S), their lengths [s] and
        the global step at each segment's end (n, S)."""
        bounds = group.bounds
        S_max = bounds.shape[1] - 1
        length = bounds[:, 1:] - bounds[:, :-1]
        real = np.arange(S_max)[None, :] < group.count[:, None]
        steps = np.where(real, np.maximum(1, np.ceil(length / h - 1e-9)).astype(int) * self._refine, 0)
        hs = length / np.maximum(steps, 1)
        return steps, hs, np.cumsum(steps, axis=1)

    def _chunk_for(self, group: _Group, h) -> int:
        """Cases per chunk of this group: :attr:`chunk`, halved while the
        chunk's samples would exceed :data:`CHUNK_BYTES` (the longest case's
        steps, its samples per step, the observed rows)."""
        _, _, ends = self._plan_steps(group, h)
        observe = self._call("observe", 1)
        rows = observe.nnz_out(0) + observe.nnz_out(1)
        per_case = 8.0 * int(ends[:, -1].max()) * (self._samples + 1) * rows
        chunk = self.chunk
        while chunk > 32 and chunk * per_case > CHUNK_BYTES:
            chunk //= 2
        return chunk

    def _run_chunk(self, group: _Group, P, h):
        """Integrate one chunk of cases; sample times (n, K), clearance
        samples (n, K, R), segment of each sample (n, K), deflection
        samples (n, K, D).

        Every case runs its own plan, step after step: at global step g
        each case is in one of its segments (its mode flags an input of
        the compiled step), a case that starts a segment there is first
        released (the jump, with its release mask) and gets its derivative
        anew, and a case that ends one is observed at its end. Each case's
        samples are, in order, its steps' and its segments' ends, as if it
        ran alone; the shorter sequences are padded with copies of their
        last sample (times equal: no parabola, no crossing joins them).
        States and derivatives pass from one step to the next through two
        pairs of buffers bound to the compiled step (no copies); the
        samples are written case-major, so that each case's sequence is
        one contiguous run (no transposed copy)."""
        n = len(P)
        M = self._samples
        bounds = group.bounds
        rows = np.arange(n)
        steps, hs, ends = self._plan_steps(group, h)
        total = ends[:, -1]
        G = int(total.max())
        g = np.arange(G)
        # each case's segment at each global step (its last one once it is done)
        seg_at = np.minimum((g[None, :, None] >= ends[:, None, :]).sum(axis=2), group.count[:, None] - 1)
        valid = g[None, :] < total[:, None]
        k_in = np.where(valid, g[None, :] - (ends - steps)[rows[:, None], seg_at], steps[rows[:, None], seg_at])
        t0 = bounds[rows[:, None], seg_at]
        T = t0 + k_in * hs[rows[:, None], seg_at]
        H = np.where(valid, hs[rows[:, None], seg_at], 0.0)
        fresh = valid & (k_in == 0)
        last = valid & (k_in == steps[rows[:, None], seg_at] - 1)
        T_end = bounds[rows[:, None], seg_at + 1]
        impulsive = np.ascontiguousarray(group.impulsive)
        Pf = np.ascontiguousarray(P.ravel())
        X = np.ascontiguousarray(np.tile(self._project(self.model.initial_state()), n))
        X2 = np.empty_like(X)
        F, F2, Fn = np.empty_like(X), np.empty_like(X), np.empty_like(X)
        step, observe = self._call("step", n), self._call("observe", n)
        R, D_rows = observe.nnz_out(0) // n, observe.nnz_out(1) // n
        C = np.empty((n, G, M + 1, R))
        D = np.empty((n, G, M + 1, D_rows))
        nr = len(X) // n
        Ck, Dk = np.empty((n, M, R)), np.empty((n, M, D_rows))
        for k in range(G):
            s_k = seg_at[:, k]
            mode = np.ascontiguousarray(group.modes[rows, s_k].ravel())
            dynamic = np.ascontiguousarray(group.dynamic[rows, s_k])
            tk = np.ascontiguousarray(T[:, k])
            if fresh[:, k].any():
                release = group.releases[rows, s_k] * fresh[:, k, None]
                if release.any():
                    self._call("jump", n)([X, tk, Pf, mode, np.ascontiguousarray(release.ravel()),
                                           impulsive], [X2])
                    X, X2 = X2, X
                self._call("rhs", n)([X, tk, Pf, mode, dynamic], [Fn])
                new = fresh[:, k]
                F.reshape(n, nr)[new] = Fn.reshape(n, nr)[new]
            step([X, F, tk, np.ascontiguousarray(H[:, k]), Pf, mode, dynamic], [X2, F2, Ck, Dk])
            C[:, k, :M] = Ck  # (the compiled step writes contiguous buffers)
            D[:, k, :M] = Dk
            X, X2 = X2, X
            F, F2 = F2, F
            if last[:, k].any():
                Ce = np.empty((n, 1, R))
                De = np.empty((n, 1, D_rows))
                observe([X, np.ascontiguousarray(T_end[:, k]), Pf, mode, dynamic], [Ce, De])
                C[:, k, M:] = Ce
                D[:, k, M:] = De
        # each case's samples in its own order: its steps', each segment's end after its last step
        frac = np.arange(M) / M
        times = np.concatenate([T[:, :, None] + H[:, :, None] * frac, T_end[:, :, None]], axis=2)
        keep = np.concatenate([np.repeat(valid[:, :, None], M, axis=2), last[:, :, None]], axis=2)
        seg = np.repeat(seg_at[:, :, None], M + 1, axis=2)
        keep, times, seg = keep.reshape(n, -1), times.reshape(n, -1), seg.reshape(n, -1)
        order = np.argsort(~keep, axis=1, kind="stable")
        K = int(keep.sum(axis=1).max())
        count = keep.sum(axis=1)
        # the padding: copies of the case's last sample, in segments of their own
        pick = np.where(np.arange(K)[None, :] < count[:, None], order[:, :K],
                        order[rows, count - 1][:, None])
        pad = np.arange(K)[None, :] >= count[:, None]
        seg_out = np.where(pad, -1 - np.arange(K)[None, :], np.take_along_axis(seg, pick, axis=1))
        Cf = C.reshape(n, G * (M + 1), R)
        Df = D.reshape(n, G * (M + 1), D_rows)
        return (np.take_along_axis(times, pick, axis=1), np.take_along_axis(Cf, pick[:, :, None], axis=1),
                seg_out, None, np.take_along_axis(Df, pick[:, :, None], axis=1))

    def _reduce(self, t, C, seg, _unused=None):
        """Minimum, its time and the first time below the margin of every row."""
        nS = len(self._evaluated_strapons())
        out_min, out_time, out_first, out_final = {}, {}, {}, {}
        past = None
        if self.mask_after_passage:
            ip = self.channels.index(PASSAGE)
            past = C[:, :, ip * nS:(ip + 1) * nS] > 0.0
        for ci, name in enumerate(self.channels):
            mins, tms, firsts = [], [], []
            for r in range(ci * nS, (ci + 1) * nS):
                c = C[:, :, r]
                if past is not None and name in self.criteria:
                    c = np.where(past[:, :, r - ci * nS], MASKED, c)
                if name == EXCURSION:
                    # ζ jumps between "unlimited" and finite values and has
                    # kinks where its binding event changes: a parabola
                    # through a jump would dive far below both samples, so
                    # the least sample is the minimum (as dense as the clearances')
                    i = np.argmin(c, axis=1)
                    cmin, tmin, first = c.min(axis=1), t[np.arange(len(c)), i], np.full(len(c), np.nan)
                else:
                    cmin, tmin, first = refine_samples(t, c, seg, self.margin)
                mins.append(cmin)
                tms.append(tmin)
                firsts.append(first)
            out_min[name] = np.stack(mins, axis=1)
            out_time[name] = np.stack(tms, axis=1)
            out_first[name] = np.stack(firsts, axis=1)
            out_final[name] = C[:, -1, ci * nS:(ci + 1) * nS]
        return out_min, out_time, out_first, out_final

# --------------------------------------------------------------------------
# helpers


def _released_at(sched, t: float, released: set) -> tuple:
    """Strap-ons released at time ``t`` [s] and not before."""
    return tuple(j for j, tr in sched.release.items() if j not in released and abs(tr - t) <= _MERGE)

def samples_per_step(h: float) -> int:
    """Clearance samples per step of maximum length ``h`` [s]."""
    return max(MIN_SAMPLES, int(math.ceil(h / SAMPLE_SPACING - 1e-6)))

def _hermite(x0, f0, x1, f1, h, s: float):
    """Cubic Hermite interpolant of a step at ``s`` in [0, 1]."""
    h00 = 2 * s ** 3 - 3 * s ** 2 + 1
    h10 = s ** 3 - 2 * s ** 2 + s
    h01 = -2 * s ** 3 + 3 * s ** 2
    h11 = s ** 3 - s ** 2
    return h00 * x0 + h10 * h * f0 + h01 * x1 + h11 * h * f1

def refine_samples(t: np.ndarray, c: np.ndarray, seg: np.ndarray, margin: float):
    """Minimum over the window, its time and the first time below ``margin``.

    Parameters
    ----------
    t, c : ndarray (n, K)
        Sample times [s] and clearances [m] of n cases.
    seg : ndarray (K,) or (n, K)
        Segment of each sample (of every case, or per case); parabolas
        never join two segments.
    margin : float
        m.

    Returns
    -------
    cmin, tmin, first : ndarray (n,)
        ``first`` is NaN where the clearance never falls below the margin.
    """
    n, K = c.shape
    seg = np.broadcast_to(seg, c.shape)
    cmin = c.min(axis=1)
    i = np.argmin(c, axis=1)
    tmin = t[np.arange(n), i]
    first = np.full(n, np.nan)
    if K < 3:
        below = c < margin
        r = np.nonzero(below.any(axis=1))[0]
        first[r] = t[r, np.argmax(below[r], axis=1)]
        return cmin, tmin, first
    # sampled local minima inside a segment (ties: the first of a run)
    inner = (seg[:, :-2] == seg[:, 1:-1]) & (seg[:, 2:] == seg[:, 1:-1])
    cm = c[:, 1:-1]
    local = (cm < c[:, :-2]) & (cm <= c[:, 2:]) & inner
    r, k = np.nonzero(local)
    k = k + 1
    a, b, ok = _parabola(t, c, r, k)
    ok &= a > 0
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = np.where(ok, -b / (2 * a), 0.0)
        cv = np.where(ok, c[r, k] - b * b / (4 * a), c[r, k])
    # the least refined value of each case (refined minima or any sample)
    better = np.nonzero(cv < cmin[r])[0]
    order = better[np.argsort(cv[better])[::-1]]  # assign the least last
    cmin[r[order]] = cv[order]
    tmin[r[order]] = t[r[order], k[order]] + uv[order]

    # first time below the margin: a sample below it, or an earlier dip
    below = c < margin
    hit = below.any(axis=1)
    kb = np.where(hit, np.argmax(below, axis=1), K)
    dips = np.nonzero((cv < margin) & (c[r, k] >= margin) & (k < kb[r]))[0]
    if len(dips):  # the earliest dip of each case wins over its first sample below
        dd = dips[np.argsort(k[dips])[::-1]]
        kb[r[dd]] = -1 - dd  # marks: dip index dd
    rows = np.nonzero(kb != K)[0]
    for rr in rows[kb[rows] < 0]:
        d = -1 - kb[rr]
        aa, bb, cc = a[d], b[d], c[r[d], k[d]] - margin
        first[rr] = t[rr, k[d]] + (-bb - math.sqrt(max(bb * bb - 4 * aa * cc, 0.0))) / (2 * aa)
    rows = rows[kb[rows] >= 0]
    if len(rows):
        kk = kb[rows]
        km = np.maximum(kk - 1, 0)
        tk, ck = t[rows, kk], c[rows, kk]
        t0, c0 = t[rows, km], c[rows, km]
        start = (kk == 0) | (seg[rows, km] != seg[rows, kk]) | (t0 >= tk)
        with np.errstate(divide="ignore", invalid="ignore"):
            chord = tk + (t0 - tk) * (ck - margin) / (ck - c0)
        a2, b2, ok2 = _parabola(t, c, rows, np.minimum(kk, K - 2))
        with np.errstate(divide="ignore", invalid="ignore"):
            disc = np.sqrt(np.maximum(b2 * b2 - 4 * a2 * (ck - margin), 0.0))
            root = tk + (-b2 - disc) / (2 * a2)
        good = ok2 & (kk <= K - 2) & (np.abs(a2) > 0) & (root >= t0) & (root <= tk)
        first[rows] = np.where(start, tk, np.where(good, root, chord))
    return cmin, tmin, first

def _parabola(t, c, r, k):
    """Coefficients of p(u) = c_k + b u + a u^2 (u = t - t_k) through
    samples k-1, k, k+1 of rows r, and whether they are usable."""
    u0 = t[r, k - 1] - t[r, k]
    u2 = t[r, k + 1] - t[r, k]
    ok = (u0 < 0) & (u2 > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        e0 = c[r, k - 1] - c[r, k]
        e2 = c[r, k + 1] - c[r, k]
        a = (e2 / u2 - e0 / u0) / (u2 - u0)
        b = e2 / u2 - a * u2
    return np.where(ok, a, 0.0), np.where(ok, b, 0.0), ok

def _spread(n: int, k: int) -> np.ndarray:
    """``k`` indices spread evenly over ``range(n)``."""
    return np.unique(np.linspace(0, n - 1, min(n, k)).round().astype(int))

def _matrix(result: BatchResult) -> np.ndarray:
    return np.concatenate([result.min_clearance[c] for c in result.criteria]
                          + [result.final_clearance[c] for c in result.criteria], axis=1)

def _scatter(parts, n, ev) -> BatchResult:
    strapons = tuple(ev.model.separating)
    nS = len(strapons)
    out = [{c: np.full((n, nS), np.nan) for c in ev.channels} for _ in range(4)]
    for idx, values in parts:
        for dst, src in zip(out, values):
            for c in ev.channels:
                # a symmetric ring: strap-on 1's values are every strap-on's
                dst[c][idx] = src[c] if src[c].shape[1] == nS else np.repeat(src[c], nS, axis=1)
    mins, tms, firsts, finals = out
    moment = None
    if ev.core_moment:
        moment = -mins.pop(MOMENT)[:, 0] if MOMENT in mins else np.zeros(n)
        for d in (tms, firsts, finals):
            d.pop(MOMENT, None)
    passed = None
    if PASSAGE in ev.channels:
        passed = finals.pop(PASSAGE)
        for d in (mins, tms, firsts):
            d.pop(PASSAGE)
    error = least = None
    if ev.core_control:
        error = -mins.pop(CORE_ERROR)[:, 0]
        zeta = mins.pop(EXCURSION)
        least = excursion.to_numeric(zeta.min(axis=1))
        for d in (tms, firsts, finals):
            d.pop(CORE_ERROR)
            d.pop(EXCURSION)
    return BatchResult(list(ev.criteria), strapons, mins, tms, firsts, ev.margin, finals, moment, passed,
                       None, error, least)

def _roots(t, d, c, r, i) -> np.ndarray:
    """Zeros of the samples ``d[c, :, r]`` at times ``t[c]`` between
    samples ``i`` and ``i + 1``, for every (c, r, i) at once (``t`` (n, K),
    ``d`` (n, K, rows)): of the parabola through them and the sample before
    (else the one after) when it is at a distinct time and the parabola has
    a zero in the interval, else of the chord. Only the four samples
    around each crossing are read."""
    K = t.shape[1]

    def at(j):  # the samples j of every crossing
        jj = np.clip(j, 0, K - 1)
        return t[c, jj], d[c, jj, r]

    t0, d0 = at(i)
    t1, d1 = at(i + 1)
    chord = t0 + (t1 - t0) * d0 / (d0 - d1)
    out = chord.copy()
    pending = np.ones(len(i), dtype=bool)
    for third in (i - 1, i + 2):
        ok = pending & (third >= 0) & (third < K)
        tj, dj = at(third)
        before = third < i
        # the three points in time order, relative to t0
        xa = np.where(before, tj, t0) - t0
        xb = np.where(before, t0, t1) - t0
        xc = np.where(before, t1, tj) - t0
        da = np.where(before, dj, d0)
        db = np.where(before, d0, d1)
        dc = np.where(before, d1, dj)
        ok &= (xb > xa) & (xc > xb)
        with np.errstate(all="ignore"):
            s1 = (db - da) / (xb - xa)
            c2 = ((dc - da) / (xc - xa) - s1) / (xc - xb)
            c1 = s1 - c2 * (xa + xb)
            c0 = da - c1 * xa - c2 * xa**2
            disc = c1**2 - 4 * c2 * c0
            q = -0.5 * (c1 + np.copysign(np.sqrt(np.maximum(disc, 0.0)), c1))
            r1 = np.where(c2 != 0, q / c2, -c0 / c1)
            r2 = np.where(c2 != 0, c0 / q, np.nan)
        real = (c2 == 0) | (disc >= 0)
        best = np.full(len(i), np.nan)
        for root in (r1, r2):
            tr = root + t0
            inside = real & np.isfinite(tr) & (tr >= t0) & (tr <= t1)
            closer = inside & (np.isnan(best) | (np.abs(tr - chord) < np.abs(best - chord)))
            best = np.where(closer, tr, best)
        hit = ok & np.isfinite(best)
        out = np.where(hit, best, out)
        pending &= ~hit
    return out

def _store(out: BatchResult | None, result: BatchResult, rows: np.ndarray, done: np.ndarray,
           n: int) -> BatchResult:
    """Copy the finished cases (``done``) of ``result``, which holds cases
    ``rows`` of a batch of ``n``, into ``out`` (made on the first call)."""
    names = ("min_clearance", "min_time", "first_below", "final_clearance")
    if out is None:
        out = BatchResult(result.criteria, result.strapons,
                          *[{c: np.full((n,) + v.shape[1:], np.nan) for c, v in getattr(result, k).items()}
                            for k in names[:3]], result.margin,
                          {c: np.full((n,) + v.shape[1:], np.nan)
                           for c, v in result.final_clearance.items()},
                          None if result.core_moment_peak is None else np.full(n, np.nan),
                          None if result.passage_final is None else
                          np.full((n,) + result.passage_final.shape[1:], np.nan),
                          None,
                          None if result.core_error_peak is None else np.full(n, np.nan),
                          None if result.excursion_min is None else np.full(n, np.nan))
    if result.core_moment_peak is not None:
        out.core_moment_peak[rows[done]] = result.core_moment_peak[done]
    for name in ("core_error_peak", "excursion_min"):
        if getattr(result, name) is not None:
            getattr(out, name)[rows[done]] = getattr(result, name)[done]
    if result.passage_final is not None:
        out.passage_final[rows[done]] = result.passage_final[done]
    for k in names:
        for c, v in getattr(result, k).items():
            getattr(out, k)[c][rows[done]] = v[done]
    return out

def _debounced(found: list) -> list:
    """Contact changes ``(time, j, k, on)`` sorted by time, with the sign
    noise of δ at a located event removed: the changes of one spring less
    than :data:`EVENT_TIME_TOL` apart are one change (to the state after
    the last of them), or none when they return to the state before. A
    ring whose springs all let go at one instant puts every later pass's
    segment boundaries on those instants, where δ is zero to rounding; a
    spurious "on" there would keep a spring pulling for the rest of the
    window (six and nine strap-on rings collided by 1.7 m in the batch
    while the simulator found them 0.1 m clear)."""
    by_spring: dict = {}
    for e in sorted(found):
        by_spring.setdefault(e[1:3], []).append(e)
    out = []
    for (j, k), changes in by_spring.items():
        state = not changes[0][3]  # the state before the first change
        i = 0
        while i < len(changes):
            cluster = [changes[i]]
            while i + len(cluster) < len(changes) and \
                    changes[i + len(cluster)][0] - cluster[-1][0] <= EVENT_TIME_TOL:
                cluster.append(changes[i + len(cluster)])
            after = cluster[-1][3]
            if after != state:
                out.append((cluster[0][0], j, k, after))
                state = after
            i += len(cluster)
    return sorted(out)


def _events_converged(a, b) -> bool:
    """Whether two passes found the same contact changes, each to within
    :data:`EVENT_TIME_TOL` (changes at one instant compared spring by
    spring: their order in time is rounding)."""
    a = [sorted(e, key=lambda x: (x[1], x[2], x[0])) for e in a]
    b = [sorted(e, key=lambda x: (x[1], x[2], x[0])) for e in b]
    for ea, eb in zip(a, b):
        if len(ea) != len(eb):
            return False
        for x, y in zip(ea, eb):
            if x[1:] != y[1:] or abs(x[0] - y[0]) > EVENT_TIME_TOL:
                return False
    return True

class _Bound:
    """A compiled function called through buffers bound to numpy arrays:
    arguments and results are passed as arrays (contiguous float64 of the
    exact sizes), nothing is copied."""

    def __init__(self, f: ca.Function):
        self.function = f
        self._buf, self._eval = f.buffer()
        self._keep = None

    def nnz_out(self, i: int) -> int:
        return self.function.nnz_out(i)

    def __call__(self, args, results) -> None:
        for i, a in enumerate(args):
            self._buf.set_arg(i, memoryview(a))
        for i, r in enumerate(results):
            self._buf.set_res(i, memoryview(r.reshape(-1)))
        self._keep = (args, results)
        self._eval()
