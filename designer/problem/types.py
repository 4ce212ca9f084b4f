"""Scalar field types shared by every section of a problem file.

TOML booleans and quoted numbers are refused wherever a number is expected
(pydantic would otherwise take ``true`` for 1.0 and ``"20000"`` for 20000),
and every model forbids unknown keys, NaN and inf.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field, PlainValidator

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
    """A positive length [m] or "inf" (an infinitely long core)."""
    if isinstance(value, str) and value.strip().lower() in ("inf", "infinity"):
        return math.inf
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f'expected a length in metres or "inf" (got {value!r})')
    value = float(value)
    if math.isnan(value):
        raise ValueError("must be a finite number or \"inf\" (got nan)")
    if not value > 0:
        raise ValueError(f"must be > 0 (got {value:g})")
    return value


Real = Annotated[float, BeforeValidator(_reject_bool)]
Positive = Annotated[float, BeforeValidator(_reject_bool), Field(gt=0)]
NonNegative = Annotated[float, BeforeValidator(_reject_bool), Field(ge=0)]
LengthOrInf = Annotated[float, PlainValidator(_length_or_inf)]
Criterion = Literal["zone", "tips", "projection", "distance"]
"""The collision criteria (docs/conventions.md §3)."""


def zone_only() -> list[Criterion]:
    """The default criteria: the no-collision zone alone."""
    return ["zone"]


Vec3 = Annotated[list[Real], Field(min_length=3, max_length=3)]
PositiveVec3 = Annotated[list[Positive], Field(min_length=3, max_length=3)]


class StrictModel(BaseModel):
    """A section of a problem file: unknown keys, NaN and inf refused; immutable."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)
