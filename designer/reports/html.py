"""``designer report RESULTS_DIR``: one self-contained HTML page of a
results folder.

The page summarises whatever results of this tool the folder holds — a
simulation (``summary.json``), a design (``design.json``, ``design.toml``),
an envelope (``envelope.json``), a comparison (``comparison.json``,
or ``.csv``), a Monte Carlo run (``montecarlo.json``, ``worst/``) or a
rare-event estimate (``rare_event.json``)
— one section per kind: a headline verdict, the key numbers as small
tables (units in the headers) and every figure of the folder embedded as a
base64 data URI. Nothing on the page points outside it (no scripts, fonts,
style sheets or links), so the file can be mailed, archived or printed.

The page only reads saved results (never live solver objects); a key that
a document lacks is skipped, one it has but the page does not know is
ignored. This module assembles the page; the numbers of each kind are
shaped as text by its own module (``simulation``, ``design``,
``envelope``, ``comparison``, ``montecarlo``, ``rare_event``), and every piece of markup
is in the Jinja2 templates beside them (``page.html.j2``, one body
template per kind, the macros of ``macros.html.j2``).

>>> import designer
>>> designer.report("results/config-a-example1-case1")     # doctest: +SKIP
PosixPath('results/config-a-example1-case1/report.html')
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path

import jinja2
import markupsafe

from designer.reports import comparison, design, envelope, montecarlo, rare_event, simulation
from designer.reports.figures import embedded, figure_files, order
from designer.reports.folder import listing, read_json, regular, toml_description
from designer.reports.text import file_size, fmt, looks_numeric, verdict
from designer.results.files import REPORT_NAME, atomic_write_text
from designer.version import __version__


@dataclass(frozen=True)
class _Kind:
    """A kind of result: its files, and how its section is shaped."""

    key: str
    title: str
    document: str  # the JSON document read for the section ("" none)
    markers: tuple[str, ...]  # files whose presence means the folder holds this kind
    owns: Callable[[str], bool]  # figure file stems belonging to this kind
    shape: Callable[[Path, dict], dict]  # the context of the body template, ``<key>.html.j2``

    def present(self, folder: Path) -> bool:
        return any(regular(folder / m) for m in self.markers)


_SIMULATION_FIGURES = {"clearance", "zone", "tips", "projection", "excursion", "snapshots",
                       "separation", "core_disturbance", "core_control", "aerodynamic_loads"}

KINDS = (
    _Kind("simulation", "Simulation", "summary.json", ("summary.json", "trajectory.csv"),
          lambda stem: stem in _SIMULATION_FIGURES, simulation.shape),
    _Kind("design", "Design", "design.json", ("design.json", "design.toml"),
          lambda stem: stem.startswith("design"), design.shape),
    _Kind("envelope", "Envelope", "envelope.json", ("envelope.json",),
          lambda stem: stem.startswith("envelope"), envelope.shape),
    _Kind("comparison", "Comparison", "comparison.json",
          ("comparison.md", "comparison.csv", "comparison.json"),
          lambda stem: stem.startswith("comparison"), comparison.shape),
    _Kind("montecarlo", "Monte Carlo", "montecarlo.json", ("montecarlo.json",),
          lambda stem: stem.startswith(("montecarlo", "mc_")), montecarlo.shape),
    _Kind("rare_event", "Rare event", "rare_event.json", ("rare_event.json",),
          lambda stem: stem.startswith("rare_event"), rare_event.shape),
)
"""The results this tool writes, in the order of the page."""


def _assign_figures(folder: Path, kinds: list[_Kind]) -> tuple[dict[str, list[Path]], list[Path]]:
    """Figures of the folder by kind: each to the first kind that owns its
    name, or to the only kind present; the rest returned apart."""
    by_kind: dict[str, list[Path]] = {k.key: [] for k in kinds}
    other: list[Path] = []
    for path in figure_files(folder):
        owner = next((k for k in kinds if k.owns(path.stem)), kinds[0] if len(kinds) == 1 else None)
        (by_kind[owner.key] if owner else other).append(path)
    for kind in kinds:
        by_kind[kind.key].sort(key=order)
    return by_kind, other


def _section(kind: _Kind, folder: Path, figures: list[Path]) -> tuple[dict, dict]:
    """One kind's section for ``page.html.j2`` (``key``, ``title``,
    ``template``, ``body`` or ``error``, ``figures``), and its document
    ({} if unreadable)."""
    section: dict[str, object] = {"key": kind.key, "title": kind.title,
                                  "template": f"{kind.key}.html.j2", "body": None, "error": None}
    try:
        doc = read_json(folder / kind.document) if kind.document else {}
        section["body"] = kind.shape(folder, doc)
    except (OSError, ValueError, KeyError, TypeError, AttributeError, IndexError) as exc:
        doc = {}
        section["error"] = (f"The {kind.title.lower()} files could not be summarised "
                            f"({type(exc).__name__}: {exc}).")
    section["figures"] = [embedded(p) for p in figures]
    return section, doc


def _requirements(docs: list[dict]) -> dict | None:
    """The sign-off table at the top of the page: every requirement the
    problem file states against its value (``requirements`` of each
    document, designer.results.requirements), failed first; None if none."""
    rows = [r for d in docs for r in (d.get("requirements") or [])]
    if not rows:
        return None
    failed = sum(r["pass"] is False for r in rows)
    undecided = sum(r["pass"] is None for r in rows)
    head = (f"{failed} of {len(rows)} requirements FAILED" if failed else
            f"every requirement met ({len(rows)})" if not undecided else
            f"{len(rows) - undecided} of {len(rows)} requirements met, {undecided} without a limit")
    cells = [[{True: "pass", False: "FAIL", None: "—"}[r["pass"]], r["name"],
              fmt(r["value"]) if not isinstance(r["value"], str) else r["value"], r["unit"] or "",
              "" if r["margin"] is None else fmt(r["margin"]), r.get("where") or ""] for r in rows]
    return {"verdict": verdict(head, False if failed else (None if undecided else True)),
            "rows": cells}


def _title(folder: Path, docs: list[dict]) -> str:
    """The problem name(s) of the documents, else the folder's name."""
    names = list(dict.fromkeys(str(d["problem"]) for d in docs if d.get("problem")))
    return ", ".join(names) or folder.resolve().name


def _description(folder: Path, docs: list[dict]) -> str | None:
    """The problem's description, from a document or the folder's TOML."""
    return next((d["description"] for d in docs
                 if isinstance(d.get("description"), str) and d["description"].strip()),
                None) or toml_description(folder)


def _generated_on() -> str:
    """Today's date, or that of ``SOURCE_DATE_EPOCH`` (the reproducible-builds
    convention), so that regenerated bundled reports do not drift."""
    epoch = os.environ.get("SOURCE_DATE_EPOCH")
    when = datetime.fromtimestamp(int(epoch), timezone.utc) if epoch else datetime.now(timezone.utc)
    return when.strftime("%Y-%m-%d")


_TEMPLATES = jinja2.Environment(loader=jinja2.PackageLoader("designer.reports", "."),
                                autoescape=True, keep_trailing_newline=True,
                                undefined=jinja2.StrictUndefined)
_TEMPLATES.tests["numeric"] = looks_numeric  # a cell that reads as a number: right-aligned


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
        section, doc = _section(kind, folder, figures[kind.key])
        sections.append(section)
        docs.append(doc)
    files = [[name, file_size(size)]
             for name, size in listing(folder, (skip or folder / REPORT_NAME).resolve())]
    css = (Path(__file__).parent / "report.css").read_text(encoding="utf-8")
    return _TEMPLATES.get_template("page.html.j2").render(
        title=_title(folder, docs), description=_description(folder, docs), folder=str(folder),
        generated=_generated_on(), version=__version__, css=markupsafe.Markup(css),
        requirements=_requirements(docs), sections=sections,
        other_figures=[embedded(p) for p in other], files=files)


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
