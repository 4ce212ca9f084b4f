"""The physical sections of a problem file: ``[problem]``, ``[core]``,
``[strapons]``, ``[mechanism]`` and ``[clearance]`` (docs/problem-files.md,
frames and units in docs/conventions.md)."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BeforeValidator, Field, model_validator

from designer.problem import limits
from designer.problem.types import (
    Angle,
    Angles,
    Coordinate,
    Criterion,
    Distance,
    Duration,
    Factor,
    Factors,
    Force,
    Frequencies,
    Gains,
    Inertia,
    Length,
    LengthOrInf,
    Mass,
    Moment,
    Moments,
    Point,
    PositiveFactor,
    Rates,
    Real,
    SignedForce,
    Stiffness,
    StrictModel,
    Time,
    Velocity,
    zone_only,
)

# --------------------------------------------------------------------------
# Sections


def _separating(value: Any) -> Any:
    # one message for both forms (pydantic's union would report the "all"
    # branch for a list with one bad entry)
    if value == "all":
        return value
    if isinstance(value, list):
        for i, n in enumerate(value):
            if isinstance(n, bool) or not isinstance(n, int):
                raise ValueError(f"entry [{i}] is not a strap-on number (got {n!r}): give "
                                 "'all' or numbers 1..count")
        return value
    raise ValueError(f"must be 'all' or a list of strap-on numbers 1..count (got {value!r})")


def _folder_name(name: str) -> str:
    if set(name) == {"."}:
        raise ValueError(f"{name!r} is not a folder name of its own (results/{name} is not "
                         "inside results/); use letters, digits, '.', '_' or '-'")
    return name


class ProblemSection(StrictModel):
    """``[problem]``: name and time window."""

    # the folder results/<name>/: one path component, not "." or "..",
    # short enough for every file system (255 bytes) with the temporary names
    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9._-]+$", min_length=1, max_length=100),
                    AfterValidator(_folder_name)]
    duration: Duration
    output_step: Duration
    description: str = ""


class AttitudeTable(StrictModel):
    """``[core.attitude_table]``: prescribed core attitude, linear in time.

    ``angles_deg[k]`` are the 3-2-1 angles (θ1, θ2, θ3) of the core body
    frame relative to C at ``time[k]``; the first row is at t = 0 with zero
    angles (B_0 coincides with C at t = 0).
    """

    time: list[Time] = Field(min_length=2, max_length=int(limits.TABLE_ROWS.value))
    angles_deg: list[Angles] = Field(min_length=2, max_length=int(limits.TABLE_ROWS.value))


class ThrustCurve(StrictModel):
    """A thrust-time curve: ``factor[k]`` multiplies the thrust level at
    ``time[k]`` [s] after the curve's start (the strap-on's release, the
    thruster's ignition, t = 0 for the core); linear between the nodes and
    held after the last (docs/conventions.md, "Thrust-time curves"). Its
    nodes are time events of the integrator: no step straddles a kink."""

    time: list[Time] = Field(min_length=2, max_length=int(limits.TABLE_ROWS.value))
    factor: list[Factor] = Field(min_length=2, max_length=int(limits.TABLE_ROWS.value))


class CoreControl(StrictModel):
    """``[core.control]``: the core's attitude under its control system
    (docs/conventions.md, "The core's control loop").

    Per core body axis i: the commanded moment is
    ``-(kp_i e_i + kd_i ė_i + ki_i ∫e_i)``, saturated at ``max_moment_i``
    and applied through a first-order lag of ``actuator_time_constant``.
    Gains are given directly (``kp``, ``kd``) or as a bandwidth ω_n and
    damping ratio ζ (``kp = I ω_n²``, ``kd = 2 ζ ω_n I``, I the core's
    inertia about that axis).
    """

    kp: Gains | None = None                       # N m/rad
    kd: Gains | None = None                       # N m s/rad
    ki: Gains = [0.0, 0.0, 0.0]                   # N m/(rad s)
    bandwidth_rad_s: Frequencies | None = None    # rad/s
    damping_ratio: Factors | None = None
    max_moment: Annotated[list[Annotated[Moment, Field(gt=0)]],
                          Field(min_length=3, max_length=3)] | None = None  # N m; absent: unsaturated
    actuator_time_constant: Time = 0.0            # s; 0: no lag
    disturbance_moment: Moments = [0.0, 0.0, 0.0]  # N m, core body axes, from t = 0

    @model_validator(mode="after")
    def _one_gain_form(self) -> "CoreControl":
        direct = (self.kp is not None, self.kd is not None)
        modal = (self.bandwidth_rad_s is not None, self.damping_ratio is not None)
        if any(direct) and any(modal):
            raise ValueError("give the gains either as kp and kd or as bandwidth_rad_s and "
                             "damping_ratio, not both")
        if direct.count(True) == 1 or modal.count(True) == 1:
            missing = ("kd" if direct[0] else "kp") if any(direct) else \
                ("damping_ratio" if modal[0] else "bandwidth_rad_s")
            raise ValueError(f"'{missing}' is missing: the gains are kp with kd, or "
                             "bandwidth_rad_s with damping_ratio")
        if not any(direct) and not any(modal):
            raise ValueError("needs gains: kp and kd [N m/rad, N m s/rad], or bandwidth_rad_s "
                             "and damping_ratio")
        return self

    @property
    def modal(self) -> bool:
        """The gains are given as bandwidth and damping ratio."""
        return self.bandwidth_rad_s is not None


class Core(StrictModel):
    """``[core]``: the core with everything that stays on it (body 0)."""

    mass: Mass
    inertia: Inertia
    diameter: Length
    forward_length: LengthOrInf = math.inf
    aft_length: LengthOrInf = math.inf
    thrust: SignedForce = 0.0
    thrust_curve: ThrustCurve | None = None  # absent: constant thrust
    rates: Rates = [0.0, 0.0, 0.0]
    attitude_table: AttitudeTable | None = None
    control: CoreControl | None = None  # absent: ideal control (the attitude prescribed)


class StraponThrust(StrictModel):
    """``[strapons.thrust]``: residual (tail-off) thrust, constant or
    ``magnitude`` times a curve over the time since release."""

    magnitude: Force = 0.0
    point: Point = [0.0, 0.0, 0.0]
    cant_deg: Angle = 0.0
    cant_azimuth_deg: Angle = 0.0
    curve: ThrustCurve | None = None  # absent: constant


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


class Strapons(StrictModel):
    """``[strapons]``: a ring of identical strap-ons (bodies 1..N)."""

    count: Annotated[int, Field(strict=True, ge=1, le=int(limits.STRAPONS.value))]
    radius: Length
    height: Coordinate = 0.0
    azimuth_deg: Angle = 0.0
    separating: Annotated[Literal["all"] | list[int], BeforeValidator(_separating)] = "all"
    release_time: Time = 0.0
    mass: Mass
    inertia: Inertia
    diameter: Length
    forward_length: Length
    aft_length: Length
    thrust: StraponThrust = StraponThrust()
    release_delay: list[Time] | None = None
    spring_force_factor: list[PositiveFactor] | None = None
    thrust_factor: list[Factor] | None = None
    cant_error_deg: list[Angle] | None = None
    cant_azimuth_error_deg: list[Angle] | None = None

    @model_validator(mode="before")
    @classmethod
    def _per_strapon_defaults(cls, data: Any) -> Any:
        # per strap-on lists exist in every problem, so that a scenario or a
        # dispersion can name one strap-on's entry (strapons.release_delay.2)
        # (only for a count within the limit: 2**63 copies would exhaust memory
        # before the count's own check)
        if isinstance(data, dict) and isinstance(data.get("count"), int) \
                and 1 <= data["count"] <= limits.STRAPONS.value:
            data = dict(data)
            for key, default in PER_STRAPON_DEFAULTS.items():
                data.setdefault(key, [default] * data["count"])
        return data


class ForceTable(StrictModel):
    """Tabulated spring force P(δ): linear between points, held at the ends."""

    deflection: list[Coordinate] = Field(min_length=2, max_length=int(limits.TABLE_ROWS.value))
    force: list[Force] = Field(min_length=2, max_length=int(limits.TABLE_ROWS.value))


class Spring(StrictModel):
    """``[[mechanism.springs]]``: one spring, repeated on every strap-on."""

    core_point: Point
    strapon_point: Point
    compression: Coordinate
    stiffness: Stiffness | None = None
    force_polynomial: list[Real] | None = Field(default=None, min_length=1,
                                                max_length=int(limits.POLYNOMIAL.value))
    force_table: ForceTable | None = None

    @property
    def law(self) -> str:
        """Which force law is given: ``linear``, ``polynomial`` or ``table``."""
        if self.stiffness is not None:
            return "linear"
        if self.force_polynomial is not None:
            return "polynomial"
        return "table"


class Thruster(StrictModel):
    """``[[mechanism.thrusters]]``: one side thruster, on every strap-on."""

    point: Point
    thrust: Force
    cant_deg: Angle = 90.0
    cant_azimuth_deg: Angle = 0.0
    burn: tuple[Time, Time]
    ignition_delay: Time = 0.0  # s: the burn starts and ends this late after its commands
    curve: ThrustCurve | None = None  # thrust times a curve over the time since ignition


class Mechanism(StrictModel):
    """``[mechanism]``: black box, springs or side thrusters."""

    type: Literal["black_box", "springs", "thrusters"]
    duration: Time = 0.0
    delta_velocity: Velocity = [0.0, 0.0, 0.0]
    delta_rate: Rates = [0.0, 0.0, 0.0]
    delta_angle_deg: Angles = [0.0, 0.0, 0.0]
    delta_position: Point = [0.0, 0.0, 0.0]
    springs: list[Spring] = Field(default_factory=list, max_length=int(limits.SPRINGS.value))
    thrusters: list[Thruster] = Field(default_factory=list,
                                      max_length=int(limits.THRUSTERS.value))


CRITERIA = ("zone", "tips", "projection", "distance")


class TipPair(StrictModel):
    """``[[clearance.tips]]``: a critical strap-on point and its core counterpart."""

    name: Annotated[str, Field(min_length=1)]
    strapon_point: Point
    core_point: Point


class Clearance(StrictModel):
    """``[clearance]``: which criteria decide the outcome, and the margin."""

    criteria: list[Criterion] = Field(default_factory=zone_only, min_length=1)
    margin: Distance = 0.0
    tips: list[TipPair] = Field(default_factory=list, max_length=int(limits.TIP_PAIRS.value))


MECHANISM_KEYS = {
    "black_box": {"type", "duration", "delta_velocity", "delta_rate",
                  "delta_angle_deg", "delta_position"},
    "springs": {"type", "springs"},
    "thrusters": {"type", "thrusters"},
}
"""The keys that belong to each mechanism type (the others are refused)."""
