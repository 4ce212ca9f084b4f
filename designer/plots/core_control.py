"""The core under its control loop: its attitude error against the
permissible excursion, and the control moment against its limits
(docs/control.md)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from designer.model import control as loop
from designer.plots.figure import legend_outside, show_or_save

EXCURSION_AXIS_FACTOR = 3.0
"""The error panel's y-axis reaches this many times the larger of the peak
error and the least permissible excursion: a 140 deg excursion while the
strap-on is far away must not flatten a 0.1 deg error to the axis."""


def plot_core_control(result, filename=None):
    """Two panels over the window: (1) the error angle φ [deg] and the least
    permissible excursion ζ over the separating strap-ons [deg]; (2) the
    applied control moment per axis [N m], its limits dashed and the
    saturation intervals shaded.

    Parameters
    ----------
    result : designer.simulation.run.SimulationResult
        Of a problem with ``[core.control]``.
    filename : str or Path, optional
        Save there (atomically); otherwise return the figure.
    """
    traj = result.trajectory_solution
    t = result.times
    rows = traj.evaluate("control", t)[0]  # designer.model.control.OUTPUTS
    summary = result.summary["core"]["control"]
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8.5, 6.0), sharex=True, layout="constrained")

    phi = np.degrees(rows[:, loop.ANGLE])
    ax1.plot(t, phi, color="C0", label="attitude error φ")
    top = float(phi.max())
    exc = result.excursion
    if exc is not None:
        sep = [j - 1 for j in traj.model.separating]
        zeta = np.degrees(np.min(np.asarray(exc["zeta"])[:, sep], axis=1))
        finite = np.isfinite(zeta)
        if finite.any():
            ax1.plot(exc["times"][finite], zeta[finite], color="C3", ls="--",
                     label="least permissible excursion ζ")
            least = summary.get("permissible_excursion_min_deg")
            if least is not None:
                top = max(top, least)
    ax1.set_ylim(0.0, EXCURSION_AXIS_FACTOR * top if top > 0 else 1.0)
    ax1.set_ylabel("angle (deg)")
    verdict = summary["excursion_verdict"]
    if summary.get("error_rising_at_end"):
        verdict += "; still rising when the window ends"
    ax1.set_title(f"Core attitude error: peak {summary['attitude_error_peak_deg']:.4g} deg "
                  f"at {summary['attitude_error_peak_time']:.3f} s ({verdict})", fontsize=10)
    legend_outside(ax1)

    limits = None
    c = result.problem.core.control
    if c.max_moment is not None:
        limits = [traj.model.value(traj.p, f"core.control.max_moment.{i}") for i in range(3)]
    for i in range(3):
        ax2.plot(t, rows[:, loop.APPLIED.start + i], color=f"C{i}", label=f"M{i + 1}")
        # the limits of the axes that act (a still axis' limit would only clutter)
        if limits is not None and np.abs(rows[:, loop.APPLIED.start + i]).max() > 0.01 * limits[i]:
            for sign in (1, -1):
                ax2.axhline(sign * limits[i], color=f"C{i}", ls=":", lw=0.8)
    for s in summary["saturation"]:
        ax2.axvspan(s["start"], s["end"], color=f"C{s['axis'] - 1}", alpha=0.12)
    ax2.set_xlabel("time since separation initiation (s)")
    ax2.set_ylabel("control moment (N m)")
    ax2.set_title("Applied control moment, core body axes (limits dotted, saturation shaded)",
                  fontsize=10)
    legend_outside(ax2)
    return show_or_save(fig, filename)
