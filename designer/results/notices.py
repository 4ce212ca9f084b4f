"""Warnings of third-party libraries, caught and reported once with what
they mean for the result (docs/conventions.md §5, "Numbers on the
console"): none reaches the console as a raw warning.

>>> import warnings
>>> with caught("SALib", {"power of 2": "use a power of 2"}) as notes:
...     for _ in range(3):
...         warnings.warn("n should be a power of 2")
>>> notes
['SALib warned 3 times: n should be a power of 2 (UserWarning); use a power of 2']
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator
from contextlib import contextmanager

UNKNOWN = "its effect on the result is not known; check the result against a larger run"
"""The meaning of a warning no table entry matches."""


@contextmanager
def caught(source: str, meanings: dict[str, str]) -> Iterator[list[str]]:
    """Catch every warning raised inside the block.

    Parameters
    ----------
    source : str
        Who warns (``SALib``), for the note.
    meanings : dict
        Part of a warning's message -> what it means for the result (the
        first key found in the message is taken, else :data:`UNKNOWN`).

    Yields
    ------
    list of str
        Filled when the block ends: one note per distinct warning
        (category and message), with how many times it was raised and its
        meaning, in the order first raised.
    """
    notes: list[str] = []
    with warnings.catch_warnings(record=True) as records:
        warnings.simplefilter("always")
        yield notes
    counts: dict[tuple[str, str], int] = {}
    for r in records:
        key = (r.category.__name__, str(r.message).strip())
        counts[key] = counts.get(key, 0) + 1
    for (category, message), n in counts.items():
        meaning = next((m for part, m in meanings.items() if part in message), UNKNOWN)
        times = f" {n} times" if n > 1 else ""
        notes.append(f"{source} warned{times}: {message} ({category}); {meaning}")


__all__ = ["UNKNOWN", "caught"]
