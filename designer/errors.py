"""Exceptions that the command line maps to exit codes (docs/conventions.md §5)."""

from __future__ import annotations


class ProblemError(ValueError):
    """An invalid problem file (exit code 2).

    Parameters
    ----------
    path : str
        Key path into the problem, e.g. ``strapons.inertia[1]``; empty for
        the file as a whole.
    message : str
        What is wrong, in words an engineer can act on.
    file : str, optional
        The problem file the key came from.
    """

    def __init__(self, path: str, message: str, file: str | None = None):
        self.path = path
        self.message = message
        self.file = file
        super().__init__(str(self))

    def __str__(self) -> str:
        where = f"{self.file}: " if self.file else ""
        key = f"{self.path}: " if self.path else ""
        return f"{where}{key}{self.message}"


class SolverError(RuntimeError):
    """A numerical method that did not succeed (exit code 1)."""


class NonFiniteError(SolverError):
    """A result that holds NaN or inf where a verdict needs a number (exit
    code 1): never read as "no collision".

    Parameters
    ----------
    what : str
        The quantity, e.g. ``min_zone clearance``.
    bad, total : int
        How many of how many values are not finite.
    first : str
        Where the first one is (a sample, a grid point).
    """

    def __init__(self, what: str, bad: int, total: int, first: str):
        super().__init__(f"{what}: {bad} of {total} values are NaN or inf (first at {first}); "
                         "no verdict is given on numbers that are not finite")
