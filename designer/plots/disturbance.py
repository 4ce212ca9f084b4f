"""Mechanism disturbance on the core (paper Eq. 14)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from designer.model.metrics import ZERO_FORCE, ZERO_MOMENT
from designer.plots.figure import legend_outside, show_or_save
from designer.plots.zoom import mark_zoom, union, zoom_window


def plot_disturbance(result, *, filename=None):
    """Force [N] and moment [N m] of the mechanism on the core, body axes.

    A component whose peak is below :data:`~designer.model.metrics.ZERO_FORCE`
    (``ZERO_MOMENT``) is rounding noise, the reactions of a symmetric ring
    cancelling: it is not drawn, and the panel says "zero" (a panel with
    every component zero holds only that text). When the mechanism acts
    over less than :data:`~designer.plots.zoom.ZOOM_BELOW` of the window (a
    spring's stroke), a second column zooms on the interval where it acts
    (:func:`designer.plots.zoom.zoom_window`), shaded on the full panels."""
    t, dist = result.disturbance_times, np.asarray(result.disturbance)
    panels = []
    for name, offset, unit, zero in (("F", 0, "N", ZERO_FORCE), ("M", 3, "N m", ZERO_MOMENT)):
        drawn = {i: dist[:, offset + i] for i in range(3)
                 if np.max(np.abs(dist[:, offset + i]), initial=0.0) >= zero}
        panels.append((name, unit, zero, drawn))
    window = union(*(zoom_window([(t, y) for y in p[3].values()]) for p in panels))
    if window is None:
        fig, axes = plt.subplots(2, 1, figsize=(7, 5), sharex=True, squeeze=False)
    else:
        fig, axes = plt.subplots(2, 2, figsize=(10.5, 5), gridspec_kw={"width_ratios": [1.7, 1]})
        axes[1, 0].sharex(axes[0, 0])
        axes[0, 0].tick_params(labelbottom=False)  # each zoom keeps its times: one may be off
    symmetric = result.problem.strapons.count > 1
    for row, (name, unit, zero, drawn) in zip(axes, panels):
        ax = row[0]
        for i, y in drawn.items():
            for a in row:
                a.plot(t, y, color=f"C{i}", label=f"{name}{i + 1}")
        zeros = [f"{name}{i + 1}" for i in range(3) if i not in drawn]
        if zeros:
            bound = f"{zero:.0e}".replace("e-0", "e-")
            if len(zeros) == 3:
                why = " (symmetric ring)" if symmetric else ""
                text = f"zero{why}: |{name}| < {bound} {unit}"
            else:
                text = f"{', '.join(zeros)}: zero, < {bound} {unit}"
            ax.text(0.5, 0.5 if len(zeros) == 3 else 0.92, text, transform=ax.transAxes,
                    ha="center", va="center" if len(zeros) == 3 else "top", fontsize=9, color="0.25")
        ax.grid(alpha=0.3)
        if not drawn:
            ax.set_yticks([0.0])
            ax.set_ylim(-1, 1)
            if window is not None:
                row[1].set_axis_off()
            continue
        if window is not None:
            mark_zoom(ax, row[1], window)
        legend_outside(row[-1], fontsize=8)
    axes[0, 0].set_ylabel("Force on core (N)")
    axes[1, 0].set_ylabel("Moment on core (N m)")
    axes[1, 0].set_xlabel("Time (s)")
    if window is not None:
        [a for a in axes[:, 1] if a.axison][-1].set_xlabel("Time (s)")
    if len(t):
        axes[1, 0].set_xlim(t[0], t[-1])
    axes[0, 0].set_title(f"Mechanism disturbance on the core: {result.summary['problem']}")
    if window is not None:
        fig.tight_layout()
    return show_or_save(fig, filename)
