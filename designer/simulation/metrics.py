"""Figures of merit of a simulated separation: the RMS moment on the core,
the mechanism's impulse and stored energy (docs/compare.md, docs/design.md).

One home for each, used by the comparison, the design's verification and
its convex start."""

from __future__ import annotations

import math

import numpy as np

from designer.criteria.history import refined_peaks
from designer.model.metrics import (
    DISTURBANCE_FORCE,
    DISTURBANCE_MOMENT,
    moment_magnitude,
    strapon_impulse,
    strapon_spring_energy,
)
from designer.simulation.trajectory import event_time

GAUSS_POINTS = 3
"""Gauss-Legendre points per history interval of the RMS quadrature."""


def moment_rms(traj, nodes: np.ndarray) -> float:
    """RMS magnitude of the mechanism's moment on the core over the window [N m].

    sqrt(∫ |M(t)|² dt / T) over the window [0, T] (``traj.end``, the
    ``duration`` of ``summary.json``), cut at the disturbance history's
    nodes (non-uniform: the output samples plus every time and state
    event; T is added should the nodes stop short of it). The mode is
    fixed inside each interval between nodes, so the integrand is smooth
    there and each interval is integrated by Gauss-Legendre quadrature on
    the continuous solution: a spring that starts or stops pushing at a
    node is a jump of |M| at the node, which the points inside the
    intervals never straddle (a trapezoid rule on the node values would
    smear it over the neighbouring interval).

    Parameters
    ----------
    traj : designer.simulation.trajectory.Trajectory
        The simulation's solution (``SimulationResult.trajectory_solution``).
    nodes : ndarray (M,)
        Node times of the disturbance history [s].

    Returns
    -------
    float
    """
    end = traj.end
    edges = np.append(nodes[nodes < end - 1e-12], end)
    x, w = np.polynomial.legendre.leggauss(GAUSS_POINTS)
    a, b = edges[:-1], edges[1:]
    half = 0.5 * (b - a)
    t = (0.5 * (a + b))[:, None] + half[:, None] * x[None, :]
    square = moment_magnitude(traj.evaluate("disturbance", t.ravel())[0]).reshape(t.shape) ** 2
    integral = float(np.sum(half[:, None] * w[None, :] * square))
    return math.sqrt(integral / (end - edges[0]))


def disturbance_peaks(traj, nodes: np.ndarray, disturbance: np.ndarray | None = None,
                      of=moment_magnitude) -> list[tuple[float, float]]:
    """Peaks of a function of the mechanism's reaction on the core, located
    in continuous time (between the history's nodes, as the clearance
    minima are: :func:`designer.criteria.history.refined_peaks`).

    Parameters
    ----------
    traj : designer.simulation.trajectory.Trajectory
    nodes : ndarray (M,)
        Node times of the disturbance history [s] (``traj.nodes()``).
    disturbance : ndarray (M, 6), optional
        The ``disturbance`` output at the nodes (force [N], moment [N m],
        core body axes), when already evaluated.
    of : callable
        Rows (K, 6) -> values (K,); the moment's magnitude |M| [N m] by
        default.

    Returns
    -------
    list of (time [s], value)
        The highest first.
    """
    if disturbance is None:
        disturbance = traj.evaluate("disturbance", nodes)[0]
    fun = lambda s: float(of(traj.evaluate("disturbance", [s])[0])[0])  # noqa: E731
    return refined_peaks(nodes, of(disturbance), fun)


def disturbance_summary(traj, nodes: np.ndarray, disturbance: np.ndarray) -> dict:
    """``summary.json``'s peaks of the reaction on the core, each located
    in continuous time: ``peak_disturbance_moment`` (largest |M_i| per
    component, N m), ``..._magnitude`` (|M|) and ``..._time`` [s], and the
    same of the force (N)."""
    out: dict = {}
    for name, rows in (("moment", DISTURBANCE_MOMENT), ("force", DISTURBANCE_FORCE)):
        comps = [disturbance_peaks(traj, nodes, disturbance,
                                   lambda D, k=k, rows=rows: np.abs(np.asarray(D)[:, rows][:, k]))[0][1]
                 for k in range(3)]
        t_peak, peak = disturbance_peaks(traj, nodes, disturbance,
                                         lambda D, rows=rows: np.linalg.norm(np.asarray(D)[:, rows], axis=1))[0]
        out[f"peak_disturbance_{name}"] = comps
        out[f"peak_disturbance_{name}_magnitude"] = peak
        out[f"peak_disturbance_{name}_time"] = t_peak
    return out


def thruster_impulse(model, p: np.ndarray, end: float) -> float:
    """Total impulse of every side thruster of every separating strap-on
    within the simulated window [0, ``end``] [N s].

    The design optimiser's :func:`designer.model.metrics.strapon_impulse`
    (Σ thrust x (cut-off - ignition) of one strap-on), with each strap-on's
    burns cut off at the window's end (burns count from its release,
    :func:`designer.simulation.trajectory.event_time`).

    Parameters
    ----------
    model : designer.model.dynamics.SeparationModel
    p : ndarray
        Parameter vector.
    end : float
        End of the window [s].
    """
    burns = [model.index[f"mechanism.thrusters.{k}.burn.{b}"]
             for k in range(len(model.thrusters)) for b in (0, 1)]
    total = 0.0
    for j in model.separating:
        left = max(end - float(event_time(model, p, ("release", j, None))), 0.0)
        clipped = p.copy()
        clipped[burns] = np.clip(p[burns], 0.0, left)
        total += float(strapon_impulse(model, clipped))
    return total


def black_box_impulse(model, p: np.ndarray) -> float:
    """Impulse a black box gives the separating strap-ons [N s]:
    m |Δv| per strap-on (mass ``strapons.mass`` [kg], ``Δv`` the
    body-axis velocity increment [m/s]), summed."""
    dv = np.array([model.value(p, f"mechanism.delta_velocity.{i}") for i in range(3)])
    return len(model.separating) * model.value(p, "strapons.mass") * float(np.linalg.norm(dv))


def spring_energy(model, p: np.ndarray) -> float:
    """Energy stored at t = 0 in the springs of every separating strap-on [J].

    The design optimiser's :func:`designer.model.metrics.strapon_spring_energy`
    (∫_0^ρ P(δ) dδ over one strap-on's springs, for every force law),
    times each strap-on's ``spring_force_factor``, which scales its force
    law (:meth:`designer.model.dynamics.SeparationModel.spring_forces`).
    """
    per_strapon = float(strapon_spring_energy(model, p))
    return sum(model.value(p, f"strapons.spring_force_factor.{j - 1}") * per_strapon
               for j in model.separating)
