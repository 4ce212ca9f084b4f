"""``[scenarios]``: uncertain conditions a design or an envelope must cover.

A table whose keys are quoted key paths of the problem and whose values are
lists of values::

    [scenarios]
    "strapons.thrust.magnitude" = [0.0, 10.0e3, 20.0e3, 30.0e3]

Several keys combine as their Cartesian product, or element by element
with ``combine = "zip"`` (lists of equal length). No ``[scenarios]`` means
one scenario: the problem's own values.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable
from typing import Any

from pydantic import BaseModel, ConfigDict, model_validator

from designer.problem.paths import numeric_leaves, problem_data
from designer.problem.suggest import not_a_key
from designer.problem.units import assignment_text


class Scenarios(BaseModel):
    """Validated ``[scenarios]`` table (paths checked against the problem
    by :func:`check`)."""

    model_config = ConfigDict(extra="allow", frozen=True)

    combine: str = "product"

    @model_validator(mode="before")
    @classmethod
    def _shape(cls, data: Any) -> Any:
        if not isinstance(data, dict):
            raise ValueError("[scenarios] must be a table of key path = [values]")
        combine = data.get("combine", "product")
        if combine not in ("product", "zip"):
            raise ValueError(f"combine must be \"product\" or \"zip\" (got {combine!r})")
        for key, values in data.items():
            if key == "combine":
                continue
            if not isinstance(values, list) or not values:
                raise ValueError(f"\"{key}\" must be a non-empty list of numbers")
            for v in values:
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                    raise ValueError(f"\"{key}\" must hold finite numbers (got {v!r})")
        return data

    @property
    def values(self) -> dict[str, list[float]]:
        """Key path -> list of values, in file order."""
        return {k: [float(x) for x in v] for k, v in (self.model_extra or {}).items()}


def check(problem, fail) -> None:
    """Every scenario path must be a numeric key of the problem; zipped
    lists must have equal lengths."""
    if problem.scenarios is None:
        return
    leaves = numeric_leaves(problem_data(problem))
    values = problem.scenarios.values
    if not values:
        fail("scenarios", "names no key path")
    for path in values:
        if path not in leaves:
            fail(f'scenarios."{path}"', not_a_key(path, leaves))
    if problem.scenarios.combine == "zip" and len({len(v) for v in values.values()}) > 1:
        fail("scenarios", "with combine = \"zip\" every list must have the same length")


def expand(problem) -> list[dict[str, float]]:
    """The scenarios as parameter values (key path -> value), nominal
    first when there is none: ``[{}]``."""
    if problem.scenarios is None:
        return [{}]
    values = problem.scenarios.values
    keys = list(values)
    rows: Iterable[tuple[Any, ...]]
    if problem.scenarios.combine == "zip":
        rows = zip(*values.values())
    else:
        rows = itertools.product(*values.values())
    return [dict(zip(keys, row)) for row in rows]


def label(values: dict[str, float]) -> str:
    """Text for a scenario, its whole key paths with units, e.g.
    ``strapons.thrust.magnitude = 10 kN`` (figures, tables, reports);
    "nominal" when it sets nothing."""
    if not values:
        return "nominal"
    return ", ".join(assignment_text(k, v) for k, v in values.items())


__all__ = ["Scenarios", "check", "expand", "label"]
