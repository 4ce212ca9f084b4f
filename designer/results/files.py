"""Writing results: every file goes to a temporary name first and is then
renamed, so a folder never holds a half-written result."""

from __future__ import annotations

import json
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

def to_json(document: dict, compact: bool = False) -> str:
    """JSON text of a result document (numpy scalars and arrays allowed);
    ``compact`` drops the indentation (large grids)."""

    def default(o):
        if isinstance(o, np.ndarray):
            return o.tolist()
        if isinstance(o, np.generic):
            return o.item()
        raise TypeError(f"not JSON serialisable: {type(o).__name__}")

    if compact:
        return json.dumps(document, separators=(",", ":"), default=default) + "\n"
    return json.dumps(document, indent=2, default=default) + "\n"

def trajectory_csv(times: np.ndarray, trajectory: np.ndarray, columns: list[str]) -> str:
    """``t,body,x1,...`` with one row per body per sample (docs/conventions.md §5)."""
    K, nb, _ = trajectory.shape
    lines = [",".join(["t", "body", *columns])]
    for k in range(K):
        for b in range(nb):
            vals = ",".join(f"{v:.12g}" for v in trajectory[k, b])
            lines.append(f"{times[k]:.12g},{b},{vals}")
    return "\n".join(lines) + "\n"
