"""The aerodynamic loads of a simulated separation (issue 26;
docs/aerodynamics.md): each body's force and moment magnitudes over the
window, with their peaks."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from designer.model.aerodynamics import LOAD_COLUMNS
from designer.plots.figure import legend_outside, show_or_save

_FORCE = slice(LOAD_COLUMNS.index("force_1"), LOAD_COLUMNS.index("force_1") + 3)
_MOMENT = slice(_FORCE.stop, _FORCE.stop + 3)
"""Columns of the force [N] and the moment [N m] in a row of the model's
``aerodynamics`` function."""


def _magnitudes(block: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.linalg.norm(block[..., _FORCE], axis=-1), np.linalg.norm(block[..., _MOMENT], axis=-1)


def plotted_loads(result) -> dict:
    """The data the figure draws: ``times`` [s] and, per body with a load
    (``"core"``, ``"strap-on j"``), ``(|F| [N], |M| [N m])`` at those times,
    NaN before a strap-on's release; and the summary's peaks."""
    traj = result.trajectory_solution
    t = result.times
    rows = traj.evaluate("aerodynamics", t)[0]  # (K, N+1, 9): designer.model.aerodynamics.LOAD_COLUMNS
    out: dict = {"times": t, "bodies": {}, "peaks": {}}
    core = result.summary["core"].get("aerodynamics")
    if core is not None:
        out["bodies"]["core"] = _magnitudes(rows[:, 0, :])
        out["peaks"]["core"] = core
    for s in result.summary["strapons"]:
        e = s.get("aerodynamics")
        if e is None:
            continue
        j = s["number"]
        F, M = _magnitudes(rows[:, j, :])
        before = t < e["load_from"]  # a strap-on's load counts from its release
        out["bodies"][f"strap-on {j}"] = (np.where(before, np.nan, F), np.where(before, np.nan, M))
        out["peaks"][f"strap-on {j}"] = e
    return out


def plot_aerodynamic_loads(result, filename=None):
    """Two panels over the window: (1) the magnitude of each body's
    aerodynamic force [N], (2) of its moment about its centre of mass
    [N m], isolated load and proximity increments together; each peak
    (located between the samples) marked.

    Parameters
    ----------
    result : designer.simulation.run.SimulationResult
        Of a problem with ``[aerodynamics]``.
    filename : str or Path, optional
        Save there (atomically); otherwise return the figure.
    """
    data = plotted_loads(result)
    a = result.summary["aerodynamics"]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8.5, 6.0), sharex=True, layout="constrained")
    for k, (name, (F, M)) in enumerate(data["bodies"].items()):
        peak = data["peaks"][name]
        color = f"C{k % 10}"
        ax1.plot(data["times"], F, color=color, label=name)
        ax1.plot([peak["peak_force_time"]], [peak["peak_force_magnitude"]], "o", color=color, ms=4)
        ax2.plot(data["times"], M, color=color, label=name)
        ax2.plot([peak["peak_moment_time"]], [peak["peak_moment_magnitude"]], "o", color=color, ms=4)
    ax1.set_ylabel("|force| (N)")
    ax1.set_title(f"Aerodynamic force, q = {a['q']:.6g} Pa, V = {a['speed']:.6g} m/s, "
                  f"alpha = {a['alpha_deg']:g} deg, beta = {a['beta_deg']:g} deg (peaks marked)",
                  fontsize=10)
    ax2.set_ylabel("|moment| (N m)")
    ax2.set_title("Aerodynamic moment about each body's centre of mass", fontsize=10)
    ax2.set_xlabel("time since separation initiation (s)")
    for ax in (ax1, ax2):
        ax.set_ylim(bottom=0.0)
        legend_outside(ax)
    return show_or_save(fig, filename)
