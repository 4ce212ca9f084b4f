"""The ``[design.reliability]`` section: a probabilistic requirement on the
design under the problem's ``[dispersions]`` (docs/reliability.md)."""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

from designer.problem import limits
from designer.problem.types import SYMBOLIC_CRITERIA, Criterion, NonNegative, Real, StrictModel


class Reliability(StrictModel):
    """``[design.reliability]``: no contact in all but ``max_probability``
    of the flights, shown at ``confidence`` by an independent Monte Carlo
    certificate.

    Attributes
    ----------
    max_probability : float
        Largest acceptable probability of contact (e.g. 1.35e-3, 3 sigma
        one-sided).
    confidence : float
        One-sided confidence of the certificate's upper bound.
    criteria : list of str, optional
        Criteria that decide contact: a sample is a contact when any of
        them falls below the margin (default: every criterion of
        ``[clearance].criteria`` the batch evaluator can sample,
        :func:`contact_criteria`).
    margin : float
        m; a sample is a contact when a criterion's least clearance falls
        below it (default 0: physical contact).
    samples : int, optional
        Monte Carlo samples per iteration of the design loop and of the
        certificate (default: ``[dispersions].samples``, at least the
        zero-failure count of the requirement).
    max_iterations : int
        Designs tried before the requirement is reported unmet.
    """

    max_probability: Annotated[Real, Field(gt=0, lt=0.5)]
    confidence: Annotated[Real, Field(gt=0, lt=1)] = 0.9
    criteria: Annotated[list[Criterion], Field(min_length=1)] | None = None
    margin: Annotated[NonNegative, Field(le=limits.LENGTH.value)] = 0.0
    samples: Annotated[int, Field(strict=True, ge=100, le=int(limits.SAMPLES.value))] | None = None
    max_iterations: Annotated[int, Field(strict=True, ge=1, le=20)] = 6


def check(problem, fail) -> None:
    """Rules of ``[design.reliability]`` that involve the rest of the file."""
    design = problem.design
    if design is None or design.reliability is None:
        return
    if problem.dispersions is None:
        fail("design.reliability", "a probabilistic requirement needs a [dispersions] section "
                                   "(the tolerances the probability is taken under)")
    if design.reliability.criteria is None and not contact_criteria(problem):
        fail("design.reliability.criteria", "[clearance].criteria has no criterion the batch evaluator "
                                            f"can sample; name some of {', '.join(SYMBOLIC_CRITERIA)}")
    for i, name in enumerate(design.reliability.criteria or []):
        if name not in SYMBOLIC_CRITERIA:
            fail(f"design.reliability.criteria[{i}]",
                 f"'{name}' cannot be sampled by the batch evaluator; use one of "
                 f"{', '.join(SYMBOLIC_CRITERIA)}")


def contact_criteria(problem) -> list[str]:
    """The criteria that decide contact for ``[design.reliability]``: its
    own ``criteria``, or every criterion of ``[clearance].criteria`` the
    batch evaluator can sample (``distance`` cannot)."""
    req = problem.design.reliability
    if req.criteria is not None:
        return list(req.criteria)
    return [c for c in problem.clearance.criteria if c in SYMBOLIC_CRITERIA]
