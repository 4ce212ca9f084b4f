"""A whole problem file as one typed, validated object (:class:`Problem`).

Validation happens in two passes (:mod:`designer.problem.load`):

1. pydantic checks types, finiteness, ranges and unknown keys, per key;
2. :mod:`designer.problem.checks` checks the rules that span keys (inertia
   triangle inequality, overlap at t = 0, spring geometry, mechanism keys
   that do not fit the mechanism type, ...).

Both raise :class:`designer.errors.ProblemError` naming the key path
(``strapons.inertia[1]``) and what is wrong. Deeper code never reads raw
dictionaries: it reads these objects.
"""

from __future__ import annotations

from typing import Any

from pydantic import PrivateAttr

from designer.errors import ProblemError
from designer.problem import dispersions
from designer.problem.aerodynamics import Aerodynamics
from designer.problem.design import Design
from designer.problem.envelope import Envelope
from designer.problem.scenarios import Scenarios
from designer.problem.types import StrictModel
from designer.problem.vehicle import Clearance, Core, Mechanism, ProblemSection, Strapons


class Problem(StrictModel):
    """A whole problem file.

    Attributes
    ----------
    source : str
        The file it was read from (for messages), or ``"<dict>"``.
    """

    problem: ProblemSection
    core: Core
    strapons: Strapons
    mechanism: Mechanism
    clearance: Clearance = Clearance()
    aerodynamics: Aerodynamics | None = None  # absent: vacuum (docs/aerodynamics.md)
    design: Design | None = None
    scenarios: Scenarios | None = None
    envelope: Envelope | None = None
    dispersions: dict[str, Any] | None = None
    _source: str = PrivateAttr(default="<dict>")
    _csv_tables: dict = PrivateAttr(default_factory=dict)  # key path -> the CSV file it was read from

    # ------------------------------------------------------------------
    @property
    def source(self) -> str:
        """The file the problem was read from (for messages)."""
        return self._source

    @property
    def csv_tables(self) -> dict[str, str]:
        """Key path (dotted) of each table read from a CSV file -> that
        file (:mod:`designer.problem.tables`)."""
        return dict(self._csv_tables)

    @property
    def name(self) -> str:
        return self.problem.name

    @property
    def separating(self) -> tuple[int, ...]:
        """1-based numbers of the strap-ons that separate."""
        s = self.strapons.separating
        if s == "all":
            return tuple(range(1, self.strapons.count + 1))
        return tuple(sorted(set(s)))

    def is_separating(self, number: int) -> bool:
        return number in self.separating

    def dispersion_spec(self):
        """The ``[dispersions]`` section expanded and checked
        (:class:`designer.problem.dispersions.Dispersions`), or None."""
        def fail(path, message):
            raise ProblemError(path, message, self.source)

        return dispersions.parse(self, fail)
