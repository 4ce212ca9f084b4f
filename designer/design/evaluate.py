"""A design judged by the forward simulator with the exact criteria.

One evaluation simulates every scenario at the design's values and gives
the objective, the conditions of the design (each a number >= 0 when kept)
and, for a certificate of optimality, the objective's *pieces*: the
functions whose maximum the objective is (one per scenario, and for the
peak moment one per mode of the separation, so that two peaks of nearly
the same height are two smooth functions instead of one kinked one).
Used by the convex start (:mod:`designer.design.convex_start`) and the
certificate (:mod:`designer.design.certificate`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from designer.criteria import history
from designer.criteria.excursion import excursion_history
from designer.design.nlp import expand_linked, surface_gap, window_end_value
from designer.model.metrics import DISTURBANCE_MOMENT, moment_magnitude, strapon_impulse, strapon_spring_energy
from designer.simulation import core_control
from designer.simulation.metrics import disturbance_peaks, moment_rms
from designer.simulation.trajectory import compiled_model, integrate


@dataclass
class Evaluation:
    """One design, simulated in every scenario.

    Attributes
    ----------
    objective : float
        The design's objective in its units (N s, J, N m; for
        ``max_min_clearance`` minus the least clearance, m).
    conditions : ndarray
        Every condition, >= 0 when kept (see :class:`Evaluator`).
    pieces : dict
        (scenario, mode key) -> objective piece; the objective is their
        maximum (``objective_scenario = "worst"``) or the nominal ones'.
    trajectories : list of Trajectory
    peaks : dict
        Of a peak-moment objective: scenario -> the smooth pieces of its
        local peaks of |M| (within 20 % of its largest, in continuous
        time), each (key, |M| [N m], the moment vector M [N m, core body
        axes]); see :func:`_peak_pieces`. A local model of each piece's
        vector, affine in the design, keeps the curvature of |M| where a
        model of a mode's largest |M| cannot: two peaks of one mode change
        hands, two events change order, and near a cancellation |M| is a
        cone (the coarse-mesh spring design, issue 24;
        :mod:`designer.design.local_search`).
    """

    objective: float
    conditions: np.ndarray
    pieces: dict
    trajectories: list
    peaks: dict = field(default_factory=dict)


class Evaluator:
    """Objective and conditions of a design by forward simulation.

    The conditions of each scenario, in this order (``labels`` names each
    row as (scenario, condition, strap-on or None, unit)): the least
    clearance over the design's criteria minus the margin [m]; the
    window's end condition, the least smooth clearance at the window's end
    extrapolated one window ahead minus the margin [m]
    (:func:`designer.design.nlp.window_end_value`); with
    ``[design.constraints]``, each separating strap-on's radial gap at the
    window's end minus ``final_radial_gap`` [m], its end rates' room below
    ``max_final_rate`` and the core moment's below ``max_core_moment``
    (relative to those bounds), and the least permissible excursion's room
    above ``min_excursion_deg`` (relative); with ``[core.control]``, the
    core's peak attitude and rate errors' room below
    ``max_core_attitude_error_deg`` and ``max_core_rate_error_deg_s``
    (relative).

    Parameters
    ----------
    problem : designer.problem.Problem
        With a ``[design]`` section.
    scenarios : list of dict
        Parameter values of each scenario (key path -> value).
    """

    def __init__(self, problem, scenarios):
        self.problem = problem
        self.spec = problem.design
        self.scenarios = scenarios
        self.compiled = compiled_model(problem)
        self.margin = self.spec.margin if self.spec.margin is not None else problem.clearance.margin
        self.calls = 0  # simulations run
        self.clearance_rows: list[int] = []  # where the margins are among the conditions
        self.labels: list[tuple] = []

    def __call__(self, values: dict) -> tuple[float, np.ndarray]:
        """Objective and conditions of the design ``values`` (name -> value)."""
        e = self.evaluate(values)
        return e.objective, e.conditions

    def evaluate(self, values: dict) -> Evaluation:
        """Every scenario of the design ``values`` (variable name -> value) simulated."""
        model = self.compiled.model
        paths = expand_linked(self.spec.variables, values)
        objective: list[float] = []
        rows: list[float] = []
        clearance_rows: list[int] = []
        labels: list[tuple] = []
        pieces: dict = {}
        peaks: dict = {}
        trajs: list = []
        for s, sc in enumerate(self.scenarios):
            p = model.parameter_vector({**paths, **sc})
            traj = integrate(self.compiled, p)
            self.calls += 1
            trajs.append(traj)
            worst = history.least_clearance(traj, self.spec.criteria, self.margin)
            clearance_rows.append(len(rows))
            rows.append(worst - self.margin)
            labels.append((s, "clearance_margin", None, "m"))
            rows.append(window_end_value(self.compiled, self.spec.criteria, traj) - self.margin)
            labels.append((s, "window_end", None, "m"))
            cond, lab = self.constraint_conditions(traj, p)
            rows.extend(cond)
            labels.extend((s, *entry) for entry in lab)
            own, own_peaks = self._pieces(traj, p, worst)
            objective.append(max(own.values()))
            if s == 0 or self.spec.objective_scenario == "worst":
                pieces.update({(s, key): value for key, value in own.items()})
                if own_peaks:
                    peaks[s] = own_peaks
        self.clearance_rows, self.labels = clearance_rows, labels
        J = max(objective) if self.spec.objective_scenario == "worst" else objective[0]
        return Evaluation(float(J), np.array(rows), pieces, trajs, peaks)

    def constraint_conditions(self, traj, p) -> tuple[list[float], list[tuple]]:
        """``[design.constraints]`` of one simulation, >= 0 when kept, and
        their labels (condition, strap-on, unit)."""
        c = self.spec.constraints
        model = self.compiled.model
        out, labels = [], []
        if c.final_radial_gap is not None:
            gaps = surface_gap(model, p, traj.evaluate("clearance_zone", [traj.end])[2][0])
            for j in model.separating:
                out.append(float(gaps[j - 1] - c.final_radial_gap))
                labels.append(("final_radial_gap", j, "m"))
        if c.max_final_rate is not None:
            x_end, _ = traj.states([traj.end])
            for j in model.separating:
                w = x_end[0, model.strapon_rate_slice(j)]
                out.append(float(1.0 - np.abs(w).max() / c.max_final_rate))
                labels.append(("max_final_rate", j, "relative"))
        if c.max_core_moment is not None:
            peak = disturbance_peaks(traj, traj.nodes())[0][1]
            out.append(float(1.0 - peak / c.max_core_moment))
            labels.append(("max_core_moment", None, "relative"))
        if c.min_excursion_deg is not None:
            least = min(np.degrees(excursion_history(traj)["min"]), 10 * c.min_excursion_deg)
            out.append(float(least / c.min_excursion_deg - 1.0))
            labels.append(("min_excursion_deg", None, "relative"))
        if c.max_core_attitude_error_deg is not None:
            out.append(float(1.0 - core_control.error_peak_deg(traj) / c.max_core_attitude_error_deg))
            labels.append(("max_core_attitude_error_deg", None, "relative"))
        if c.max_core_rate_error_deg_s is not None:
            out.append(float(1.0 - core_control.rate_error_peak_deg_s(traj) / c.max_core_rate_error_deg_s))
            labels.append(("max_core_rate_error_deg_s", None, "relative"))
        return out, labels

    def _pieces(self, traj, p, worst) -> tuple[dict, list]:
        """The objective of one simulation as the maximum of smooth pieces:
        the peak moment per mode (a mode's phases share one piece), any
        other objective as one piece; and of a peak moment its local peaks
        with their moment vectors (:class:`Evaluation`)."""
        kind = self.spec.objective
        model = self.compiled.model
        n_sep = len(model.separating)
        if kind == "total_impulse":
            return {None: n_sep * float(strapon_impulse(model, p))}, []
        if kind == "spring_energy":
            return {None: n_sep * float(strapon_spring_energy(model, p))}, []
        if kind == "max_min_clearance":
            return {None: -worst}, []
        if kind == "core_attitude_error_peak":
            return {None: core_control.error_peak_deg(traj)}, []
        t = traj.nodes()
        if kind == "core_moment_rms":
            return {None: moment_rms(traj, t)}, []
        dist = traj.evaluate("disturbance", t)[0]
        M = moment_magnitude(dist)
        # the mode on each side of a node: a peak at a switch belongs to both
        step = lambda tt: np.clip(np.searchsorted(traj.t0, tt, side="right") - 1,  # noqa: E731
                                  0, len(traj.t0) - 1)
        before, after = traj.mode[step(np.maximum(t - 1e-12, 0.0))], traj.mode[step(t)]
        out: dict = {}
        for modes in (before, after):
            # modes in order of first appearance: a set of bytes would order
            # them by the process's hash seed, and the certificate's QP (its
            # rows in this order) would round differently in every process
            for key in dict.fromkeys(m.tobytes() for m in modes):
                sel = np.all(modes == np.frombuffer(key, dtype=modes.dtype), axis=1)
                out[key] = max(out.get(key, -np.inf), float(M[sel].max()))
        # the peaks between the nodes (docs/design.md): each raises its mode's piece
        peaks = disturbance_peaks(traj, t, dist)
        for tp, value in peaks:
            for m in (traj.mode[step(max(tp - 1e-12, 0.0))], traj.mode[step(tp)]):
                key = m.tobytes()
                if key in out:
                    out[key] = max(out[key], value)
        return out, _peak_pieces(traj, peaks)


CORNER_TOL = 1e-7
"""s: a peak this close to an event sits on the event's corner of |M|."""
CORNER_WINDOW = 1e-3
"""s: the events this close to a peak are each a piece of it."""


def _peak_pieces(traj, peaks) -> list:
    """The smooth pieces of a moment history's peaks (:class:`Evaluation`):
    each interior peak, keyed ("t", time); and at every event within
    :data:`CORNER_WINDOW` of a peak, the moment just after it, keyed ("e",
    what the event changes, its occurrence). A let-go is a corner of |M|:
    two let-goes microseconds apart (where an optimum puts them) make a
    peak whose value depends on their order, the larger of two smooth
    corners (the coarse-mesh spring design: 0.3 us apart)."""
    events = []  # (time, identity) of each mode change
    seen: dict = {}
    for i in range(1, len(traj.t0)):
        changed = np.nonzero(traj.mode[i] != traj.mode[i - 1])[0]
        if not len(changed):
            continue
        what = (tuple(changed.tolist()), tuple(traj.mode[i][changed].tolist()))
        seen[what] = seen.get(what, 0) + 1
        events.append((float(traj.t0[i]), ("e", what, seen[what])))
    times: list[float] = []
    keys: list[tuple] = []
    for tp, _ in peaks:
        if not any(abs(tp - te) <= CORNER_TOL for te, _ in events):
            times.append(tp)
            keys.append(("t", tp))
        for te, key in events:
            if abs(tp - te) <= CORNER_WINDOW and key not in keys:
                times.append(te)
                keys.append(key)
    if not times:
        return []
    vectors = traj.evaluate("disturbance", times)[0][:, DISTURBANCE_MOMENT]
    return [(key, float(np.linalg.norm(vectors[i])), vectors[i]) for i, key in enumerate(keys)]


def violation(c: np.ndarray) -> float:
    """The largest shortfall of a condition (0 when every one is kept)."""
    return float(max(0.0, -c.min())) if len(c) else 0.0


__all__ = ["Evaluation", "Evaluator", "violation"]
