"""Runge-Kutta transcriptions of the model's right-hand side, built
symbolically from the one ``rhs`` function.

* :func:`dop853_step` — one step of Dormand & Prince's 8(5,3) pair with its
  7th-order dense output (Hairer, Nørsett & Wanner, *Solving ODEs I*,
  II.10; the tableau is scipy's), for the adaptive single-case simulator
  (the batch evaluator, :mod:`designer.batch.evaluator`, builds its fixed RK4 steps
  from the same ``rhs``).

The step is a CasADi function of ``(x, t, h, p, tol)`` with the hybrid mode
fixed when it is built: multiplications by the mode's zeros and ones fold
away, so each mode gets the lean right-hand side it needs.
"""

from __future__ import annotations

import casadi as ca
import numpy as np
from scipy.integrate import DOP853

SAFETY = 0.9
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0


def _combine(coefficients, stages):
    """``Σ c_i k_i`` over the nonzero coefficients, left to right."""
    out = None
    for c, k in zip(coefficients, stages):
        if c != 0.0:
            out = float(c) * k if out is None else out + float(c) * k
    return 0 if out is None else out


def _stage_function(rhs: ca.Function, mode, name: str, p):
    """``f(t, x)``: the right-hand side at the step's parameters ``p`` and
    ``mode`` (MX) as a call of one SX function, generated once in C and
    called by every stage. A fixed ``mode`` (a DM) is substituted inside
    that function, so its zeros still fold away."""
    xs, ts = ca.SX.sym("x", rhs.size1_in(0)), ca.SX.sym("t")
    ps = ca.SX.sym("p", rhs.size1_in(2))
    options = {"cse": True}
    if isinstance(mode, ca.DM):
        stage = ca.Function(f"{name}_rhs", [xs, ts, ps], [rhs(xs, ts, ps, mode)], options)
        return lambda tt, yy: stage(yy, tt, p)
    ms = ca.SX.sym("mode", rhs.size1_in(3))
    stage = ca.Function(f"{name}_rhs", [xs, ts, ps, ms], [rhs(xs, ts, ps, ms)], options)
    return lambda tt, yy: stage(yy, tt, p, mode)


def dop853_step(rhs: ca.Function, mode: np.ndarray | None, name: str = "dop853",
                observe: ca.Function | None = None) -> ca.Function:
    """``step(x, t, h, p, tol) -> (x_new, error, F[, g])`` of DOP853 in ``mode``,
    or ``step(x, t, h, p, tol, mode)`` with ``mode=None``: one function for
    every mode, the flags an input (the flags multiply their terms, so an
    inactive term adds an exact zero: the same numbers as the specialised
    step, which folds them away at build time).

    ``error`` is Hairer's scaled norm of the embedded 5th/3rd-order error
    estimates with relative and absolute tolerance ``tol`` (accept the step
    when it is below 1); ``F`` (7 x nx) holds the dense-output coefficients
    evaluated by :func:`dense_output`; ``g`` is ``observe(x_new, t + h, p,
    mode)`` when ``observe`` is given (the springs' deflections at the
    step's end, watched by :mod:`designer.native.driver`).
    """
    # the step is an MX graph: the stages' sums are vector loops in the
    # generated C and the right-hand side one function every stage calls
    # (:func:`_stage_function`), not 16 inlined copies and their sums
    # unrolled element by element (gcc took 13 s on the twelve-strap-on step)
    nx = rhs.size1_in(0)
    x = ca.MX.sym("x", nx)
    t = ca.MX.sym("t")
    h = ca.MX.sym("h")
    p = ca.MX.sym("p", rhs.size1_in(2))
    tol = ca.MX.sym("tol")
    inputs, in_names = [x, t, h, p, tol], ["x", "t", "h", "p", "tol"]
    if mode is None:
        mode = ca.MX.sym("mode", rhs.size1_in(3))
        inputs.append(mode)
        in_names.append("mode")
    else:
        mode = ca.DM(mode)
    f = _stage_function(rhs, mode, name, p)

    n = DOP853.n_stages
    A, B, C = DOP853.A, DOP853.B, DOP853.C
    K = [f(t, x)]
    for s in range(1, n):
        K.append(f(t + C[s] * h, x + h * _combine(A[s, :s], K[:s])))
    x_new = x + h * _combine(B, K)
    f_new = f(t + h, x_new)
    K.append(f_new)
    err5 = _combine(DOP853.E5, K)
    err3 = _combine(DOP853.E3, K)
    for a, c in zip(DOP853.A_EXTRA, DOP853.C_EXTRA):
        s = len(K)
        K.append(f(t + c * h, x + h * _combine(a[:s], K[:s])))
    dy = x_new - x
    F = [dy, h * K[0] - dy, 2 * dy - h * (f_new + K[0])]
    F += [h * _combine(d, K) for d in DOP853.D]
    # Hairer's error norm, as in scipy's DOP853
    scale = tol + ca.fmax(ca.fabs(x), ca.fabs(x_new)) * tol
    e5 = ca.sumsqr(err5 / scale)
    e3 = ca.sumsqr(err3 / scale)
    error = ca.fabs(h) * e5 / ca.sqrt(ca.fmax((e5 + 0.01 * e3) * nx, 1e-300))
    outputs = [x_new, error, ca.vertcat(*[v.T for v in F])]
    names = ["x_new", "error", "F"]
    if observe is not None:
        outputs.append(observe(x_new, t + h, p, mode))
        names.append("g")
    return ca.Function(name, inputs, outputs, in_names, names, {"cse": True})


def dense_output(y0: np.ndarray, F: np.ndarray, s) -> np.ndarray:
    """State inside a DOP853 step at normalised times ``s = (t - t0)/h``.

    Parameters
    ----------
    y0 : ndarray (nx,)
    F : ndarray (7, nx)
    s : float or ndarray (m,)

    Returns
    -------
    ndarray (nx,) or (m, nx)
    """
    s = np.asarray(s, dtype=float)
    scalar = s.ndim == 0
    s = np.atleast_1d(s)[:, None]
    y = np.zeros((len(s), len(y0)))
    for i, f in enumerate(reversed(F)):
        y += f
        y *= s if i % 2 == 0 else (1 - s)
    y += y0
    return y[0] if scalar else y


def dense_weights(s) -> np.ndarray:
    """Weights (m, 7) of the DOP853 dense-output coefficients at normalised
    times ``s`` (m,): ``x(s) = y0 + dense_weights(s) @ F`` — the nested
    scheme of :func:`dense_output` multiplied out, s (1-s) alternating."""
    s = np.asarray(s, dtype=float)
    u = 1 - s
    w = np.empty((len(s), 7))
    w[:, 0] = s
    w[:, 1] = s * u
    w[:, 2] = w[:, 1] * s
    w[:, 3] = w[:, 2] * u
    w[:, 4] = w[:, 3] * s
    w[:, 5] = w[:, 4] * u
    w[:, 6] = w[:, 5] * s
    return w
