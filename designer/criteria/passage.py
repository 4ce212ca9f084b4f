"""When a strap-on is past the vehicle: the geometric half of the completion
test (docs/conventions.md §3, "When a separation is complete").

One symbolic function of the model's state, used by the single-case
simulator's continuation (:mod:`designer.simulation.completion`) and by the
batch evaluator's (:mod:`designer.batch.completion`) alike:

``aft_passage(x, t, p, mode) -> (N,)`` [m], positive once strap-on j has
passed: with a finite core, how far the forward-most point of its cylinder
(length l_f forward and l_a aft of its centre of mass, diameter d) lies
behind the plane of the vehicle's aft end, min(−L_a, h − l_a) along the
core's X1 (the core's aft face and the ring's aft faces at height h). With
an infinite core (``core.aft_length = inf``) there is no aft end: the value
is instead the *escape* room, the lateral distance of the strap-on's centre
of mass from the core's axis minus D/2, minus its bounding-sphere radius
√(l² + d²/4) (l the longer length), minus the margin.
"""

from __future__ import annotations

import casadi as ca

NAME = "aft_passage"
INFINITE = 1e6
"""m; a core aft length beyond this is infinite (no aft end: escape instead)."""


def build(model) -> ca.Function:
    """``aft_passage(x, t, p, mode) -> (N,)`` [m] of ``model`` (module notes)."""
    x, t, mode = model.x, model.t, model.mode
    xe = model.effective_state(x, t, mode)
    poses = model.poses(xe, t, mode)
    par = model.par
    lf, la, d = par("strapons.forward_length"), par("strapons.aft_length"), par("strapons.diameter")
    core_aft = par("core.aft_length")
    infinite = core_aft >= INFINITE
    aft_end = ca.fmin(-ca.fmin(core_aft, INFINITE), par("strapons.height") - la)
    reach = ca.sqrt(ca.fmax(lf, la) ** 2 + (0.5 * d) ** 2)
    axis = poses[0, 3:6].T  # the core's X1 in C
    rows = []
    for j in range(1, model.n + 1):
        rel = (poses[j, 0:3] - poses[0, 0:3]).T
        along = ca.dot(rel, axis)
        cos = ca.fmin(ca.fmax(ca.dot(poses[j, 3:6].T, axis), -1.0), 1.0)
        front = along + ca.fmax(lf * cos, -la * cos) + 0.5 * d * ca.sqrt(1.0 - cos ** 2)
        lateral = ca.norm_2(rel - along * axis)
        escape = lateral - 0.5 * par("core.diameter") - reach - par("clearance.margin")
        rows.append(ca.if_else(infinite, escape, aft_end - front))
    return ca.Function(NAME, [x, t, model.p, mode], [ca.vertcat(*rows)], ["x", "t", "p", "mode"],
                       ["passage"])


def function(compiled) -> ca.Function:
    """The compiled model's ``aft_passage``, built once per model structure
    and kept with its functions (not in the disk cache: it builds in
    milliseconds)."""
    f = compiled.functions.get(NAME)
    if f is None:
        f = compiled.functions[NAME] = build(compiled.model)
    return f


__all__ = ["INFINITE", "NAME", "build", "function"]
