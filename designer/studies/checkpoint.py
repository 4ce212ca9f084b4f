"""Checkpoints of long sweeps: finished blocks of cases saved atomically,
so that an interrupted run (Ctrl-C, a killed process) resumes without
recomputing or losing them.

A checkpoint is one ``.npz`` file holding named arrays, the number of
finished blocks, a fingerprint of everything the results depend on (the
problem's numbers, the sweep's settings, the integration step) and a
SHA-256 checksum of its content. A checkpoint whose fingerprint differs
belongs to another sweep: it is ignored and replaced. One that is damaged
(unreadable, truncated, a checksum that does not match, arrays that do not
fit the run) is set aside as ``<name>.rejected`` with one warning, and the
work is redone: a checkpoint never gives a wrong result or a crash. (The
checksum guards against damage and edits, not against a forger who redoes
it over plausible values: such a user could as well edit the results.)

A checkpoint is kept until the run's results are saved (the result's
``save`` removes it), so that a kill while the boundaries, figures or files
are being written loses nothing. Temporary files of a write that was killed
are removed when the checkpoint is next opened.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import numpy as np

from designer.results.files import to_json

STALE_S = 60.0
"""s, age after which a temporary checkpoint file is a killed write's
(a write takes well under a second)."""


class CheckpointWarning(UserWarning):
    """A checkpoint was set aside and its work is redone."""


def fingerprint(*parts) -> str:
    """SHA-256 of the JSON text of ``parts`` (numpy values allowed)."""

    return hashlib.sha256(to_json({"parts": list(parts)}).encode()).hexdigest()

def checksum(key: str, done: int, arrays: dict) -> str:
    """SHA-256 of a checkpoint's content: its key, block count and every
    array's name, dtype, shape and bytes."""
    h = hashlib.sha256(f"{key}\x00{int(done)}".encode())
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"\x00{name}\x00{a.dtype.str}\x00{a.shape}\x00".encode())
        h.update(a.tobytes())
    return h.hexdigest()

Check = Callable[[int, dict], "str | None"]
"""``check(done, arrays)``: why a checkpoint's content does not fit the run
(shapes, counts, ranges), or None when it does."""


class Checkpoint:
    """A sweep's checkpoint file.

    Parameters
    ----------
    path : Path
        The ``.npz`` file.
    key : str
        Fingerprint of the sweep (:func:`fingerprint`).
    check : callable, optional
        :data:`Check` of the run's shapes, counts and ranges.
    """

    def __init__(self, path: Path, key: str, check: Check | None = None):
        self.path = Path(path)
        self.key = key
        self.check = check

    def load(self) -> tuple[int, dict] | None:
        """``(finished blocks, arrays)``, or None when there is no usable
        checkpoint (missing, of another sweep, or damaged: then set aside
        with a :class:`CheckpointWarning`)."""
        self._remove_stale_temporaries()
        if not self.path.exists():
            return None
        try:
            with np.load(self.path, allow_pickle=False) as data:
                meta = json.loads(str(data["__meta__"]))
                if meta.get("key") != self.key:
                    return None
                arrays = {k: data[k].copy() for k in data.files if k != "__meta__"}
            done = meta["done"]
            if isinstance(done, bool) or not isinstance(done, int):
                raise ValueError(f"a block count of {done!r}")
            if meta.get("checksum") != checksum(self.key, done, arrays):
                raise ValueError("its checksum does not match its content")
            reason = self.check(done, arrays) if self.check is not None else None
            if reason is not None:
                raise ValueError(reason)
        except Exception as exc:  # any damage: zip, npy, JSON, content (never trusted)
            self._set_aside(f"{type(exc).__name__}: {exc}" if not isinstance(exc, ValueError)
                            else str(exc))
            return None
        return done, arrays

    def save(self, done: int, arrays: dict) -> None:
        """Write atomically (temporary file, then rename)."""
        self.path.parent.mkdir(parents=True, exist_ok=True)
        meta = {"key": self.key, "done": int(done), "checksum": checksum(self.key, done, arrays)}
        fd, tmp = tempfile.mkstemp(dir=self.path.parent, prefix=f".{self.path.stem}.", suffix=".npz")
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, __meta__=np.array(json.dumps(meta)), **arrays)
            os.replace(tmp, self.path)
        except BaseException:
            if os.path.exists(tmp):
                os.unlink(tmp)
            raise

    def remove(self) -> None:
        """Delete the checkpoint (once the run's results are saved)."""
        if self.path.exists():
            self.path.unlink()

    def _set_aside(self, reason: str) -> None:
        aside = self.path.with_name(self.path.name + ".rejected")
        try:
            os.replace(self.path, aside)
            where = f"set aside as {aside.name}"
        except OSError:
            where = "ignored"
        warnings.warn(f"{self.path}: checkpoint {where} ({reason}); its work is redone",
                      CheckpointWarning, stacklevel=3)

    def _remove_stale_temporaries(self) -> None:
        folder = self.path.parent
        if not folder.is_dir():
            return
        now = time.time()
        for tmp in folder.glob(f".{self.path.stem}.*.npz"):
            try:
                if tmp != self.path and now - tmp.stat().st_mtime > STALE_S:
                    tmp.unlink()
            except OSError:
                pass  # another run's, or gone already
