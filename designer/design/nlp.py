"""The design NLP: every scenario's separation transcribed by collocation
(phase by phase, see :mod:`designer.design.phases`) around shared design
variables, with the objective and constraints of the ``[design]`` section.

Variables are scaled (design variables by their ``scale``, states by their
magnitude in the starting simulation, phase durations by the window's
length); clearance constraints are in metres, the core moment in units of
its starting peak.
"""

from __future__ import annotations

import ctypes
import functools
import os
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from designer.criteria import build_look_ahead, build_smooth, excursion, history
from designer.criteria import zone as zone_criterion
from designer.design import jacobian
from designer.design.collocation import PhaseGrid, Scheme, transcribe_phase
from designer.design.phases import phases_of
from designer.design.pointwise import PointFunctions
from designer.model.metrics import strapon_impulse, strapon_spring_energy
from designer.model.symmetry import orbits, phase_reduction
from designer.simulation.trajectory import compiled_model, event_time, integrate

MUMPS_PIVTOL = 0.1
"""MUMPS's relative pivot threshold (IPOPT's default 1e-6). The collocation
KKT systems mix rows of very different size (defects of states that hardly
move, such as a strap-on's roll rate, beside spring and moment rows), and
with the default threshold MUMPS accepts pivots so small that it counts one
to three eigenvalues of the wrong sign: IPOPT then believes the KKT matrix
has the wrong inertia and raises its regularisation step by step to 1e20
(14 factorisations per iteration), which stalled the six-strap-on design
and made the spring design's convergence depend on rounding. With 0.1 the
inertia is right and one or two factorisations per iteration suffice
(docs/design.md, "How it is solved")."""

@functools.cache
def single_threaded_blas() -> None:
    """Run the BLAS inside CasADi's IPOPT (its own OpenBLAS, loaded with the
    plugin) on one thread, unless ``OPENBLAS_NUM_THREADS`` says otherwise.

    MUMPS factorises the collocation KKT systems in many small fronts, on
    which two BLAS threads on two cores spend more in handing work over
    than they save: the six-strap-on design's first NLP took 24.2 s with
    them and 19.8 s with one (the same 29 iterations). It also leaves the
    other core to the Python side and to parallel solves. Once per process
    (loading the plugin again makes CasADi warn).
    """
    if "OPENBLAS_NUM_THREADS" in os.environ:
        return
    ca.load_nlpsol("ipopt")
    for name in ("libcasadi-tp-openblas.so.0", "libcasadi-tp-openblas.dylib", "libcasadi-tp-openblas.so"):
        path = Path(ca.__file__).parent / name
        if path.exists():
            try:
                ctypes.CDLL(str(path)).openblas_set_num_threads(1)
            except (OSError, AttributeError):  # another BLAS build: leave it as it is
                pass
            return


NLP_TOL = 1e-7
"""IPOPT's convergence tolerance (its scaled NLP error)."""
POINT_FUNCTIONS_KEPT = 8
"""Model structures whose point functions a process keeps (least recently used dropped)."""
_POINT_FUNCTIONS: OrderedDict = OrderedDict()


def shared_point_functions(cm, design_rows: list[int], criteria) -> tuple:
    """The point functions of a model structure, with its smooth clearance
    function and labels, built once per process.

    Every NLP of a solve (the first, a re-phased one, a refined mesh) and
    every solve of a multistart uses the same model functions with the same
    design rows, so their point Jacobians (and the maps of a given size)
    are built once: 0.35 s of each 1 s NLP build for six strap-ons.
    """
    key = (cm.key, tuple(design_rows), tuple(criteria))
    if key in _POINT_FUNCTIONS:
        _POINT_FUNCTIONS.move_to_end(key)
    else:
        smooth_fn, labels = build_smooth(cm.model, criteria)
        _POINT_FUNCTIONS[key] = (PointFunctions(cm.functions, design_rows, len(cm.model.paths)),
                                 smooth_fn, labels)
        while len(_POINT_FUNCTIONS) > POINT_FUNCTIONS_KEPT:
            _POINT_FUNCTIONS.popitem(last=False)
    return _POINT_FUNCTIONS[key]


_LOOK_AHEAD: OrderedDict = OrderedDict()


WINDOW_END_SCREEN = 1.0
"""m: the NLP carries a scenario's window-end condition only when its
starting design keeps its margin in the window and its look-ahead comes
within this of the margin. Far from it (8.4 m above on Example 1's thrust
design) the condition changes no optimum but its rate term, the
derivative of the whole right-hand side, slowed the quasi-Newton solve
from 40 iterations to more than 60; from a start that strikes the core
(Example 1's bottom thruster at 19 kN, a multistart's start) it kept
IPOPT's restoration from the feasible design it finds without it. The
simulator's evaluations (the certificate, the local search) always carry
it."""


def window_end_value(cm, criteria, traj) -> float:
    """The least look-ahead clearance of a simulated trajectory at its
    window's end [m] (:func:`window_end_function`, one window ahead)."""
    fn, _ = window_end_function(cm, criteria)
    x, mode = traj.states([traj.end])
    tau = traj.p[cm.model.index["problem.duration"]]
    return float(np.asarray(fn(x[0], traj.end, traj.p, mode[0], tau)).min())


def window_end_function(cm, criteria) -> tuple:
    """The look-ahead of the smooth clearances at the window's end
    (:func:`designer.criteria.build_look_ahead`) of a model structure and
    its labels, built once per process: the NLP, the simulator's
    evaluations and the certificate all keep it (docs/design.md)."""
    key = (cm.key, tuple(criteria))
    if key not in _LOOK_AHEAD:
        _LOOK_AHEAD[key] = build_look_ahead(cm.model, criteria)
        while len(_LOOK_AHEAD) > POINT_FUNCTIONS_KEPT:
            _LOOK_AHEAD.popitem(last=False)
    return _LOOK_AHEAD[key]


STATUS = {"Solve_Succeeded": "optimal", "Solved_To_Acceptable_Level": "optimal",
          "Infeasible_Problem_Detected": "infeasible"}

@dataclass
class ScenarioGrid:
    """One scenario's transcription: phases, symbols and what to evaluate."""

    values: dict
    p: ca.MX
    phases: list
    traj: object  # the starting design's simulation (phases, guess, scales)
    reps: list  # strap-ons that carry the constraints (see representatives)
    orbit: dict  # strap-on -> designer.model.symmetry.Image (its representative and map)
    intervals: list = field(default_factory=list)  # collocation intervals per phase
    labels: list = field(default_factory=list)  # (criterion, strap-on) per clearance row
    grids: list = field(default_factory=list)
    clearance: list = field(default_factory=list)  # per phase: MX (rows, points)
    moments: list = field(default_factory=list)  # per phase: (M / M_ref (3, points), weights, times)
    errors: list = field(default_factory=list)  # per phase, with a loop: (e / E_ref, ė / W_ref), (3, points) each
    x_end: ca.MX | None = None
    t_end: ca.MX | None = None
    margin_constraints: list = field(default_factory=list)

@dataclass
class NLPSolution:
    """Numbers from a solved (or failed) design NLP."""

    status: str
    ipopt_status: str
    iterations: int
    wall_time_s: float
    objective: float
    variables: dict
    min_clearance: list  # per scenario: criterion -> min over points [m]
    margin_sensitivity: float  # d(objective)/d(margin)
    bound_multipliers: dict  # path -> (lower dual, upper dual, active side or None)
    constraint_report: list
    moment_history: list  # per scenario: (t, |M|) at the points
    clearance_history: list  # per scenario: criterion -> (t, min g)
    states: list  # per scenario: (t (M,), x (M, nx)) at every collocation point
    hessian_evaluations: int = 0  # exact Hessians IPOPT evaluated (0 with limited-memory)
    intervals: list = field(default_factory=list)  # per scenario: intervals of its phases in all
    # (scenario, condition, strap-on or None) -> d(objective)/d(bound), objective units per bound unit
    condition_multipliers: dict = field(default_factory=dict)

def _objective_value(kind, J, M_ref, E_ref=1.0):
    if kind == "core_attitude_error_peak":  # |e| = sin φ (designer.model.control)
        return float(np.degrees(np.arcsin(min(E_ref * np.sqrt(max(J, 0.0)), 1.0))))
    if kind == "core_moment_peak":
        return M_ref * float(np.sqrt(max(J, 0.0)))
    if kind == "core_moment_rms":
        return M_ref * float(np.sqrt(max(J, 0.0)))
    if kind == "max_min_clearance":
        return -J
    return J

def phase_intervals(phases, traj, intervals: int, moment_ref: float | None = None,
                    others: tuple = ()) -> list[int]:
    """Collocation intervals of each phase (at least 2 each, 1 for a phase
    whose share rounds to none).

    In proportion to the phases' durations; with ``moment_ref`` [N m], in
    proportion to the length of the curve (t / window, |M| / moment_ref) of
    the core moment in the starting simulation instead, so that the phases
    in which the mechanism loads the core (a spring phase of 0.16 s beside
    1.34 s of free flight) get the points that resolve the moment's peak.
    The moment is the largest of ``traj``'s and those of the ``others``
    (the other scenarios' starting simulations) at each time: a symmetric
    scenario, whose own moment is zero, is meshed where the others load the
    core, not by time alone (which gave the six-strap-on design's nominal
    scenario 25 of its 41 intervals in the free flight after the springs).
    """
    total = sum(ph.end - ph.start for ph in phases)
    weights = []
    for ph in phases:
        dur = max(ph.end - ph.start, 1e-9)
        if moment_ref is None:
            weights.append(dur / total)
            continue
        t = np.linspace(ph.start, max(ph.end, ph.start + 1e-12), 201)
        t = np.clip(t, 0, traj.end)
        M = np.max([tr.core_moment(np.clip(t, 0, tr.end)) for tr in (traj, *others)], axis=0) / moment_ref
        weights.append(float(np.sum(np.hypot(np.diff(t) / total, np.diff(M)))) or dur / total)
    share = np.asarray(weights) / sum(weights)
    # a phase whose share rounds to no interval at all (two events
    # microseconds apart, such as the springs of equal strap-ons on either
    # side of a weaker one letting go) gets one; the others at least two
    return [max(1 if intervals * w < 0.5 else 2, int(np.rint(intervals * w))) for w in share]

def representatives(model, p_values, orbit: dict | None = None) -> list[int]:
    """Separating strap-ons that stand for all the others in constraints.

    With the core not rotating (no rates, no attitude table), turning the
    ring by ``s`` places maps strap-on j onto j + s; when every strap-on's
    own values (release delay, spring force factor, ...; whether it
    separates) equal those of its image, the whole configuration is
    invariant under that turn and strap-ons j and j + s move identically in
    their own S frames (tests/test_invariants.py), so their clearance and
    spring constraints are copies of each other. Copies of active
    constraints make the NLP degenerate (its constraint Jacobian loses
    rank), so each group of copies is constrained once. Equal values alone
    are not enough: when another strap-on differs (one weaker spring), the
    core drifts sideways and equal strap-ons on either side of it move
    differently (by 1.1 mm in the six-strap-on problem), so none of them
    stands for another. Only the representatives' states are transcribed
    (:func:`designer.model.symmetry.phase_reduction`: the copies' are
    theirs turned), and the verification simulates and checks them all.
    """
    orbit = orbits(model, p_values) if orbit is None else orbit
    return [j for j in model.separating if orbit[j].r == j]

def distinct_event_times(model, p, z, events) -> list:
    """The times of a boundary's time events, each condition once.

    Event times are sums of parameters (linear in the design variables
    ``z``); two events whose times differ by a constant — e.g. the releases
    of an opposite pair, the same release time plus equal delays — are one
    condition on the phase's end, and imposing both would duplicate a row
    of the constraint Jacobian (a rank loss IPOPT can only regularise).
    Times that differ through the variables stay separate conditions: the
    event sequence asks them to coincide.
    """
    out = []
    for ev in events:
        te = event_time(model, p, ev)
        if not any(_constant(te - other, z) for other in out):
            out.append(te)
    return out

def _constant(expr, z) -> bool:
    """Whether a linear expression of ``z`` does not change with ``z``."""
    if not ca.depends_on(expr, z):
        return True
    slope = ca.substitute(ca.jacobian(expr, z), z, ca.DM.zeros(z.shape))
    return float(ca.norm_inf(ca.evalf(slope))) == 0.0

def state_event(boundary, reps):
    """The spring (j, k) whose zero deflection ends a phase, or None.

    A representative's spring if one leaves contact here (its copies leave
    with it), else any: every state event must fix its phase's end, or that
    phase's duration is a free variable the dynamics do not determine.
    """
    events = [jk for jk in boundary.springs if jk[0] in reps] or list(boundary.springs)
    return events[0] if events else None

def surface_gap(model, p, r):
    """Radial gap [m] between the core's and a strap-on's surfaces when
    the strap-on's centre of mass is ``r`` [m] from the core's axis,
    r - (D + d) / 2 (numbers or CasADi symbols alike)."""
    return r - (p[model.index["core.diameter"]] + p[model.index["strapons.diameter"]]) / 2

def expand_linked(variables, values: dict) -> dict:
    """Values by variable name -> values of every key path they set."""
    return {path: values[v.name] for v in variables for path in v.paths}

def solve_nlp(problem, scenarios: list[dict], start: dict, intervals: int,
              verbose: bool = False, warm: dict | None = None,
              backoff: float = 0.0, excursion_backoff: float = 0.0) -> NLPSolution:
    """Transcribe and solve the design NLP once (see :class:`DesignNLP`)."""
    return DesignNLP(problem, scenarios, start, intervals, verbose).solve(
        warm=warm, backoff=backoff, excursion_backoff=excursion_backoff)

class DesignNLP:
    """The design NLP of one mesh, built once and solved as often as asked.

    The margin and the least permissible excursion are NLP parameters, so
    the back-off re-solves of :func:`designer.design.solve.solve` change
    two numbers and warm-start IPOPT instead of rebuilding the transcription
    and its derivatives (the larger part of a solve's time).

    Parameters
    ----------
    problem : designer.problem.Problem
        With a ``[design]`` section.
    scenarios : list of dict
        Parameter values of each scenario (key path -> value).
    start : dict
        Starting values of the design variables (key path -> value).
    intervals : int
        Collocation intervals over the window, shared among the phases by
        :func:`phase_intervals` (at least 2 each, so the total can exceed it).
    verbose : bool
        Print IPOPT's iterations.
    max_iter : int
        IPOPT's iteration limit.
    max_wall_time : float, optional
        IPOPT's wall-time limit [s] (what is left of ``[design] max_seconds``).
    """

    def __init__(self, problem, scenarios: list[dict], start: dict, intervals: int,
                 verbose: bool = False, max_iter: int = 3000, max_wall_time: float | None = None):
        spec = problem.design
        cm = compiled_model(problem)  # the simulator's: the starting trajectories
        # the transcription's model: the same, its aerodynamic tables in their C1
        # form (linear interpolation's kinks inside an interval cut collocation's
        # convergence to first order); the optimum is verified on the simulator's
        cm_nlp = compiled_model(problem, smooth_tables=True)
        model = cm.model
        fns = cm_nlp.functions
        margin = spec.margin if spec.margin is not None else problem.clearance.margin
        scheme = Scheme.build(spec.transcription.degree, spec.transcription.scheme)
        zone_fn = zone_criterion.build(model)
        n_sep = len(model.separating)

        opti = ca.Opti()
        dvars = spec.variables
        paths = [v.name for v in dvars]
        which = {path: i for i, v in enumerate(dvars) for path in v.paths}  # linked paths share one
        scale = np.array([v.scale or max(abs(v.lower), abs(v.upper), abs(start[v.name]), 1e-9)
                          for v in dvars])
        lower = np.array([v.lower for v in dvars]) / scale
        upper = np.array([v.upper for v in dvars]) / scale
        z = opti.variable(len(dvars))
        opti.set_initial(z, np.array([start[p] for p in paths]) / scale)
        lo_con = z >= lower
        up_con = z <= upper
        opti.subject_to(lo_con)
        opti.subject_to(up_con)
        v = z * scale
        m_par = opti.parameter()  # margin + back-off [m]
        zeta_par = opti.parameter()  # least permissible excursion + back-off [rad]

        # reference magnitudes from the starting simulations
        grids: list[ScenarioGrid] = []
        M_ref = 1.0
        E_ref = W_ref = 1e-6  # the core's attitude [rad] and rate [rad/s] errors, with a loop
        for values in scenarios:
            p_num = model.parameter_vector({**expand_linked(dvars, start), **values})
            traj = integrate(cm, p_num)
            M_ref = max(M_ref, float(traj.core_moment(traj.nodes()).max()))
            if model.control is not None:
                rows = traj.evaluate("control", traj.nodes())[0]
                E_ref = max(E_ref, float(np.linalg.norm(rows[:, 0:3], axis=1).max()))
                W_ref = max(W_ref, float(np.linalg.norm(rows[:, 3:6], axis=1).max()))
            entries = [v[which[path]] if path in which else float(p_num[i])
                       for i, path in enumerate(model.paths)]
            p_sym = ca.vertcat(*entries)
            orbit = orbits(model, traj.p)
            grids.append(ScenarioGrid(values, p_sym, phases_of(traj), traj,
                                      representatives(model, traj.p, orbit), orbit))

        design_rows = [i for i, path in enumerate(model.paths) if path in which]
        fixed, smooth_fn, labels = shared_point_functions(cm_nlp, design_rows, spec.criteria)
        errors_fn = _control_errors_function(model)
        calls: list = []  # every mapped model call, for the assembled Jacobian
        moment_weighted = (spec.objective in ("core_moment_peak", "core_moment_rms")
                                           or spec.constraints.max_core_moment is not None)
        for sg in grids:
            traj = sg.traj
            sg.intervals = phase_intervals(sg.phases, traj, intervals, M_ref if moment_weighted else None,
                                           tuple(other.traj for other in grids if other is not sg))
            x_all = traj.states(traj.samples)[0]
            x_scale = np.maximum(np.abs(x_all).max(axis=0), 1e-1)
            p_sym = sg.p
            total = sum(ph.end - ph.start for ph in sg.phases)
            # state at the first phase's start: releases at t = 0 already applied
            x = ca.DM(model.initial_state())
            x_attached = model.initial_state()
            first = sg.phases[0].mode
            impulsive = 1.0 if model.mechanism != "black_box" or \
                float(traj.p[model.index["mechanism.duration"]]) == 0 else 0.0
            for j in range(1, model.n + 1):
                if first[model.modes.released(j)] and j in model.separating:
                    x = fns[f"release_{j}"](x, 0.0, p_sym, first, impulsive)
            t0 = 0.0
            reps = sg.reps
            rows = [i for i, lab in enumerate(labels) if lab[1] in reps]
            sg.labels = [labels[i] for i in rows]
            for n_ph, ph in enumerate(sg.phases):
                mode = ph.mode
                dur0 = max(ph.end - ph.start, 1e-9)
                T = opti.variable()  # in units of the window: phases can grow or shrink freely
                opti.set_initial(T, dur0 / total)
                Tph = total * T
                opti.subject_to(T >= 0)
                N = sg.intervals[n_ph]
                guess = lambda tt: traj.states(np.clip(tt, 0, traj.end))[0]  # noqa: E731
                def at(name, X, T, function=None, mode=mode):
                    return fixed.at(name, mode, X, T, p_sym, traj.p, function, record=calls)

                # only the core's and the released representatives' states are
                # variables; copies and attached strap-ons follow from them
                red = phase_reduction(model, sg.orbit, mode, x_attached)
                reduced = transcribe_phase(
                    opti, scheme, lambda X, T, at=at, red=red: red.project(at("rhs", red.embed(X), T)),
                    red.project(x), t0, Tph, N, guess=lambda tt, red=red: red.project(guess(tt)),
                    span=(ph.start, dur0), x_scale=red.project(x_scale))
                grid = PhaseGrid(red.embed(reduced.X), reduced.t, reduced.w, red.embed(reduced.x_end))
                sg.grids.append(grid)
                G = at("smooth", grid.X, grid.t, smooth_fn)[rows, :]
                con = ca.vec(G) >= m_par
                opti.subject_to(con)
                sg.margin_constraints.append(con)
                sg.clearance.append(G)
                dist = at("disturbance", grid.X, grid.t)[3:6, :] / M_ref
                sg.moments.append((dist, grid.w, grid.t))
                if errors_fn is not None:
                    E = at("control_errors", grid.X, grid.t, errors_fn)
                    sg.errors.append((E[0:3, :] / E_ref, E[3:6, :] / W_ref))
                # the mode sequence holds: springs keep the sign of their phase
                if model.springs:
                    delta = at("deflection", grid.X, grid.t)
                    for j in reps:
                        if not mode[model.modes.released(j)]:
                            continue
                        for k in range(len(model.springs)):
                            i = (j - 1) * len(model.springs) + k
                            on = mode[model.modes.contact(j, k)]
                            opti.subject_to(((delta[i, :] if on else -delta[i, :])).T >= 0)
                t_end = t0 + Tph
                x_end = grid.x_end
                if ph.boundary is not None:
                    for te in distinct_event_times(model, p_sym, z, ph.boundary.time_events):
                        opti.subject_to(t_end == te)
                    event = state_event(ph.boundary, reps)
                    if event is not None:
                        j, k = event
                        dl = fns["deflection"](x_end, t_end, p_sym, mode)
                        opti.subject_to(dl[(j - 1) * len(model.springs) + k] == 0)
                    for j in ph.boundary.releases:
                        x_end = fns[f"release_{j}"](x_end, t_end, p_sym, mode, impulsive)
                x, t0 = x_end, t_end
            last_release = event_time(model, p_sym, ("release", model.separating[0], None))
            for j in model.separating[1:]:
                last_release = ca.fmax(last_release, event_time(model, p_sym, ("release", j, None)))
            window = last_release + p_sym[model.index["problem.duration"]]
            opti.subject_to(t0 == window)
            sg.x_end, sg.t_end = x, t0

        # objective
        kind = spec.objective
        p0 = grids[0].p
        use = grids if spec.objective_scenario == "worst" else grids[:1]
        if kind == "total_impulse":
            ref = max(float(_num(strapon_impulse(model, model.parameter_vector(expand_linked(dvars, start))))), 1.0)
            J = n_sep * strapon_impulse(model, p0) / ref
            J_scale = ref
        elif kind == "spring_energy":
            p_start = model.parameter_vector(expand_linked(dvars, start))
            ref = max(float(_num(strapon_spring_energy(model, p_start))), 1.0)
            J = n_sep * strapon_spring_energy(model, p0) / ref
            J_scale = ref
        elif kind == "core_moment_peak":
            gamma = opti.variable()
            opti.set_initial(gamma, 1.0)
            for sg in use:
                for d, _, _ in sg.moments:
                    opti.subject_to(ca.sum1(d**2).T <= gamma)
            J, J_scale = gamma, 1.0
        elif kind == "core_moment_rms":
            eta = opti.variable()
            opti.set_initial(eta, 1.0)
            for sg in use:
                ms = sum(ca.dot(w.T, ca.sum1(d**2).T) for d, w, _ in sg.moments) / sg.t_end
                opti.subject_to(ms <= eta)
            J, J_scale = eta, 1.0
        elif kind == "core_attitude_error_peak":
            gamma = opti.variable()
            opti.set_initial(gamma, 1.0)
            for sg in use:
                for e, _ in sg.errors:
                    opti.subject_to(ca.sum1(e**2).T <= gamma)
            J, J_scale = gamma, 1.0
        else:  # max_min_clearance
            zmin = opti.variable()
            opti.set_initial(zmin, margin)
            for sg in use:
                for G in sg.clearance:
                    opti.subject_to(ca.vec(G) >= zmin)
            J, J_scale = -zmin, 1.0
        opti.minimize(J)

        # further constraints, each kept with d(dual)/d(bound) for the report:
        # (scenario, condition, strap-on or None, constraint, factor) such that
        # d(objective)/d(bound) = factor * sum(dual) in the NLP's scaled objective
        c = spec.constraints
        conditions = []
        look_ahead, _ = window_end_function(cm, spec.criteria)
        for s_i, sg in enumerate(grids):
            reps = sg.reps
            # the window's end: no separating strap-on closing on the core
            # so fast that it would reach the margin within one more window
            # (docs/conventions.md §3; the verification's completion test
            # judges the design, this keeps the NLP away from designs it
            # would refuse). Screened: only where the start keeps its
            # margin and comes within WINDOW_END_SCREEN of it at the end
            ahead = look_ahead(sg.x_end, sg.t_end, sg.p, sg.phases[-1].mode,
                               sg.p[model.index["problem.duration"]])
            con = ahead[[i for i, lab in enumerate(labels) if lab[1] in reps]] >= m_par
            ahead_start = window_end_value(cm, spec.criteria, sg.traj) - margin
            if ahead_start < WINDOW_END_SCREEN and \
                    history.least_clearance(sg.traj, spec.criteria, margin) >= margin:
                opti.subject_to(con)
                conditions.append((s_i, "window_end", None, con, 1.0, False))
            if c.final_radial_gap is not None:
                r = zone_fn(sg.x_end, sg.t_end, sg.p, sg.phases[-1].mode)[2]
                gaps = surface_gap(model, sg.p, r)
                for j in reps:
                    con = gaps[j - 1] >= c.final_radial_gap
                    opti.subject_to(con)
                    conditions.append((s_i, "final_radial_gap", j, con, 1.0, False))
            if c.max_final_rate is not None:
                for j in reps:
                    w = sg.x_end[model.strapon_rate_slice(j)]
                    con = opti.bounded(-c.max_final_rate, w, c.max_final_rate)
                    opti.subject_to(con)
                    # raising the bound relaxes both sides: -|dual| per unit
                    conditions.append((s_i, "max_final_rate", j, con, -1.0, True))
            if c.max_core_moment is not None:
                cap = (c.max_core_moment / M_ref) ** 2
                for d, _, _ in sg.moments:
                    con = ca.sum1(d**2).T <= cap
                    opti.subject_to(con)
                    conditions.append((s_i, "max_core_moment", None, con,
                                       -2 * c.max_core_moment / M_ref**2, False))
            if c.max_core_attitude_error_deg is not None:
                # |e|² <= sin²(bound): e = sin φ n (designer.model.control)
                s_b = np.sin(np.radians(c.max_core_attitude_error_deg))
                for e, _ in sg.errors:
                    con = ca.sum1(e**2).T <= (s_b / E_ref) ** 2
                    opti.subject_to(con)
                    conditions.append((s_i, "max_core_attitude_error_deg", None, con,
                                       -2 * s_b * np.sqrt(1 - s_b**2) / E_ref**2 * np.pi / 180, False))
            if c.max_core_rate_error_deg_s is not None:
                r_b = np.radians(c.max_core_rate_error_deg_s)
                for _, w in sg.errors:
                    con = ca.sum1(w**2).T <= (r_b / W_ref) ** 2
                    opti.subject_to(con)
                    conditions.append((s_i, "max_core_rate_error_deg_s", None, con,
                                       -2 * r_b / W_ref**2 * np.pi / 180, False))
            if c.min_excursion_deg is not None:
                con = _excursion_constraints(opti, model, fixed, sg, zeta_par, calls)
                if con is not None:
                    conditions.append((s_i, "min_excursion_deg", None, con, np.pi / 180, False))

        # Converged at 1e-7 (the objective to about 1e-7 relative; it was
        # 1e-9, whose last three or four iterations moved the six-strap-on
        # optimum by 1e-8 of itself and cost 2.7 s of its 23 s), acceptable
        # after 5 iterations (IPOPT's default count is 15) at the levels
        # below: optimality is judged on the simulator
        # (design.certificate, to 0.1 %), and a transcription with phases
        # nanoseconds long (events that meet at the optimum) holds the dual
        # infeasibility at 1e-7..1e-6 for good: the six-strap-on design's
        # re-phased NLP reached its optimum in 20 iterations and then spent
        # 40 more at 3e-7.
        # The stall test (issue 24): the spring design started from the
        # simulation crept for more than 600 L-BFGS iterations with its
        # dual infeasibility stuck at 2e-6 and its objective falling by
        # 1e-10 per iteration. So "acceptable" also takes an error below
        # 1e-5 once the objective has stopped moving (1e-9 relative, 5
        # iterations in a row) and the constraints hold to 1e-6.
        ipopt = {"print_level": 5 if verbose else 0, "max_iter": max_iter, "tol": NLP_TOL,
                 "acceptable_tol": 1e-5, "acceptable_obj_change_tol": 1e-9,
                 "acceptable_constr_viol_tol": 1e-6,
                 "acceptable_iter": 5, "mu_strategy": "adaptive", "sb": "yes",
                 "mumps_pivtol": MUMPS_PIVTOL,
                 "hessian_approximation": spec.transcription.hessian}
        if max_wall_time is not None:  # [design] max_seconds: what is left of it
            ipopt["max_wall_time"] = float(max_wall_time)
        if spec.transcription.hessian == "limited-memory":
            # the quasi-Newton update as extra rows of the KKT matrix, factorised
            # with it, instead of Sherman-Morrison with 2 x 6 more back-solves per
            # solve: the six-strap-on NLP's back-solves 1.5 s -> 0.65 s, the same iterates
            ipopt["limited_memory_aug_solver"] = "extended"
            # the constraint multipliers start at zero instead of IPOPT's
            # least-squares estimate, which costs a factorisation of its own
            # (0.3 s per six-strap-on NLP) and leaves the iterations as they were
            ipopt["constr_mult_init_max"] = 0.0
        # Exact Hessians need second derivatives, which the expanded scalar
        # graph gives cheaply. A quasi-Newton solve needs only the constraint
        # Jacobian, assembled by the chain rule around the mapped point
        # functions (design.jacobian: 25 ms per evaluation instead of CasADi's
        # 63 ms for six strap-ons, and no slower to build). So IPOPT is called
        # through nlpsol on Opti's canonical problem (opti.x, opti.g, ...):
        # Opti stays the modelling layer, its expressions and duals evaluated
        # at the solution.
        expand = spec.transcription.hessian == "exact"
        single_threaded_blas()
        x_all, p_all, g_all = opti.x, opti.p, opti.g  # (each access rebuilds them)
        self.jac_g = None if expand else jacobian.assembled_jacobian(x_all, p_all, g_all, calls)
        self.g_fn = None if expand else jacobian.with_jacobian(x_all, p_all, g_all, self.jac_g)
        g = g_all if self.g_fn is None else self.g_fn(x_all, p_all)
        self._nlp_dict = {"x": x_all, "p": p_all, "f": opti.f, "g": g}
        self._nlp_options = {"expand": expand, "print_time": False, "calc_lam_p": False,
                             "ipopt": ipopt}
        self.solver = ca.nlpsol("design_nlp", "ipopt", self._nlp_dict, self._nlp_options)
        self._solvers = {None: self.solver}  # by iteration limit (None: the transcription's)
        self.bounds_g = ca.Function("bounds_g", [p_all], [opti.lbg, opti.ubg])
        self.x_all, self.p_all = x_all, p_all
        self.opti, self.model, self.spec, self.kind = opti, model, spec, kind
        self.z, self.J, self.J_scale, self.M_ref, self.E_ref = z, J, J_scale, M_ref, E_ref
        self.m_par, self.zeta_par, self.margin = m_par, zeta_par, margin
        self.paths, self.scale, self.lower, self.upper = paths, scale, lower, upper
        self.lo_con, self.up_con, self.grids = lo_con, up_con, grids
        self.conditions = conditions
        self.guess = opti.initial()  # the starting simulation's states, for every solve

    def solve(self, warm: dict | None = None, backoff: float = 0.0,
              excursion_backoff: float = 0.0, max_iter: int | None = None) -> NLPSolution:
        """Solve with the margin raised by ``backoff`` [m] and the least
        permissible excursion by ``excursion_backoff`` [deg], within
        ``max_iter`` iterations (the transcription's own limit if None).

        Every solve starts from the starting simulation's states, with the
        design variables at ``warm`` (key path -> value) if given. (Starting
        a re-solve from the previous optimum instead saves an iteration or
        two, but with the excursion constraint's kinks IPOPT then failed to
        converge in 3000 iterations where this start needs 20.)
        """
        opti, model, spec, kind = self.opti, self.model, self.spec, self.kind
        z, J, J_scale, M_ref = self.z, self.J, self.J_scale, self.M_ref
        paths, scale, lower, upper = self.paths, self.scale, self.lower, self.upper
        lo_con, up_con, grids = self.lo_con, self.up_con, self.grids
        margin = self.margin + backoff
        opti.set_value(self.m_par, margin)
        need = spec.constraints.min_excursion_deg
        opti.set_value(self.zeta_par, np.radians((need or 0.0) + excursion_backoff))
        opti.set_initial(self.guess)
        if warm is not None:
            opti.set_initial(z, np.array([warm[p] for p in paths]) / scale)
        x0 = opti.debug.value(self.x_all, opti.initial())
        p_val = opti.value(self.p_all)
        lbg, ubg = self.bounds_g(p_val)
        tic = time.perf_counter()
        if max_iter not in self._solvers:  # the same problem, another iteration limit
            options = {**self._nlp_options, "ipopt": {**self._nlp_options["ipopt"], "max_iter": max_iter}}
            self._solvers[max_iter] = ca.nlpsol("design_nlp", "ipopt", self._nlp_dict, options)
        self.solver = self._solvers[max_iter]
        res = self.solver(x0=x0, p=p_val, lbg=lbg, ubg=ubg)
        wall = time.perf_counter() - tic
        # the solution as Opti's current values, to evaluate its expressions and duals
        opti.set_initial(self.x_all, res["x"])
        opti.set_initial(opti.lam_g, res["lam_g"])
        at_solution = opti.initial()

        def val(e):  # dense numbers whatever the sparsity
            v = opti.debug.value(e, at_solution)
            v = v.toarray() if hasattr(v, "toarray") else v
            return np.asarray(v, dtype=float).ravel() if np.ndim(v) else float(v)

        stats = self.solver.stats()
        ipopt_status = stats.get("return_status", "unknown")
        status = STATUS.get(ipopt_status, "failed")

        zv = np.clip(np.atleast_1d(val(z)), lower, upper)  # IPOPT relaxes bounds by ~1e-8
        variables = {path: float(zv[i] * scale[i]) for i, path in enumerate(paths)}
        Jv = float(val(J)) * J_scale
        objective = _objective_value(kind, Jv, M_ref, self.E_ref)

        # multipliers: the objective's sensitivity to the margin and the bounds
        def dual(con):
            try:
                return np.atleast_1d(val(opti.dual(con)))
            except RuntimeError:  # not a constraint of this NLP
                return None

        to_units = _sensitivity_factor(kind, float(val(J)), J_scale, M_ref, self.E_ref)
        sens = 0.0
        margin_by_scenario: dict = {}
        report = []
        for s_i, sg in enumerate(grids):
            for ph_i, con in enumerate(sg.margin_constraints):
                lam = dual(con)
                if lam is None:
                    continue
                sens += float(np.sum(lam))
                margin_by_scenario[s_i] = margin_by_scenario.get(s_i, 0.0) + float(np.sum(lam))
                G = np.atleast_1d(val(ca.vec(sg.clearance[ph_i])))
                active = int(np.sum(G - margin < 1e-6))
                if active:
                    report.append({"constraint": "clearance >= margin", "scenario": s_i, "phase": ph_i,
                                   "active_points": active, "multiplier_sum": float(np.sum(lam))})
        lam_lo, lam_up = dual(lo_con), dual(up_con)
        bounds = {}
        for i, path in enumerate(paths):
            lo_d = 0.0 if lam_lo is None else float(lam_lo[i]) / scale[i]  # per unit of the variable
            up_d = 0.0 if lam_up is None else float(lam_up[i]) / scale[i]
            side = "lower" if abs(zv[i] - lower[i]) < 1e-6 else "upper" if abs(zv[i] - upper[i]) < 1e-6 else None
            bounds[path] = (lo_d * to_units, up_d * to_units, side)

        # [design.constraints]: d(objective)/d(bound) per condition, scenario and strap-on;
        # the margin's per scenario (their sum is margin_sensitivity)
        multipliers = {(s_i, "clearance_margin", None): float(m) * to_units
                       for s_i, m in margin_by_scenario.items()}
        for s_i, name, j, cons, factor, absolute in self.conditions:
            for con in cons if isinstance(cons, list) else [cons]:
                lam = dual(con)
                if lam is None:
                    continue
                total = float(np.sum(np.abs(lam) if absolute else lam))
                key = (s_i, name, j)
                multipliers[key] = multipliers.get(key, 0.0) + factor * total * to_units
        min_clear, moment_hist, clear_hist, states = [], [], [], []
        for sg in grids:
            per = {}
            hist = {}
            ts = np.concatenate([np.atleast_1d(val(grid.t)) for grid in sg.grids])
            G = np.concatenate([np.atleast_1d(val(ca.vec(Gp))).reshape(-1, len(sg.labels))
                                for Gp in sg.clearance])
            for crit in spec.criteria:
                cols = [i for i, lab in enumerate(sg.labels) if lab[0] == crit]
                per[crit] = float(G[:, cols].min())
                hist[crit] = (ts, G[:, cols].min(axis=1))
            min_clear.append(per)
            clear_hist.append(hist)
            Ms = np.concatenate([np.linalg.norm(np.atleast_1d(val(ca.vec(d))).reshape(-1, 3), axis=1)
                                 for d, _, _ in sg.moments]) * M_ref
            moment_hist.append((ts, Ms))
            X = np.concatenate([np.atleast_1d(val(ca.vec(grid.X))).reshape(-1, model.nx)
                                for grid in sg.grids])
            states.append((ts, X))
        return NLPSolution(status, ipopt_status, int(stats.get("iter_count", 0)), wall, objective,
                           variables, min_clear, sens * to_units, bounds, report,
                           moment_hist, clear_hist, states,
                           int(stats.get("n_call_nlp_hess_l", 0)),
                           [int(sum(sg.intervals)) for sg in grids], multipliers)

def _excursion_constraints(opti, model, fixed, sg, zeta_min, calls: list) -> list | None:
    """The core's permissible attitude excursion ζ >= ``zeta_min`` [rad] (an NLP parameter) at
    every collocation point, for every representative strap-on.

    ζ (:mod:`designer.criteria.excursion`) is the exact first-contact
    angle: smooth while the binding contact event stays the same, with
    kinks where it changes. It is used as it is (no smoothing): IPOPT
    converges when the binding event does not switch at the optimum, and
    the verification checks ζ by simulation either way. Returns the
    constraints (one per phase with a released strap-on), None if none."""

    full = excursion.build(model)
    x, t, p, mode = (ca.SX.sym("x", model.nx), ca.SX.sym("t"), ca.SX.sym("p", len(model.paths)),
                     ca.SX.sym("mode", model.modes.size))
    zeta = ca.Function("excursion_zeta", [x, t, p, mode], [full(x, t, p, mode)[0]])
    rows = [j - 1 for j in sg.reps]
    cons = []
    for ph, grid in zip(sg.phases, sg.grids):
        released = [j - 1 for j in sg.reps if ph.mode[model.modes.released(j)]]
        if not released:
            continue  # attached strap-ons: the core cannot turn into them alone
        Z = fixed.at("excursion", ph.mode, grid.X, grid.t, sg.p, sg.traj.p, zeta, record=calls)
        keep = [r for r in rows if r in released]
        con = ca.vec(Z[keep, :]) >= zeta_min
        opti.subject_to(con)
        cons.append(con)
    return cons or None

def _control_errors_function(model):
    """``(x, t, p, mode) -> [e; ė]`` of the core's loop (rad, rad/s; the
    first six rows of its ``control`` function, without the norms whose
    derivatives are undefined at zero), or None without ``[core.control]``."""
    if model.control is None:
        return None
    x, t, p, mode = (ca.SX.sym("x", model.nx), ca.SX.sym("t"), ca.SX.sym("p", len(model.paths)),
                     ca.SX.sym("mode", model.modes.size))
    return ca.Function("control_errors", [x, t, p, mode], [model.functions["control"](x, t, p, mode)[0:6]])


def _sensitivity_factor(kind, J, J_scale, M_ref, E_ref=1.0):
    """d(objective in its units)/d(scaled NLP objective J) at the optimum:
    the peak and RMS moments are M_ref sqrt(J), the max-min clearance -J,
    the peak attitude error asin(E_ref sqrt(J)) in degrees."""
    if kind == "core_attitude_error_peak":
        s = min(E_ref * np.sqrt(max(J, 1e-300)), 1 - 1e-12)
        return float(np.degrees(E_ref / (2 * np.sqrt(max(J, 1e-300)) * np.sqrt(1 - s * s))))
    if kind in ("core_moment_peak", "core_moment_rms"):
        return M_ref / (2 * np.sqrt(max(J, 1e-300)))
    if kind == "max_min_clearance":
        return -1.0
    return J_scale

def _num(expr) -> float:
    return float(ca.evalf(expr)) if isinstance(expr, (ca.MX, ca.SX)) else float(expr)
