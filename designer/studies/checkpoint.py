"""Checkpoints of long sweeps: finished blocks of cases saved atomically,
so that an interrupted run (Ctrl-C, a killed process) resumes without
recomputing or losing them.

A checkpoint is one ``.npz`` file holding named arrays, the number of
finished blocks and a fingerprint of everything the results depend on
(the problem's numbers, the sweep's settings, the integration step). A
checkpoint whose fingerprint differs is ignored and replaced.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

import numpy as np

from designer.results.files import to_json


def fingerprint(*parts) -> str:
    """SHA-256 of the JSON text of ``parts`` (numpy values allowed)."""

    return hashlib.sha256(to_json({"parts": list(parts)}).encode()).hexdigest()

class Checkpoint:
    """A sweep's checkpoint file.

    Parameters
    ----------
    path : Path
        The ``.npz`` file.
    key : str
        Fingerprint of the sweep (:func:`fingerprint`).
    """

    def __init__(self, path: Path, key: str):
        self.path = Path(path)
        self.key = key

    def load(self) -> tuple[int, dict] | None:
        """``(finished blocks, arrays)``, or None when there is no usable
        checkpoint (missing, unreadable or of another sweep)."""
        if not self.path.exists():
            return None
        try:
            with np.load(self.path, allow_pickle=False) as data:
                meta = json.loads(str(data["__meta__"]))
                if meta.get("key") != self.key:
                    return None
                arrays = {k: data[k].copy() for k in data.files if k != "__meta__"}
            return int(meta["done"]), arrays
        except (OSError, ValueError, KeyError):
            return None

    def save(self, done: int, arrays: dict) -> None:
        """Write atomically (temporary file, then rename)."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=self.path.parent, prefix=f".{self.path.stem}.", suffix=".npz")
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, __meta__=np.array(json.dumps({"key": self.key, "done": done})), **arrays)
            os.replace(tmp, self.path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise

    def remove(self) -> None:
        if self.path.exists():
            self.path.unlink()
