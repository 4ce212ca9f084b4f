"""Rules of a problem file that span several keys (the second validation
pass, after the per-key types of pydantic)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NoReturn

import numpy as np

from designer.errors import ProblemError
from designer.problem import aerodynamics, dispersions, envelope, limits, reliability, scenarios
from designer.problem.paths import numeric_leaves, problem_data
from designer.problem.schema import Problem
from designer.problem.suggest import not_a_key
from designer.problem.vehicle import MECHANISM_KEYS, PER_STRAPON_DEFAULTS, Spring, Strapons

Fail = Callable[[str, str], NoReturn]


def check_semantics(p: Problem, raw: dict) -> None:
    """Rules that span several keys; raise :class:`ProblemError` on the first.

    Parameters
    ----------
    p : Problem
        The problem, valid key by key.
    raw : dict
        The dictionary it was read from (to tell keys given from defaults).
    """

    def fail(path: str, message: str) -> NoReturn:
        raise ProblemError(path, message, p.source)

    _check_window(p, fail)
    _check_sizes(p, fail)
    _check_bodies(p, fail)
    _check_attitude_table(p, fail)
    _check_thrust_curves(p, fail)
    _check_ring(p, fail)
    _check_mechanism(p, raw.get("mechanism", {}), fail)
    scenarios.check(p, fail)
    envelope.check(p, fail)
    dispersions.parse(p, fail)
    if p.design is not None:
        _check_design(p, fail)
        reliability.check(p, fail)
    _check_tips(p, fail)
    aerodynamics.check(p.aerodynamics, fail)


def _check_window(p: Problem, fail: Fail) -> None:
    if p.problem.output_step > p.problem.duration:
        fail("problem.output_step",
             f"must not exceed problem.duration ({p.problem.output_step} > {p.problem.duration})")


def window_end(p: Problem) -> float:
    """Latest time of the output grid [s]: the last release (with its
    delay and a black box's duration) plus problem.duration."""
    s, m = p.strapons, p.mechanism
    delays = s.release_delay or []
    last = max((delays[n - 1] for n in p.separating if 0 < n <= len(delays)), default=0.0)
    extra = m.duration if m.type == "black_box" else 0.0
    return s.release_time + last + extra + p.problem.duration


def _check_sizes(p: Problem, fail: Fail) -> None:
    """The documented limits that span keys (docs/problem-files.md, Limits)."""
    # output steps of the grid (as the simulator lays it: the last one may be short)
    samples = math.ceil(window_end(p) / p.problem.output_step - 1e-9)
    if samples > limits.OUTPUT_SAMPLES.value:
        fail("problem.output_step", f"the output grid to {window_end(p):g} s has "
             + limits.too_many(samples, limits.OUTPUT_SAMPLES))
    if "distance" in p.clearance.criteria:
        work = samples * len(p.separating)
        if work > limits.DISTANCE_SAMPLES.value:
            fail("clearance.criteria", f"'distance' over {samples:,} output steps of "
                 f"{len(p.separating)} separating strap-on(s) is "
                 + limits.too_many(work, limits.DISTANCE_SAMPLES)
                 + "; use a coarser problem.output_step or the other criteria")
    for i, sp in enumerate(p.mechanism.springs):
        base = f"mechanism.springs[{i}]"
        if sp.force_polynomial is not None:
            # the largest force the law can give over its stroke
            stroke = max(abs(sp.compression), 0.0)
            peak = sum(abs(c) * stroke ** k for k, c in enumerate(sp.force_polynomial))
            if not peak <= limits.FORCE.value:
                fail(f"{base}.force_polynomial",
                     f"can give {peak:g} N over the compression of {stroke:g} m: more than "
                     f"the limit of {limits.FORCE.text()}; docs/problem-files.md, Limits")
    if p.scenarios is not None:
        lists = list(p.scenarios.values.values())
        count = (len(lists[0]) if lists else 0) if p.scenarios.combine == "zip" \
            else math.prod(len(v) for v in lists)
        if count > limits.SCENARIOS.value:
            fail("scenarios", f"combine = \"{p.scenarios.combine}\" gives "
                 + limits.too_many(count, limits.SCENARIOS))
    env = p.envelope
    if env is not None:
        rows = 1
        if p.scenarios is not None:
            rows = len(scenarios.expand(p)) if p.scenarios.combine == "zip" else \
                math.prod(len(v) for v in p.scenarios.values.values())
        cases = env.axes[0].points * env.axes[1].points * rows
        if cases > limits.ENVELOPE_CASES.value:
            fail("envelope.axes", f"{env.axes[0].points} x {env.axes[1].points} points in {rows} "
                 "scenario(s) are " + limits.too_many(cases, limits.ENVELOPE_CASES))
        if env.step is not None and window_end(p) / env.step > limits.BATCH_STEPS.value:
            fail("envelope.step", f"the window of {window_end(p):g} s takes "
                 + limits.too_many(window_end(p) / env.step, limits.BATCH_STEPS))
    if p.design is not None:
        if p.design.margin is not None and p.design.margin > limits.LENGTH.value:
            fail("design.margin", limits.out_of_range(p.design.margin, 0.0, limits.LENGTH.value,
                                                      limits.LENGTH))
        for i, v in enumerate(p.design.variables):
            if v.scale is not None and v.scale > limits.SCALE.value:
                fail(f"design.variables[{i}].scale", limits.out_of_range(
                    v.scale, 0.0, limits.SCALE.value, limits.SCALE))
        tr = p.design.transcription
        if tr.intervals > limits.INTERVALS.value:
            fail("design.transcription.intervals", "asks for "
                 + limits.too_many(tr.intervals, limits.INTERVALS))
        if tr.max_refinements > limits.REFINEMENTS.value:
            fail("design.transcription.max_refinements", "asks for "
                 + limits.too_many(tr.max_refinements, limits.REFINEMENTS))


def _check_bodies(p: Problem, fail: Fail) -> None:
    for section, inertia in (("core", p.core.inertia), ("strapons", p.strapons.inertia)):
        for i in range(3):
            a, b, c = inertia[i], inertia[(i + 1) % 3], inertia[(i + 2) % 3]
            if a > b + c:
                fail(f"{section}.inertia[{i}]",
                     f"principal inertias violate the triangle inequality "
                     f"({a:g} > {b:g} + {c:g}): no rigid body has them")


def _check_attitude_table(p: Problem, fail: Fail) -> None:
    table = p.core.attitude_table
    if table is None:
        return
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


def _check_thrust_curves(p: Problem, fail: Fail) -> None:
    curves = [("core.thrust_curve", p.core.thrust_curve),
              ("strapons.thrust.curve", p.strapons.thrust.curve)]
    if p.mechanism.type == "thrusters":
        curves += [(f"mechanism.thrusters[{k}].curve", t.curve)
                   for k, t in enumerate(p.mechanism.thrusters)]
    for path, curve in curves:
        if curve is None:
            continue
        if len(curve.factor) != len(curve.time):
            fail(f"{path}.factor", f"has {len(curve.factor)} entries but time has {len(curve.time)}")
        if curve.time[0] != 0.0:
            fail(f"{path}.time[0]", "must be 0 (the curve starts at its release, ignition or t = 0)")
        for k in range(1, len(curve.time)):
            if not curve.time[k] > curve.time[k - 1]:
                fail(f"{path}.time[{k}]", f"times must increase ({curve.time[k]:g} s after "
                                          f"{curve.time[k - 1]:g} s)")


def _check_ring(p: Problem, fail: Fail) -> None:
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


def _check_mechanism(p: Problem, raw_mech: dict, fail: Fail) -> None:
    m = p.mechanism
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
        _check_spring(p, sp, f"mechanism.springs[{i}]", fail)
    for i, th in enumerate(m.thrusters):
        if th.burn[1] <= th.burn[0]:
            fail(f"mechanism.thrusters[{i}].burn",
                 f"cut-off {th.burn[1]:g} s must come after ignition {th.burn[0]:g} s")


def _check_spring(p: Problem, sp: Spring, base: str, fail: Fail) -> None:
    laws = [k for k in ("stiffness", "force_polynomial", "force_table")
            if getattr(sp, k) is not None]
    if len(laws) != 1:
        fail(base, "give exactly one of stiffness, force_polynomial, force_table"
             + (f" (got {', '.join(laws)})" if laws else ""))
    if sp.compression < 0:
        fail(f"{base}.compression", f"must be >= 0 (got {sp.compression:g})")
    if spring_initial_length(p.strapons, sp) < 1e-9:
        fail(base, "core_point and strapon_point coincide at t = 0 (Q = 0): "
             "the spring has no line of action")
    t = sp.force_table
    if t is not None:
        if len(t.deflection) != len(t.force):
            fail(f"{base}.force_table.force",
                 f"has {len(t.force)} values but deflection has {len(t.deflection)}")
        for k in range(1, len(t.deflection)):
            if not t.deflection[k] > t.deflection[k - 1]:
                fail(f"{base}.force_table.deflection[{k}]", "deflections must increase")
        if t.deflection[0] < 0:
            fail(f"{base}.force_table.deflection[0]", "must be >= 0")


def spring_initial_length(strapons: Strapons, spring: Spring) -> float:
    """Distance Q [m] between a spring's attachment points at t = 0.

    At t = 0 both bodies' frames coincide with C, and the strap-on's centre
    of mass and the core point e_p both turn with the azimuth φ about X_C1
    (docs/conventions.md), so the length is that of the strap-on at φ = 0:
    ``|(h, r, 0) + f_p - e_p|``, identical on every strap-on of the ring.
    """
    offset = (np.array([strapons.height, strapons.radius, 0.0]) + np.asarray(spring.strapon_point)
              - np.asarray(spring.core_point))
    return float(np.linalg.norm(offset))


def _check_tips(p: Problem, fail: Fail) -> None:
    names = [t.name for t in p.clearance.tips]
    for i, n in enumerate(names):
        if n in names[:i]:
            fail(f"clearance.tips[{i}].name", f"tip pair name '{n}' is used twice")
    if "tips" in p.clearance.criteria and not names:
        fail("clearance.tips", "criterion 'tips' needs at least one [[clearance.tips]] pair")


def _check_design(p: Problem, fail: Fail) -> None:
    """Design variables must be numeric keys of the problem, inside bounds."""
    assert p.design is not None
    design = p.design
    leaves = numeric_leaves(problem_data(p))
    seen = set()
    for i, v in enumerate(design.variables):
        base = f"design.variables[{i}]"
        for path in v.paths:
            if path not in leaves:
                fail(f"{base}.path", not_a_key(path, leaves))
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
    if "tips" in design.criteria and not p.clearance.tips:
        fail("design.criteria", "criterion 'tips' needs [[clearance.tips]] pairs")
    for path, message in design.inapplicable(p.mechanism.type, p.core.control is not None):
        fail(path, message)
