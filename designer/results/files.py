"""Writing results: every file goes to a temporary name first and is then
renamed, so a folder never holds a half-written result."""

from __future__ import annotations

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
