"""Scalar field types shared by every section of a problem file.

TOML booleans and quoted numbers are refused wherever a number is expected
(pydantic would otherwise take ``true`` for 1.0 and ``"20000"`` for 20000),
and every model forbids unknown keys, NaN and inf.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, PlainValidator

from designer.problem import limits
from designer.problem.limits import Limit

# Scalar types


def _reject_bool(value: Any) -> Any:
    # TOML booleans and quoted numbers would otherwise pass as numbers.
    if isinstance(value, bool):
        raise ValueError(f"expected a number, got a boolean ({str(value).lower()})")
    if isinstance(value, str):
        if value.strip().lower() in ("inf", "infinity", "nan", "-inf"):
            raise ValueError(f"must be a finite number (got {value!r}); only the core's "
                             "forward_length and aft_length may be \"inf\"")
        raise ValueError(f"expected a number, got a string ({value!r})")
    return value


def _length_or_inf(value: Any) -> float:
    """A positive length [m] up to the limit, or "inf" (an infinitely long core)."""
    if isinstance(value, str) and value.strip().lower() in ("inf", "infinity"):
        return math.inf
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f'expected a length in metres or "inf" (got {value!r})')
    value = float(value)
    if math.isnan(value):
        raise ValueError("must be a finite number or \"inf\" (got nan)")
    if not value > 0:
        raise ValueError(f"must be > 0 (got {value:g})")
    if not math.isinf(value):
        _in(value, limits.SMALLEST_LENGTH.value, limits.LENGTH.value, limits.LENGTH)
    return value


def _in(value: float, low: float, high: float, limit: Limit) -> float:
    if not low <= value <= high:
        raise ValueError(limits.out_of_range(value, low, high, limit))
    return value


def _within(limit: Limit, smallest: Limit | None = None, symmetric: bool = False):
    """A check that a value lies inside ``limit`` (and above ``smallest``)."""
    low = -limit.value if symmetric else (smallest.value if smallest else 0.0)

    def check(v: float) -> float:
        if smallest is not None and v < smallest.value:
            return _in(v, low, limit.value, smallest)
        return _in(v, low, limit.value, limit)

    return AfterValidator(check)


Real = Annotated[float, BeforeValidator(_reject_bool)]
Positive = Annotated[float, BeforeValidator(_reject_bool), Field(gt=0)]
NonNegative = Annotated[float, BeforeValidator(_reject_bool), Field(ge=0)]
LengthOrInf = Annotated[float, PlainValidator(_length_or_inf)]
# Magnitudes inside the documented limits (designer.problem.limits): the
# sign rules above come first, with their own messages.
Coordinate = Annotated[Real, _within(limits.LENGTH, symmetric=True)]  # m
Length = Annotated[Positive, _within(limits.LENGTH, limits.SMALLEST_LENGTH)]  # m
Distance = Annotated[NonNegative, _within(limits.LENGTH)]  # m, from 0
Time = Annotated[NonNegative, _within(limits.TIME)]  # s
Duration = Annotated[Positive, _within(limits.TIME)]  # s
Mass = Annotated[Positive, _within(limits.MASS, limits.SMALLEST_MASS)]  # kg
Force = Annotated[NonNegative, _within(limits.FORCE)]  # N
SignedForce = Annotated[Real, _within(limits.FORCE, symmetric=True)]  # N
Moment = Annotated[Real, _within(limits.MOMENT, symmetric=True)]  # N m
Stiffness = Annotated[NonNegative, _within(limits.STIFFNESS)]  # N/m
Angle = Annotated[Real, _within(limits.ANGLE, symmetric=True)]  # deg
Rate = Annotated[Real, _within(limits.RATE, symmetric=True)]  # rad/s
Speed = Annotated[Real, _within(limits.SPEED, symmetric=True)]  # m/s
Factor = Annotated[NonNegative, _within(limits.FACTOR)]
Gain = Annotated[NonNegative, _within(limits.GAIN)]  # N m/rad, N m s/rad, N m/(rad s)
Frequency = Annotated[Positive, _within(limits.FREQUENCY)]  # rad/s
PositiveFactor = Annotated[Positive, _within(limits.FACTOR)]
InertiaComponent = Annotated[Positive, _within(limits.INERTIA, limits.SMALLEST_INERTIA)]  # kg m^2
Criterion = Literal["zone", "tips", "projection", "distance"]
"""The collision criteria (docs/conventions.md §3)."""


SYMBOLIC_CRITERIA = ("zone", "tips", "projection")
"""The criteria with a symbolic form, which the batch evaluator samples
(envelopes, Monte Carlo, reliability); ``distance`` is numeric only."""


def zone_only() -> list[Criterion]:
    """The default criteria: the no-collision zone alone."""
    return ["zone"]


Vec3 = Annotated[list[Real], Field(min_length=3, max_length=3)]
PositiveVec3 = Annotated[list[Positive], Field(min_length=3, max_length=3)]
Point = Annotated[list[Coordinate], Field(min_length=3, max_length=3)]  # m
Inertia = Annotated[list[InertiaComponent], Field(min_length=3, max_length=3)]  # kg m^2
Angles = Annotated[list[Angle], Field(min_length=3, max_length=3)]  # deg
Rates = Annotated[list[Rate], Field(min_length=3, max_length=3)]  # rad/s
Velocity = Annotated[list[Speed], Field(min_length=3, max_length=3)]  # m/s
Gains = Annotated[list[Gain], Field(min_length=3, max_length=3)]
Frequencies = Annotated[list[Frequency], Field(min_length=3, max_length=3)]  # rad/s
Factors = Annotated[list[Factor], Field(min_length=3, max_length=3)]
Moments = Annotated[list[Moment], Field(min_length=3, max_length=3)]  # N m


class StrictModel(BaseModel):
    """A section of a problem file: unknown keys, NaN and inf refused; immutable."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)
