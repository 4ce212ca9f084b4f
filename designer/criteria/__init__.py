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


def build_look_ahead(model, names) -> "casadi.Function":  # noqa: F821
    """``look_ahead(x, t, p, mode, tau) -> g + tau dg/dt``, the smooth
    constraints of :func:`build_smooth` extrapolated linearly ``tau``
    seconds ahead, and their labels.

    The design's window-end condition (docs/conventions.md §3, "When a
    separation is complete"): at the window's end every entry must stay
    above the margin ``tau`` = one more window ahead, so that the NLP, the
    certificate and the local search keep to designs whose separating
    strap-ons are not closing on the core when the window ends. dg/dt is
    the total derivative along the one model's right-hand side (the core's
    attitude is prescribed in time, hence the partial in t).
    """
    smooth, labels = build_smooth(model, names)
    x, t, p, mode = model.x, model.t, model.p, model.mode
    tau = ca.SX.sym("tau")
    g = smooth(x, t, p, mode)
    rate = ca.jtimes(g, x, model.rhs(x, t, mode)) + ca.jacobian(g, t)
    return ca.Function("look_ahead", [x, t, p, mode, tau], [g + tau * rate],
                       ["x", "t", "p", "mode", "tau"], ["g_ahead"]), labels
