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
    """The symbols of one transcribed phase.

    Attributes
    ----------
    X : list of list of MX
        ``X[k][j]`` state at point j of interval k (j = 0 the start).
    t : list of list of MX
        Times [s] of those points.
    weights : list of list of MX
        Quadrature weights [s] of the points (for integrals over the phase).
    x_end : MX
        State at the phase's end.
    """

    X: list
    t: list
    weights: list
    x_end: ca.MX

    def points(self):
        """(state, time, weight) at every point, interval starts included
        (their weight is zero for Legendre points)."""
        for Xk, tk, wk in zip(self.X, self.t, self.weights):
            yield from zip(Xk, tk, wk)


def transcribe_phase(opti: ca.Opti, scheme: Scheme, rhs, x_start, t_start, duration,
                     intervals: int, guess=None, span=None, x_scale=None) -> PhaseGrid:
    """Add one phase's collocation variables and equations to ``opti``.

    Parameters
    ----------
    rhs : callable
        ``rhs(x, t) -> dx/dt`` in this phase's mode (MX in, MX out).
    x_start : MX
        State at the phase's start (a previous phase's end, or a jump of it).
    t_start, duration : MX or float
        Start time and duration [s] of the phase (free or fixed).
    intervals : int
        Number of equal intervals.
    guess : callable, optional
        ``guess(t) -> x`` (numbers, t an array of times [s]) for the
        initial values, with ``span`` = (start, duration) of the phase in
        that guess.
    x_scale : ndarray, optional
        Typical magnitude of each state (the variables are scaled by it).
    """
    d = len(scheme.tau) - 1
    nx = x_start.shape[0]
    scale = np.ones(nx) if x_scale is None else np.asarray(x_scale)
    h = duration / intervals
    if guess is not None:
        g0, gT = span
        times = g0 + gT * (np.arange(intervals)[:, None] + scheme.tau[None, :]) / intervals
        guesses = guess(times.ravel()).reshape(intervals, d + 1, nx)
    X, T, W = [], [], []
    xk = x_start
    for k in range(intervals):
        t0 = t_start + k * h
        pts = [xk]
        for j in range(1, d + 1):
            z = opti.variable(nx)
            xj = scale * z
            if guess is not None:
                opti.set_initial(z, guesses[k, j] / scale)
            pts.append(xj)
        times = [t0 + scheme.tau[j] * h for j in range(d + 1)]
        for j in range(1, d + 1):
            xp = sum(scheme.C[r, j] * pts[r] for r in range(d + 1))
            opti.subject_to((h * rhs(pts[j], times[j]) - xp) / scale == 0)
        x_end = sum(scheme.D[r] * pts[r] for r in range(d + 1))
        X.append(pts)
        T.append(times)
        W.append([scheme.B[j] * h for j in range(d + 1)])
        if k < intervals - 1:
            z = opti.variable(nx)
            xk = scale * z
            if guess is not None:
                opti.set_initial(z, guesses[k + 1, 0] / scale)
            opti.subject_to((xk - x_end) / scale == 0)
        else:
            xk = x_end
    return PhaseGrid(X, T, W, xk)
