"""``designer report RESULTS_DIR``: one self-contained HTML page of a
results folder.

The page summarises whatever results of this tool the folder holds — a
simulation (``summary.json``), a design (``design.json``, ``design.toml``),
an envelope (``envelope.json``), a comparison (``comparison.json``,
or ``.csv``) or a Monte Carlo run (``montecarlo.json``, ``worst/``)
— one section per kind: a headline verdict, the key numbers as small
tables (units in the headers) and every figure of the folder embedded as a
base64 data URI. Nothing on the page points outside it (no scripts, fonts,
style sheets or links), so the file can be mailed, archived or printed.

The page only reads saved results (never live solver objects); a key that
a document lacks is skipped, one it has but the page does not know is
ignored.

>>> import designer
>>> designer.report("results/config-a-example1-case1")     # doctest: +SKIP
PosixPath('results/config-a-example1-case1/report.html')
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import math
import os
import re
import stat
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import jinja2
import markupsafe

from designer.model.metrics import ZERO_FORCE, ZERO_MOMENT
from designer.problem.scenarios import label as scenario_label
from designer.problem.units import path_text
from designer.results.files import REPORT_NAME, TIMING_FILE, atomic_write_text, merge_timings
from designer.studies import compare
from designer.version import __version__

_MIME = {".png": "image/png", ".gif": "image/gif"}

_CAPTIONS = {
    "clearance": "Clearance histories of every criterion, with the margin and the first contact",
    "zone": "No-collision zone in the plane of tilt and radial position (paper Fig. 2)",
    "tips": "Loci of the pairs of tips (paper Fig. 3)",
    "projection": "Two-plane projection of the falling strap-ons (paper Fig. 4)",
    "excursion": "Permissible attitude excursion of the core (paper Fig. 5)",
    "snapshots": "Planar snapshots of the falling strap-on (paper Fig. 6)",
    "separation": "Animation of the separation",
    "core_disturbance": "Force and moment of the mechanism on the core",
    "design_variables": "Design variables: start and optimum within their bounds",
    "design_clearance": "Re-simulated clearance of the optimum, per scenario and criterion",
    "design_core_moment": "Moment of the mechanism on the core, per scenario",
    "design_comparison": "Starting design against the optimum, every scenario",
    "envelope": "Specification envelope: no-collision boundaries, common safe region, "
                "box and ellipse (paper Fig. 7)",
    "envelope_fields": "Minimum clearance over the window, per scenario",
    "envelope_regions": "Safe region of each scenario with the common region and the specification",
    "envelope_verification": "Verification of the box and the ellipse by single-case re-simulation",
    "comparison_clearance": "Clearance of every design and scenario, least over the separating "
                            "strap-ons, per criterion",
    "comparison_core_moment": "Moment of the mechanism on the core, every design and scenario",
    "montecarlo_sobol": "Sobol indices of the least clearance and of contact per tolerance",
}
"""Captions of the figures this tool writes, by file stem; other figures get
their file name in words."""

_OBJECTIVE_UNITS = {"total_impulse": "N s", "core_moment_peak": "N m", "core_moment_rms": "N m",
                    "spring_energy": "J", "max_min_clearance": "m"}

class _Html(str):
    """Text that is already HTML: inserted as is, never escaped again."""

def _e(value) -> str:
    """Escaped text of ``value`` (an :class:`_Html` passes unchanged)."""
    return value if isinstance(value, _Html) else html.escape(str(value))

# --- numbers -----------------------------------------------------------------------------------

def _fmt(value, spec: str | None = None) -> str:
    """Text of a number, list or map from a JSON document.

    Parameters
    ----------
    value : object
        None gives an em dash, booleans "yes"/"no"; numbers use ``spec``
        (default: integers as they are, other numbers ``.4g``); lists and
        maps are formatted element by element.
    spec : str, optional
        Format specification of the numbers (``".4f"``).
    """
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, float)):
        if isinstance(value, float) and not math.isfinite(value):
            return str(value)
        if spec is None:
            return str(value) if isinstance(value, int) else format(value, ".4g")
        return format(value, spec)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_fmt(v, spec) for v in value) + "]"
    if isinstance(value, dict):
        return ", ".join(f"{k} = {_fmt(v, spec)}" for k, v in value.items())
    return str(value)

def _values_text(values) -> str:
    """A scenario's values (``{"key.path": number}``) as text; "nominal" if none."""
    if not values:
        return "nominal"
    if not isinstance(values, dict):
        return _fmt(values)
    try:  # the key paths with their units, as in the figures
        return scenario_label({str(k): float(v) for k, v in values.items()})
    except (KeyError, TypeError, ValueError):  # not key paths of a problem, or not numbers
        return ", ".join(f"{k} = {_fmt(v, 'g')}" for k, v in values.items())

def _timing_pairs(timing) -> list:
    """Rows of a ``timing_s`` map: durations in s, rates (``*_per_s``) per second."""
    if not isinstance(timing, dict):
        return []
    pairs = []
    for k, v in timing.items():
        if not _is_number(v):
            continue
        if k.endswith("_per_s"):
            pairs.append((f"{k[:-len('_per_s')].replace('_', ' ')} per second", v))
        else:
            pairs.append((f"time: {k.replace('_', ' ')} (s)", v))
    return pairs

def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)

# --- HTML pieces -------------------------------------------------------------------------------

def _p(text, cls: str | None = None) -> str:
    """A paragraph of escaped ``text``."""
    attr = f' class="{cls}"' if cls else ""
    return f"<p{attr}>{_e(text)}</p>"

def _h3(text) -> str:
    return f"<h3>{_e(text)}</h3>"

def _verdict(text, good: bool | None) -> str:
    """The headline of a section: green when ``good``, red when not,
    neutral when None."""
    cls = "verdict" + {True: " good", False: " bad", None: ""}[good]
    return f'<p class="{cls}">{_e(text)}</p>'

def _table(headers: list, rows: list[list], align: list[str] | None = None) -> str:
    """An HTML table.

    Parameters
    ----------
    headers : list
        Column headers (text, units in parentheses).
    rows : list of list
        Cells: text or :class:`_Html`; numbers should be formatted already
        (:func:`_fmt`), but bare numbers are formatted with it.
    align : list of str, optional
        CSS text alignment per column (``"left"``, ``"right"``, ``"center"``);
        default: right for cells that read as numbers.
    """
    if not rows:
        return ""
    head = "".join(f"<th>{_e(h)}</th>" for h in headers)
    body = []
    for row in rows:
        cells = []
        for j, cell in enumerate(row):
            text = _fmt(cell) if not isinstance(cell, str) else cell
            style = ""
            if align is not None and j < len(align) and align[j]:
                style = f' style="text-align: {align[j]}"'
            elif _looks_numeric(text):
                style = ' class="num"'
            cells.append(f"<td{style}>{_e(text)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><thead><tr>{head}</tr></thead><tbody>{''.join(body)}</tbody></table>"

_NUMERIC = re.compile(r"^[-+−]?(\d[\d,]*\.?\d*|\.\d+)([eE][-+]?\d+)?( ?%)?$")


def _looks_numeric(text: str) -> bool:
    return bool(_NUMERIC.match(text.strip()))

def _given(value, spec: str) -> str | None:
    """``value`` formatted with ``spec`` if it is a number, else None
    (skipped by :func:`_kv_table`)."""
    return _fmt(value, spec) if _is_number(value) else None

def _zero_or(value, zero: float):
    """A magnitude below ``zero`` (rounding noise of a symmetric ring, or
    none at all) as the word "zero", else the value."""
    if _is_number(value) and abs(value) < zero:
        return f"zero (below {zero:.0e})".replace("e-0", "e-")
    return value

def _kv_table(pairs: list[tuple[str, object]]) -> str:
    """A two-column table of (quantity with unit, value); None values skipped."""
    rows = [[k, v if isinstance(v, str) else _fmt(v)] for k, v in pairs if v is not None]
    return _table(["quantity", "value"], rows)

def _records_table(records: list, specs: dict | None = None, labels: dict | None = None) -> str:
    """A table of a list of flat maps, one row each.

    Parameters
    ----------
    records : list of dict
        The rows; the columns are the union of their keys in order of
        appearance, nested values shown as text.
    specs : dict, optional
        Number format per key (:func:`_fmt`).
    labels : dict, optional
        Column header per key (with its unit); default the key in words.
    """
    records = [r for r in records if isinstance(r, dict)]
    keys: list[str] = []
    for r in records:
        keys += [k for k in r if k not in keys]
    specs, labels = specs or {}, labels or {}
    rows = [[_fmt(r.get(k), specs.get(k)) if k in r else "" for k in keys] for r in records]
    return _table([labels.get(k, str(k).replace("_", " ")) for k in keys], rows)

# --- figures -----------------------------------------------------------------------------------

def _caption(path: Path) -> str:
    """Caption of a figure from its file name."""
    words = _CAPTIONS.get(path.stem) or path.stem.replace("_", " ").replace("-", " ").capitalize()
    return f"{words} ({path.name})"

def _regular(path: Path) -> bool:
    """A regular file of the results folder itself: not a symlink, nor in a
    symlinked subfolder (a results folder is untrusted input: a link named
    comparison.md could point at any file of the machine)."""
    try:
        return (stat.S_ISREG(os.lstat(path).st_mode) and not path.parent.is_symlink())
    except OSError:
        return False


def _read_bytes(path: Path) -> bytes:
    """The bytes of a regular file, refusing a symlink even if one is put
    in its place after :func:`_regular` said yes (O_NOFOLLOW)."""
    if not _regular(path):
        raise FileNotFoundError(f"{path}: not a regular file of the results folder")
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    with os.fdopen(fd, "rb") as fh:
        if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
            raise FileNotFoundError(f"{path}: not a regular file")
        return fh.read()


def _read_text(path: Path) -> str:
    return _read_bytes(path).decode("utf-8")


def _figure(path: Path) -> str:
    """A figure embedded as a base64 data URI, with its caption."""
    data = base64.b64encode(_read_bytes(path)).decode("ascii")
    caption = _caption(path)
    return (f'<figure><img src="data:{_MIME[path.suffix.lower()]};base64,{data}" '
            f'alt="{_e(caption)}"><figcaption>{_e(caption)}</figcaption></figure>')

def _figures(paths: list[Path]) -> str:
    if not paths:
        return ""
    return _h3("Figures") + "".join(_figure(p) for p in paths)

_FIGURE_ORDER = {stem: k for k, stem in enumerate(_CAPTIONS)}


def _figure_key(path: Path) -> tuple[int, str]:
    """Sort key of figures: the usual order of this tool's figures, then by name."""
    return _FIGURE_ORDER.get(path.stem, len(_FIGURE_ORDER)), path.name

# --- reading -----------------------------------------------------------------------------------

def _read_json(path: Path) -> dict:
    """A JSON document of the folder; {} when the file does not exist."""
    if not _regular(path):
        return {}
    doc = json.loads(_read_text(path))
    if not isinstance(doc, dict):
        raise TypeError(f"{path.name}: not a JSON object")
    timing = path.parent / TIMING_FILE  # the run times, kept apart from the document
    if _regular(timing):
        try:
            times = json.loads(_read_text(timing)).get(path.name)
        except (ValueError, AttributeError):
            times = None
        if isinstance(times, dict):
            doc = merge_timings(doc, times)
    return doc

def _toml_description(folder: Path) -> str | None:
    """``[problem] description`` of the first problem file in the folder
    (``design.toml``, or a Monte Carlo run's ``worst/*.toml``)."""
    for path in sorted(folder.glob("*.toml")) + sorted(folder.glob("*/*.toml")):
        try:
            desc = tomllib.loads(_read_text(path)).get("problem", {}).get("description")
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, AttributeError):
            continue
        if isinstance(desc, str) and desc.strip():
            return desc.strip()
    return None

# --- simulation --------------------------------------------------------------------------------

def _separating(doc: dict) -> list[dict]:
    return [s for s in doc.get("strapons", []) if isinstance(s, dict) and s.get("separating", True)]

def _first_contact(doc: dict) -> tuple[dict, dict] | None:
    """(strap-on, contact) of the earliest contact of a simulation, or None."""
    found = [(s["contact"]["time"], i, s, s["contact"]) for i, s in enumerate(_separating(doc))
             if isinstance(s.get("contact"), dict) and _is_number(s["contact"].get("time"))]
    if not found:
        return None
    # times equal to round-off (symmetric strap-ons): the lower-numbered one
    _, _, strapon, contact = min(found, key=lambda f: (round(f[0], 9), f[1]))
    return strapon, contact

def _least_clearance(doc: dict) -> tuple[float, str, dict] | None:
    """(clearance, criterion, strap-on) of the least minimum clearance."""
    found = [(v, c, s) for s in _separating(doc) for c, v in (s.get("min_clearance") or {}).items()
             if _is_number(v)]
    return min(found, key=lambda f: f[0]) if found else None

def _simulation_verdict(doc: dict) -> str:
    outcome = str(doc.get("outcome", "unknown"))
    first = _first_contact(doc)
    if first is not None:
        strapon, c = first
        return _verdict(f"{outcome.upper()}: first contact at t = {_fmt(c['time'], '.4f')} s, "
                        f"strap-on {strapon.get('number', '?')}, {c.get('location', '?')} "
                        f"({c.get('criterion', '?')} criterion)", False)
    least = _least_clearance(doc)
    text = outcome.upper()
    if least is not None:
        v, crit, s = least
        t = (s.get("min_clearance_time") or {}).get(crit)
        text += (f": least clearance {_fmt(v, '.4f')} m ({crit} criterion, strap-on "
                 f"{s.get('number', '?')}" + (f", t = {_fmt(t, '.4f')} s" if _is_number(t) else "")
                 + f"), margin {_fmt(doc.get('margin'), 'g')} m")
    return _verdict(text, {"clear": True, "collision": False}.get(outcome))

def _settings_line(doc: dict, extra: tuple[str, ...] = ()) -> str:
    """One line of a document's criteria, margin and window."""
    bits = []
    if doc.get("criteria"):
        bits.append("criteria " + ", ".join(map(str, doc["criteria"])))
    if _is_number(doc.get("margin")):
        bits.append(f"margin {_fmt(doc['margin'], 'g')} m")
    if _is_number(doc.get("duration")):
        bits.append(f"window {_fmt(doc['duration'], 'g')} s")
    bits += list(extra)
    return _p("Settings: " + "; ".join(bits) + ".") if bits else ""

def _strapon_table(doc: dict) -> str:
    strapons = _separating(doc)
    crits = list(doc.get("criteria") or (strapons[0].get("min_clearance", {}) if strapons else []))
    headers = ["strap-on", "azimuth (deg)"]
    for c in crits:
        headers += [f"{c} min (m)", f"{c} at t (s)"]
    headers.append("first contact")
    rows = []
    for s in strapons:
        row = [_fmt(s.get("number")), _fmt(s.get("azimuth_deg"), "g")]
        for c in crits:
            row += [_fmt((s.get("min_clearance") or {}).get(c), ".4f"),
                    _fmt((s.get("min_clearance_time") or {}).get(c), ".4f")]
        c = s.get("contact")
        row.append(f"{c.get('location', '?')} at {_fmt(c.get('time'), '.4f')} s ({c.get('criterion', '?')})"
                   if isinstance(c, dict) else "none")
        rows.append(row)
    return _h3("Minimum clearance per separating strap-on") + _table(headers, rows)

def _contacts_table(doc: dict) -> str:
    rows = [[_fmt(s.get("number")), crit, _fmt(c.get("time"), ".4f"), _fmt(c.get("location"))]
            for s in _separating(doc) for crit, c in (s.get("contacts") or {}).items()
            if isinstance(c, dict)]
    if not rows:
        return ""
    return (_h3("First contact per criterion")
            + _table(["strap-on", "criterion", "time (s)", "location"], rows))

def _final_table(doc: dict) -> str:
    rows = []
    for s in _separating(doc):
        f = s.get("final")
        if not isinstance(f, dict):
            continue
        rows.append([_fmt(s.get("number")), _fmt(f.get("radial_velocity"), ".4g"),
                     _fmt(f.get("velocity_relative_S"), ".4g"), _fmt(f.get("rates"), ".4g"),
                     _fmt(f.get("angles_deg"), ".4g"),
                     _fmt(s.get("permissible_excursion_min_deg"), ".4g"),
                     _fmt(s.get("permissible_excursion_min_time"), ".4f")])
    if not rows:
        return ""
    return (_h3("End of the window")
            + _table(["strap-on", "radial velocity (m/s)", "velocity rel. S (m/s)",
                      "rates (rad/s)", "angles θ1, θ2, θ3 (deg)", "least permissible excursion (deg)",
                      "at t (s)"], rows))

def _core_table(doc: dict) -> str:
    core = doc.get("core") or {}
    integ = doc.get("integration") or {}
    table = _kv_table([
        ("peak mechanism moment on the core (N m)",
         _zero_or(core.get("peak_disturbance_moment_magnitude"), ZERO_MOMENT)),
        ("peak mechanism force on the core (N)",
         _zero_or(core.get("peak_disturbance_force_magnitude"), ZERO_FORCE)),
        ("least permissible core excursion (deg)", core.get("permissible_excursion_min_deg")),
        ("least permissible core excursion at t (s)",
         _given(core.get("permissible_excursion_min_time"), ".4f")),
        ("least permissible core excursion set by strap-on", core.get("permissible_excursion_strapon")),
        ("integration steps", integ.get("steps")),
        ("position error bound (m)", integ.get("position_error_estimate_m")),
        ("integration method", integ.get("method")),
    ])
    return _h3("Core and integration") + table if table else ""

def _events_table(doc: dict) -> str:
    events = doc.get("events")
    if not isinstance(events, list) or not events:
        return ""
    return _h3("Events") + _records_table(events, {"time": ".4f"}, {"time": "time (s)"})

def _simulation(folder: Path, doc: dict) -> list[str]:
    """Body of the simulation section (``summary.json``)."""
    if not doc:
        return [_p("summary.json is missing: only the trajectory and figures are here.", "warning")]
    attached = [str(s.get("number")) for s in doc.get("strapons", [])
                if isinstance(s, dict) and not s.get("separating", True)]
    extra = (f"attached strap-ons {', '.join(attached)}",) if attached else ()
    return [_simulation_verdict(doc), _settings_line(doc, extra), _strapon_table(doc),
            _contacts_table(doc), _final_table(doc), _core_table(doc), _events_table(doc)]

# --- design ------------------------------------------------------------------------------------

def _design_verdict(doc: dict) -> str:
    status = str(doc.get("status", "unknown"))
    verified = doc.get("verified")
    text = f"{status.upper()}, " + {True: "verified by simulation",
                                    False: "NOT verified by simulation"}.get(verified, "verification unknown")
    obj = doc.get("objective")
    if isinstance(obj, dict):
        unit = _OBJECTIVE_UNITS.get(obj.get("name"))
        text += (f": objective {obj.get('name', '?')}"
                 + (f" ({obj['scenario']} scenario)" if obj.get("scenario") else "")
                 + f" = {_fmt(obj.get('value'), '.6g')}" + (f" {unit}" if unit else ""))
    if doc.get("violated"):
        text += "; violated: " + _fmt(doc["violated"])
    return _verdict(text, status == "optimal" and verified is True)

def _variables_table(doc: dict) -> str:
    variables = doc.get("variables")
    if not isinstance(variables, dict) or not variables:
        return ""
    bounds = doc.get("bounds") or {}
    active = ((doc.get("sensitivity") or {}).get("bounds")) or {}
    rows = []
    for path, value in variables.items():
        lo, hi = (bounds.get(path) or [None, None])[:2]
        side = (active.get(path) or {}).get("active")
        rows.append([path, _fmt(value, ".6g"), _fmt(lo, "g"), _fmt(hi, "g"), side or ""])
    return (_h3("Design variables (SI units of each key path)")
            + _table(["key path", "optimum", "lower", "upper", "active bound"], rows))

def _design_scenarios_table(doc: dict) -> str:
    scenarios = [s for s in doc.get("scenarios") or [] if isinstance(s, dict)]
    if not scenarios:
        return ""
    crits = list(doc.get("criteria") or scenarios[0].get("min_clearance_nlp", {}))
    headers = ["scenario"]
    for c in crits:
        headers += [f"{c} NLP (m)", f"{c} re-simulated (m)"]
    # a thruster design's moment on the core is zero in every scenario: no column of zeros
    moment = any(_is_number(s.get("peak_core_moment_sim")) and s["peak_core_moment_sim"] >= ZERO_MOMENT
                 for s in scenarios)
    headers += ["margin kept"] + (["peak core moment (N m)"] if moment else [])
    rows = []
    for s in scenarios:
        row = [_values_text(s.get("values"))]
        for c in crits:
            row += [_fmt((s.get("min_clearance_nlp") or {}).get(c), ".6f"),
                    _fmt((s.get("min_clearance_sim") or {}).get(c), ".6f")]
        row += [_fmt(s.get("margin_kept_sim"))]
        if moment:
            row += [_fmt(s.get("peak_core_moment_sim"), ".4g")]
        rows.append(row)
    note = "" if moment else _p("The mechanism's moment on the core is zero in every scenario.")
    return _h3("Scenarios: least clearance of the optimum") + _table(headers, rows) + note

def _solver_table(doc: dict) -> str:
    solver = doc.get("solver") or {}
    tr = solver.get("transcription") or {}
    sens = doc.get("sensitivity") or {}
    obj = doc.get("objective") or {}
    unit = _OBJECTIVE_UNITS.get(obj.get("name"), "objective unit")
    scheme = (f"{tr.get('scheme', '?')}, degree {tr.get('degree', '?')}, "
              f"{tr.get('intervals', '?')} intervals") if tr else None
    table = _kv_table([
        (f"d(objective)/d(margin) ({unit} per m)", _given(sens.get("objective_per_margin"), ".5g")),
        ("solver", solver.get("name")),
        ("return status", solver.get("return_status")),
        ("iterations", solver.get("iterations")),
        ("wall time (s)", solver.get("wall_time_s")),
        ("transcription", scheme),
    ])
    return _h3("Solver and sensitivity") + table if table else ""

def _mesh_table(doc: dict) -> str:
    history = doc.get("mesh_history")
    if not isinstance(history, list) or len(history) < 1:
        return ""
    return (_h3("Mesh refinement")
            + _records_table(history, {"objective": ".6g", "worst_clearance_sim": ".6f"},
                             {"worst_clearance_sim": "worst re-simulated clearance (m)"}))

def _design_toml(folder: Path) -> str:
    path = folder / "design.toml"
    if not _regular(path):
        return ""
    return (f"<details><summary>design.toml: the problem with the optimum filled in</summary>"
            f"<pre>{_e(_read_text(path))}</pre></details>")

def _design(folder: Path, doc: dict) -> list[str]:
    """Body of the design section (``design.json``, ``design.toml``)."""
    head = ([_design_verdict(doc), _settings_line(doc)] if doc
            else [_p("design.json is missing: only the designed problem file is here.", "warning")])
    return head + [_reliability(doc), _variables_table(doc), _design_scenarios_table(doc),
                   _solver_table(doc), _mesh_table(doc), _design_toml(folder)]


def _reliability(doc: dict) -> str:
    """The probabilistic requirement, its certificate and the loop's history."""
    rel = doc.get("reliability")
    if not isinstance(rel, dict):
        return ""
    cert = rel.get("certificate") or {}
    verdict = _verdict(
        f"P(contact) <= {_fmt(rel.get('max_probability'), '.3g')} at "
        f"{_fmt(100 * rel.get('confidence', 0), '.0f')} % confidence: "
        + ("CERTIFIED" if rel.get("certified") else "NOT CERTIFIED")
        + (f" by {cert.get('failures')} contacts in {cert.get('samples')} fresh samples, upper bound "
           f"{_fmt(cert.get('upper_bound'), '.3g')}" if cert else ""), bool(rel.get("certified")))
    price = rel.get("price") or {}
    rows = [{"iteration": h.get("iteration"), "beta": h.get("beta"), "objective": h.get("objective"),
             "samples": h.get("samples"), "contacts": h.get("failures"), "estimate": h.get("estimate"),
             "upper bound": h.get("upper_bound")} for h in rel.get("history") or [] if isinstance(h, dict)]
    return (_h3("Reliability") + verdict
            + _kv_table([("objective", _fmt(price.get("objective"), ".6g")),
                         ("scenario-robust objective", _fmt(price.get("scenario_robust"), ".6g")),
                         ("price of reliability (relative)", _fmt(price.get("relative"), "+.2%"))])
            + _records_table(rows, {"beta": ".4g", "objective": ".6g", "estimate": ".3g",
                                    "upper bound": ".3g"}))

# --- envelope ----------------------------------------------------------------------------------

def _axis_names(doc: dict) -> list[str]:
    return [str(a.get("path", f"axis {k + 1}")) if isinstance(a, dict) else f"axis {k + 1}"
            for k, a in enumerate(doc.get("axes") or [])]

def _envelope_verdict(doc: dict) -> str:
    spec = doc.get("specification") or {}
    names = _axis_names(doc)
    box, ell = spec.get("box"), spec.get("ellipse")
    if not isinstance(box, dict) and not isinstance(ell, dict):
        return _verdict(f"No specification ({spec.get('status', 'none')})", False)
    bits = []
    if isinstance(box, dict) and box.get("center") is not None:
        bits.append("box " + ", ".join(
            f"{n} = {_fmt(c, '.4g')} ± {_fmt(w, '.4g')}"
            for n, c, w in zip(names, box["center"], box.get("half_width") or [])))
    if isinstance(ell, dict) and ell.get("center") is not None:
        bits.append("ellipse centre (" + ", ".join(_fmt(c, ".4g") for c in ell["center"]) + ")"
                    + (", half-extent " + ", ".join(f"± {_fmt(h, '.4g')}" for h in ell["half_extent"])
                       if ell.get("half_extent") else ""))
    verified = spec.get("verified")
    status = {True: "Specification verified", False: "Specification NOT verified"}.get(
        verified, "Specification")
    worst = spec.get("worst_clearance")
    tail = f" (worst re-simulated clearance {_fmt(worst, '.4f')} m)" if _is_number(worst) else ""
    return _verdict(f"{status}: " + "; ".join(bits) + tail, verified)

def _axes_table(doc: dict) -> str:
    rows = []
    for a in doc.get("axes") or []:
        if not isinstance(a, dict):
            continue
        values = a.get("values") or []
        rng = f"{_fmt(min(values), 'g')} to {_fmt(max(values), 'g')}" if values else "—"
        rows.append([_fmt(a.get("path")), _fmt(a.get("label", "")), rng, _fmt(len(values))])
    return _h3("Axes") + _table(["key path", "label", "range", "points"], rows) if rows else ""

def _envelope_scenarios_table(doc: dict) -> str:
    rows = [[_fmt(s.get("label") or _values_text(s.get("values"))),
             _fmt(100 * s["safe_fraction"], ".1f") if _is_number(s.get("safe_fraction")) else "—"]
            for s in doc.get("scenarios") or [] if isinstance(s, dict)]
    if _is_number(doc.get("common_safe_fraction")):
        rows.append(["safe in every scenario", _fmt(100 * doc["common_safe_fraction"], ".1f")])
    return _h3("Scenarios") + _table(["scenario", "safe share of the grid (%)"], rows) if rows else ""

def _specification_table(doc: dict) -> str:
    spec = doc.get("specification") or {}
    names = _axis_names(doc)
    rows = []
    for name in ("box", "ellipse"):
        shape = spec.get(name)
        if not isinstance(shape, dict):
            continue
        check = (spec.get("verification") or {}).get(name) or {}
        half = shape.get("half_width") if name == "box" else shape.get("half_extent")
        cells = [f"{_fmt(c, '.4g')} ± {_fmt(h, '.4g')}" for c, h in
                 zip(shape.get("center") or [], half or [])]
        cells += [""] * (len(names) - len(cells))
        rows.append([name, *cells[:len(names)], _fmt(check.get("verified", shape.get("verified"))),
                     _fmt(check.get("worst_clearance"), ".4f"),
                     _fmt(check.get("worst_interior_batch"), ".4f"), _fmt(check.get("simulations")),
                     _fmt(check.get("scale"), ".3g")])
    headers = ["shape", *[f"{n} (centre ± half-width)" for n in names], "verified",
               "worst re-simulated clearance (m)", "worst inside, batch (m)", "re-simulations",
               "scale of the optimum"]
    return _h3("Specification") + _table(headers, rows) if rows else ""

def _envelope_run_table(doc: dict) -> str:
    timing = doc.get("timing_s") or {}
    batch = doc.get("batch") or {}
    table = _kv_table([("cases", doc.get("cases")), ("batch step (s)", batch.get("max_step_s")),
                       ("threads", batch.get("threads")),
                       *_timing_pairs(timing)])
    return _h3("Run") + table if table else ""

def _envelope(folder: Path, doc: dict) -> list[str]:
    """Body of the envelope section (``envelope.json``)."""
    return [_envelope_verdict(doc), _settings_line(doc), _axes_table(doc),
            _envelope_scenarios_table(doc), _specification_table(doc), _envelope_run_table(doc)]

# --- comparison --------------------------------------------------------------------------------

_CODE = re.compile(r"`([^`]+)`")


def _inline(text: str) -> _Html:
    """Escaped text with `code` spans (the comparison's design names) rendered."""
    return _Html(_CODE.sub(r"<code>\1</code>", html.escape(text)))


def _csv_table(path: Path) -> str:
    """HTML table of a CSV file (first row the header)."""
    rows = [r for r in csv.reader(io.StringIO(_read_text(path), newline="")) if r]
    return _table(rows[0], rows[1:]) if rows else ""

def _comparison(folder: Path, doc: dict) -> list[str]:
    """Body of the comparison section: the table and robustness margins of
    ``comparison.json``, rendered by the same functions that write
    ``comparison.md`` (or ``comparison.csv`` alone when the document has no
    scenarios)."""
    designs = [d for d in doc.get("designs") or [] if isinstance(d, dict)]
    names = [str(d["name"]) for d in designs if d.get("name")]
    head = [_verdict(f"{len(designs)} designs compared" + (": " + ", ".join(names) if names else ""),
                     None)] if designs else []
    if designs and all(isinstance(d.get("scenarios"), list) for d in designs):
        titles, cells, zero = compare.markdown_table({**doc, "criteria": list(doc.get("criteria") or [])})
        header = [_inline(h) for h in titles]
        rows = [[_inline(c) for c in row] for row in cells]
        margins = "".join(f"<li>{_inline(compare.robustness_text(d))}</li>" for d in designs)
        note = [_p(compare.ZERO_MOMENTS_NOTE)] if zero else []
        return head + [_table(header, rows), *note, _h3("Robustness margin"), f"<ul>{margins}</ul>"]
    table = folder / "comparison.csv"
    if _regular(table):
        return head + [_csv_table(table)]
    return head + [_p("No comparison table to show.", "warning")]


# --- Monte Carlo -------------------------------------------------------------------------------

def _interval(ci) -> str | None:
    if isinstance(ci, (list, tuple)) and len(ci) == 2 and all(map(_is_number, ci)):
        return f"{_fmt(ci[0], '.4g')} to {_fmt(ci[1], '.4g')}"
    return None

def _montecarlo_verdict(doc: dict) -> str:
    p = doc.get("p_collision")
    text = f"P(collision) = {_fmt(p, '.4g')}"
    ci = _interval(doc.get("ci95"))
    if ci:
        text += f", 95 % interval {ci}"
    counts = []
    if _is_number(doc.get("collisions")):
        counts.append(f"{doc['collisions']} collisions")
    if _is_number(doc.get("samples")):
        counts.append(f"in {doc['samples']} samples")
    if counts:
        text += ": " + " ".join(counts)
    good = None if not _is_number(p) else p == 0
    return _verdict(text, good)

def _per_criterion_table(doc: dict) -> str:
    per = doc.get("per_criterion")
    if not isinstance(per, dict) or not per:
        return ""
    rows = [[c, _fmt(v.get("collisions")), _fmt(v.get("p_collision"), ".4g"),
             _interval(v.get("ci95")) or "—"] for c, v in per.items() if isinstance(v, dict)]
    return _h3("Per criterion") + _table(["criterion", "collisions", "P(collision)",
                                          "95 % interval"], rows)

def _quantile_rows(quantiles, spec: str) -> list[list[str]]:
    def key(item):
        try:
            return float(item[0])
        except ValueError:
            return math.inf

    if not isinstance(quantiles, dict):
        return []
    return [[str(q), _fmt(v, spec)] for q, v in sorted(quantiles.items(), key=key)]

def _clearance_quantiles_table(doc: dict) -> str:
    rows = _quantile_rows(doc.get("min_clearance_quantiles"), ".4f")
    return (_h3("Minimum clearance over the window: quantiles")
            + _table(["quantile", "minimum clearance (m)"], rows)) if rows else ""

def _core_moment_table(doc: dict) -> str:
    peak = doc.get("core_moment_peak")
    if not isinstance(peak, dict):
        return ""
    if _is_number(peak.get("max")) and peak["max"] < ZERO_MOMENT:  # thrusters: none on the core
        return _p("The mechanism's moment on the core is zero in every sample.")
    rows = [["mean", _fmt(peak.get("mean"), ".4g")], ["standard deviation", _fmt(peak.get("std"), ".4g")]]
    rows = [r for r in rows if r[1] != "—"]
    rows += [[f"quantile {q}", v] for q, v in _quantile_rows(peak.get("quantiles"), ".4g")]
    return _h3("Peak mechanism moment on the core") + _table(["statistic", "moment (N m)"], rows) \
        if rows else ""

def _dispersions_table(doc: dict) -> str:
    rows = []
    for d in doc.get("dispersions") or []:
        if isinstance(d, dict):
            params = {k: v for k, v in d.items() if k not in ("path", "distribution")}
            rows.append([_fmt(path_text(str(d.get("path")))), _fmt(d.get("distribution")),
                         _fmt(params, "g")])
    return (_h3("Dispersions (SI units of each key path)")
            + _table(["key path", "distribution", "parameters"], rows)) if rows else ""

def _worst_table(folder: Path, doc: dict) -> str:
    rows = []
    for w in doc.get("worst_cases") or []:
        if not isinstance(w, dict):
            continue
        file = w.get("file")
        missing = bool(file) and not _regular(folder / str(file))
        rows.append([_fmt(w.get("sample")), _fmt(file) + (" (missing)" if missing else ""),
                     _fmt(w.get("batch_min_clearance"), ".4f"),
                     _fmt(w.get("simulated_min_clearance"), ".4f"), _fmt(w.get("outcome"))])
    return (_h3("Worst cases, re-simulated")
            + _table(["sample", "problem file", "batch min clearance (m)",
                      "simulated min clearance (m)", "outcome"], rows)) if rows else ""

def _montecarlo_run_table(doc: dict) -> str:
    timing = doc.get("timing_s")
    pairs = [("seed", doc.get("seed")), *_timing_pairs(timing)]
    table = _kv_table(pairs)
    return _h3("Run") + table if table else ""

def _montecarlo(folder: Path, doc: dict) -> list[str]:
    """Body of the Monte Carlo section (``montecarlo.json``, ``worst/``)."""
    return [_montecarlo_verdict(doc), _settings_line(doc), _per_criterion_table(doc),
            _clearance_quantiles_table(doc), _core_moment_table(doc), _dispersions_table(doc),
            _worst_table(folder, doc), _montecarlo_run_table(doc)]

# --- the page ----------------------------------------------------------------------------------

@dataclass(frozen=True)
class _Kind:
    """A kind of result: its files and how its section is built."""

    key: str
    title: str
    document: str  # the JSON document read for the section ("" none)
    markers: tuple[str, ...]  # files whose presence means the folder holds this kind
    owns: Callable[[str], bool]  # figure file stems belonging to this kind
    build: Callable[[Path, dict], list[str]]

    def present(self, folder: Path) -> bool:
        return any(_regular(folder / m) for m in self.markers)

_SIMULATION_FIGURES = {"clearance", "zone", "tips", "projection", "excursion", "snapshots",
                       "separation", "core_disturbance"}

KINDS = (
    _Kind("simulation", "Simulation", "summary.json", ("summary.json", "trajectory.csv"),
          lambda stem: stem in _SIMULATION_FIGURES, _simulation),
    _Kind("design", "Design", "design.json", ("design.json", "design.toml"),
          lambda stem: stem.startswith("design"), _design),
    _Kind("envelope", "Envelope", "envelope.json", ("envelope.json",),
          lambda stem: stem.startswith("envelope"), _envelope),
    _Kind("comparison", "Comparison", "comparison.json",
          ("comparison.md", "comparison.csv", "comparison.json"),
          lambda stem: stem.startswith("comparison"), _comparison),
    _Kind("montecarlo", "Monte Carlo", "montecarlo.json", ("montecarlo.json",),
          lambda stem: stem.startswith(("montecarlo", "mc_")), _montecarlo),
)
"""The results this tool writes, in the order of the page."""


def _assign_figures(folder: Path, kinds: list[_Kind]) -> tuple[dict[str, list[Path]], list[Path]]:
    """Figures of the folder by kind: each to the first kind that owns its
    name, or to the only kind present; the rest returned apart."""
    figures = sorted(p for p in folder.iterdir()
                     if _regular(p) and p.suffix.lower() in _MIME and not p.name.startswith("."))
    by_kind: dict[str, list[Path]] = {k.key: [] for k in kinds}
    other = []
    for path in figures:
        owner = next((k for k in kinds if k.owns(path.stem)), kinds[0] if len(kinds) == 1 else None)
        (by_kind[owner.key] if owner else other).append(path)
    for kind in kinds:
        by_kind[kind.key].sort(key=_figure_key)
    return by_kind, other

def _section(kind: _Kind, folder: Path, figures: list[Path]) -> tuple[str, dict]:
    """HTML of one kind's section, and its document ({} if unreadable)."""
    try:
        doc = _read_json(folder / kind.document) if kind.document else {}
        body = kind.build(folder, doc)
    except (OSError, ValueError, KeyError, TypeError, AttributeError, IndexError) as exc:
        doc, body = {}, [_p(f"The {kind.title.lower()} files could not be summarised "
                            f"({type(exc).__name__}: {exc}).", "warning")]
    html_ = "".join(body) + _figures(figures)
    return f'<section id="{kind.key}"><h2>{_e(kind.title)}</h2>{html_}</section>', doc

def _file_size(n: int) -> str:
    """A size in bytes as text (kB = 1000 B)."""
    if n < 1000:
        return f"{n} B"
    return f"{n / 1e3:.1f} kB" if n < 1e6 else f"{n / 1e6:.2f} MB"

def _requirements_section(docs: list[dict]) -> str:
    """The sign-off table at the top of the page: every requirement the
    problem file states against its value (``requirements`` of each
    document, designer.results.requirements), failed first."""
    rows = [r for d in docs for r in (d.get("requirements") or [])]
    if not rows:
        return ""
    failed = sum(r["pass"] is False for r in rows)
    undecided = sum(r["pass"] is None for r in rows)
    head = (f"{failed} of {len(rows)} requirements FAILED" if failed else
            f"every requirement met ({len(rows)})" if not undecided else
            f"{len(rows) - undecided} of {len(rows)} requirements met, {undecided} without a limit")
    cells = [[{True: "pass", False: "FAIL", None: "—"}[r["pass"]], r["name"],
              _fmt(r["value"]) if not isinstance(r["value"], str) else r["value"], r["unit"] or "",
              "" if r["margin"] is None else _fmt(r["margin"]), r.get("where") or ""] for r in rows]
    return (f'<section id="requirements"><h2>Requirements</h2>'
            f'{_verdict(head, False if failed else (None if undecided else True))}'
            f'{_table(["", "requirement", "value", "unit", "margin", "where"], cells)}</section>')


def _files_section(folder: Path, skip: Path) -> str:
    """The folder's files (subfolders included, hidden files left out)."""
    rows = []
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder)
        if not _regular(path) or any(part.startswith(".") for part in rel.parts):
            continue
        if path.resolve() == skip:
            continue
        rows.append([rel.as_posix(), _file_size(path.stat().st_size)])
    return (f'<section id="files"><h2>Files</h2>'
            f'{_table(["file", "size"], rows, ["left", "right"])}</section>')

def _title(folder: Path, docs: list[dict]) -> str:
    """The problem name(s) of the documents, else the folder's name."""
    names = list(dict.fromkeys(str(d["problem"]) for d in docs if d.get("problem")))
    return ", ".join(names) or folder.resolve().name

def _description(folder: Path, docs: list[dict]) -> str | None:
    """The problem's description, from a document or the folder's TOML."""
    return next((d["description"] for d in docs
                 if isinstance(d.get("description"), str) and d["description"].strip()),
                None) or _toml_description(folder)


def _generated_on() -> str:
    """Today's date, or that of ``SOURCE_DATE_EPOCH`` (the reproducible-builds
    convention), so that regenerated bundled reports do not drift."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    when = datetime.fromtimestamp(int(epoch), timezone.utc) if epoch else datetime.now(timezone.utc)
    return when.strftime("%Y-%m-%d")


_TEMPLATES = jinja2.Environment(loader=jinja2.PackageLoader("designer.reports", "."),
                                autoescape=True, keep_trailing_newline=True,
                                undefined=jinja2.StrictUndefined)


def render(folder: str | Path, *, skip: Path | None = None) -> str:
    """The HTML page of a results folder.

    Parameters
    ----------
    folder : str or Path
        The results folder.
    skip : Path, optional
        A file left out of the page's file list (the page itself).

    Returns
    -------
    str
        The page.

    Raises
    ------
    FileNotFoundError
        When ``folder`` is not a folder or holds no result of this tool.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise FileNotFoundError(f"{folder}: no such results folder")
    kinds = [k for k in KINDS if k.present(folder)]
    if not kinds:
        expected = ", ".join(dict.fromkeys(m for k in KINDS for m in k.markers))
        raise FileNotFoundError(f"{folder}: no result of designer here (expected one of {expected})")
    figures, other = _assign_figures(folder, kinds)
    sections, docs = [], []
    for kind in kinds:
        html_, doc = _section(kind, folder, figures[kind.key])
        sections.append(html_)
        docs.append(doc)
    signed = _requirements_section(docs)
    if signed:
        sections.insert(0, signed)
    if other:
        sections.append(f'<section id="figures"><h2>Other figures</h2>{_figures(other)}</section>')
    sections.append(_files_section(folder, (skip or folder / REPORT_NAME).resolve()))
    links = ([("requirements", "Requirements")] if signed else []) + \
        ([(k.key, k.title) for k in kinds] + ([("figures", "Other figures")] if other else [])
             + [("files", "Files")])
    css = (Path(__file__).parent / "report.css").read_text(encoding="utf-8")
    return _TEMPLATES.get_template("page.html.j2").render(
        title=_title(folder, docs), description=_description(folder, docs), folder=str(folder),
        generated=_generated_on(), version=__version__, links=links, css=markupsafe.Markup(css),
        sections=[markupsafe.Markup(s) for s in sections])

def report(folder: str | Path, out: str | Path | None = None) -> Path:
    """Write the self-contained HTML page of a results folder.

    Parameters
    ----------
    folder : str or Path
        A folder written by ``designer simulate``, ``solve``, ``envelope``,
        ``compare`` or ``montecarlo`` (several of them are fine).
    out : str or Path, optional
        The HTML file to write; default ``folder/report.html``.

    Returns
    -------
    Path
        The file written (atomically: a reader never sees half a page).

    Raises
    ------
    FileNotFoundError
        When ``folder`` is not a folder or holds no result of this tool;
        nothing is written then.
    """
    folder = Path(folder)
    path = Path(out) if out is not None else folder / REPORT_NAME
    return atomic_write_text(path, render(folder, skip=path.resolve()))
