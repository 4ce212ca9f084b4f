"""Problem files: TOML parsed once into typed, validated objects.

The schema follows SPEC section 4; every key, unit and default is documented
in ``docs/problem-files.md``. Validation happens in two passes:

1. pydantic checks types, finiteness, ranges and unknown keys, per key;
2. :func:`_check_semantics` checks the rules that span keys (inertia
   triangle inequality, overlap at t = 0, spring geometry, mechanism keys
   that do not fit the mechanism type, ...).

Both raise :class:`designer.errors.ProblemError` naming the key path
(``strapons.inertia[1]``) and what is wrong. Deeper code never reads raw
dictionaries: it reads these objects.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PlainValidator,
    PrivateAttr,
    ValidationError,
    model_validator,
)

from designer.design.spec import Design
from designer.envelope_section import Envelope
from designer.errors import ProblemError
from designer.scenarios import Scenarios

# --------------------------------------------------------------------------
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
Vec3 = Annotated[list[Real], Field(min_length=3, max_length=3)]
PositiveVec3 = Annotated[list[Positive], Field(min_length=3, max_length=3)]


class _Model(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


# --------------------------------------------------------------------------
# Sections


class ProblemSection(_Model):
    """``[problem]``: name and time window."""

    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9._-]+$", min_length=1)]
    duration: Positive
    output_step: Positive
    description: str = ""


class AttitudeTable(_Model):
    """``[core.attitude_table]``: prescribed core attitude, linear in time.

    ``angles_deg[k]`` are the 3-2-1 angles (θ1, θ2, θ3) of the core body
    frame relative to C at ``time[k]``; the first row is at t = 0 with zero
    angles (B_0 coincides with C at t = 0).
    """

    time: list[NonNegative] = Field(min_length=2)
    angles_deg: list[Vec3] = Field(min_length=2)


class Core(_Model):
    """``[core]``: the core with everything that stays on it (body 0)."""

    mass: Positive
    inertia: PositiveVec3
    diameter: Positive
    forward_length: LengthOrInf = math.inf
    aft_length: LengthOrInf = math.inf
    thrust: Real = 0.0
    rates: Vec3 = [0.0, 0.0, 0.0]
    attitude_table: AttitudeTable | None = None


class StraponThrust(_Model):
    """``[strapons.thrust]``: constant residual (tail-off) thrust."""

    magnitude: NonNegative = 0.0
    point: Vec3 = [0.0, 0.0, 0.0]
    cant_deg: Real = 0.0
    cant_azimuth_deg: Real = 0.0


PER_STRAPON_DEFAULTS = {
    "release_delay": 0.0,           # s, added to release_time
    "spring_force_factor": 1.0,     # multiplies the strap-on's spring forces
    "thrust_factor": 1.0,           # multiplies its residual thrust magnitude
    "cant_error_deg": 0.0,          # deg, added to its residual thrust's cant
    "cant_azimuth_error_deg": 0.0,  # deg, added to its residual thrust's cant azimuth
}
"""The per-strap-on lists of ``[strapons]`` (one entry per strap-on) and their
defaults: the ways one strap-on may differ from the others (scenarios,
dispersions)."""


class Strapons(_Model):
    """``[strapons]``: a ring of identical strap-ons (bodies 1..N)."""

    count: Annotated[int, Field(strict=True, ge=1)]
    radius: Positive
    height: Real = 0.0
    azimuth_deg: Real = 0.0
    separating: Literal["all"] | list[Annotated[int, Field(strict=True)]] = "all"
    release_time: NonNegative = 0.0
    mass: Positive
    inertia: PositiveVec3
    diameter: Positive
    forward_length: Positive
    aft_length: Positive
    thrust: StraponThrust = StraponThrust()
    release_delay: list[NonNegative] | None = None
    spring_force_factor: list[Positive] | None = None
    thrust_factor: list[NonNegative] | None = None
    cant_error_deg: list[Real] | None = None
    cant_azimuth_error_deg: list[Real] | None = None

    @model_validator(mode="before")
    @classmethod
    def _per_strapon_defaults(cls, data: Any) -> Any:
        # per strap-on lists exist in every problem, so that a scenario or a
        # dispersion can name one strap-on's entry (strapons.release_delay.2)
        if isinstance(data, dict) and isinstance(data.get("count"), int) and data["count"] >= 1:
            data = dict(data)
            for key, default in PER_STRAPON_DEFAULTS.items():
                data.setdefault(key, [default] * data["count"])
        return data


class ForceTable(_Model):
    """Tabulated spring force P(δ): linear between points, held at the ends."""

    deflection: list[Real] = Field(min_length=2)
    force: list[NonNegative] = Field(min_length=2)


class Spring(_Model):
    """``[[mechanism.springs]]``: one spring, repeated on every strap-on."""

    core_point: Vec3
    strapon_point: Vec3
    compression: Real
    stiffness: NonNegative | None = None
    force_polynomial: list[Real] | None = Field(default=None, min_length=1)
    force_table: ForceTable | None = None

    @property
    def law(self) -> str:
        """Which force law is given: ``linear``, ``polynomial`` or ``table``."""
        if self.stiffness is not None:
            return "linear"
        if self.force_polynomial is not None:
            return "polynomial"
        return "table"


class Thruster(_Model):
    """``[[mechanism.thrusters]]``: one side thruster, on every strap-on."""

    point: Vec3
    thrust: NonNegative
    cant_deg: Real = 90.0
    cant_azimuth_deg: Real = 0.0
    burn: tuple[NonNegative, NonNegative]


class Mechanism(_Model):
    """``[mechanism]``: black box, springs or side thrusters."""

    type: Literal["black_box", "springs", "thrusters"]
    duration: NonNegative = 0.0
    delta_velocity: Vec3 = [0.0, 0.0, 0.0]
    delta_rate: Vec3 = [0.0, 0.0, 0.0]
    delta_angle_deg: Vec3 = [0.0, 0.0, 0.0]
    delta_position: Vec3 = [0.0, 0.0, 0.0]
    springs: list[Spring] = Field(default_factory=list)
    thrusters: list[Thruster] = Field(default_factory=list)


CRITERIA = ("zone", "tips", "projection", "distance")


class TipPair(_Model):
    """``[[clearance.tips]]``: a critical strap-on point and its core counterpart."""

    name: Annotated[str, Field(min_length=1)]
    strapon_point: Vec3
    core_point: Vec3


class Clearance(_Model):
    """``[clearance]``: which criteria decide the outcome, and the margin."""

    criteria: list[Literal["zone", "tips", "projection", "distance"]] = Field(
        default_factory=lambda: ["zone"], min_length=1
    )
    margin: NonNegative = 0.0
    tips: list[TipPair] = Field(default_factory=list)


class Problem(_Model):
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
    design: Design | None = None
    scenarios: Scenarios | None = None
    envelope: Envelope | None = None
    dispersions: dict[str, Any] | None = None
    _source: str = PrivateAttr(default="<dict>")

    # ------------------------------------------------------------------
    @property
    def source(self) -> str:
        """The file the problem was read from (for messages)."""
        return self._source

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
        (:class:`designer.dispersions.Dispersions`), or None."""
        from designer import dispersions

        def fail(path, message):
            raise ProblemError(path, message, self.source)

        return dispersions.parse(self, fail)


# --------------------------------------------------------------------------
# Loading


MECHANISM_KEYS = {
    "black_box": {"type", "duration", "delta_velocity", "delta_rate",
                  "delta_angle_deg", "delta_position"},
    "springs": {"type", "springs"},
    "thrusters": {"type", "thrusters"},
}


def load_problem(path: str | Path) -> Problem:
    """Read and validate a problem file.

    Parameters
    ----------
    path : str or Path
        A TOML file following SPEC section 4.

    Returns
    -------
    Problem

    Raises
    ------
    ProblemError
        The file is unreadable, not TOML, or violates the schema; the
        message names the file and the key path.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as exc:
        raise ProblemError("", f"cannot read the file ({exc.strerror})", str(path)) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProblemError("", f"not valid TOML: {exc}", str(path)) from None
    return problem_from_dict(data, source=str(path))


def problem_from_dict(data: dict, source: str = "<dict>") -> Problem:
    """Validate a problem given as a (TOML-like) dictionary.

    See :func:`load_problem`.
    """
    if not isinstance(data, dict):
        raise ProblemError("", "a problem must be a table", source)
    try:
        problem = Problem.model_validate(data)
    except ValidationError as exc:
        raise _first_error(exc, data, source) from None
    problem._source = source
    _check_semantics(problem, data)
    return problem


def format_path(loc: tuple) -> str:
    """``('strapons', 'inertia', 1)`` -> ``strapons.inertia[1]``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def _clean_loc(loc: tuple, data: Any, keep_last: bool) -> tuple:
    """The part of a pydantic location that names real keys and indices of
    ``data`` (pydantic adds union-branch and validator tags to locations)."""
    out = []
    node = data
    for n, part in enumerate(loc):
        if isinstance(node, dict) and isinstance(part, str) and part in node:
            out.append(part)
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node):
            out.append(part)
            node = node[part]
        elif keep_last and n == len(loc) - 1:
            out.append(part)
    return tuple(out)


def _model_at(loc: tuple) -> type[BaseModel] | None:
    """The pydantic model class whose fields live at ``loc`` (for suggestions)."""
    import typing

    model: Any = Problem
    for part in loc:
        if isinstance(part, int):
            continue
        field = model.model_fields.get(part)
        if field is None:
            return None
        ann = field.annotation
        candidates = [ann, *typing.get_args(ann)]
        nxt = None
        for c in candidates:
            for cc in [c, *typing.get_args(c)]:
                if isinstance(cc, type) and issubclass(cc, BaseModel):
                    nxt = cc
        if nxt is None:
            return None
        model = nxt
    return model


def _first_error(exc: ValidationError, data: dict, source: str) -> ProblemError:
    errors = exc.errors()
    # Report unknown keys and missing keys before type errors they may cause.
    order = {"extra_forbidden": 0, "missing": 1}
    errors.sort(key=lambda e: order.get(e["type"], 2))
    err = errors[0]
    kind = err["type"]
    loc = _clean_loc(err["loc"], data, keep_last=kind == "missing")
    path = format_path(loc)
    if kind == "extra_forbidden":
        parent = _model_at(loc[:-1])
        message = f"unknown key '{loc[-1]}'"
        if parent is not None:
            fields = list(parent.model_fields)
            close = difflib.get_close_matches(str(loc[-1]), fields, n=1, cutoff=0.6)
            if close:
                message += f" (did you mean '{close[0]}'?)"
            else:
                message += f"; expected one of: {', '.join(fields)}"
    elif kind == "missing":
        message = "missing required key"
    elif kind == "finite_number":
        message = f"must be a finite number (got {err.get('input')!r})"
    else:
        message = err["msg"]
        if "input" in err and not isinstance(err["input"], dict):
            message += f" (got {err['input']!r})"
        if err.get("ctx", {}).get("error") is not None and kind == "value_error":
            message = str(err["ctx"]["error"])
    more = len(errors) - 1
    if more:
        message += f" [and {more} more problem{'s' if more > 1 else ''} in the file]"
    return ProblemError(path, message, source)


def _check_semantics(p: Problem, raw: dict) -> None:
    """Rules that span several keys; raise :class:`ProblemError` on the first."""
    from designer.model import geometry  # late: geometry needs casadi

    def fail(path: str, message: str) -> None:
        raise ProblemError(path, message, p.source)

    if p.problem.output_step > p.problem.duration:
        fail("problem.output_step",
             f"must not exceed problem.duration ({p.problem.output_step} > {p.problem.duration})")

    for section, inertia in (("core", p.core.inertia), ("strapons", p.strapons.inertia)):
        for i in range(3):
            a, b, c = inertia[i], inertia[(i + 1) % 3], inertia[(i + 2) % 3]
            if a > b + c:
                fail(f"{section}.inertia[{i}]",
                     f"principal inertias violate the triangle inequality "
                     f"({a:g} > {b:g} + {c:g}): no rigid body has them")

    table = p.core.attitude_table
    if table is not None:
        if any(r != 0.0 for r in p.core.rates):
            fail("core.rates", "give either core.rates or core.attitude_table, not both")
        if len(table.time) != len(table.angles_deg):
            fail("core.attitude_table.angles_deg",
                 f"has {len(table.angles_deg)} rows but time has {len(table.time)}")
        if table.time[0] != 0.0:
            fail("core.attitude_table.time[0]", "must be 0 (the table starts at separation)")
        if any(a != 0.0 for a in table.angles_deg[0]):
            fail("core.attitude_table.angles_deg[0]",
                 "must be [0, 0, 0]: the core body frame coincides with C at t = 0")
        for k in range(1, len(table.time)):
            if not table.time[k] > table.time[k - 1]:
                fail(f"core.attitude_table.time[{k}]", "times must increase")

    s = p.strapons
    if s.radius < (p.core.diameter + s.diameter) / 2:
        fail("strapons.radius",
             f"strap-on overlaps the core at t = 0: radius {s.radius:g} m < (D + d)/2 = "
             f"{(p.core.diameter + s.diameter) / 2:g} m")
    if s.count >= 2:
        spacing = 2 * s.radius * math.sin(math.pi / s.count)
        if spacing < s.diameter:
            fail("strapons.count",
                 f"{s.count} strap-ons of diameter {s.diameter:g} m on radius {s.radius:g} m "
                 f"overlap each other at t = 0 (centre spacing {spacing:.4g} m)")
    for key in PER_STRAPON_DEFAULTS:
        values = getattr(s, key)
        if values is not None and len(values) != s.count:
            fail(f"strapons.{key}", f"needs one value per strap-on ({s.count}), got {len(values)}")
    if s.separating != "all":
        if not s.separating:
            fail("strapons.separating", "names no strap-on; use \"all\" or numbers 1..count")
        for i, n in enumerate(s.separating):
            if not 1 <= n <= s.count:
                fail(f"strapons.separating[{i}]",
                     f"strap-on {n} does not exist (numbers run 1..{s.count})")
        if len(set(s.separating)) != len(s.separating):
            fail("strapons.separating", "names a strap-on twice")

    m = p.mechanism
    raw_mech = raw.get("mechanism", {})
    allowed = MECHANISM_KEYS[m.type]
    for key in raw_mech:
        if key not in allowed:
            fail(f"mechanism.{key}",
                 f"does not fit mechanism type '{m.type}' (its keys: {', '.join(sorted(allowed))})")
    if m.type == "springs" and not m.springs:
        fail("mechanism.springs", "mechanism type 'springs' needs at least one [[mechanism.springs]]")
    if m.type == "thrusters" and not m.thrusters:
        fail("mechanism.thrusters",
             "mechanism type 'thrusters' needs at least one [[mechanism.thrusters]]")

    for i, sp in enumerate(m.springs):
        base = f"mechanism.springs[{i}]"
        laws = [k for k in ("stiffness", "force_polynomial", "force_table")
                if getattr(sp, k) is not None]
        if len(laws) != 1:
            fail(base, "give exactly one of stiffness, force_polynomial, force_table"
                 + (f" (got {', '.join(laws)})" if laws else ""))
        if sp.compression < 0:
            fail(f"{base}.compression", f"must be >= 0 (got {sp.compression:g})")
        q0 = geometry.spring_initial_length(p, sp)
        if q0 < 1e-9:
            fail(base, "core_point and strapon_point coincide at t = 0 (Q = 0): "
                 "the spring has no line of action")
        if sp.force_table is not None:
            t = sp.force_table
            if len(t.deflection) != len(t.force):
                fail(f"{base}.force_table.force",
                     f"has {len(t.force)} values but deflection has {len(t.deflection)}")
            for k in range(1, len(t.deflection)):
                if not t.deflection[k] > t.deflection[k - 1]:
                    fail(f"{base}.force_table.deflection[{k}]",
                         "deflections must increase")
            if t.deflection[0] < 0:
                fail(f"{base}.force_table.deflection[0]", "must be >= 0")

    for i, th in enumerate(m.thrusters):
        if th.burn[1] <= th.burn[0]:
            fail(f"mechanism.thrusters[{i}].burn",
                 f"cut-off {th.burn[1]:g} s must come after ignition {th.burn[0]:g} s")

    from designer import scenarios as _scenarios

    _scenarios.check(p, fail)
    from designer import envelope_section as _envelope

    _envelope.check(p, fail)
    from designer import dispersions as _dispersions

    _dispersions.parse(p, fail)
    if p.design is not None:
        _check_design(p, fail)

    names = [t.name for t in p.clearance.tips]
    for i, n in enumerate(names):
        if n in names[:i]:
            fail(f"clearance.tips[{i}].name", f"tip pair name '{n}' is used twice")
    if "tips" in p.clearance.criteria and not names:
        fail("clearance.tips", "criterion 'tips' needs at least one [[clearance.tips]] pair")


def _check_design(p: Problem, fail) -> None:
    """Design variables must be numeric keys of the problem, inside bounds."""
    from designer.model.parameters import numeric_leaves, problem_data

    leaves = numeric_leaves(problem_data(p))
    seen = set()
    for i, v in enumerate(p.design.variables):
        base = f"design.variables[{i}]"
        for path in v.paths:
            if path not in leaves:
                close = difflib.get_close_matches(path, list(leaves), n=1, cutoff=0.7)
                hint = f" (did you mean '{close[0]}'?)" if close else ""
                fail(f"{base}.path", f"'{path}' is not a numeric key of this problem{hint}")
            if path in seen:
                fail(f"{base}.path", f"'{path}' is set by two design variables")
            seen.add(path)
        if p.scenarios is not None and set(v.paths) & set(p.scenarios.values):
            fail(f"{base}.path", "a design variable cannot also be a scenario key")
        if not v.lower < v.upper:
            fail(f"{base}.upper", f"must exceed lower ({v.upper:g} <= {v.lower:g})")
        start = leaves[v.name] if v.initial is None else v.initial
        if not v.lower <= start <= v.upper:
            fail(f"{base}.initial" if v.initial is not None else f"{base}.lower",
                 f"the starting value {start:g} lies outside [{v.lower:g}, {v.upper:g}]")
    if "tips" in p.design.criteria and not p.clearance.tips:
        fail("design.criteria", "criterion 'tips' needs [[clearance.tips]] pairs")
