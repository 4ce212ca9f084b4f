"""Collision criteria (paper "Geometry of Collision", SPEC section 3).

Each criterion is a module with ``NAME``, ``build(model) -> casadi.Function``
(``(x, t, p, mode) -> (clearance[N], aux...)``, symbolic, from the one
model) and ``location(aux, j, model) -> str``. :mod:`designer.clearance.history`
turns them into numbers over a trajectory.
"""

from __future__ import annotations

from designer.clearance import projection, tips, zone

CRITERIA = {m.NAME: m for m in (zone, tips, projection)}


def criterion(name: str):
    """The criterion module called ``name``.

    Raises
    ------
    NotImplementedError
        The criterion is part of the schema but not available yet.
    """
    if name not in CRITERIA:
        raise NotImplementedError(
            f"clearance criterion '{name}' is not available in this version "
            f"(available: {', '.join(CRITERIA)})")
    return CRITERIA[name]
