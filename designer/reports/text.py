"""The numbers of a results document as the report's text: the shaping
that stays in Python while the page's markup lives in the templates."""

from __future__ import annotations

import math
import re

from designer.problem.scenarios import label as scenario_label


def is_number(value) -> bool:
    """True for an int or float that is not a bool."""
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def fmt(value, spec: str | None = None) -> str:
    """Text of a number, list or map from a JSON document.

    Parameters
    ----------
    value : object
        None gives an em dash, booleans "yes"/"no"; numbers use ``spec``
        (default: integers as they are, other numbers ``.4g``); lists and
        maps are formatted element by element.
    spec : str, optional
        Format specification of the numbers (``".4f"``).

    Returns
    -------
    str
        The text.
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
        return "[" + ", ".join(fmt(v, spec) for v in value) + "]"
    if isinstance(value, dict):
        return ", ".join(f"{k} = {fmt(v, spec)}" for k, v in value.items())
    return str(value)


def given(value, spec: str) -> str | None:
    """``value`` formatted with ``spec`` if it is a number, else None
    (a row :func:`pairs` leaves out)."""
    return fmt(value, spec) if is_number(value) else None


def zero_or(value, zero: float):
    """A magnitude below ``zero`` (rounding noise of a symmetric ring, or
    none at all) as the word "zero", else the value."""
    if is_number(value) and abs(value) < zero:
        return f"zero (below {zero:.0e})".replace("e-0", "e-")
    return value


def pairs(items: list[tuple[str, object]]) -> list[list[str]]:
    """Rows of a key/value table: (quantity with unit, value) with the
    values as text, the None values left out."""
    return [[k, v if isinstance(v, str) else fmt(v)] for k, v in items if v is not None]


def records(items: list, specs: dict | None = None, labels: dict | None = None) -> dict:
    """A table of a list of flat maps, one row each.

    Parameters
    ----------
    items : list of dict
        The rows; the columns are the union of their keys in order of
        appearance, nested values shown as text.
    specs : dict, optional
        Number format per key (:func:`fmt`).
    labels : dict, optional
        Column header per key (with its unit); default the key in words.

    Returns
    -------
    dict
        ``headers`` and ``rows`` (text) of the table.
    """
    items = [r for r in items if isinstance(r, dict)]
    keys: list[str] = []
    for r in items:
        keys += [k for k in r if k not in keys]
    specs, labels = specs or {}, labels or {}
    return {"headers": [labels.get(k, str(k).replace("_", " ")) for k in keys],
            "rows": [[fmt(r.get(k), specs.get(k)) if k in r else "" for k in keys] for r in items]}


def values_text(values) -> str:
    """A scenario's values (``{"key.path": number}``) as text; "nominal" if none."""
    if not values:
        return "nominal"
    if not isinstance(values, dict):
        return fmt(values)
    try:  # the key paths with their units, as in the figures
        return scenario_label({str(k): float(v) for k, v in values.items()})
    except (KeyError, TypeError, ValueError):  # not key paths of a problem, or not numbers
        return ", ".join(f"{k} = {fmt(v, 'g')}" for k, v in values.items())


def timing_pairs(timing) -> list[tuple[str, object]]:
    """Rows of a ``timing_s`` map: durations in s, rates (``*_per_s``) per second."""
    if not isinstance(timing, dict):
        return []
    out: list[tuple[str, object]] = []
    for k, v in timing.items():
        if not is_number(v):
            continue
        if k.endswith("_per_s"):
            out.append((f"{k[:-len('_per_s')].replace('_', ' ')} per second", v))
        else:
            out.append((f"time: {k.replace('_', ' ')} (s)", v))
    return out


def interval(ci) -> str | None:
    """A 95 % interval ``[low, high]`` as "low to high", or None."""
    if isinstance(ci, (list, tuple)) and len(ci) == 2 and all(map(is_number, ci)):
        return f"{fmt(ci[0], '.4g')} to {fmt(ci[1], '.4g')}"
    return None


def quantile_rows(quantiles, spec: str) -> list[list[str]]:
    """Rows (quantile, value) of a ``{"0.01": value}`` map, by quantile
    (keys that are no number last)."""
    def key(item):
        try:
            return float(item[0])
        except ValueError:
            return math.inf

    if not isinstance(quantiles, dict):
        return []
    return [[str(q), fmt(v, spec)] for q, v in sorted(quantiles.items(), key=key)]


def file_size(n: int) -> str:
    """A size in bytes as text (kB = 1000 B)."""
    if n < 1000:
        return f"{n} B"
    return f"{n / 1e3:.1f} kB" if n < 1e6 else f"{n / 1e6:.2f} MB"


_NUMERIC = re.compile(r"^[-+−]?(\d[\d,]*\.?\d*|\.\d+)([eE][-+]?\d+)?( ?%)?$")


def looks_numeric(cell) -> bool:
    """True when a table cell (text, or a list of ``(text, is_code)``
    pieces) reads as a number: the page right-aligns it."""
    text = cell if isinstance(cell, str) else "".join(f"`{t}`" if code else t for t, code in cell)
    return bool(_NUMERIC.match(text.strip()))


_CODE = re.compile(r"`([^`]+)`")


def code_pieces(text: str) -> list[tuple[str, bool]]:
    """``text`` split at its `code` spans (the comparison's design names):
    ``(piece, is_code)`` pairs, rendered by the templates."""
    pieces, at = [], 0
    for match in _CODE.finditer(text):
        pieces.append((text[at:match.start()], False))
        pieces.append((match.group(1), True))
        at = match.end()
    pieces.append((text[at:], False))
    return [p for p in pieces if p[0]]


def verdict(text: str, good: bool | None) -> dict:
    """The headline of a section: green when ``good``, red when not,
    neutral when None."""
    return {"text": text, "good": {True: True, False: False, None: None}[good]}


def settings(doc: dict, extra: tuple[str, ...] = ()) -> str:
    """One line of a document's criteria, margin and window ("" if none)."""
    bits = []
    if doc.get("criteria"):
        bits.append("criteria " + ", ".join(map(str, doc["criteria"])))
    if is_number(doc.get("margin")):
        bits.append(f"margin {fmt(doc['margin'], 'g')} m")
    if is_number(doc.get("duration")):
        bits.append(f"window {fmt(doc['duration'], 'g')} s")
    bits += list(extra)
    return "Settings: " + "; ".join(bits) + "." if bits else ""
