"""Writing results: every file goes to a temporary name first and is then
renamed, so a folder never holds a half-written result."""

from __future__ import annotations

import copy
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np


def atomic_write(path: Path, write) -> Path:
    """Create ``path`` atomically: ``write(tmp_name)`` fills a temporary
    file in the same folder, which is then renamed over ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    try:
        write(tmp)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)  # mkstemp makes 0600; results are for sharing
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path

def atomic_write_text(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically."""

    def write(tmp):
        with open(tmp, "w", encoding="utf-8", newline="") as fh:
            fh.write(text)

    return atomic_write(path, write)

def atomic_savefig(fig, path: Path) -> Path:
    """Save a matplotlib figure atomically."""
    return atomic_write(path, lambda tmp: fig.savefig(tmp, dpi=120, bbox_inches="tight"))

MAX_NULLS_LISTED = 50
"""Non-finite numbers listed one by one under ``null_values`` (then counted)."""


def to_json(document: dict, compact: bool = False) -> str:
    """JSON text of a result document (numpy scalars and arrays allowed);
    ``compact`` drops the indentation (large grids).

    NaN and inf are not JSON: each is written as ``null`` and listed, by
    key path, under ``"null_values"`` with what it was, so that the file
    stays valid JSON and a reader sees why a number is missing.
    """
    nulls: dict[str, str] = {}
    clean = _finite(document, "", nulls)
    if nulls:
        clean = {**clean, "null_values": {
            "reason": "not a finite number (NaN or inf), written as null",
            "values": nulls}}
    if compact:
        return json.dumps(clean, separators=(",", ":"), allow_nan=False) + "\n"
    return json.dumps(clean, indent=2, allow_nan=False) + "\n"

def _finite(o, path: str, nulls: dict):
    """``o`` with numpy values as Python ones and non-finite floats as None
    (recorded in ``nulls`` by key path)."""
    if isinstance(o, dict):
        return {k: _finite(v, f"{path}.{k}" if path else str(k), nulls) for k, v in o.items()}
    if isinstance(o, np.ndarray):
        bad = ~np.isfinite(o) if o.dtype.kind == "f" else np.zeros(o.shape, dtype=bool)
        if not bad.any():
            return o.tolist()
        # one entry per array (a grid may hold millions)
        nulls[path] = (f"{int(np.isnan(o).sum())} nan, {int(np.isinf(o).sum())} inf "
                       f"of {o.size} entries")
        cells = o.astype(object)
        cells[bad] = None
        return cells.tolist()
    if isinstance(o, (list, tuple)):
        return [_finite(v, f"{path}[{i}]", nulls) for i, v in enumerate(o)]
    if isinstance(o, np.generic):
        o = o.item()
    if isinstance(o, float) and not math.isfinite(o):
        if len(nulls) < MAX_NULLS_LISTED:
            nulls[path] = str(o)
        else:
            nulls["more"] = str(int(nulls.get("more", "0")) + 1)
        return None
    if o is None or isinstance(o, (str, int, float, bool)):
        return o
    raise TypeError(f"not JSON serialisable: {type(o).__name__} at {path}")

def trajectory_csv(times: np.ndarray, trajectory: np.ndarray, columns: list[str]) -> str:
    """``t,body,x1,...`` with one row per body per sample (docs/conventions.md §5)."""
    K, nb, _ = trajectory.shape
    lines = [",".join(["t", "body", *columns])]
    for k in range(K):
        for b in range(nb):
            vals = ",".join(f"{v:.12g}" for v in trajectory[k, b])
            lines.append(f"{times[k]:.12g},{b},{vals}")
    return "\n".join(lines) + "\n"


TIMING_KEYS = frozenset({"wall_time_s", "timing_s", "time_s"})
"""Keys of a result document that hold how long something took: written to
``timing.json`` beside the document, not into it, so that a rerun of the same
physics rewrites the document byte for byte (docs/conventions.md §5)."""

TIMING_FILE = "timing.json"


def split_timings(document: dict) -> tuple[dict, dict]:
    """``document`` without its :data:`TIMING_KEYS` entries (at any depth,
    in lists too), and those entries by dotted key path
    (``solver.wall_time_s``, ``mesh_history.0.wall_time_s``)."""
    timings: dict = {}

    def strip(o, path: str):
        if isinstance(o, dict):
            out = {}
            for k, v in o.items():
                where = f"{path}.{k}" if path else str(k)
                if k in TIMING_KEYS:
                    timings[where] = v
                else:
                    out[k] = strip(v, where)
            return out
        if isinstance(o, list):
            return [strip(v, f"{path}.{i}") for i, v in enumerate(o)]
        return o

    return strip(document, ""), timings


def merge_timings(document: dict, timings: dict) -> dict:
    """The inverse of :func:`split_timings`: ``document`` with the timing
    entries put back at their key paths (those whose parent is missing are
    skipped)."""

    out = copy.deepcopy(document)
    for path, value in timings.items():
        *parents, last = path.split(".")
        node = out
        try:
            for part in parents:
                node = node[int(part)] if isinstance(node, list) else node[part]
        except (KeyError, IndexError, ValueError, TypeError):
            continue
        if isinstance(node, dict):
            node[last] = value
    return out


def save_document(directory: Path, name: str, document: dict, compact: bool = False) -> list[Path]:
    """Write a result document ``name`` (e.g. ``design.json``) into
    ``directory`` without its timings, and the timings under ``name`` in
    ``timing.json`` (both atomically)."""
    directory = Path(directory)
    clean, timings = split_timings(document)
    written = [atomic_write_text(directory / name, to_json(clean, compact=compact))]
    if timings:
        path = directory / TIMING_FILE
        try:
            previous = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}
        except (OSError, ValueError):
            previous = {}
        if not isinstance(previous, dict):
            previous = {}
        previous[name] = timings
        written.append(atomic_write_text(path, to_json(previous)))
    return written


REPORT_NAME = "report.html"
"""The HTML report of a results folder (``designer report``)."""


def remove_stale_report(directory: Path) -> bool:
    """Remove ``directory``'s report.html, if any, before new results are
    written there: a report never describes other results than those
    beside it (``designer report DIR`` writes a fresh one). True when one
    was removed."""
    path = Path(directory) / REPORT_NAME
    if path.is_file() or path.is_symlink():
        path.unlink()
        return True
    return False

