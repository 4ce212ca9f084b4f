"""The ``[design]`` section of a problem file (see docs/design.md)."""

from __future__ import annotations

import re
from typing import Annotated, Literal

from pydantic import Field

from designer.problem.reliability import Reliability
from designer.problem.types import Coordinate, Criterion, Moment, Rate, Real, StrictModel, zone_only

OBJECTIVES = ("core_moment_peak", "core_moment_rms", "total_impulse", "spring_energy",
              "max_min_clearance", "core_attitude_error_peak")
CONTROL_OBJECTIVES = ("core_attitude_error_peak",)
"""Objectives of the core's control loop: they need ``[core.control]``."""
CONTROL_PATHS = r"core\.control\..*"
"""Key paths of the loop's parameters (gains, limit, lag) as design variables."""

# Objectives that measure one kind of mechanism: its type, and the key paths
# (patterns) of the design variables the objective changes with.
_OBJECTIVE_NEEDS = {
    "total_impulse": ("thrusters", "side thrusters", "thrust levels and burn times",
                      r"mechanism\.thrusters\.\d+\.(thrust|burn\.[01])"),
    "spring_energy": ("springs", "springs", "spring laws and compressions",
                      r"mechanism\.springs\.\d+\.(stiffness|compression|force_polynomial\.\d+"
                      r"|force_table\.(deflection|force)\.\d+)"),
}
MOMENT_OBJECTIVES = ("core_moment_peak", "core_moment_rms")


class DesignVariable(StrictModel):
    """``[[design.variables]]``: a numeric key path the optimiser chooses,
    or several that take the same value (e.g. a spring's two attachment
    points moved together along the axis)."""

    path: Annotated[str, Field(min_length=1)] | Annotated[list[str], Field(min_length=1)]
    lower: Real
    upper: Real
    initial: Real | None = None
    scale: Annotated[Real, Field(gt=0)] | None = None

    @property
    def paths(self) -> list[str]:
        """Every key path this variable sets."""
        return [self.path] if isinstance(self.path, str) else list(self.path)

    @property
    def name(self) -> str:
        """The variable's name in reports: its first path."""
        return self.paths[0]


class DesignConstraints(StrictModel):
    """``[design.constraints]``: optional constraints beyond clearance."""

    final_radial_gap: Coordinate | None = None   # m, surface gap to the core at the window's end
    max_final_rate: Annotated[Rate, Field(gt=0)] | None = None  # rad/s, each body rate at the end
    max_core_moment: Annotated[Moment, Field(gt=0)] | None = None  # N m, mechanism moment on the core
    min_excursion_deg: Annotated[Real, Field(gt=0, lt=90)] | None = None  # deg, core's permissible excursion
    # deg, deg/s: the core's attitude and rate errors under [core.control]
    max_core_attitude_error_deg: Annotated[Real, Field(gt=0, lt=90)] | None = None
    max_core_rate_error_deg_s: Annotated[Real, Field(gt=0)] | None = None

    @property
    def of_control(self) -> list[str]:
        """The constraints set that need ``[core.control]``."""
        return [k for k in ("max_core_attitude_error_deg", "max_core_rate_error_deg_s")
                if getattr(self, k) is not None]


class Transcription(StrictModel):
    """``[design.transcription]``: the collocation scheme."""

    scheme: Literal["legendre", "radau"] = "legendre"
    degree: Annotated[int, Field(strict=True, ge=1, le=9)] = 3
    intervals: Annotated[int, Field(strict=True, ge=2)] = 30
    max_refinements: Annotated[int, Field(strict=True, ge=0)] = 2
    # IPOPT's Hessian of the Lagrangian: exact (built symbolically, the larger
    # part of a big NLP's time) or limited-memory quasi-Newton (docs/design.md)
    hessian: Literal["exact", "limited-memory"] = "exact"


class Design(StrictModel):
    """``[design]``: objective, variables, constraints, transcription."""

    objective: Literal["core_moment_peak", "core_moment_rms", "total_impulse", "spring_energy",
                       "max_min_clearance", "core_attitude_error_peak"]
    objective_scenario: Literal["worst", "nominal"] = "worst"
    start: Literal["convex", "simulation"] = "convex"  # designer.design.convex_start
    # local solves from this many seeded Latin-hypercube starts besides the
    # problem's own (designer.design.multistart); 0: the problem's start only
    multistart: Annotated[int, Field(strict=True, ge=0, le=64)] = 0
    multistart_seed: Annotated[int, Field(strict=True, ge=0)] = 0
    # s: wall-time budget of one solve; past it the solve returns its best
    # verified design (docs/design.md)
    max_seconds: Annotated[Real, Field(gt=0)] | None = None
    # local searches on the simulator from this many seeded Latin-hypercube
    # starts beside the NLP (designer.design.solve); None: 3 for problems of
    # at most 8 variables without a multistart or [design.reliability], else 0
    simulator_starts: Annotated[int, Field(strict=True, ge=0, le=64)] | None = None

    @property
    def simulator_start_count(self) -> int:
        """The simulator starts the solve runs (``simulator_starts`` resolved)."""
        if self.simulator_starts is not None:
            return self.simulator_starts
        # the reliability loop's solves start from the last optimum, as a
        # multistart's starts do: none by default
        return 3 if len(self.variables) <= 8 and self.multistart == 0 and self.reliability is None else 0
    criteria: list[Criterion] = Field(default_factory=zone_only, min_length=1)
    margin: Annotated[Real, Field(ge=0)] | None = None
    variables: list[DesignVariable] = Field(min_length=1)
    constraints: DesignConstraints = DesignConstraints()
    transcription: Transcription = Transcription()
    reliability: Reliability | None = None  # docs/reliability.md

    def inapplicable(self, mechanism: str, controlled: bool = False) -> list[tuple[str, str]]:
        """(key path, message) for each part of the design that cannot apply
        to a ``mechanism`` ("springs", "thrusters", "black_box"): an
        objective that would be constant whatever the design, which IPOPT
        would report "optimal" for nothing (issue 11). Only springs load the
        core in the model (Eq. 14): thrusters act on the strap-ons alone and
        the black box has no reaction modelled. ``controlled``: the core has
        ``[core.control]``, which the loop's objective and constraints need."""
        out = []
        kind = self.objective
        if not controlled:
            if kind in CONTROL_OBJECTIVES:
                out.append(("design.objective",
                            f"'{kind}' measures the core's attitude error under its control "
                            "loop, but the problem has no [core.control]: the core follows its "
                            "prescribed attitude exactly"))
            for key in self.constraints.of_control:
                out.append((f"design.constraints.{key}",
                            "needs [core.control]: without it the core follows its prescribed "
                            "attitude exactly"))
        elif kind in CONTROL_OBJECTIVES and mechanism != "springs" and not any(
                re.fullmatch(CONTROL_PATHS, path) for v in self.variables for path in v.paths):
            out.append(("design.objective",
                        f"'{kind}' changes only with the springs (the mechanism's moment on the "
                        f"core) or the loop's parameters (core.control.*); mechanism "
                        f"'{mechanism}' puts no moment on the core and no design variable sets "
                        "one of the loop's: every design would have the same value"))
        if kind in _OBJECTIVE_NEEDS:
            need, what, changes, pattern = _OBJECTIVE_NEEDS[kind]
            if mechanism != need:
                out.append(("design.objective",
                            f"'{kind}' measures {what}, but the mechanism is '{mechanism}': "
                            "it would be 0 whatever the design"))
            elif not any(re.fullmatch(pattern, path) for v in self.variables for path in v.paths):
                out.append(("design.objective",
                            f"'{kind}' changes only with {changes}, and no design variable "
                            "sets one: every design would have the same value"))
        if kind in MOMENT_OBJECTIVES and mechanism != "springs":
            why = ("acts on the strap-ons alone" if mechanism == "thrusters"
                   else "has no reaction on the core modelled")
            out.append(("design.objective",
                        f"'{kind}' measures the mechanism's moment on the core, but mechanism "
                        f"'{mechanism}' {why}: it would be 0 whatever the design"))
        if self.constraints.max_core_moment is not None and mechanism != "springs":
            out.append(("design.constraints.max_core_moment",
                        f"mechanism '{mechanism}' puts no modelled moment on the core: "
                        "the cap could never bind"))
        return out
