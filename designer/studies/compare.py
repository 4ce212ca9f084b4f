"""``designer.compare``: designs side by side (docs/conventions.md §5).

Every design (a problem file, or a ``design.toml`` written by ``designer
solve``) is simulated with :func:`designer.simulate` in every scenario of
its own ``[scenarios]`` section (none: the nominal one), and each run is
reduced to the quantities an engineer weighs designs by:

* the minimum clearance of each criterion the design evaluates, over its
  separating strap-ons, with its time and strap-on, and the first contact
  (strap-on, criterion, time, location), taken from ``summary.json``;
* the peak and the RMS magnitude of the mechanism's disturbance moment on
  the core (:func:`moment_rms`);
* the mechanism's effort: the impulse of side thrusters
  (:func:`thruster_impulse`) or of a black box (:func:`black_box_impulse`),
  or the energy stored in the springs (:func:`spring_energy`);
* the strap-ons' relative motion at the end of the window and the core's
  minimum permissible attitude excursion (``summary.json``);
* per design, its robustness margin: the worst minimum clearance over its
  scenarios and criteria, minus its margin.

A quantity a design does not have is ``None`` (``null`` in JSON, an empty
cell in CSV, "–" in the tables), never a zero: a spring design has no
impulse, a thruster design no spring energy, a design that does not
evaluate a criterion no clearance under it, and a black box — which stands
for the mechanism's effect on the strap-on only — no modelled reaction on
the core. Side thrusters act on the strap-ons only, so their moment on the
core is physically zero and reported as 0.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from designer.errors import ProblemError
from designer.model.metrics import ZERO_MOMENT, moment_magnitude
from designer.problem import scenarios as scenario_section
from designer.problem.load import as_problem
from designer.problem.schema import Problem
from designer.results import requirements, summaries
from designer.results.files import atomic_write_text, remove_stale_report, to_json
from designer.results.labels import short_label
from designer.results.numbers import plain
from designer.simulation.metrics import black_box_impulse, moment_rms, spring_energy, thruster_impulse
from designer.simulation.run import simulate
from designer.studies.montecarlo import montecarlo

MISSING = "–"
"""Table cell of a quantity a design does not have."""

UNITS = {
    "min_clearance": "m", "time": "s", "core_moment": "N m", "impulse": "N s",
    "spring_energy": "J", "radial_velocity": "m/s", "rates": "rad/s",
    "permissible_excursion": "deg", "margin": "m", "robustness_margin": "m",
}
"""Units of the document's quantities (SI; the excursion in degrees)."""


@dataclass
class Run:
    """Histories of one design x scenario, for the overlay figures.

    Attributes
    ----------
    design : str
        Name of the design in the comparison.
    scenario : str
        Label of the scenario (:func:`designer.problem.scenarios.label`).
    margin : float
        The design's clearance margin [m].
    clearance : dict
        Criterion -> (times [s], least clearance over the separating
        strap-ons [m]) at the history nodes.
    moment : tuple or None
        (times [s], magnitude of the mechanism's moment on the core [N m])
        at the disturbance nodes; None when the mechanism's reaction on the
        core is not modelled (black box).
    """

    design: str
    scenario: str
    margin: float
    clearance: dict
    moment: tuple | None

@dataclass(repr=False)
class ComparisonResult:
    """A comparison of designs, as numbers.

    Attributes
    ----------
    problems : list of designer.problem.Problem
        The designs, in the order given.
    document : dict
        The document written as ``comparison.json``: ``criteria`` (every
        criterion some design evaluates), ``units`` and ``designs``, one
        entry per design with its ``scenarios`` (see :func:`compare`).
    runs : list of Run
        Histories per design x scenario, in the document's order.
    """

    problems: list
    document: dict
    runs: list = field(default_factory=list)

    def __repr__(self) -> str:
        return summaries.comparison_repr(self.document)

    def _repr_html_(self) -> str:
        """A notebook's table: one row per design, then the requirements."""
        return summaries.comparison_html(self.document)

    def save(self, directory: str | Path, figures: bool = True) -> list[Path]:
        """Write ``comparison.json``, ``comparison.csv``, ``comparison.md``
        and (``figures``) the overlay figures into ``directory``.

        Returns
        -------
        list of Path
            The files written.
        """

        directory = Path(directory)
        remove_stale_report(directory)
        written = [
            atomic_write_text(directory / "comparison.json", to_json(self.document)),
            atomic_write_text(directory / "comparison.csv", comparison_csv(self.document)),
            atomic_write_text(directory / "comparison.md", comparison_markdown(self.document)),
        ]
        if figures:
            from designer.plots.comparison import comparison_figures

            written += comparison_figures(self, directory)
        return written

# --------------------------------------------------------------------------
# computing


def compare(problems: list[Problem], *, samples: int | None = None) -> ComparisonResult:
    """Simulate designs in their scenarios and put them side by side.

    Parameters
    ----------
    problems : list of designer.problem.Problem
        The designs: problem files or ``design.toml`` files of ``designer
        solve``, loaded with :func:`designer.load_problem`. Each is run in
        every scenario of its own ``[scenarios]`` section.

    Returns
    -------
    ComparisonResult
        ``document["designs"][i]`` holds ``name`` (the problem name, made
        unique by its file, :func:`design_names`), ``file``,
        ``mechanism``, ``criteria``, ``margin`` [m], ``scenarios`` (one
        entry per scenario, see :func:`scenario_entry`) and
        ``robustness`` (:func:`robustness`).

    Raises
    ------
    ProblemError
        No design given, or a file that is not a valid problem.
    """
    problems = [as_problem(p) for p in problems]
    if not problems:
        raise ProblemError("", "compare needs at least one design (a problem file or a design.toml)")
    criteria = list(dict.fromkeys(c for p in problems for c in p.clearance.criteria))
    designs, runs = [], []
    for problem, name in zip(problems, design_names(problems)):
        entry, design_runs = design_entry(problem, name, criteria)
        if samples is not None:
            entry["contact_probability"] = contact_probability(problem, samples)
        designs.append(entry)
        runs += design_runs
    document = {"criteria": criteria, "units": UNITS, "designs": designs}
    document["requirements"] = requirements.of_comparison(document)
    return ComparisonResult(list(problems), document, runs)

def contact_probability(problem, samples: int) -> dict | None:
    """P(contact) of a design under its ``[dispersions]`` (None without):
    ``samples``, ``seed``, ``criteria``, ``margin`` [m], ``collisions``,
    ``p_contact`` and its exact 95 % interval ``ci95``."""
    if problem.dispersions is None:
        return None
    doc = montecarlo(problem, samples=samples, worst=0, progress=False).document
    return {"samples": doc["samples"], "seed": doc["seed"], "criteria": doc["criteria"],
            "margin": doc["margin"], "collisions": doc["collisions"], "p_contact": doc["p_collision"],
            "ci95": doc["ci95"]}


def probability_text(design: dict) -> str | None:
    """One line: a design's P(contact) and its interval, or None."""
    p = design.get("contact_probability")
    if p is None:
        return None
    lo, hi = p["ci95"]
    return (f"`{design['name']}`: P(contact) = {p['p_contact']:.4g} ({p['collisions']} of "
            f"{p['samples']}), 95 % interval [{lo:.4g}, {hi:.4g}]")


def design_names(problems: list) -> list[str]:
    """Problem names; a name given by several files is followed by the
    shortest end of each file's path that tells them apart, unless that is
    the name's own file (``config-a-thruster-design (design.toml)`` beside
    ``config-a-thruster-design`` of ``config-a-thruster-design.toml``), and
    the same file given twice is numbered ``name [2]``."""
    names = []
    for p in problems:
        twins = [q for q in problems if q.name == p.name]
        tail = _file_tail(p, twins) if len(twins) > 1 else f"{p.name}.toml"
        names.append(p.name if tail == f"{p.name}.toml" else f"{p.name} ({tail})")
    seen: dict[str, int] = {}
    for i, name in enumerate(names):
        seen[name] = seen.get(name, 0) + 1
        if seen[name] > 1:
            names[i] = f"{name} [{seen[name]}]"
    return names


def _file_tail(problem, twins: list) -> str:
    """The fewest last parts of ``problem``'s file path that no other file
    of ``twins`` ends with (the whole path when none does)."""
    parts = Path(str(problem.source)).parts
    others = [o for o in (Path(str(q.source)).parts for q in twins) if o != parts]
    for k in range(1, len(parts) + 1):
        tail = parts[-k:]
        if all(o[-k:] != tail for o in others):
            return str(Path(*tail))
    return str(Path(*parts)) if parts else str(problem.source)

def design_entry(problem, name: str, criteria: list[str]) -> tuple[dict, list[Run]]:
    """One design simulated in each of its scenarios.

    Parameters
    ----------
    problem : designer.problem.Problem
    name : str
        Its name in the comparison.
    criteria : list of str
        Every criterion of the comparison (those the design does not
        evaluate come out as None).

    Returns
    -------
    (dict, list of Run)
        The design's entry of the document and its histories.
    """
    entries, runs = [], []
    for values in scenario_section.expand(problem):
        sim = simulate(problem, values=values)
        entries.append(scenario_entry(sim, values, criteria))
        runs.append(run_histories(sim, name, entries[-1]))
    entry = {"name": name, "file": str(problem.source), "mechanism": problem.mechanism.type,
             "criteria": list(problem.clearance.criteria), "margin": problem.clearance.margin,
             "scenarios": entries}
    entry["robustness"] = robustness(entry)
    return entry, runs

def scenario_entry(sim, values: dict, criteria: list[str]) -> dict:
    """The comparison's numbers of one simulation.

    Parameters
    ----------
    sim : designer.simulation.run.SimulationResult
    values : dict
        The scenario's parameter values (key path -> value).
    criteria : list of str

    Returns
    -------
    dict
        ``label``, ``values``, ``outcome``, ``window`` [s];
        ``min_clearance``: criterion -> {``value`` [m], ``time`` [s],
        ``strapon``} or None; ``contact`` (:func:`first_contact`);
        ``core_moment``: {``peak``, ``rms``} [N m], None values when not
        modelled; ``impulse`` [N s] and ``spring_energy`` [J] (None when
        the mechanism has none); ``final`` (:func:`final_motion`);
        ``permissible_excursion`` (:func:`permissible_excursion`);
        ``core_attitude_error_deg``: the core's peak attitude error under
        its ``[core.control]`` loop [deg], None under ideal control.
    """
    s = sim.summary
    effort = mechanism_effort(sim)
    return {
        "label": scenario_section.label(values),
        "values": dict(values),
        "outcome": s["outcome"],
        "window": s["duration"],
        "min_clearance": least_clearances(s, criteria),
        "contact": first_contact(s),
        "core_moment": core_moment(sim),
        "impulse": effort["impulse"],
        "spring_energy": effort["spring_energy"],
        "final": final_motion(s),
        "permissible_excursion": permissible_excursion(s),
        "core_attitude_error_deg": (s["core"].get("control") or {}).get("attitude_error_peak_deg"),
    }

def least_clearances(summary: dict, criteria: list[str]) -> dict:
    """Minimum clearance of each criterion over the separating strap-ons.

    Parameters
    ----------
    summary : dict
        ``summary.json`` of a simulation.
    criteria : list of str

    Returns
    -------
    dict
        Criterion -> {``value`` [m], ``time`` [s], ``strapon``} for the
        criteria the simulation evaluated (the first strap-on on a tie),
        None for the others.
    """
    out = {}
    separating = [e for e in summary["strapons"] if e["separating"]]
    for name in criteria:
        if name not in summary["criteria"]:
            out[name] = None
            continue
        e = min(separating, key=lambda e: e["min_clearance"][name])
        out[name] = {"value": e["min_clearance"][name], "time": e["min_clearance_time"][name],
                     "strapon": e["number"]}
    return out

def first_contact(summary: dict) -> dict | None:
    """The earliest contact of any separating strap-on, or None.

    Returns
    -------
    dict or None
        {``strapon``, ``criterion``, ``time`` [s], ``location``}.
    """
    hits = [(e["contact"]["time"], e["number"], e["contact"]) for e in summary["strapons"]
            if e["separating"] and e["contact"] is not None]
    if not hits:
        return None
    t, j, c = min(hits, key=lambda h: (h[0], h[1]))
    return {"strapon": j, "criterion": c["criterion"], "time": t, "location": c["location"]}

def core_moment(sim) -> dict:
    """Peak and RMS magnitude of the mechanism's moment on the core [N m].

    The peak is ``summary.json``'s (maximum over the disturbance nodes);
    the RMS is :func:`moment_rms`. Both are None for a black box, which
    models the mechanism's effect on the strap-ons but not its reaction on
    the core; thrusters have none (docs/conventions.md §2), so theirs are 0.
    """
    if sim.problem.mechanism.type == "black_box":
        return {"peak": None, "rms": None}
    return {"peak": sim.summary["core"]["peak_disturbance_moment_magnitude"],
            "rms": moment_rms(sim.trajectory_solution, sim.disturbance_times)}

def mechanism_effort(sim) -> dict:
    """The mechanism's impulse [N s] and stored spring energy [J] of a run
    (None for what its type does not have), from the parameter vector the
    simulation used."""
    traj = sim.trajectory_solution
    model, p = traj.model, traj.p
    kind = model.mechanism
    impulse = energy = None
    if kind == "thrusters":
        impulse = thruster_impulse(model, p, traj.end)
    elif kind == "black_box":
        impulse = black_box_impulse(model, p)
    else:
        energy = spring_energy(model, p)
    return {"impulse": impulse, "spring_energy": energy}

def final_motion(summary: dict) -> list[dict]:
    """Each separating strap-on's motion at the end of the window:
    ``strapon``, ``radial_velocity`` relative to the core's centre of mass
    along its X_S2 [m/s] and body ``rates`` [rad/s] (``summary.json``)."""
    return [{"strapon": e["number"], "radial_velocity": e["final"]["radial_velocity"],
             "rates": list(e["final"]["rates"])}
            for e in summary["strapons"] if e["separating"]]

def permissible_excursion(summary: dict) -> dict:
    """The core's minimum permissible attitude excursion over the window
    (paper Eqs. 20-23, ``summary.json``): ``min_deg`` [deg], ``time`` [s]
    and ``strapon``, all None when unlimited."""
    core = summary["core"]
    return {"min_deg": core.get("permissible_excursion_min_deg"),
            "time": core.get("permissible_excursion_min_time"),
            "strapon": core.get("permissible_excursion_strapon")}

def robustness(design: dict) -> dict:
    """A design's worst minimum clearance over its scenarios and criteria.

    Returns
    -------
    dict
        ``worst_min_clearance`` [m], the ``criterion`` and ``scenario``
        (label) where it occurs, ``margin`` [m] and ``robustness_margin``
        = worst minimum clearance - margin [m] (negative: some scenario
        misses the margin).
    """
    worst = min(((sc["min_clearance"][c]["value"], c, sc["label"])
                 for sc in design["scenarios"] for c in design["criteria"]),
                key=lambda w: w[0])
    return {"worst_min_clearance": worst[0], "criterion": worst[1], "scenario": worst[2],
            "margin": design["margin"], "robustness_margin": worst[0] - design["margin"]}

def run_histories(sim, name: str, entry: dict) -> Run:
    """The histories of one simulation drawn by the overlay figures."""
    cols = [j - 1 for j in sim.problem.separating]
    clearance = {c: (h.times, h.clearance[:, cols].min(axis=1)) for c, h in sim.clearances.items()}
    moment = None
    if entry["core_moment"]["peak"] is not None:
        moment = (sim.disturbance_times, moment_magnitude(sim.disturbance))
    return Run(name, entry["label"], sim.problem.clearance.margin, clearance, moment)

# --------------------------------------------------------------------------
# tables


def csv_columns(criteria: list[str]) -> list[str]:
    """Header of ``comparison.csv`` (units in the names)."""
    cols = ["design", "file", "mechanism", "scenario", "outcome", "margin_m"]
    for c in criteria:
        cols += [f"min_clearance_{c}_m", f"min_clearance_{c}_time_s", f"min_clearance_{c}_strapon"]
    cols += ["contact_strapon", "contact_criterion", "contact_time_s", "contact_location",
             "core_moment_peak_Nm", "core_moment_rms_Nm", "impulse_Ns", "spring_energy_J",
             "final_radial_velocity_min_m_s", "final_radial_velocity_max_m_s"]
    for i in (1, 2, 3):
        cols += [f"final_rate_w{i}_min_rad_s", f"final_rate_w{i}_max_rad_s"]
    cols += ["final_rate_magnitude_max_rad_s", "permissible_excursion_min_deg",
             "permissible_excursion_time_s", "permissible_excursion_strapon",
             "design_worst_min_clearance_m", "design_robustness_margin_m",
             "core_attitude_error_peak_deg"]
    return cols

def table_rows(document: dict) -> list[dict]:
    """One flat row per design x scenario, keyed by :func:`csv_columns`
    (None where a design lacks the quantity)."""
    rows = []
    for d in document["designs"]:
        for sc in d["scenarios"]:
            rows.append(_row(document["criteria"], d, sc))
    return rows

def _row(criteria: list[str], design: dict, sc: dict) -> dict:
    row = {"design": design["name"], "file": design["file"], "mechanism": design["mechanism"],
           "scenario": sc["label"], "outcome": sc["outcome"], "margin_m": design["margin"]}
    for c in criteria:
        m = sc["min_clearance"][c] or {}
        row[f"min_clearance_{c}_m"] = m.get("value")
        row[f"min_clearance_{c}_time_s"] = m.get("time")
        row[f"min_clearance_{c}_strapon"] = m.get("strapon")
    contact = sc["contact"] or {}
    row.update({"contact_strapon": contact.get("strapon"),
                "contact_criterion": contact.get("criterion"),
                "contact_time_s": contact.get("time"), "contact_location": contact.get("location"),
                "core_moment_peak_Nm": sc["core_moment"]["peak"],
                "core_moment_rms_Nm": sc["core_moment"]["rms"],
                "impulse_Ns": sc["impulse"], "spring_energy_J": sc["spring_energy"]})
    vr = [f["radial_velocity"] for f in sc["final"]]
    rates = np.array([f["rates"] for f in sc["final"]])
    row["final_radial_velocity_min_m_s"], row["final_radial_velocity_max_m_s"] = min(vr), max(vr)
    for i in (1, 2, 3):
        row[f"final_rate_w{i}_min_rad_s"] = float(rates[:, i - 1].min())
        row[f"final_rate_w{i}_max_rad_s"] = float(rates[:, i - 1].max())
    row["final_rate_magnitude_max_rad_s"] = float(np.linalg.norm(rates, axis=1).max())
    exc = sc["permissible_excursion"]
    row.update({"permissible_excursion_min_deg": exc["min_deg"],
                "permissible_excursion_time_s": exc["time"],
                "permissible_excursion_strapon": exc["strapon"],
                "design_worst_min_clearance_m": design["robustness"]["worst_min_clearance"],
                "design_robustness_margin_m": design["robustness"]["robustness_margin"],
                "core_attitude_error_peak_deg": sc.get("core_attitude_error_deg")})
    return row

def comparison_csv(document: dict) -> str:
    """``comparison.csv``: one row per design x scenario, empty cells for
    missing quantities."""
    cols = csv_columns(document["criteria"])
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(cols)
    for row in table_rows(document):
        writer.writerow([_csv_cell(row[c]) for c in cols])
    return buf.getvalue()

def _csv_cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.10g}"
    return str(v)

def _num(v, fmt: str, unit: str = "") -> str:
    """A table cell: below the noise of ``unit`` as 0 (:mod:`designer.results.numbers`)."""
    return plain(v, unit, fmt, MISSING)

def _span(lo, hi, fmt: str, unit: str = "") -> str:
    """``lo`` or ``lo to hi`` when the strap-ons differ in the shown digits."""
    a, b = _num(lo, fmt, unit), _num(hi, fmt, unit)
    return a if a == b else f"{a} to {b}"

def _contact_text(c: dict | None) -> str:
    if c is None:
        return "none"
    return f"strap-on {c['strapon']}, {c['criterion']}, {c['location']} at {c['time']:.4f} s"

def markdown_header(criteria: list[str]) -> list[str]:
    """Column titles of the markdown table (units in parentheses)."""
    return (["design", "mechanism", "scenario", "outcome"]
            + [f"{c} min clearance (m) at t (s)" for c in criteria]
            + ["first contact (clearance < margin)", "peak core moment (N m)", "RMS core moment (N m)",
               "impulse (N s)", "spring energy (J)", "final radial velocity (m/s)",
               "final pitch rate w3 (rad/s)", "min permissible core excursion (deg)",
               CONTROL_COLUMN])

def markdown_cells(criteria: list[str], row: dict) -> list[str]:
    """One row of the markdown table as text cells."""
    cells = [f"`{row['design']}`", row["mechanism"], row["scenario"], row["outcome"]]
    for c in criteria:
        v = row[f"min_clearance_{c}_m"]
        cells.append(MISSING if v is None else f"{v:.4f} at {row[f'min_clearance_{c}_time_s']:.4f}")
    contact = None if row["contact_time_s"] is None else {
        "strapon": row["contact_strapon"], "criterion": row["contact_criterion"],
        "location": row["contact_location"], "time": row["contact_time_s"]}
    cells += [_contact_text(contact), _num(row["core_moment_peak_Nm"], ".4g", "N m"),
              _num(row["core_moment_rms_Nm"], ".4g", "N m"), _num(row["impulse_Ns"], ".6g", "N s"),
              _num(row["spring_energy_J"], ".6g", "J"),
              _span(row["final_radial_velocity_min_m_s"], row["final_radial_velocity_max_m_s"], ".3f", "m/s"),
              _span(row["final_rate_w3_min_rad_s"], row["final_rate_w3_max_rad_s"], ".4f", "rad/s"),
              _num(row["permissible_excursion_min_deg"], ".3f", "deg"),
              "ideal control" if row["core_attitude_error_peak_deg"] is None
              else _num(row["core_attitude_error_peak_deg"], ".4g", "deg")]
    return cells

CONTROL_COLUMN = "peak core attitude error (deg)"
"""The markdown table's column of the core's loop (docs/control.md), left out
when every design has ideal control."""

MOMENT_COLUMNS = ("peak core moment (N m)", "RMS core moment (N m)")
"""The markdown table's core-moment columns, left out when every run's
moment is zero or not modelled (:func:`markdown_table`)."""

ZERO_MOMENTS_NOTE = ("The mechanism's moment on the core is zero (side thrusters) or not "
                     "modelled (black box) in every run: its columns are left out.")


def markdown_table(document: dict) -> tuple[list[str], list[list[str]], bool]:
    """Header and text cells of the markdown table, and whether the
    core-moment columns were left out: they are when no run puts a moment
    above :data:`~designer.model.metrics.ZERO_MOMENT` on the core (no
    columns of zeros)."""
    crit = document["criteria"]
    rows = table_rows(document)
    header = markdown_header(crit)
    cells = [markdown_cells(crit, row) for row in rows]
    zero = all(row["core_moment_peak_Nm"] is None or row["core_moment_peak_Nm"] < ZERO_MOMENT
               for row in rows)
    ideal = all(row["core_attitude_error_peak_deg"] is None for row in rows)
    drop = (MOMENT_COLUMNS if zero else ()) + ((CONTROL_COLUMN,) if ideal else ())
    if drop:
        keep = [i for i, h in enumerate(header) if h not in drop]
        header = [header[i] for i in keep]
        cells = [[c[i] for i in keep] for c in cells]
    return header, cells, zero


def robustness_text(design: dict) -> str:
    """One line: a design's robustness margin and where its worst case is."""
    r = design["robustness"]
    return (f"`{design['name']}`: {r['robustness_margin']:+.3g} m (worst minimum clearance "
            f"{r['worst_min_clearance']:.4f} m, {r['criterion']}, {r['scenario']}; "
            f"margin {r['margin']:g} m)")

def comparison_markdown(document: dict) -> str:
    """``comparison.md``: a GitHub pipe table (one header row) of every
    design x scenario, then one robustness line per design."""
    header, cells, zero = markdown_table(document)
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for row in cells:
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in row) + " |")
    note = ("Minimum clearances over the separating strap-ons and the window; outcome and "
            "first contact against each design's own margin (docs/conventions.md §5); "
            f"{MISSING}: the design does not have the quantity."
            + (" " + ZERO_MOMENTS_NOTE if zero else ""))
    title = ("Robustness margin (worst minimum clearance over the design's scenarios and "
             "criteria, minus its margin):")
    lines += ["", note, "", title, ""]
    lines += [f"- {robustness_text(d)}" for d in document["designs"]]
    probabilities = [t for t in map(probability_text, document["designs"]) if t]
    if probabilities:
        lines += ["", "Probability of contact under each design's [dispersions] (Monte Carlo, "
                      "exact binomial interval):", ""] + [f"- {t}" for t in probabilities]
    return "\n".join(lines) + "\n"

def print_comparison(document: dict, out: Path) -> None:
    """The comparison on the terminal, then where it was written: each
    design's file, then one row per design x scenario (the scenario by its
    values, :func:`~designer.results.labels.short_label`), units in the
    column titles and values below their noise as 0
    (:mod:`designer.results.numbers`)."""
    for line in comparison_lines(document):
        print(line)
    print(f"  written to {out}/")


def comparison_lines(document: dict) -> list[str]:
    """The lines :func:`print_comparison` prints, without the folder."""
    crit = document["criteria"]
    designs = document["designs"]
    runs = sum(len(d["scenarios"]) for d in designs)
    out = [f"comparison of {len(designs)} designs, {runs} runs"]
    width = max(len(d["name"]) for d in designs)
    out += [f"  {d['name']:<{width}}  {d['mechanism']:<10} {d['file']}" for d in designs]
    rows = [(d, sc, short_label(sc["values"] or {})) for d in designs for sc in d["scenarios"]]
    scen = max(len("scenario"), *(len(r[2]) for r in rows))
    columns = [(f"{c} (m)", "m", ".4f") for c in crit] + [
        ("peak M (N m)", "N m", ".4g"), ("RMS M (N m)", "N m", ".4g"),
        ("impulse (N s)", "N s", ".6g"), ("energy (J)", "J", ".6g")]
    cw = [max(10, len(title)) for title, _, _ in columns]
    out.append(f"  {'design':<{width}}  {'scenario':<{scen}}  {'outcome':<10}"
               + "".join(f" {title:>{w}}" for (title, _, _), w in zip(columns, cw)))
    for d, sc, text in rows:
        row = _row(crit, d, sc)
        keys = [f"min_clearance_{c}_m" for c in crit] + [
            "core_moment_peak_Nm", "core_moment_rms_Nm", "impulse_Ns", "spring_energy_J"]
        cells = "".join(f" {plain(row[k], unit, spec, MISSING):>{w}}"
                        for k, (_, unit, spec), w in zip(keys, columns, cw))
        out.append(f"  {d['name']:<{width}}  {text:<{scen}}  {sc['outcome']:<10}{cells}")
    for d in designs:
        out.append(f"  robustness {robustness_text(d).replace('`', '')}")
        if probability_text(d):
            out.append(f"  {probability_text(d).replace('`', '')}")
    out += requirements.lines(document.get("requirements") or [])
    return out

__all__ = ["ComparisonResult", "Run", "compare", "print_comparison"]
