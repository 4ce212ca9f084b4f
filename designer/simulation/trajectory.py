"""Forward simulation of the hybrid separation model with located events.

The window is cut at every *time event* (releases, thruster ignition and
cut-off, the end of a finite black box, attitude-table nodes); each piece
is integrated by adaptive DOP853 steps of the compiled model
(:func:`designer.simulation.dop853.dop853_step`, one step per structure with
the mode flags as an input).
*State events* (a spring leaving or regaining contact: δ crossing 0) are
located by Brent's method on the step's dense output, and the integration
restarts there in the new mode: no switch is ever smeared over a step.
Output samples come from the dense output, not from step boundaries.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from designer import criteria as clearance
from designer.criteria import excursion
from designer.errors import ProblemError, SolverError
from designer.model.dynamics import SeparationModel
from designer.model.metrics import moment_magnitude
from designer.native.compile import FastCall, native_function, serialized_functions
from designer.native.driver import SegmentDriver, _library, dense_states
from designer.problem.paths import numeric_leaves, problem_data
from designer.simulation.dop853 import (
    MAX_FACTOR,
    MIN_FACTOR,
    SAFETY,
    dense_output,
    dense_weights,
    dop853_step,
)

RTOL = 1e-10  # relative and absolute (SI units) local error tolerance
EVENT_TIME_TOL = 1e-12  # s, event location accuracy
FEW_TIMES = 32
"""Up to this many times, :meth:`Trajectory.evaluate` calls the function
time by time through its buffers (cheaper than building a mapped call)."""
_MERGE = 1e-12  # s, grid times closer than this are one


@dataclass
class CompiledModel:
    """A model with its numeric functions, shared by every problem of the
    same structure (see :func:`compiled_model`)."""

    model: SeparationModel
    functions: dict
    key: tuple = ()
    mode_input: bool = True
    """One DOP853 step for every mode, the flags an input (one compiled
    library per structure instead of one per mode); False: one step
    specialised to each mode (its zeros folded away)."""
    _steps: dict = field(default_factory=dict)
    _maps: dict = field(default_factory=dict)

    def step(self, mode: np.ndarray) -> FastCall:
        """The DOP853 step for ``mode``, compiled (once per structure, or
        once per mode without :attr:`mode_input`); called with
        ``(x, t, h, p, tol[, mode])``."""
        return self._step(mode)[0]

    def driver(self, mode: np.ndarray):
        """The C loop over that step (:class:`designer.native.driver.SegmentDriver`),
        or None without a compiler."""
        return self._step(mode)[1]

    def _step(self, mode: np.ndarray) -> tuple:
        key = "any mode" if self.mode_input else mode.astype(np.int8).tobytes()
        if key not in self._steps:
            springs = bool(self.model.springs)
            fixed = None if self.mode_input else mode.copy()
            what = f"the DOP853 step of {self.model.n} strap-ons" + \
                ("" if self.mode_input else " in one mode")
            # keyed on the structure (and the mode): a cache hit builds no graph
            step, lib = native_function(
                "dop853", (self.key, "dop853", None if fixed is None else tuple(fixed.tolist()),
                           springs),
                lambda: dop853_step(self.functions["rhs"], fixed,
                                    observe=self.functions["deflection"] if springs else None),
                what=what)
            driver = None
            if lib is not None and _library() is not None:
                ng = self.functions["deflection"].size1_out(0) if springs else 0
                driver = SegmentDriver(step, lib, self.model.nx, ng)
            self._steps[key] = (FastCall(step), driver)
        return self._steps[key]

    def fast(self, name: str) -> FastCall:
        """Buffered caller of model function ``name`` (cached)."""
        key = ("fast", name)
        if key not in self._maps:
            self._maps[key] = FastCall(self.functions[name])
        return self._maps[key]

    def fast_mapped(self, name: str, n: int) -> FastCall:
        """Buffered caller of function ``name`` mapped over ``n`` columns (cached)."""
        key = ("fast-map", name, n)
        if key not in self._maps:
            self._maps[key] = FastCall(self.mapped(name, n))
        return self._maps[key]

    def mapped(self, name: str, n: int) -> ca.Function:
        """Function ``name`` mapped over ``n`` columns (cached)."""
        key = (name, n)
        if key not in self._maps:
            self._maps[key] = self.functions[name].map(n) if n > 1 else self.functions[name]
        return self._maps[key]

def _structure_key(problem, model_paths) -> tuple:
    m = problem.mechanism
    laws = tuple(s.law for s in m.springs) if m.type == "springs" else ()
    return (tuple(model_paths), problem.separating, m.type, laws,
            tuple(problem.clearance.criteria))

_NOT_PHYSICS = ("problem", "design", "scenarios", "envelope", "dispersions")


def structure_key(problem) -> tuple:
    """What determines the compiled functions of ``problem``, for the disk
    cache: the structure (strap-on count and which separate, by the
    parameter paths; mechanism kind and its entries' laws; criteria) and
    every other non-numeric entry of the physics sections (strings,
    booleans), so that no option the model reads can be left out."""
    data = problem_data(problem)
    options = []

    def walk(node, path):
        if isinstance(node, dict):
            for k, v in node.items():
                walk(v, f"{path}.{k}" if path else k)
        elif isinstance(node, (list, tuple)):
            for i, v in enumerate(node):
                walk(v, f"{path}.{i}")
        elif isinstance(node, bool) or not isinstance(node, (int, float)):
            options.append((path, repr(node)))

    walk({k: v for k, v in data.items() if k not in _NOT_PHYSICS}, "")
    return (_structure_key(problem, numeric_leaves(data)), tuple(options))

_CACHE: dict[tuple, CompiledModel] = {}


def has_tables(problem) -> bool:
    """Whether ``problem`` has aerodynamic tables (coefficients over the
    incidence, or proximity increments): the only part of the model whose
    smooth form (:class:`SeparationModel`'s ``smooth_tables``) differs."""
    aero = problem.aerodynamics
    if aero is None:
        return False
    return aero.proximity is not None or any(b.table is not None for _, b in aero.bodies())


def compiled_model(problem, smooth_tables: bool = False) -> CompiledModel:
    """The compiled model for ``problem``'s structure: built once per
    process, and its functions (the model's, the criteria's, the
    excursion's) serialized in the disk cache under
    :func:`structure_key`, so that a new process loads them instead of
    building the graphs (:func:`designer.native.compile.serialized_functions`).
    ``smooth_tables``: the design NLP's model, its aerodynamic tables C1
    (the same model when the problem has none)."""

    smooth = bool(smooth_tables) and has_tables(problem)
    key = structure_key(problem) + ((("smooth_tables", True),) if smooth else ())
    if key not in _CACHE:
        built = []

        def build() -> dict:
            model = SeparationModel(problem, smooth_tables=smooth)
            built.append(model)
            functions = dict(model.functions)
            for name in problem.clearance.criteria:
                if clearance.is_symbolic(name):
                    functions[f"clearance_{name}"] = clearance.criterion(name).build(model)
            functions[excursion.NAME] = excursion.build(model)
            return functions

        # serialized in the disk cache: a new process loads the graphs
        functions, _ = serialized_functions("model", key, build,
                                            what=f"the model of {problem.strapons.count} strap-ons")
        model = built[0] if built else _LoadedModel(problem, functions, smooth)
        _CACHE[key] = CompiledModel(model, dict(functions), key)
    cm = _CACHE[key]
    if cm.model.problem is not problem:
        # Same structure, other numbers: the functions take p as input.
        cm = CompiledModel(_rebind(cm.model, problem), cm.functions, cm.key, cm.mode_input,
                           cm._steps, cm._maps)
    return cm

class _LoadedModel(SeparationModel):
    """The model with its functions loaded from the cache instead of built
    (its symbols and numeric layout are set up as always)."""

    def __init__(self, problem, functions: dict, smooth_tables: bool = False):
        self._loaded = functions
        super().__init__(problem, smooth_tables=smooth_tables)

    def _build(self) -> dict:
        own = ("rhs", "effective", "deflection", "spring_force", "outputs", "disturbance", "poses",
               "control", "aerodynamics", "proximity")
        return {k: f for k, f in self._loaded.items() if k in own or k.startswith("release_")}


def _rebind(model: SeparationModel, problem) -> SeparationModel:

    clone = object.__new__(SeparationModel)
    clone.__dict__.update(model.__dict__)
    clone.problem = problem
    clone.p_nominal = np.array(list(numeric_leaves(problem_data(problem)).values()), dtype=float)
    return clone

# --------------------------------------------------------------------------
# Schedule


@dataclass(frozen=True)
class Schedule:
    """Known switching times of one simulation, from the parameter values."""

    end: float
    samples: np.ndarray
    release: dict  # strap-on number -> release time [s]
    burns: list  # (j, k, start, stop) [s]
    black_box: dict  # j -> (start, stop) [s] of a finite black box
    table_times: list  # core attitude table times [s]
    impulsive: bool
    curve_times: list = field(default_factory=list)  # per curve use, its nodes' times [s]

    def breakpoints(self) -> list[float]:
        pts = list(self.release.values())
        for _, _, a, b in self.burns:
            pts += [a, b]
        for a, b in self.black_box.values():
            pts += [a, b]
        pts += self.table_times
        for times in self.curve_times:
            pts += times
        return [t for t in pts if 0 <= t <= self.end]

def event_time(model: SeparationModel, p, event):
    """Time [s] of a time event ``(kind, j, k)`` as an expression of the
    parameter vector ``p`` (numbers or CasADi symbols: one formula serves
    the simulator's schedule and the optimiser's phase boundaries).

    Kinds: ``release`` (of strap-on j: the ring's release time plus its
    own delay), ``ignition`` and ``cutoff`` (of thruster k on strap-on j,
    its ignition delay included), ``black_box_end`` (strap-on j), ``table``
    (node k of the core's attitude table), ``curve`` (node k of the model's
    curve use j, :attr:`SeparationModel.curves`: its start plus the node's time).
    """
    first, *rest = _event_terms(model, event)
    out = p[first]
    for i in rest:
        out = out + p[i]
    return out

def _event_terms(model: SeparationModel, event) -> tuple:
    """Every event time is a sum of parameters: their indices, in the order
    they are added (cached on the model; the simulator asks for them on
    every run)."""
    cache = model.__dict__.setdefault("_event_terms", {})
    if event not in cache:
        kind, j, k = event
        index = model.index
        release = ()
        if j is not None and kind != "curve":
            release = (index["strapons.release_time"], index[f"strapons.release_delay.{j - 1}"])
        if kind == "release":
            terms = release
        elif kind in ("ignition", "cutoff"):
            terms = release + (index[f"mechanism.thrusters.{k}.burn.{0 if kind == 'ignition' else 1}"],
                               index[f"mechanism.thrusters.{k}.ignition_delay"])
        elif kind == "curve":
            use = model.curves[j]
            start = _event_terms(model, use.start) if use.start is not None else ()
            terms = start + (index[f"{use.prefix}.time.{k}"],)
        elif kind == "black_box_end":
            terms = release + (index["mechanism.duration"],)
        elif kind == "table":
            terms = (index[f"core.attitude_table.time.{k}"],)
        else:
            raise ValueError(f"unknown time event {kind!r}")
        cache[event] = terms
    return cache[event]

def schedule(model: SeparationModel, p: np.ndarray) -> Schedule:
    """The time events of a run with parameter vector ``p``."""
    values = p.tolist()  # Python floats: the same sums, without numpy's scalar overhead
    v = lambda path: values[model.index[path]]  # noqa: E731
    at = lambda *event: float(event_time(model, values, event))  # noqa: E731
    release = {j: at("release", j, None) for j in model.separating}
    duration = v("problem.duration")
    end = max(release.values()) + duration if release else duration
    step = v("problem.output_step")
    n = int(math.floor(end / step + 1e-9))
    samples = np.arange(n + 1) * step
    if end - samples[-1] > 1e-9:
        samples = np.append(samples, end)
    burns = []
    for j in model.separating:
        for k in range(len(model.thrusters)):
            burns.append((j, k, at("ignition", j, k), at("cutoff", j, k)))
    black_box = {}
    impulsive = True
    if model.mechanism == "black_box":
        impulsive = v("mechanism.duration") == 0
        if not impulsive:
            black_box = {j: (release[j], at("black_box_end", j, None)) for j in model.separating}
    table = [at("table", None, k) for k in range(model.n_table)]
    curves = [[at("curve", c, i) for i in range(use.nodes)] for c, use in enumerate(model.curves)]
    return Schedule(end, samples, release, burns, black_box, table, impulsive, curves)

def time_modes(model: SeparationModel, sched: Schedule, t_mid: float, mode: np.ndarray) -> np.ndarray:
    """``mode`` with the time-driven flags set for an interval containing ``t_mid``."""
    L = model.modes
    mode = mode.copy()
    for j in range(1, model.n + 1):
        mode[L.released(j)] = 1.0 if j in sched.release and t_mid > sched.release[j] else 0.0
    for j, k, a, b in sched.burns:
        mode[L.thruster(j, k)] = 1.0 if a <= t_mid < b else 0.0
    for j, (a, b) in sched.black_box.items():
        mode[L.black_box(j)] = 1.0 if a <= t_mid < b else 0.0
    if model.n_table:
        seg = bisect.bisect_right(sched.table_times, t_mid) - 1
        for k in range(model.n_table):
            mode[L.table_segment(k)] = 1.0 if k == min(seg, model.n_table - 1) else 0.0
    for c, times in enumerate(sched.curve_times):
        # before its start no segment is on (its thrust acts only once it has started)
        seg = bisect.bisect_right(times, t_mid) - 1
        for i in range(len(times)):
            mode[L.curve_segment(c, i)] = 1.0 if i == min(seg, len(times) - 1) else 0.0
    return mode

# --------------------------------------------------------------------------
# Trajectory


@dataclass
class Trajectory:
    """The numeric solution: every accepted DOP853 step with its dense
    output and mode, and the means to evaluate any model function at any
    time of the window.

    Attributes
    ----------
    t0, t1 : ndarray (S,)
        Start and end of each step [s] (a step cut by an event ends there).
    h : ndarray (S,)
        Length the step was computed with [s] (its dense output's scale).
    y0 : ndarray (S, nx)
        State at each step's start (after any jump at that time).
    F : ndarray (S, 7, nx)
        Dense-output coefficients.
    mode : ndarray (S, nm)
        Mode during each step.
    samples : ndarray (K,)
        Output sample times [s].
    events : list of dict
        Located state events ({"time", "strapon", "spring", "kind"}).
    breakpoints : ndarray
        Times of the time events [s].
    """

    compiled: CompiledModel
    p: np.ndarray
    t0: np.ndarray
    t1: np.ndarray
    h: np.ndarray
    y0: np.ndarray
    F: np.ndarray
    mode: np.ndarray
    samples: np.ndarray
    events: list
    breakpoints: np.ndarray

    @property
    def model(self) -> SeparationModel:
        return self.compiled.model

    @property
    def end(self) -> float:
        return float(self.t1[-1])

    def _step_index(self, t: np.ndarray) -> np.ndarray:
        i = np.searchsorted(self.t0, t, side="right") - 1
        return np.clip(i, 0, len(self.t0) - 1)

    def states(self, t, columns=None) -> tuple[np.ndarray, np.ndarray]:
        """States (m, nx) and modes (m, nm) at sorted times ``t`` [s]; at a
        switch time the values after it (right-continuous). ``columns``
        restricts the state to some of its entries."""
        x, idx = self.dense(t, columns)
        return x, self.mode[idx]

    def dense(self, t, columns=None) -> tuple[np.ndarray, np.ndarray]:
        """States (m, nx) at sorted times ``t`` [s] and the index of the
        step each time falls in (see :meth:`states`)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        if len(t) == 1:
            return self._dense_one(float(t[0]), columns)
        if len(t) > 1:
            cols = self._all_columns if columns is None else columns
            fast = dense_states(self, t, cols)
            if fast is not None:
                return fast
        idx = self._step_index(t)
        s = (t - self.t0[idx]) / self.h[idx]
        W = dense_weights(s)
        cols = slice(None) if columns is None else columns
        F = self.F[:, :, cols]
        y0 = self.y0[:, cols]
        x = np.empty((len(t), F.shape[2]))
        # samples come sorted, so each step's samples are one block
        cuts = (np.flatnonzero(np.diff(idx)) + 1).tolist()
        for a, b in zip([0, *cuts], [*cuts, len(t)]):
            i = idx[a]
            np.matmul(W[a:b], F[i], out=x[a:b])
            x[a:b] += y0[i]
        return x, idx

    def _dense_one(self, t: float, columns=None) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`dense` at one time, without the array bookkeeping (the
        refinement searches call it thousands of times): the same
        operations on the same numbers, so the same state."""
        starts = self.__dict__.get("_t0_list")
        if starts is None:
            starts = self.__dict__["_t0_list"] = self.t0.tolist()
        i = min(max(bisect.bisect_right(starts, t) - 1, 0), len(starts) - 1)
        s = (t - starts[i]) / float(self.h[i])
        u = 1 - s
        w1 = s * u
        w2 = w1 * s
        w3 = w2 * u
        w4 = w3 * s
        w5 = w4 * u
        W = np.array([[s, w1, w2, w3, w4, w5, w5 * s]])
        if columns is None:
            x = np.matmul(W, self.F[i])
            x += self.y0[i]
        else:
            x = np.matmul(W, self.F[i][:, columns])
            x += self.y0[i, columns]
        return x, np.array([i])

    @property
    def _all_columns(self) -> np.ndarray:
        return np.arange(self.y0.shape[1])

    def evaluate(self, name: str, t) -> list[np.ndarray]:
        """Model function ``name`` (inputs x, t, p, mode) at times ``t``;
        one array per output, stacked along a new first axis."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        x, mode = self.states(t)
        f = self.compiled.functions[name]
        K = len(t)
        if K <= FEW_TIMES:  # buffered calls, no DM round trip (refinement searches)
            fast = self.compiled.fast(name)
            shaped = [np.empty((K, *f.size_out(k))) if f.size2_out(k) > 1
                      else np.empty((K, f.size1_out(k))) for k in range(f.n_out())]
            for i in range(K):
                for k, o in enumerate(fast(x[i], t[i], self.p, mode[i])):
                    shaped[k][i] = o.reshape(f.size_out(k), order="F") if f.size2_out(k) > 1 else o
            return shaped
        # the mapped function through its buffers: the row-major (K, n)
        # arrays are the map's column-major (n, K) inputs as they stand
        outs = self.compiled.fast_mapped(name, K)(x.ravel(), t, np.tile(self.p, K), mode.ravel())
        shaped = []
        for k, o in enumerate(outs):
            r, c = f.size_out(k)
            # the map lays the K results side by side, column-major (r, K*c)
            shaped.append(o.reshape(K, c, r).transpose(0, 2, 1).copy() if c > 1
                          else o.reshape(K, r).copy())
        return shaped

    def core_moment(self, t) -> np.ndarray:
        """Magnitude [N m] of the mechanism's moment on the core (the
        ``disturbance`` output's moment rows, Eq. 14b) at times ``t``, (K,)."""
        return moment_magnitude(self.evaluate("disturbance", t)[0])

    def nodes(self) -> np.ndarray:
        """Samples, time events and state events, sorted [s]: the times at
        which histories are tabulated."""
        ev = [e["time"] for e in self.events]
        t = np.concatenate([self.samples, self.breakpoints, ev])
        # the last sample is the schedule's end, which the step grid holds
        # rounded to 1e-12 s: keep it (clipped), do not drop it
        t = np.minimum(t[(t >= 0) & (t <= self.end + 1e-9)], self.end)
        return np.unique(t)

STEP_MEMORY = 2 ** 29
"""bytes, the most the accepted steps' dense output may take (a run that
would need more is refused, exit 2)."""


def integrate(compiled: CompiledModel, p: np.ndarray, rtol: float = RTOL,
              use_driver: bool = True) -> Trajectory:
    """Integrate one run of the hybrid model.

    Parameters
    ----------
    compiled : CompiledModel
    p : ndarray
        Parameter vector (see :class:`designer.model.dynamics.SeparationModel`).
    rtol : float
        Relative and absolute local error tolerance of DOP853 (SI units).
    use_driver : bool
        Run the step loop in C (:mod:`designer.native.driver`) when it is
        compiled; False runs the same loop in Python (identical results).

    Raises
    ------
    SolverError
        The step size collapsed (a stiff or singular configuration).
    ProblemError
        The window needs more steps than :data:`STEP_MEMORY` holds (path
        ``problem.duration``).
    """
    model = compiled.model
    sched = schedule(model, p)
    deflection = compiled.fast("deflection")
    L = model.modes
    breakpoints = sched.breakpoints()
    # rounded to 1e-12 s as numpy's round does it (scale, round half to even, unscale)
    grid = sorted({round(v * 1e12) / 1e12 for v in (0.0, *breakpoints, sched.end)})
    grid = [t for t in grid if t <= sched.end + _MERGE]
    nx = model.nx

    x = model.initial_state()
    mode = np.zeros(L.size)
    steps = _Steps()
    events: list[dict] = []
    released: set[int] = set()
    h_try = min(0.05, sched.end)

    # the steps' dense output (state and 7 stages) is kept: bound its memory
    # (issue 16: a strap-on spun up by a large torque needs ever more steps)
    budget = int(STEP_MEMORY / (8 * 8 * nx))
    for g, t in enumerate(grid[:-1]):
        for j, tr in sched.release.items():
            if j not in released and abs(tr - t) <= _MERGE:
                x = compiled.fast(f"release_{j}")(x, t, p, mode, float(sched.impulsive))[0].copy()
                released.add(j)
                mode[L.released(j)] = 1.0
                delta = deflection(x, t, p, mode)[0] if model.springs else ()
                for k in range(len(model.springs)):
                    i = (j - 1) * len(model.springs) + k
                    mode[L.contact(j, k)] = 1.0 if delta[i] > 0 else 0.0
        t_next = grid[g + 1]
        mode = time_modes(model, sched, 0.5 * (t + t_next), mode)
        while t < t_next - _MERGE:
            if steps.count > budget:
                raise ProblemError("problem.duration", (
                    f"the integration needs more than {budget:,} steps by t = {t:.4g} s of the "
                    f"{sched.end:.4g} s window (their dense output would pass "
                    f"{STEP_MEMORY / 2 ** 20:.0f} MiB): a body spins or vibrates too fast "
                    "(a light body under large forces or torques); shorten the window or "
                    "check the masses, inertias and forces (docs/problem-files.md, Limits)"),
                    model.problem.source)
            driver = compiled.driver(mode) if use_driver else None
            if driver is not None:
                # the C loop runs the steps up to the segment's end or to the
                # first step that ends across a spring's contact boundary
                status, t, h_try, block = driver.run(x, t, t_next, h_try, p, rtol, _MERGE, SAFETY,
                                                     MIN_FACTOR, MAX_FACTOR, _watch(model, mode), mode)
                steps.add_block(block, mode)
                if status in (0, 2):
                    continue
                if status < 0:
                    raise SolverError(f"integration step collapsed at t = {t:.6g} s")
                h, factor, to_end = driver.pending
                x_new = driver.x_new.copy()
                F = driver.F_pending.reshape(nx, 7).T.copy()
                to_end = bool(to_end)
            else:
                step = compiled.step(mode)
                extra = (mode,) if compiled.mode_input else ()
                h = min(h_try, t_next - t)
                while True:
                    x_out, en_out, F_out = step(x, t, h, p, rtol, *extra)[:3]
                    en = float(en_out[0])
                    if en < 1:
                        factor = MAX_FACTOR if en == 0 else min(MAX_FACTOR, SAFETY * en ** (-1 / 8))
                        x_new, F = x_out.copy(), F_out.reshape(nx, 7).T.copy()
                        break
                    h *= max(MIN_FACTOR, SAFETY * en ** (-1 / 8))
                    if h < 1e-12:
                        raise SolverError(f"integration step collapsed at t = {t:.6g} s")
                to_end = h == t_next - t  # after any rejection: only an accepted step counts
            event = _first_spring_event(model, deflection, x, t, h, F, x_new, p, mode)
            if event is None:
                steps.add(t, t + h, h, x, F, mode)
                x, t = x_new, (t_next if to_end else t + h)
                if not to_end:  # a step cut short by the grid says nothing of h
                    h_try = h * factor
                continue
            t_ev, x_ev, toggles = event
            steps.add(t, t_ev, h, x, F, mode)
            for j, k in toggles:
                idx = L.contact(j, k)
                mode[idx] = 1.0 - mode[idx]
                events.append({"time": float(t_ev), "strapon": j, "spring": k,
                               "kind": "contact" if mode[idx] else "separation"})
            x, t = np.array(x_ev, dtype=float), t_ev
    t0, t1, hh, y0, FF, modes = steps.arrays()
    return Trajectory(compiled, p, t0, t1, hh, y0, FF, modes, sched.samples, events,
                      np.array(sorted(breakpoints)))

class _Steps:
    """Accepted steps, gathered one by one (Python loop) or in blocks (C loop)."""

    def __init__(self):
        self.parts: list[tuple] = []
        self.count = 0

    def add(self, t0, t1, h, y0, F, mode) -> None:
        self.count += 1
        self.parts.append((np.array([t0]), np.array([t1]), np.array([h]), np.array(y0)[None],
                           np.asarray(F)[None], mode[None].copy()))

    def add_block(self, block, mode) -> None:
        self.count += len(block[0])
        if len(block[0]):
            self.parts.append((*block, np.repeat(mode[None], len(block[0]), axis=0)))

    def arrays(self) -> tuple:
        if len(self.parts) == 1:
            return self.parts[0]
        return tuple(np.concatenate(a) for a in zip(*self.parts))

def _watch(model, mode) -> np.ndarray:
    """Per deflection entry (strap-on j, spring k): +1 while in contact (the
    deflection must stay > 0), -1 while not (must stay <= 0), 0 for a
    strap-on not released."""
    L = model.modes
    ns = len(model.springs)
    sign = np.zeros(model.n * ns)
    if not ns:
        return sign
    for j in model.separating:
        if mode[L.released(j)]:
            for k in range(ns):
                sign[(j - 1) * ns + k] = 1.0 if mode[L.contact(j, k)] > 0 else -1.0
    return sign

def _first_spring_event(model, deflection, x0, t0, h, F, x1, p, mode):
    """The earliest spring contact change within the step, located on its
    dense output to ``EVENT_TIME_TOL``, with every other change within
    ``1e3 * EVENT_TIME_TOL`` of it (toggled together); None if there is none.

    Only the earliest change is located: the one whose deflection's linear
    interpolation crosses first is found by Brent's method, and one
    evaluation of every deflection there says whether another changed
    earlier (then that one is located, before it) — a change later in the
    step is found again from the event, so locating it here was wasted
    (half of the six-strap-on simulation's event searches were).
    """
    if not model.springs:
        return None
    L = model.modes
    d1 = deflection(x1, t0 + h, p, mode)[0].copy()
    ns = len(model.springs)
    watched, keys = [], []
    for j in model.separating:
        if not mode[L.released(j)]:
            continue
        for k in range(ns):
            i = (j - 1) * ns + k
            on = mode[L.contact(j, k)] > 0
            if (on and d1[i] <= 0) or (not on and d1[i] > 0):
                watched.append(i)
                keys.append((j, k))
    if not watched:
        return None

    def at(tau):
        return deflection(dense_output(x0, F, tau / h), t0 + tau, p, mode)[0]

    d0 = at(0.0)
    old = {i: d0[i] > 0 for i in watched}  # the side each deflection starts the step on
    changing = [n for n, i in enumerate(watched) if old[i] != (d1[i] > 0)]  # not already across
    if not changing:
        return None

    def crossed(d, n):
        return (d[watched[n]] > 0) != old[watched[n]]

    cand, hi = changing, h
    while True:
        # the first to cross by the straight line between the step's ends
        n = min(cand, key=lambda m: d0[watched[m]] / (d0[watched[m]] - d1[watched[m]]))
        i = watched[n]
        tau = brentq(lambda s: float(at(s)[i]), 0.0, hi, xtol=EVENT_TIME_TOL,
                     rtol=4 * np.finfo(float).eps)
        if len(cand) == 1:
            break
        d_tau = at(tau)
        earlier = [m for m in cand if m != n and crossed(d_tau, m)]
        if not earlier:
            break
        cand, hi = earlier, tau  # one of them changed first: locate it, before tau
    toggles = [keys[n]]
    others = [m for m in changing if m != n]
    if others:
        d_tie = at(min(tau + 1e3 * EVENT_TIME_TOL, h))
        toggles += [keys[m] for m in others if crossed(d_tie, m)]
    return t0 + tau, dense_output(x0, F, tau / h), sorted(toggles)
