"""``[aerodynamics]``: the free stream at separation and each body's
isolated aerodynamic coefficients (issue 26, phase 1; docs/aerodynamics.md).

The section is optional: without it the separation is in vacuum, as in
the paper's analysis, and the model is the one it always was. With it,

* ``q`` [Pa], ``speed`` [m/s] (the vehicle's speed relative to the air;
  the density is ``2 q / speed²``), an optional ``mach`` (recorded only:
  the coefficients of this phase do not depend on it), and the vehicle's
  angle of attack ``alpha_deg`` and sideslip ``beta_deg`` at separation
  (the direction of its velocity relative to the air in the C frame);
* ``[aerodynamics.core]`` and ``[aerodynamics.strapons]`` (each optional:
  a body without one takes no load): reference area [m²] and length [m],
  the moment reference point [m] in the body frame, and the coefficients
  C_A, C_Y, C_N, C_l, C_m, C_n as constants and derivatives (per rad),
  rate damping C_mq, C_nr, and an optional table over the body's own
  incidence (α, β) [deg], bilinear, end values held beyond the axes; the
  table adds to the constant form.

Frames and signs are those of docs/conventions.md, "Aerodynamic loads".
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Annotated, Any, Literal, NoReturn

from pydantic import BeforeValidator, Field

from designer.problem import limits
from designer.problem.types import Coordinate, Factor, Length, Point, StrictModel, _reject_bool, _within

DynamicPressure = Annotated[float, BeforeValidator(_reject_bool), Field(ge=0),
                            _within(limits.DYNAMIC_PRESSURE)]  # Pa
Airspeed = Annotated[float, BeforeValidator(_reject_bool), Field(gt=0), _within(limits.AIRSPEED)]  # m/s
Mach = Annotated[float, BeforeValidator(_reject_bool), Field(ge=0), _within(limits.MACH)]
Area = Annotated[float, BeforeValidator(_reject_bool), Field(gt=0),
                 _within(limits.AREA, limits.SMALLEST_AREA)]  # m^2
Coefficient = Annotated[float, BeforeValidator(_reject_bool),
                        _within(limits.COEFFICIENT, symmetric=True)]  # 1, 1/rad
Incidence = Annotated[float, BeforeValidator(_reject_bool), Field(ge=-180, le=180)]  # deg
Sideslip = Annotated[float, BeforeValidator(_reject_bool), Field(ge=-90, le=90)]  # deg

COEFFICIENTS = ("CA", "CY", "CN", "Cl", "Cm", "Cn")
"""The six coefficients, in the order of the load vector: axial, side and
normal force, rolling, pitching and yawing moment (docs/aerodynamics.md)."""

_AXIS = Field(min_length=1, max_length=int(limits.AERO_AXIS.value))
_Table2D = list[list[Coefficient]] | None


class CoefficientTable(StrictModel):
    """``[aerodynamics.<body>.table]``: coefficients over the body's own
    incidence, bilinear in (α, β), the end values held beyond the axes.

    ``alpha_deg`` and ``beta_deg`` are the axes [deg], strictly increasing
    (one point: the coefficients do not change along that axis); each
    coefficient given is a list of rows, one per α, each with one value
    per β. Coefficients left out are 0.
    """

    alpha_deg: Annotated[list[Incidence], _AXIS]
    beta_deg: Annotated[list[Sideslip], _AXIS]
    CA: _Table2D = None
    CY: _Table2D = None
    CN: _Table2D = None
    Cl: _Table2D = None
    Cm: _Table2D = None
    Cn: _Table2D = None

    def given(self) -> list[str]:
        """The coefficients the table gives, in :data:`COEFFICIENTS` order."""
        return [c for c in COEFFICIENTS if getattr(self, c) is not None]


class BodyAerodynamics(StrictModel):
    """``[aerodynamics.core]`` or ``[aerodynamics.strapons]``: one body's
    isolated coefficients (the strap-ons': each strap-on's, in its own
    body frame).

    The static coefficients are ``C0 + derivative × angle`` (α, β in rad,
    the body's own incidence) plus the table's value; the rate damping adds
    ``Cmq q̂`` and ``Cnr r̂`` with ``q̂ = ω2 l / (2V)``, ``r̂ = ω3 l / (2V)``.
    """

    reference_area: Area                                 # m^2, S
    reference_length: Length                             # m, l
    moment_reference_point: Point = [0.0, 0.0, 0.0]      # m, body frame (from the centre of mass)
    CA0: Coefficient = 0.0
    CY0: Coefficient = 0.0
    CN0: Coefficient = 0.0
    Cl0: Coefficient = 0.0
    Cm0: Coefficient = 0.0
    Cn0: Coefficient = 0.0
    CN_alpha: Coefficient = 0.0                          # 1/rad
    CY_beta: Coefficient = 0.0                           # 1/rad
    Cm_alpha: Coefficient = 0.0                          # 1/rad
    Cn_beta: Coefficient = 0.0                           # 1/rad
    Cmq: Coefficient = 0.0                               # per unit q̂
    Cnr: Coefficient = 0.0                               # per unit r̂
    table: CoefficientTable | None = None
    force_factor: Factor = 1.0                           # uncertainty factor on C_A, C_Y, C_N
    moment_factor: Factor = 1.0                          # uncertainty factor on C_l, C_m, C_n


PROXIMITY_AXES = ("gap", "axial", "theta2", "theta3")
"""The axes a proximity table may be gridded over, each a coordinate of
the strap-on relative to the core (docs/aerodynamics.md, "Proximity
increments"): ``gap`` the surface gap r − (D + d)/2 [m] (r the distance
of its centre of mass from the core's axis), ``axial`` its height along
the core's axis above its mated height, h − ``strapons.height`` [m],
``theta3`` its tilt in the radial plane (nose outward positive) [deg],
``theta2`` its tilt out of that plane [deg]."""

_Grid = list[Any] | None  # nested lists, one level per axis (checked by check())


class ProximityTable(StrictModel):
    """``[aerodynamics.proximity]``: the increments ΔC_A..ΔC_n of every
    strap-on's coefficients from its nearness to the core, gridded over
    any of :data:`PROXIMITY_AXES` and interpolated multilinearly.

    ``axes`` names the table's axes in the order of its nesting; each
    named axis gives its breakpoints under its own key (``gap = [...]``,
    m; ``axial``, m; ``theta2``, ``theta3``, deg), strictly increasing
    (one point: no change along it). Each coefficient given is nested
    lists, the outermost over the first axis: ``CN[i][k][m]`` is the value
    at ``gap[i]``, ``axial[k]``, ``theta3[m]`` for ``axes = ["gap",
    "axial", "theta3"]``. Coefficients left out are 0. ``outside``:
    ``"hold"`` holds the end values beyond an axis; ``"refuse"`` makes a
    simulation that leaves the table exit 2 naming the axis' key path.
    """

    axes: Annotated[list[Literal["gap", "axial", "theta2", "theta3"]], Field(min_length=1, max_length=4)]
    gap: Annotated[list[Coordinate], _AXIS] | None = None        # m
    axial: Annotated[list[Coordinate], _AXIS] | None = None      # m
    theta2: Annotated[list[Incidence], _AXIS] | None = None      # deg
    theta3: Annotated[list[Incidence], _AXIS] | None = None      # deg
    outside: Literal["hold", "refuse"] = "hold"
    factor: Factor = 1.0                                 # uncertainty factor on every increment
    CA: _Grid = None
    CY: _Grid = None
    CN: _Grid = None
    Cl: _Grid = None
    Cm: _Grid = None
    Cn: _Grid = None

    def given(self) -> list[str]:
        """The coefficients the table gives, in :data:`COEFFICIENTS` order."""
        return [c for c in COEFFICIENTS if getattr(self, c) is not None]

    def shape(self) -> list[int]:
        """Points along each of ``axes``."""
        return [len(getattr(self, a) or []) for a in self.axes]


class Aerodynamics(StrictModel):
    """``[aerodynamics]``: the free stream at separation and the bodies'
    coefficients (docs/aerodynamics.md)."""

    q: DynamicPressure                                   # Pa, free-stream dynamic pressure
    speed: Airspeed                                      # m/s, the vehicle's speed relative to the air
    mach: Mach | None = None                             # recorded; no coefficient depends on it yet
    alpha_deg: Incidence = 0.0                           # deg, the vehicle's angle of attack (C frame)
    beta_deg: Sideslip = 0.0                             # deg, its sideslip
    core: BodyAerodynamics | None = None
    strapons: BodyAerodynamics | None = None
    proximity: ProximityTable | None = None

    def bodies(self) -> list[tuple[str, BodyAerodynamics]]:
        """The bodies with coefficients: ``("core", ...)``, ``("strapons", ...)``."""
        return [(k, b) for k, b in (("core", self.core), ("strapons", self.strapons)) if b is not None]


def check(aero: Aerodynamics | None, fail: Callable[[str, str], NoReturn]) -> None:
    """The rules that span keys: at least one body, and each table's axes
    strictly increasing, its size within the limits and every coefficient
    of the shape of its axes. ``fail(path, message)`` raises."""
    if aero is None:
        return
    if aero.proximity is not None and aero.strapons is None:
        fail("aerodynamics.proximity", "needs [aerodynamics.strapons] for the strap-ons' reference area, "
             "length and moment reference point (its coefficients may all be 0)")
    if not aero.bodies():
        fail("aerodynamics", "gives no body's coefficients: add [aerodynamics.core] and/or "
             "[aerodynamics.strapons] (docs/aerodynamics.md)")
    for key, body in aero.bodies():
        table = body.table
        if table is None:
            continue
        base = f"aerodynamics.{key}.table"
        for axis in ("alpha_deg", "beta_deg"):
            values = getattr(table, axis)
            for k in range(1, len(values)):
                if not values[k] > values[k - 1]:
                    fail(f"{base}.{axis}[{k}]", f"the axis must increase strictly ({values[k]:g} "
                         f"after {values[k - 1]:g})")
        na, nb = len(table.alpha_deg), len(table.beta_deg)
        if na * nb > limits.AERO_GRID.value:
            fail(base, f"{na} x {nb} points are " + limits.too_many(na * nb, limits.AERO_GRID))
        if not table.given():
            fail(base, f"gives no coefficient: add one or more of {', '.join(COEFFICIENTS)} "
                 "(rows over alpha_deg, one value per beta_deg in each)")
        for c in table.given():
            rows = getattr(table, c)
            if len(rows) != na:
                fail(f"{base}.{c}", f"has {len(rows)} rows but alpha_deg has {na} points "
                     "(one row per alpha, one value per beta in each)")
            for i, row in enumerate(rows):
                if len(row) != nb:
                    fail(f"{base}.{c}[{i}]", f"has {len(row)} values but beta_deg has {nb} points")

    if aero.proximity is not None:
        _check_proximity(aero, fail)


def _check_proximity(aero: Aerodynamics, fail: Callable[[str, str], NoReturn]) -> None:
    """``[aerodynamics.proximity]``: the strap-ons' reference lengths from
    ``[aerodynamics.strapons]``, the axes named once each with their
    breakpoints strictly increasing, the grid within the limit and every
    coefficient nested to the axes' shape with finite numbers inside the
    limits."""
    table = aero.proximity
    assert table is not None
    base = "aerodynamics.proximity"
    for k, named in enumerate(table.axes):
        if named in table.axes[:k]:
            fail(f"{base}.axes[{k}]", f"names {named!r} twice")
    for axis in PROXIMITY_AXES:
        values = getattr(table, axis)
        if axis not in table.axes:
            if values is not None:
                fail(f"{base}.{axis}", f"gives breakpoints but axes = {table.axes} leaves {axis!r} out")
            continue
        if values is None:
            fail(f"{base}.{axis}", f"is missing: axes names {axis!r}, so give its breakpoints "
                 f"({'deg' if axis.startswith('theta') else 'm'})")
        for k in range(1, len(values)):
            if not values[k] > values[k - 1]:
                fail(f"{base}.{axis}[{k}]", f"the axis must increase strictly ({values[k]:g} "
                     f"after {values[k - 1]:g})")
    shape = table.shape()
    size = math.prod(shape)
    if size > limits.AERO_GRID.value:
        fail(base, f"{' x '.join(map(str, shape))} points are " + limits.too_many(size, limits.AERO_GRID))
    if not table.given():
        fail(base, f"gives no coefficient: add one or more of {', '.join(COEFFICIENTS)} "
             f"(nested lists over {', '.join(table.axes)})")
    bound = limits.COEFFICIENT.value
    for c in table.given():
        _check_nested(getattr(table, c), shape, list(table.axes), f"{base}.{c}", bound, fail)


def _check_nested(values: Any, shape: list[int], axes: list[str], path: str, bound: float,
                  fail: Callable[[str, str], NoReturn]) -> None:
    """One coefficient's nested lists against the axes' shape; every leaf
    a finite real number within ±``bound``."""
    if not shape:
        if isinstance(values, bool) or not isinstance(values, (int, float)):
            fail(path, f"must be a number, not {values!r}")
        if not math.isfinite(values):
            fail(path, f"must be finite, not {values!r}")
        if abs(values) > bound:
            fail(path, f"{values:g} is beyond the limit of ±{bound:g} (aerodynamic coefficients)")
        return
    if not isinstance(values, list) or len(values) != shape[0]:
        got = f"{len(values)} entries" if isinstance(values, list) else repr(values)
        fail(path, f"has {got} but {axes[0]} has {shape[0]} points (nested lists, one level per axis: "
             f"{', '.join(axes)})")
    for i, v in enumerate(values):
        _check_nested(v, shape[1:], axes[1:], f"{path}[{i}]", bound, fail)
