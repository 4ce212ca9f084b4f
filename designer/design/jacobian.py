"""The design NLP's constraint Jacobian, assembled by the chain rule
around its mapped model calls.

CasADi differentiates a constraint graph by forward sweeps in as many
directions as the Jacobian's colouring needs, each sweep through the whole
graph. In the design NLP a few rows depend on many variables (the core's
rows and the moment's at a point, on every strap-on's states there; up to
48 variables for six strap-ons), and they set the colouring of all 16,556
rows: 55 sweeps, an 84,403-instruction Jacobian that took 1 s to build and
63 ms per evaluation, at every IPOPT iteration.

Here the graph is cut at its mapped model calls
(:meth:`designer.design.pointwise.PointFunctions.at`, each with its
block-diagonal Jacobian ``D_k``)::

    g(x) = glue(x, Y_1(I_1(x)), ..., Y_n(I_n(x)))
    dg/dx = d glue/dx + sum_k d glue/dY_k . D_k . dI_k/dx

The glue (collocation defects, the criteria's rows, the moment's squares,
the jumps at releases) and the inputs ``I_k`` (the points' states, times
and design parameters) are cheap expressions once the calls are cut out:
the glue's rows depend on at most 6 of (x, Y) but for a few (a phase's
start after a release), so its partial Jacobians are built once in SX,
the narrow rows by forward AD in 6 directions and the wide ones apart
(:func:`sparse_jacobian`); the inputs are linear in x, their Jacobian a
constant matrix; the products are products of sparse matrices in MX. The
result equals CasADi's own Jacobian to rounding
(tests/unit/test_assembled_jacobian.py): 25 ms per evaluation for six
strap-ons, built in 0.6 s.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

WIDE_ROW = 8
"""Rows with more nonzeros than this are differentiated apart from the others."""


@dataclass(frozen=True)
class MappedCall:
    """One call of a mapped point function in an NLP's graph.

    Attributes
    ----------
    output : MX
        The call's output, as used in the graph.
    function : casadi.Function
        The mapped function ``(X, T, Q, B) -> Y``, whose Jacobian is its
        block-diagonal custom Jacobian (zero with respect to ``B``).
    inputs : list of MX
        ``[X, T, Q, B]`` as passed.
    """

    output: ca.MX
    function: ca.Function
    inputs: list


def sparse_jacobian(expr: ca.SX, wrt: ca.SX) -> ca.SX:
    """``d expr / d wrt`` with the rows of more than :data:`WIDE_ROW`
    nonzeros differentiated apart: forward AD needs at least as many
    directions as the widest row has nonzeros, so a handful of wide rows
    would make every row pay for them (32 directions instead of 6 for the
    six-strap-on glue: 0.75 s instead of 0.25 s)."""
    pattern = ca.jacobian_sparsity(expr, wrt)
    width = np.diff(np.asarray(pattern.T.colind()))  # nonzeros per row
    wide = [int(i) for i in np.nonzero(width > WIDE_ROW)[0]]
    if not wide or len(wide) == expr.numel():
        return ca.jacobian(expr, wrt)
    narrow = [int(i) for i in np.nonzero(width <= WIDE_ROW)[0]]
    stacked = ca.vertcat(ca.jacobian(expr[narrow], wrt), ca.jacobian(expr[wide], wrt))
    place = np.empty(expr.numel(), dtype=int)
    place[narrow + wide] = np.arange(expr.numel())
    return stacked[[int(i) for i in place], :]


def assembled_jacobian(x: ca.MX, p: ca.MX, g: ca.MX, calls: list[MappedCall]) -> ca.Function:
    """The Jacobian of ``g`` with respect to ``x`` and ``p``,
    ``(x, p) -> (dg/dx, dg/dp)``, assembled around ``calls`` (module
    docstring). Every mapped call in ``g`` should be among them; one that
    is not is expanded into the glue (correct, only slower)."""
    n_x, n_p = x.numel(), p.numel()
    ys = [ca.MX.sym(f"y{k}", c.output.sparsity()) for k, c in enumerate(calls)]
    y_all = ca.veccat(*ys)
    glue = ca.graph_substitute(g, [c.output for c in calls], ys)
    inputs = ca.vertcat(*[ca.vec(c.inputs[i]) for c in calls for i in range(3)])  # X, T, Q (B: constant)

    # the glue's partial Jacobians in SX, once, with respect to (x, p) and to
    # the calls' outputs
    glue_sx = ca.Function("glue", [ca.vertcat(x, p), y_all], [glue]).expand()
    wrt, y_sx = glue_sx.sx_in()
    d_glue = sparse_jacobian(glue_sx(wrt, y_sx), ca.vertcat(wrt, y_sx))
    n = n_x + n_p
    partials = ca.Function("glue_jacobian", [wrt, y_sx], [d_glue[:, :n], d_glue[:, n:]])
    # the inputs' (the points' states, times and parameters: linear in the
    # NLP's variables, so a constant matrix, unless a transcription makes them not)
    inputs_fn = ca.Function("inputs", [ca.vertcat(x, p)], [inputs])
    d_inputs_expr = ca.jacobian(inputs, ca.vertcat(x, p))
    d_inputs_fn = ca.Function("inputs_jacobian", [ca.vertcat(x, p)], [d_inputs_expr])
    constant = not ca.depends_on(d_inputs_expr, ca.vertcat(x, p))
    d_inputs_value = d_inputs_fn(np.zeros(n)) if constant else None

    # the chain in MX: products of sparse matrices, each call's block
    # Jacobians (X, T, Q side by side) on one block diagonal
    X, P = ca.MX.sym("x", n_x), ca.MX.sym("p", n_p)
    XP = ca.vertcat(X, P)
    ins = ca.vertsplit(inputs_fn(XP), [int(i) for i in np.cumsum([0] + [
        c.inputs[i].numel() for c in calls for i in range(3)])])
    y_values, blocks = [], []
    for k, c in enumerate(calls):
        args = [ca.reshape(ins[3 * k + i], c.inputs[i].shape) for i in range(3)] + [c.inputs[3]]
        y = c.function(*args)
        y_values.append(ca.vec(y))
        blocks.append(ca.horzcat(*c.function.jacobian()(*args, y)[:3]))
    d_wrt, d_y = partials(XP, ca.vertcat(*y_values))
    d_inputs = d_inputs_value if d_inputs_value is not None else d_inputs_fn(XP)
    full = d_wrt + ca.mtimes(d_y, ca.mtimes(ca.diagcat(*blocks), d_inputs))
    return ca.Function("jac_g", [X, P], [full[:, :n_x], full[:, n_x:]], ["x", "p"], ["jac_g_x", "jac_g_p"])


class _Constraints(ca.Callback):
    """``(x, p) -> g`` with a given Jacobian and its sparsity (a plain
    Function would have CasADi find the sparsity by propagating bit
    patterns through the whole graph of g: 0.2 s per six-strap-on NLP)."""

    def __init__(self, g: ca.Function, jac: ca.Function):
        ca.Callback.__init__(self)
        self.g, self.jac = g, jac
        self.construct("nlp_g", {"enable_fd": False})

    def get_n_in(self):
        return 2

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ("x", "p")[i]

    def get_name_out(self, i):
        return "g"

    def get_sparsity_in(self, i):
        return self.g.sparsity_in(i)

    def get_sparsity_out(self, i):
        return self.g.sparsity_out(0)

    def eval(self, arg):
        return self.g.call(arg)

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        X, P = ca.MX.sym("x", self.g.sparsity_in(0)), ca.MX.sym("p", self.g.sparsity_in(1))
        out = ca.MX.sym("out_g", self.g.sparsity_out(0))
        return ca.Function(name, [X, P, out], list(self.jac.call([X, P])), inames, onames, opts)

    def has_jac_sparsity(self, oind, iind):
        return True

    def get_jac_sparsity(self, oind, iind, symmetric):
        return self.jac.sparsity_out(iind)


def with_jacobian(x: ca.MX, p: ca.MX, g: ca.MX, jac: ca.Function) -> ca.Function:
    """``(x, p) -> g`` whose Jacobian is ``jac`` (:func:`assembled_jacobian`),
    for an NLP oracle. A :class:`casadi.Callback`: keep a reference to it
    as long as a solver uses it."""
    return _Constraints(ca.Function("nlp_g_graph", [x, p], [g], ["x", "p"], ["g"]), jac)


__all__ = ["MappedCall", "assembled_jacobian", "sparse_jacobian", "with_jacobian"]
