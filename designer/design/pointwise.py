"""Model functions at many collocation points, differentiated point by point.

CasADi differentiates an NLP as one graph: with ``expand=True`` it builds
the scalar Jacobian of every point in every direction of the NLP's
colouring (for the six-strap-on design, 15 s of a 43 s solve went into
building it), and without expansion it sweeps those directions through
every mapped call at each evaluation. But collocation points are
independent: the Jacobian of a model function mapped over M points is block
diagonal, each block the Jacobian of the one small point function. Here
each mapped call carries exactly that as its custom Jacobian (CasADi's
``custom_jacobian`` with ``jac_penalty = 0``): the point Jacobian is built
once per function and mode, evaluated by ``map``, and its blocks are put
on the diagonal by a sparsity cast (the nonzeros of a row of blocks and of
the block diagonal come in the same order, column by column).

The point functions take the parameter vector split in two: ``q``, the
entries that depend on the design variables, differentiated; and ``base``,
the scenario's numbers for all entries, a constant whose Jacobian is
declared zero. Keeping the ~90 constant parameters out of the derivatives
keeps each point Jacobian small (156 instead of 1,242 nonzeros for the
six-strap-on right-hand side).
"""

from __future__ import annotations

from typing import cast

import casadi as ca
import numpy as np

from designer.design.jacobian import MappedCall


class PointFunctions:
    """Model functions with the mode fixed, mapped over collocation points.

    Parameters
    ----------
    functions : dict of casadi.Function
        The compiled model's functions ``f(x, t, p, mode)``.
    design_rows : list of int
        Rows of the parameter vector that depend on the design variables.
    n_params : int
        Length of the parameter vector.
    """

    def __init__(self, functions, design_rows: list[int], n_params: int):
        self.functions = functions
        self.rows = list(design_rows)
        self.n_params = n_params
        self._points: dict = {}
        self._maps: dict = {}

    def split(self, p_sym: ca.MX, p_base) -> tuple[ca.MX, ca.DM]:
        """(q, base): the design-dependent entries of ``p_sym`` and the numbers of all."""
        return p_sym[self.rows], ca.DM(np.asarray(p_base, dtype=float).ravel())

    def point(self, name: str, mode, function=None) -> tuple[ca.Function, ca.Function]:
        """The point function ``(x, t, q, base) -> y`` and its Jacobian function."""
        key = (name, tuple(np.asarray(mode, dtype=int)))
        if key not in self._points:
            f = function if function is not None else self.functions[name]
            x = ca.SX.sym("x", f.size1_in(0))
            t = ca.SX.sym("t")
            q = ca.SX.sym("q", len(self.rows))
            base = ca.SX.sym("base", self.n_params)
            entries = [base[i] for i in range(self.n_params)]
            for k, i in enumerate(self.rows):
                entries[i] = q[k]
            y = f(x, t, ca.vertcat(*entries), ca.DM(mode))
            tag = f"{name}_{len(self._points)}"
            fn = ca.Function(f"point_{tag}", [x, t, q, base], [y])
            # one Jacobian split in three (three Jacobians took twice as long to build)
            J = ca.jacobian(y, ca.vertcat(x, t, q))
            nx = x.numel()
            jac = ca.Function(f"point_jac_{tag}", [x, t, q, base],
                              [J[:, :nx], J[:, nx:nx + 1], J[:, nx + 1:]])
            self._points[key] = (fn, jac)
        return self._points[key]

    def mapped(self, name: str, mode, M: int, function=None) -> ca.Function:
        """``(X (nx, M), T (1, M), Q (nq, M), B (np, M)) -> Y (ny, M)`` with its
        block-diagonal Jacobian as custom Jacobian."""
        key = (name, tuple(np.asarray(mode, dtype=int)), M)
        if key not in self._maps:
            fn, jac = self.point(name, mode, function)
            tag = f"{fn.name()}_x{M}"
            ins = [ca.MX.sym(f"i{k}", fn.size1_in(k), M) for k in range(4)]
            out = ca.MX.sym("out_o0", fn.size1_out(0), M)
            blocks = jac.map(M)(*ins[:3], ins[3])
            diagonal = [_block_diagonal(blocks[k], jac.sparsity_out(k), M) for k in range(3)]
            ny = fn.size1_out(0)
            zero = ca.MX(ca.Sparsity(ny * M, self.n_params * M))  # base: a constant
            custom = ca.Function(f"jac_{tag}", [*ins, out], [*diagonal, zero],
                                 ["i0", "i1", "i2", "i3", "out_o0"],
                                 ["jac_o0_i0", "jac_o0_i1", "jac_o0_i2", "jac_o0_i3"])
            body = fn.map(M)(*ins)
            self._maps[key] = ca.Function(tag, ins, [body], ["i0", "i1", "i2", "i3"], ["o0"],
                                          {"custom_jacobian": custom, "jac_penalty": 0})
        return self._maps[key]

    def at(self, name: str, mode, X: ca.MX, T: ca.MX, p_sym: ca.MX, p_base,
           function=None, record: list | None = None) -> ca.MX:
        """The function at every column of ``X`` and ``T`` (the parameters
        ``p_sym``, whose constant entries are ``p_base``); the call is
        appended to ``record`` as a :class:`designer.design.jacobian.MappedCall`
        if given (for the NLP's assembled Jacobian)."""
        M = X.shape[1]
        q, base = self.split(p_sym, p_base)
        fn = self.mapped(name, mode, M, function)
        inputs = [X, T, ca.repmat(q, 1, M), ca.repmat(base, 1, M)]
        out = cast(ca.MX, fn(*inputs))
        if record is not None:
            record.append(MappedCall(out, fn, inputs))
        return out


def _block_diagonal(row: ca.MX, block: ca.Sparsity, M: int) -> ca.MX:
    """M blocks side by side (``map``'s output) as a block diagonal."""
    pattern = ca.diagcat(*[ca.DM(block, 1.0)] * M).sparsity()
    return ca.sparsity_cast(row, pattern)
