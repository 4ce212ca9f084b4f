"""The unit of every key path, and a key path and its value as text for
people (figure legends, tables, messages of the studies).

One home for units: the schema's field types say them in comments
(``designer/problem/types.py``), this table says them to code. A key path
names its unit through its field, the last part that is not an index
(``mechanism.thrusters.1.burn.0`` -> ``burn`` -> s). Per-strap-on entries
are shown with the strap-on numbered from 1, as in the files' lists
(``strapons.thrust_factor.0`` -> ``strapons.thrust_factor (strap-on 1)``).
"""

from __future__ import annotations

import math

from designer.problem.vehicle import PER_STRAPON_DEFAULTS

FIELD_UNITS: dict[str, str] = {
    # [problem], [clearance]
    "duration": "s", "output_step": "s", "margin": "m",
    # [core], [strapons]
    "mass": "kg", "inertia": "kg m^2", "diameter": "m", "forward_length": "m", "aft_length": "m",
    "thrust": "N", "magnitude": "N", "rates": "rad/s", "time": "s", "radius": "m", "height": "m",
    "release_time": "s", "release_delay": "s", "point": "m",
    "thrust_factor": "", "spring_force_factor": "",
    # [mechanism]
    "delta_velocity": "m/s", "delta_rate": "rad/s", "delta_position": "m",
    "core_point": "m", "strapon_point": "m", "compression": "m", "stiffness": "N/m",
    "deflection": "m", "force": "N", "burn": "s", "ignition_delay": "s",
    "factor": "",  # a thrust-time curve's factor, the proximity increments' uncertainty factor
    # [core.control]
    "kp": "N m/rad", "kd": "N m s/rad", "ki": "N m/(rad s)", "bandwidth_rad_s": "rad/s",
    "damping_ratio": "", "max_moment": "N m", "actuator_time_constant": "s",
    "disturbance_moment": "N m",
    # [aerodynamics] (docs/aerodynamics.md)
    "q": "Pa", "speed": "m/s", "mach": "", "reference_area": "m^2", "reference_length": "m",
    "moment_reference_point": "m", "CA0": "", "CY0": "", "CN0": "", "Cl0": "", "Cm0": "", "Cn0": "",
    "CN_alpha": "1/rad", "CY_beta": "1/rad", "Cm_alpha": "1/rad", "Cn_beta": "1/rad",
    "Cmq": "", "Cnr": "", "CA": "", "CY": "", "CN": "", "Cl": "", "Cm": "", "Cn": "",
    "gap": "m", "axial": "m", "theta2": "deg", "theta3": "deg",
    "force_factor": "", "moment_factor": "",
}
"""Unit of each numeric field, by the field's name ("" for a factor).
Fields whose names end in ``_deg`` are in degrees; a coefficient i of
``force_polynomial`` is in N/m^i."""


def _field(path: str) -> tuple[str, list[str]]:
    """The field a key path names and the indices after it."""
    parts = path.split(".")
    indices: list[str] = []
    while parts and parts[-1].isdigit():
        indices.insert(0, parts.pop())
    if not parts:
        raise KeyError(path)
    return parts[-1], indices


def unit(path: str) -> str:
    """The unit of the number at a key path ("" for a factor).

    Raises
    ------
    KeyError
        The path names no numeric field of a problem file.
    """
    name, indices = _field(path)
    if name.endswith("_deg"):
        return "deg"
    if name == "force_polynomial":
        i = int(indices[0]) if indices else 0
        return {0: "N", 1: "N/m"}.get(i, f"N/m^{i}")
    return FIELD_UNITS[name]


def path_text(path: str) -> str:
    """A key path for people: a per-strap-on entry names its strap-on from 1
    (``strapons.release_delay.2`` -> ``strapons.release_delay (strap-on 3)``)."""
    head, _, last = path.rpartition(".")
    if last.isdigit() and head.startswith("strapons.") and head.split(".", 1)[1] in PER_STRAPON_DEFAULTS:
        return f"{head} (strap-on {int(last) + 1})"
    return path


_PREFIXED = ("N", "N/m", "N s", "N m")


def value_text(path: str, value: float) -> str:
    """A value with its unit, in kN (MN) from 1e3 (1e6) for forces and
    stiffnesses: ``35 kN``, ``0 N``, ``0.05 s``, ``1.05``."""
    u = unit(path)
    v = float(value)
    if u in _PREFIXED and math.isfinite(v):
        for scale, prefix in ((1e6, "M"), (1e3, "k")):
            if abs(v) >= scale:
                v, u = v / scale, prefix + u
                break
    return f"{v:g} {u}".rstrip()


def assignment_text(path: str, value: float) -> str:
    """``strapons.thrust.magnitude = 35 kN``: a key path set to a value."""
    return f"{path_text(path)} = {value_text(path, value)}"


__all__ = ["FIELD_UNITS", "assignment_text", "path_text", "unit", "value_text"]


OBJECTIVE_UNITS = {"total_impulse": "N s", "spring_energy": "J", "core_moment_peak": "N m",
                   "core_moment_rms": "N m", "max_min_clearance": "m",
                   "core_attitude_error_peak": "deg"}
"""The unit of each design objective (``[design] objective``)."""
