"""``designer.simulate``: forward simulation, clearances and the summary."""

from __future__ import annotations

import math
from dataclasses import dataclass
from html import escape
from pathlib import Path

import numpy as np

from designer.criteria import excursion, history, zone
from designer.errors import NonFiniteError
from designer.model.geometry import strapon_azimuth
from designer.model.rotations import rot_x
from designer.model.state import ROW_ANGLES, ROW_RATES, VELOCITY
from designer.problem.load import as_problem, with_values
from designer.problem.schema import Problem
from designer.results import requirements
from designer.results.files import atomic_write_text, remove_stale_report, to_json, trajectory_csv
from designer.results.numbers import number
from designer.simulation import aerodynamic_loads, completion, core_control
from designer.simulation.metrics import disturbance_summary
from designer.simulation.trajectory import RTOL, Trajectory, compiled_model, integrate

TRAJECTORY_COLUMNS = ["x1", "x2", "x3", "theta1", "theta2", "theta3",
                      "v1", "v2", "v3", "w1", "w2", "w3"]

@dataclass(repr=False)
class SimulationResult:
    """Everything one simulation produced, as numbers.

    Attributes
    ----------
    problem : designer.problem.Problem
    times : ndarray (K,)
        Output sample times [s].
    trajectory : ndarray (K, N+1, 12)
        Per sample and body (0 = core): the columns of ``trajectory.csv``
        (position in C [m], 3-2-1 angles [rad], velocity relative to C in
        body axes [m/s], body rates [rad/s]).
    clearances : dict
        Criterion name -> :class:`designer.criteria.history.CriterionHistory`.
    disturbance_times : ndarray (M,)
        Node times of the disturbance history [s].
    disturbance : ndarray (M, 6)
        Mechanism reaction on the core, body axes: force [N], moment [N m].
    summary : dict
        The document written as ``summary.json``.
    excursion : dict
        The core's permissible attitude excursion history
        (:func:`designer.criteria.excursion.excursion_history`).
    poses : ndarray (K, N+1, 12)
        Per sample and body: centre of mass in C [m] and ``R_CB`` (body to
        C) flattened column by column, for drawing the bodies.
    zone_boundary : (ndarray, ndarray) or None
        Tilts θ3 [rad] and the radial positions [m] of the zone boundary
        (Eq. 18), for the zone figure.
    trajectory_solution : Trajectory
        The underlying solution (state at any time in the window).
    """

    problem: object
    times: np.ndarray
    trajectory: np.ndarray
    clearances: dict
    disturbance_times: np.ndarray
    disturbance: np.ndarray
    summary: dict
    trajectory_solution: Trajectory
    zone_boundary: tuple | None = None
    poses: np.ndarray | None = None
    excursion: dict | None = None

    def __repr__(self) -> str:
        s = self.summary
        return (f"<SimulationResult {s['problem']}: {s['outcome']} ({', '.join(s['criteria'])}; "
                f"margin {s['margin']:g} m), {len(self.times)} samples to {s['duration']:g} s, "
                f"least clearance {self._least():.4g} m>")

    def _least(self) -> float:
        """Least clearance of any separating strap-on and criterion [m]."""
        return min((v for e in self.summary["strapons"] if e["separating"]
                    for v in e["min_clearance"].values()), default=math.nan)

    def _repr_html_(self) -> str:
        """A notebook's summary: outcome and each strap-on's minima."""
        s = self.summary
        crit = list(s["criteria"])
        head = "".join(f"<th>{escape(c)} min (m) @ t (s)</th>" for c in crit)
        rows = "".join(
            f"<tr><td>{e['number']}</td>" + "".join(
                f"<td>{e['min_clearance'][c]:.4f} @ {e['min_clearance_time'][c]:.4f}</td>"
                for c in crit)
            + f"<td>{escape(str((e['contact'] or {}).get('location', 'none')))}</td></tr>"
            for e in s["strapons"] if e["separating"])
        return (f"<p><b>{escape(s['problem'])}</b>: {escape(s['outcome'].upper())} "
                f"(margin {s['margin']:g} m; {len(self.times)} samples to {s['duration']:g} s; "
                f"peak mechanism moment on the core "
                f"{number(s['core']['peak_disturbance_moment_magnitude'], 'N m')})</p>"
                f"<table><tr><th>strap-on</th>{head}<th>contact</th></tr>{rows}</table>")

    def to_dataframe(self):
        """The trajectory as a pandas DataFrame, the rows of
        ``trajectory.csv`` (``t``, ``body``, then the columns); needs pandas,
        which designer does not depend on."""
        try:
            import pandas as pd
        except ImportError:
            raise ImportError("to_dataframe needs pandas (pip install pandas)") from None
        K, nb, _ = self.trajectory.shape
        frame = pd.DataFrame(self.trajectory.reshape(K * nb, -1), columns=TRAJECTORY_COLUMNS)
        frame.insert(0, "body", np.tile(np.arange(nb), K))
        frame.insert(0, "t", np.repeat(self.times, nb))
        return frame

    def save(self, directory: str | Path, figures: bool = True) -> list[Path]:
        """Write ``summary.json``, ``trajectory.csv`` and the figures
        (docs/conventions.md, output files); each file atomically."""
        directory = Path(directory)
        remove_stale_report(directory)
        written = [
            atomic_write_text(directory / "summary.json", to_json(self.summary)),
            atomic_write_text(directory / "trajectory.csv",
                              trajectory_csv(self.times, self.trajectory, TRAJECTORY_COLUMNS)),
        ]
        if "control" in self.summary["core"]:  # the core's loop (docs/control.md)
            rows = core_control.history(self.trajectory_solution, self.times)
            written.append(atomic_write_text(directory / "control.csv",
                                             core_control.csv_text(self.times, rows)))
        else:  # not a stale one from an earlier run with a loop
            (directory / "control.csv").unlink(missing_ok=True)
        if figures:
            from designer.plots.simulation import simulation_figures  # matplotlib only when drawing

            written += simulation_figures(self, directory)
        return written


def simulate(problem: Problem, *, rtol: float = RTOL, estimate_error: bool = True,
             values: dict | None = None, check_completion: bool = True) -> SimulationResult:
    """Simulate a separation and evaluate its clearances.

    Parameters
    ----------
    problem : designer.problem.Problem, str or Path
        The problem, or the path of its file.
    rtol : float
        Local error tolerance of the integrator (relative, and absolute in
        SI units).
    estimate_error : bool
        Also run at a 100 times tighter tolerance, return that run and
        report the largest position difference between the two as its
        error bound (``summary["integration"]["position_error_estimate_m"]``).
    values : dict, optional
        Parameter values that replace the problem's (key path -> value),
        e.g. ``{"strapons.thrust.magnitude": 0.0}``; validated like the
        file (:func:`designer.problem.load.with_values`).

    Returns
    -------
    SimulationResult

    Raises
    ------
    ProblemError
        ``values`` names a key that is not a numeric key of the problem, or
        gives a value the problem file could not hold.
    """
    problem = as_problem(problem)
    with_values(problem, values)  # the checks of the file, before any work
    compiled = compiled_model(problem)
    p = compiled.model.parameter_vector(values)
    traj = integrate(compiled, p, rtol)
    error = None
    if estimate_error:
        rtol = rtol / 100
        fine = integrate(compiled, p, rtol)
        error = position_difference(traj, fine)
        traj = fine
    result = _result(problem, traj, error, rtol, check_completion)
    _require_finite(result)
    return result

def _require_finite(result: SimulationResult) -> None:
    """A NaN clearance is no contact to ``<``: refuse it instead of a verdict."""
    for entry in result.summary["strapons"]:
        for name, v in entry["min_clearance"].items():
            if entry["separating"] and not math.isfinite(v):
                raise NonFiniteError(f"minimum {name} clearance", 1, 1,
                                     f"strap-on {entry['number']}")
    bad = ~np.isfinite(result.trajectory)
    if bad.any():
        raise NonFiniteError("trajectory", int(bad.sum()), bad.size,
                             f"t = {result.times[np.argwhere(bad)[0][0]]:g} s")

def position_difference(a: Trajectory, b: Trajectory) -> float:
    """Largest difference of any body's position at the samples [m]."""
    return float(np.max(np.abs(sample_positions(a) - sample_positions(b))))

def sample_positions(traj: Trajectory) -> np.ndarray:
    """Centre-of-mass positions (K, N+1, 3) in the C frame at the samples [m]."""
    t = traj.samples
    model = traj.model
    cols = _position_columns(model)
    x, idx = traj.dense(t, cols)
    if len(model.separating) < model.n:
        attached = np.ones(len(t), dtype=bool)
    else:  # samples in a step before some strap-on's release
        unreleased = np.any(traj.mode[:, [model.modes.released(j) for j in model.separating]] < 0.5,
                            axis=1)
        attached = unreleased[idx]
    if attached.any():  # strap-ons riding with the core: their rigid motion
        x[attached] = traj.evaluate("effective", t[attached])[0][:, cols]
    return x.reshape(len(t), -1, 3)

def _position_columns(model) -> list[int]:
    cols = [0, 1, 2]
    for j in range(1, model.n + 1):
        s = model.strapon_slice(j).start
        cols += [s, s + 1, s + 2]
    return cols

def _result(problem, traj: Trajectory, error: float | None, rtol: float,
            check_completion: bool = True) -> SimulationResult:
    model = traj.model
    margin = problem.clearance.margin
    rows = traj.evaluate("outputs", traj.samples)[0]
    clearances = {name: history.evaluate(traj, name, margin) for name in problem.clearance.criteria}
    nodes = traj.nodes()
    dist = traj.evaluate("disturbance", nodes)[0]

    strapons = []
    any_hit = False
    for j in range(1, model.n + 1):
        sep = j in model.separating
        entry = {"number": j, "separating": sep,
                 "azimuth_deg": math.degrees(_azimuth(traj, j)),
                 "min_clearance": {}, "min_clearance_time": {}, "contact": None}
        contacts = []
        for name, hist in clearances.items():
            sc = hist.strapons[j]
            entry["min_clearance"][name] = sc.min_clearance
            entry["min_clearance_time"][name] = sc.min_time
            if sc.parts:
                entry.setdefault("parts", {})[name] = sc.parts
            if sc.contact is not None:
                contacts.append(sc.contact)
        entry["contacts"] = {c["criterion"]: c for c in contacts}
        if sep and contacts:
            entry["contact"] = min(contacts, key=lambda c: c["time"])
            any_hit = True
        entry["final"] = _final_state(traj, j)
        strapons.append(entry)

    outcome = "collision" if any_hit else "clear"
    complete = None
    if check_completion and any_hit:
        complete = dict(completion.NOT_NEEDED)
    elif check_completion:
        complete = completion.check(problem, traj, clearances, rtol)
        if not complete["complete"]:
            outcome = "inconclusive"  # clear so far, but the separation was not over
    summary = {
        "problem": problem.name,
        "outcome": outcome,
        "criteria": list(problem.clearance.criteria),
        "margin": margin,
        "duration": traj.end,
        "strapons": strapons,
        "core": disturbance_summary(traj, nodes, dist),
        "completion": complete,
        "events": traj.events,
        "integration": {
            "method": "DOP853 with dense output; events located by Brent's method",
            "rtol": rtol,
            "steps": int(len(traj.t0)),
            "position_error_estimate_m": error,
        },
    }
    exc = excursion.excursion_history(traj)
    entries = excursion.summary_entries(exc)
    summary["core"].update(entries["core"])
    for entry in strapons:
        entry.update(entries["strapons"][entry["number"]])
    if model.control is not None:
        summary["core"]["control"] = core_control.summary(traj, nodes, exc["min"])
    if model.aero is not None:  # docs/aerodynamics.md
        summary["aerodynamics"] = aerodynamic_loads.free_stream(model, traj.p)
        peaks = aerodynamic_loads.summary(traj, nodes)
        summary["core"]["aerodynamics"] = peaks["core"]
        for entry in strapons:
            entry["aerodynamics"] = peaks["strapons"][entry["number"]]
        aerodynamic_loads.refuse_outside(summary, model)
    summary["requirements"] = requirements.of_simulation(summary)
    boundary = None
    if "zone" in clearances:
        th = clearances["zone"].aux["theta3"]
        span = max(np.max(np.abs(th)), np.radians(5.0)) * 1.2
        grid = np.linspace(-span, span, 241)
        boundary = (grid, np.array(zone.boundary(model, traj.p, grid)))
    poses = traj.evaluate("poses", traj.samples)[0]
    return SimulationResult(problem, traj.samples, rows, clearances, nodes, dist, summary, traj,
                            boundary, poses, exc)

def _azimuth(traj: Trajectory, j: int) -> float:
    """Azimuth φ_j [rad] of strap-on j in this run."""

    model = traj.model
    return strapon_azimuth(math.radians(model.value(traj.p, "strapons.azimuth_deg")), model.n, j)

def _final_state(traj: Trajectory, j: int) -> dict:
    """A strap-on's relative motion at the end of the window: velocity
    relative to the core's centre of mass in its S axes (1 axial, 2 radial,
    3 tangential) [m/s], body rates [rad/s], 3-2-1 angles [deg]."""

    model = traj.model
    xe = traj.evaluate("effective", traj.end)[0][0]
    rows = traj.evaluate("outputs", traj.end)[0][0]
    sl = model.strapon_slice(j)
    R_CS = np.array(rot_x(_azimuth(traj, j)))
    v_rel = R_CS.T @ (xe[sl][VELOCITY] - xe[VELOCITY])
    return {"velocity_relative_S": v_rel.tolist(), "radial_velocity": float(v_rel[1]),
            "rates": rows[j, ROW_RATES].tolist(),
            "angles_deg": np.degrees(rows[j, ROW_ANGLES]).tolist()}
