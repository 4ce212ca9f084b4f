"""One "did you mean" for every message that names an unknown key."""

from __future__ import annotations

import difflib
from collections.abc import Iterable


def did_you_mean(name: str, choices: Iterable[str], cutoff: float = 0.7) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``choices``, or ``""``."""
    close = difflib.get_close_matches(name, list(choices), n=1, cutoff=cutoff)
    return f" (did you mean '{close[0]}'?)" if close else ""


def not_a_key(path: str, leaves: Iterable[str]) -> str:
    """The message for a key path that is not a numeric key of the problem."""
    return f"'{path}' is not a numeric key of this problem{did_you_mean(path, leaves)}"
