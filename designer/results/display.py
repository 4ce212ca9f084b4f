"""How a result shows itself in a console and a notebook: a one-line
``repr`` of at most :data:`MAX_REPR` characters, and a small HTML table of
its key numbers for ``_repr_html_`` (every cell escaped, the markup well
formed).
"""

from __future__ import annotations

from collections.abc import Iterable
from html import escape

from designer.results.requirements import cells

MAX_REPR = 299
"""The longest one-line ``repr`` of a result (a name of any length is cut)."""


def one_line(kind: str, body: str) -> str:
    """``<kind body>`` on one line, cut to :data:`MAX_REPR` characters with
    "..." (a long problem name, many designs).

    Parameters
    ----------
    kind : str
        The class name (``DesignResult``).
    body : str
        The key numbers, each with its unit.
    """
    text = " ".join(f"<{kind} {body}>".split())
    return text if len(text) <= MAX_REPR else text[:MAX_REPR - 4] + "...>"


def key_values(title: str, rows: Iterable[tuple[str, str]]) -> str:
    """A bold title and a two-column table of ``(quantity, value)`` rows."""
    body = "".join(f"<tr><th style=\"text-align:left\">{escape(k)}</th><td>{escape(v)}</td></tr>"
                   for k, v in rows)
    return f"<p><b>{escape(title)}</b></p><table>{body}</table>"


def table(header: list[str], rows: Iterable[list[str]]) -> str:
    """A table with one header row and text cells."""
    head = "".join(f"<th>{escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{escape(c)}</td>" for c in row) + "</tr>" for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def requirements_table(rows: list[dict]) -> str:
    """The requirements of a result document (failed first, as it holds
    them): verdict, requirement, value, margin; empty without any."""
    if not rows:
        return ""
    return table(["", "requirement", "value", "margin", "where"], (cells(r) for r in rows))


__all__ = ["MAX_REPR", "key_values", "one_line", "requirements_table", "table"]
