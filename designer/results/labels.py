"""Short scenario labels for tables and legends: each key path without its
section when the rest still names one quantity (docs/conventions.md §5,
"Numbers on the console").

``strapons.thrust.magnitude = 35 kN`` becomes ``thrust.magnitude = 35 kN``,
``strapons.spring_force_factor.1 = 0.9`` becomes ``spring_force_factor
(strap-on 2) = 0.9`` and ``mechanism.springs.0.stiffness = 30 kN/m``
becomes ``springs.0.stiffness = 30 kN/m``; a path whose rest is a single
field (``strapons.mass``, ``core.inertia.1``) keeps its section: another
section may have a field of that name. The values are those of the full label
(:func:`designer.problem.scenarios.label`), in the same units.
"""

from __future__ import annotations

from designer.problem.units import path_text, value_text
from designer.problem.vehicle import PER_STRAPON_DEFAULTS


def short_path(path: str) -> str:
    """A key path for a narrow column: its section dropped when the rest,
    without trailing indices, still has a dot (``thrust.magnitude``,
    ``springs.0.stiffness``) or is a per-strap-on list
    (``release_delay (strap-on 3)``); else the whole path (``core.mass``,
    ``strapons.inertia.1``). Per-strap-on entries are numbered from 1."""
    section, _, rest = path.partition(".")
    parts = rest.split(".")
    while parts and parts[-1].isdigit():
        parts.pop()
    if len(parts) > 1 or (section == "strapons" and parts and parts[0] in PER_STRAPON_DEFAULTS):
        return path_text(path)[len(section) + 1:]
    return path_text(path)


def short_label(values: dict[str, float]) -> str:
    """A scenario's values with short key paths, joined by ", ";
    "nominal" when it sets nothing."""
    if not values:
        return "nominal"
    return ", ".join(f"{short_path(k)} = {value_text(k, v)}" for k, v in values.items())


__all__ = ["short_label", "short_path"]
