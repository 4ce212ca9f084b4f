"""The comparison section of the report: the table and robustness margins
of ``comparison.json``, shaped by the same functions that write
``comparison.md`` (or ``comparison.csv`` alone when the document has no
scenarios), for ``comparison.html.j2``."""

from __future__ import annotations

import csv
import io
from pathlib import Path

from designer.reports.folder import read_text, regular
from designer.reports.text import code_pieces, verdict
from designer.studies import compare


def _csv(path: Path) -> dict:
    """Header and rows of a CSV file (the first row the header)."""
    rows = [r for r in csv.reader(io.StringIO(read_text(path), newline="")) if r]
    return {"headers": rows[0] if rows else [], "rows": rows[1:]}


def shape(folder: Path, doc: dict) -> dict:
    """The comparison section's context (``comparison.html.j2``).

    Parameters
    ----------
    folder : Path
        The results folder (its ``comparison.csv`` when the document has
        no scenarios).
    doc : dict
        ``comparison.json`` ({} when absent).

    Returns
    -------
    dict
        The ``verdict`` (None without designs), and either the ``table``
        of the document with its ``margins`` and ``note``, or the ``csv``
        table; cells with `code` spans as (text, is_code) pieces.
    """
    designs = [d for d in doc.get("designs") or [] if isinstance(d, dict)]
    names = [str(d["name"]) for d in designs if d.get("name")]
    out: dict = {"verdict": verdict(f"{len(designs)} designs compared"
                                    + (": " + ", ".join(names) if names else ""), None)
                 if designs else None, "table": None, "csv": None}
    if designs and all(isinstance(d.get("scenarios"), list) for d in designs):
        titles, cells, zero = compare.markdown_table({**doc, "criteria": list(doc.get("criteria") or [])})
        out["table"] = {"headers": [code_pieces(h) for h in titles],
                        "rows": [[code_pieces(c) for c in row] for row in cells]}
        out["note"] = compare.ZERO_MOMENTS_NOTE if zero else None
        out["margins"] = [code_pieces(compare.robustness_text(d)) for d in designs]
    elif regular(folder / "comparison.csv"):
        out["csv"] = _csv(folder / "comparison.csv")
    return out
