"""The simulator's polish of a verified optimum, in a second process, while
this one solves the re-phased NLP.

When an NLP's optimum separates in another event sequence, the solve
re-phases and solves the NLP again (several seconds for a large design).
The polish on the simulator alone (:func:`designer.design.certificate.polish`)
could start from that optimum at once: in the six-strap-on design both
routes end at the same certified optimum (277.31 and 277.23 N m), the
re-phased NLP's only after a polish of its own (303.8 N m at its optimum,
then 1.9 s of polish). So the polish of the first optimum runs beside the
re-phased NLP, on the other core, and the solve keeps its certified design
when it is better than the one its own polish would start from
(:func:`designer.design.solve.solve`).

Only NLPs of at least :data:`MIN_VARIABLES` variables start one (a small
NLP re-solves faster than a process starts), and the solve waits for it
whenever it asks, so the result does not depend on the machine's speed or
its number of cores. In a process that is itself a worker (a multistart
start), or whose main module a new process cannot import (a script on
standard input), the polish runs in this process when asked, with the
same result.

:class:`Beside` is the same machinery for any function: the solve's
simulator starts (:func:`designer.design.solve.search_from_starts`) run in
it beside the first NLP.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
from multiprocessing.connection import Connection

from designer.design.certificate import polish

MIN_VARIABLES = 5000
"""NLPs with fewer variables re-solve in less than a process takes to start."""


def _run(conn: Connection, function, args) -> None:
    try:
        conn.send(("ok", function(*args)))
    except Exception as exc:  # reported to the solve, which runs it itself
        conn.send(("error", repr(exc)))
    finally:
        conn.close()


def _main_importable() -> bool:
    """Whether a spawned process can import this one's main module (not a
    script read from standard input, whose path does not exist)."""
    path = getattr(sys.modules.get("__main__"), "__file__", None)
    return path is None or os.path.exists(path)


class Beside:
    """``function(*args)`` started now in a second process ("spawn": no
    CasADi state shared), or run here when asked if this process is itself
    a worker or its main module cannot be imported: the same result either
    way. ``function`` must be a module-level function."""

    def __init__(self, function, *args):
        self._function, self._args = function, args
        self._outcome: tuple | None = None
        self._process = None
        if multiprocessing.parent_process() is None and _main_importable():
            context = multiprocessing.get_context("spawn")
            self._conn, child = context.Pipe(duplex=False)
            self._process = context.Process(target=_run, args=(child, function, args), daemon=True)
            self._process.start()
            child.close()

    def result(self):
        """The function's value (waiting for it), or None if it failed."""
        if self._outcome is None:
            if self._process is None:
                try:
                    self._outcome = ("ok", self._function(*self._args))
                except Exception as exc:
                    self._outcome = ("error", repr(exc))
            else:
                try:
                    self._outcome = self._conn.recv()
                except EOFError:  # the process died
                    self._outcome = ("error", "the second process ended without a result")
                self.close()
        kind, value = self._outcome
        return value if kind == "ok" else None

    @property
    def error(self) -> str | None:
        """Why :meth:`result` gave None (the exception's text), once it has run."""
        return None if self._outcome is None or self._outcome[0] == "ok" else str(self._outcome[1])

    def close(self) -> None:
        """Stop the process if it still runs (its result is not wanted)."""
        if self._process is not None:
            if self._process.is_alive():
                self._process.terminate()
            self._process.join()
            self._conn.close()
            self._process = None


class SidePolish(Beside):
    """A polish of ``values`` (variable name -> value) started now.

    Parameters
    ----------
    problem, scenarios
        As for :func:`designer.design.certificate.polish`.
    values : dict
        The verified optimum to polish.
    start_objective : float
        Its objective (simulated), for the report.
    """

    def __init__(self, problem, scenarios: list[dict], values: dict, start_objective: float):
        self.start_objective = start_objective
        super().__init__(polish, problem, scenarios, dict(values))

    def result(self) -> tuple | None:
        """``(values, passes)`` of the polish (waiting for it), or None if it failed."""
        return super().result()


__all__ = ["Beside", "SidePolish", "MIN_VARIABLES"]
