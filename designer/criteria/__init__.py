"""Collision criteria (paper "Geometry of Collision", docs/conventions.md §3).

Each criterion is a module with ``NAME``, ``build(model) -> casadi.Function``
(``(x, t, p, mode) -> (clearance[N], aux...)``, symbolic, from the one
model) and ``location(aux, j, model) -> str``. :mod:`designer.criteria.history`
turns them into numbers over a trajectory.
"""

from __future__ import annotations

import casadi as ca

from designer.criteria import distance, projection, tips, zone

CRITERIA = {m.NAME: m for m in (zone, tips, projection, distance)}

SYMBOLIC = tuple(name for name, module in CRITERIA.items() if hasattr(module, "build"))
"""Criteria written as CasADi functions of the state (``build(model)``):
the compiled simulator and the batch evaluator evaluate them; the others
(``distance``, by coal) are evaluated numerically along a trajectory."""


def is_symbolic(name: str) -> bool:
    """Whether criterion ``name`` has a symbolic ``build(model)``."""
    return name in SYMBOLIC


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

def build_smooth(model, names) -> "casadi.Function":  # noqa: F821
    """``smooth(x, t, p, mode) -> g`` stacking every smooth constraint of
    the criteria ``names`` (each must stay >= the margin), and the list of
    (criterion, strap-on number) of each entry of g."""

    x, t, mode = model.x, model.t, model.mode
    bodies = model.bodies(model.effective_state(x, t, mode), t, mode)
    g, labels = [], []
    for name in names:
        rows = criterion(name).smooth(model, bodies)
        for j, row in enumerate(rows, start=1):
            if j not in model.separating:
                continue
            g += row
            labels += [(name, j)] * len(row)
    return ca.Function("smooth_clearance", [x, t, model.p, mode], [ca.vertcat(*g)],
                       ["x", "t", "p", "mode"], ["g"]), labels
