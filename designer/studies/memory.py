"""A memory guard for the sizes known only when a study starts (issue 16
item 4): an envelope's grid times scenarios, a Monte Carlo run's samples
times quantities. The result arrays are estimated before they are
allocated, and a run that would not fit in the memory available is refused
(exit 2) instead of dying with a MemoryError half way."""

from __future__ import annotations

import psutil

from designer.errors import ProblemError

SAFETY = 2.0
"""Times the result arrays' size a run is allowed to need: copies made when
stacking, reshaping and writing the files."""


def available_bytes() -> int:
    """Memory the machine can give without swapping [bytes]."""
    return int(psutil.virtual_memory().available)


def require(nbytes: float, what: str, path: str, source: str, available: int | None = None) -> None:
    """Refuse a run whose result arrays (``nbytes``) would not fit.

    Parameters
    ----------
    nbytes : float
        Estimated size of the run's result arrays [bytes].
    what : str
        What makes them that size (for the message).
    path : str
        The key path to change.
    source : str
        The problem file.
    available : int, optional
        Bytes available (default :func:`available_bytes`).
    """
    available = available_bytes() if available is None else available
    if SAFETY * nbytes > available:
        raise ProblemError(path, f"{what} need about {SAFETY * nbytes / 2**30:.3g} GiB, more than "
                                 f"the {available / 2**30:.3g} GiB of memory available; make the "
                                 "run smaller (docs/problem-files.md, Limits)", source)
