"""Mechanism disturbance on the core (paper Eq. 14)."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from designer.model.metrics import ZERO_FORCE, ZERO_MOMENT
from designer.plots.figure import legend_outside, show_or_save


def plot_disturbance(result, *, filename=None):
    """Force [N] and moment [N m] of the mechanism on the core, body axes.

    A component whose peak is below :data:`~designer.model.metrics.ZERO_FORCE`
    (``ZERO_MOMENT``) is rounding noise, the reactions of a symmetric ring
    cancelling: it is not drawn, and the panel says "zero" (a panel with
    every component zero holds only that text)."""
    t, dist = result.disturbance_times, np.asarray(result.disturbance)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    symmetric = result.problem.strapons.count > 1
    for ax, name, offset, unit, zero in ((a1, "F", 0, "N", ZERO_FORCE), (a2, "M", 3, "N m", ZERO_MOMENT)):
        zeros = []
        for i in range(3):
            y = dist[:, offset + i]
            if np.max(np.abs(y), initial=0.0) < zero:
                zeros.append(f"{name}{i + 1}")
                continue
            ax.plot(t, y, color=f"C{i}", label=f"{name}{i + 1}")
        if zeros:
            bound = f"{zero:.0e}".replace("e-0", "e-")
            if len(zeros) == 3:
                why = " (symmetric ring)" if symmetric else ""
                text = f"zero{why}: |{name}| < {bound} {unit}"
            else:
                text = f"{', '.join(zeros)}: zero, < {bound} {unit}"
            ax.text(0.5, 0.5 if len(zeros) == 3 else 0.92, text, transform=ax.transAxes,
                    ha="center", va="center" if len(zeros) == 3 else "top", fontsize=9, color="0.25")
        if len(zeros) == 3:
            ax.set_yticks([0.0])
            ax.set_ylim(-1, 1)
        else:
            legend_outside(ax, fontsize=8)
        ax.grid(alpha=0.3)
    a1.set_ylabel("Force on core (N)")
    a2.set_ylabel("Moment on core (N m)")
    a2.set_xlabel("Time (s)")
    if len(t):
        a2.set_xlim(t[0], t[-1])
    a1.set_title(f"Mechanism disturbance on the core: {result.summary['problem']}")
    return show_or_save(fig, filename)
