"""Direct orthogonal collocation of one phase of the separation model.

A phase of duration T is cut into N equal intervals; on each the state is
a polynomial through its value at the interval's start and at ``degree``
collocation points (Legendre or Radau roots, shifted to [0, 1]), and the
model's right-hand side is imposed at the collocation points (the standard
Lagrange-basis formulation, as in CasADi's ``direct_collocation`` example).
The transcription knows nothing of the design problem: it adds variables
and constraints to an :class:`casadi.Opti` and hands back the symbols at
every point.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Scheme:
    """Collocation points and the matrices of the Lagrange basis.

    Attributes
    ----------
    tau : ndarray (d+1,)
        0 and the d collocation points in [0, 1].
    C : ndarray (d+1, d+1)
        ``C[r, j]`` derivative of basis r at point j (times the interval).
    D : ndarray (d+1,)
        Basis values at the interval's end (continuity).
    B : ndarray (d+1,)
        Quadrature weights of the basis over the interval.
    """

    tau: np.ndarray
    C: np.ndarray
    D: np.ndarray
    B: np.ndarray

    @staticmethod
    def build(degree: int, scheme: str) -> "Scheme":
        tau = np.append(0, ca.collocation_points(degree, scheme))
        d = degree
        C = np.zeros((d + 1, d + 1))
        D = np.zeros(d + 1)
        B = np.zeros(d + 1)
        for j in range(d + 1):
            p = np.poly1d([1])
            for r in range(d + 1):
                if r != j:
                    p *= np.poly1d([1, -tau[r]]) / (tau[j] - tau[r])
            D[j] = p(1.0)
            dp = np.polyder(p)
            for r in range(d + 1):
                C[j, r] = dp(tau[r])
            B[j] = np.polyint(p)(1.0)
        return Scheme(tau, C, D, B)


@dataclass
class PhaseGrid:
    """The symbols of one transcribed phase, every point as a column.

    Attributes
    ----------
    X : MX (nx, M)
        States at all points: each interval's start and its collocation
        points, interval by interval (with Radau points, whose last is the
        interval's end, the phase's start and then the collocation points).
    t : MX (1, M)
        Their times [s].
    w : MX (1, M)
        Quadrature weights [s] (integrals over the phase: ``sum(w * f)``).
    x_end : MX (nx, 1)
        State at the phase's end.
    """

    X: ca.MX
    t: ca.MX
    w: ca.MX
    x_end: ca.MX

    @property
    def size(self) -> int:
        return self.X.shape[1]


def transcribe_phase(opti: ca.Opti, scheme: Scheme, rhs, x_start, t_start,
                     duration, intervals: int, guess=None, span=None, x_scale=None) -> PhaseGrid:
    """Add one phase's collocation variables and equations to ``opti``.

    The right-hand side is evaluated at all collocation points by one
    mapped call, so the NLP's derivatives come from the small model
    function, not from an expanded graph of every point
    (:mod:`designer.design.pointwise`).

    Parameters
    ----------
    rhs : callable
        ``rhs(X, T) -> dX/dt`` in this phase's mode, at the states ``X``
        (nx, K) and times ``T`` (1, K) of K points (the parameters inside).
    x_start : MX
        State at the phase's start (a previous phase's end, or a jump of it).
    t_start, duration : MX or float
        Start time and duration [s] of the phase.
    intervals : int
        Number of equal intervals.
    guess : callable, optional
        ``guess(t) -> x`` (numbers, t an array of times [s], rows of
        states) for the initial values, with ``span`` = (start, duration)
        of the phase in that guess.
    x_scale : ndarray, optional
        Typical magnitude of each state (the variables are scaled by it).
    """
    d = len(scheme.tau) - 1
    N = intervals
    nx = x_start.shape[0]
    S = ca.DM(np.ones(nx) if x_scale is None else np.asarray(x_scale, dtype=float))
    symbols = ca.symvar(x_start) if isinstance(x_start, ca.MX) else []  # (not opti.x: rebuilt at each read)
    if symbols and ca.depends_on(x_start, ca.veccat(*symbols)):
        # the start as variables equal to the given expression (a previous
        # phase's end, or a jump of it): the expression combines that
        # phase's last points, and the rows of this phase's first interval
        # would each depend on all of them (a denser KKT matrix: the
        # six-strap-on NLP factorised 1.8 times slower without this)
        Z0 = opti.variable(nx)
        opti.subject_to((S * Z0 - x_start) / S == 0)
        if guess is not None:
            opti.set_initial(Z0, guess(np.array([span[0]]))[0] / np.asarray(S).ravel())
        x_start = S * Z0
    h = duration / N
    Zc = opti.variable(nx, N * d)
    Xc = ca.repmat(S, 1, N * d) * Zc
    # Radau's last point is the interval's end: the next interval starts
    # there, and no start variables (nor continuity rows) are needed
    radau = bool(np.isclose(scheme.tau[-1], 1.0))
    if N > 1 and not radau:
        Zs = opti.variable(nx, N - 1)
        Xs = ca.repmat(S, 1, N - 1) * Zs
    elif N > 1:
        Xs = Xc[:, d - 1:(N - 1) * d:d]
    offsets = np.array([[k + scheme.tau[j] for j in range(1, d + 1)] for k in range(N)]).ravel()
    Tc = t_start + h * ca.DM(offsets).T
    F = rhs(Xc, Tc)
    # Every interval at once, by products with constant sparse matrices (a
    # few graph nodes per phase, whatever N: the NLP's derivative graphs stay
    # small and cheap to build and to evaluate).
    eye = np.eye(N)
    starts = x_start if N == 1 else ca.horzcat(x_start, Xs)  # (nx, N)
    slope = (ca.mtimes(starts, _sparse(np.kron(eye, scheme.C[:1, 1:])))
             + ca.mtimes(Xc, _sparse(np.kron(eye, scheme.C[1:, 1:]))))  # (nx, N d)
    defects = h * F - slope
    ends = starts * scheme.D[0] + ca.mtimes(Xc, _sparse(np.kron(eye, scheme.D[1:, None])))  # (nx, N)
    opti.subject_to(ca.vec(defects / ca.repmat(S, 1, N * d)) == 0)
    if N > 1 and not radau:
        gaps = Xs - ends[:, :N - 1]
        opti.subject_to(ca.vec(gaps / ca.repmat(S, 1, N - 1)) == 0)
    tau = (np.arange(N)[:, None] + scheme.tau[None, :]).ravel()
    weights = np.tile(scheme.B, N)
    if radau:
        # the phase's start, then the collocation points (each interval's
        # start is its predecessor's last point: its weight goes there)
        X = ca.horzcat(x_start, Xc)
        for k in range(1, N):
            weights[k * (d + 1) - 1] += weights[k * (d + 1)]
        keep = [i for i in range(N * (d + 1)) if i == 0 or i % (d + 1)]
        tau, weights = tau[keep], weights[keep]
    else:
        # points interval by interval: the start, then the collocation points
        pick_start = np.kron(eye, np.eye(1, d + 1))  # (N, N (d+1))
        pick_colloc = np.kron(eye, np.eye(d, d + 1, 1))  # (N d, N (d+1))
        X = ca.mtimes(starts, _sparse(pick_start)) + ca.mtimes(Xc, _sparse(pick_colloc))
    times = t_start + h * ca.DM(tau).T
    weights = h * ca.DM(weights).T
    if guess is not None:
        g0, gT = span
        tc = g0 + gT * offsets / N
        opti.set_initial(Zc, (guess(tc) / np.asarray(S).ravel()).T)
        if N > 1 and not radau:
            ts = g0 + gT * np.arange(1, N) / N
            opti.set_initial(Zs, (guess(ts) / np.asarray(S).ravel()).T)
    return PhaseGrid(X, times, weights, ends[:, N - 1])


def _sparse(a: np.ndarray) -> ca.DM:
    """A constant matrix with its structural zeros dropped."""
    return ca.sparsify(ca.DM(a))
