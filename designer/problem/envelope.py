"""The ``[envelope]`` section of a problem file (see docs/envelope.md).

::

    [envelope]
    criteria = ["zone"]            # default: clearance.criteria
    margin = 0.0                   # m, default: clearance.margin

    [[envelope.axes]]
    path = "mechanism.delta_velocity.1"
    range = [0.0, 4.0]
    points = 201

    [[envelope.axes]]
    path = "mechanism.delta_rate.2"
    range = [-0.8, 0.4]
    points = 201

Validated in two passes like the rest of the file: pydantic checks types
and ranges, :func:`check` the rules that need the problem (the paths must
be numeric keys, not scenario keys, the criteria symbolic).
"""

from __future__ import annotations

from typing import Annotated, Literal

from pydantic import Field, field_validator

from designer.problem.paths import numeric_leaves, problem_data
from designer.problem.suggest import not_a_key
from designer.problem.types import SYMBOLIC_CRITERIA, Distance, Duration, Real, StrictModel


class Axis(StrictModel):
    """``[[envelope.axes]]``: one numeric key path swept over a range.

    Attributes
    ----------
    path : str
        Key path (docs/conventions.md §4), e.g. ``mechanism.delta_rate.2``.
    range : (float, float)
        Lowest and highest value, in the key's unit.
    points : int
        Grid points, ends included (>= 3).
    label : str
        Axis label of the figures (default: the path).
    linked : list of str
        Key paths moved together with the axis, each keeping its offset
        from it (e.g. a spring's ``strapon_point.0`` with its
        ``core_point.0``: the spring moves along the axis instead of
        tilting).
    """

    path: Annotated[str, Field(min_length=1)]
    range: tuple[Real, Real]
    points: Annotated[int, Field(strict=True, ge=3, le=2001)] = 101
    label: str | None = None
    linked: list[Annotated[str, Field(min_length=1)]] = Field(default_factory=list)

    @field_validator("range")
    @classmethod
    def _increasing(cls, v):
        if not v[0] < v[1]:
            raise ValueError(f"must be [low, high] with low < high (got [{v[0]:g}, {v[1]:g}])")
        return v


class Envelope(StrictModel):
    """``[envelope]``: a specification envelope over two parameters.

    Attributes
    ----------
    axes : list of Axis
        Exactly two; grids are indexed ``[i][j]``, i along the first.
    criteria : list of str, optional
        Criteria that decide safety (default ``clearance.criteria``).
    margin : float, optional
        m; a case is safe when every criterion of every separating
        strap-on keeps its clearance >= margin (default ``clearance.margin``).
    center : (float, float), optional
        Fix the specification's nominal point (default: chosen by the
        optimiser).
    boundary_iterations : int
        Bisection steps per grid edge when refining the boundary: the
        boundary is located to grid spacing / 2**iterations along each
        grid line.
    verify_points : int
        Points along the boundary of the box and of the ellipse re-simulated
        by the single-case simulator in every scenario.
    max_shrink : int
        Times a specification that fails verification is shrunk (by
        ``shrink_factor`` about its centre) before it is reported unverified.
    shrink_factor : float
    step : float, optional
        s, the batch evaluator's maximum step (default: chosen by step
        doubling).
    """

    axes: list[Axis] = Field(min_length=2, max_length=2)
    criteria: list[Literal["zone", "tips", "projection", "distance"]] | None = Field(
        default=None, min_length=1)
    margin: Distance | None = None
    center: tuple[Real, Real] | None = None
    boundary_iterations: Annotated[int, Field(strict=True, ge=1, le=40)] = 14
    verify_points: Annotated[int, Field(strict=True, ge=4, le=400)] = 16
    max_shrink: Annotated[int, Field(strict=True, ge=0, le=50)] = 10
    shrink_factor: Annotated[Real, Field(gt=0, lt=1)] = 0.9
    step: Duration | None = None


def check(problem, fail) -> None:
    """Rules of ``[envelope]`` that need the rest of the problem.

    Parameters
    ----------
    problem : designer.problem.Problem
    fail : callable
        ``fail(path, message)`` raises :class:`designer.errors.ProblemError`.
    """
    env = problem.envelope
    if env is None:
        return
    leaves = numeric_leaves(problem_data(problem))
    scenario_paths = set(problem.scenarios.values) if getattr(problem, "scenarios", None) else set()
    for i, axis in enumerate(env.axes):
        base = f"envelope.axes[{i}].path"
        if axis.path not in leaves:
            fail(base, not_a_key(axis.path, leaves))
        if axis.path in scenario_paths:
            fail(base, f"'{axis.path}' is also a [scenarios] key: a parameter is either swept "
                       "or a scenario")
        for k, path in enumerate(axis.linked):
            where = f"envelope.axes[{i}].linked[{k}]"
            if path not in leaves:
                fail(where, not_a_key(path, leaves))
            if path in scenario_paths or path in {ax.path for ax in env.axes} or \
                    path in {p for j, ax in enumerate(env.axes) if j != i for p in ax.linked}:
                fail(where, f"'{path}' is already swept or a scenario key")
    if env.axes[0].path == env.axes[1].path:
        fail("envelope.axes[1].path", f"both axes are '{env.axes[0].path}'")
    criteria = env.criteria if env.criteria is not None else problem.clearance.criteria
    where = "envelope.criteria" if env.criteria is not None else "clearance.criteria"
    for c in criteria:
        if c not in SYMBOLIC_CRITERIA:
            fail(where, f"criterion '{c}' has no symbolic form and cannot be swept; "
                        f"give envelope.criteria from {', '.join(SYMBOLIC_CRITERIA)}")
    if "tips" in criteria and not problem.clearance.tips:
        fail(where, "criterion 'tips' needs [[clearance.tips]] pairs")
    if env.center is not None:
        for i, (axis, c) in enumerate(zip(env.axes, env.center)):
            if not axis.range[0] < c < axis.range[1]:
                fail(f"envelope.center[{i}]",
                     f"{c:g} lies outside the axis range [{axis.range[0]:g}, {axis.range[1]:g}]")
