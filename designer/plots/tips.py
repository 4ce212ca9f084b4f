"""The paper's Fig. 3: relative motion of each pair of tips."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from designer.plots.figure import legend_outside, show_or_save


def plot_tips(result, *, filename=None):
    """Locus of each strap-on tip relative to its core tip (Eq. 19), in the
    strap-on's initial radial plane: radial [m] (outward > 0) against axial
    [m], for the first separating strap-on. The core surface through the
    core tip is the line radial = 0 (the strap-on tip starts outside it)."""
    hist = result.clearances["tips"]
    tips = result.problem.clearance.tips
    j = result.problem.separating[0]
    entry = result.summary["strapons"][j - 1]
    parts = entry.get("parts", {}).get("tips", {})
    fig, ax = plt.subplots(figsize=(6, 5))
    ax.axvspan(-10, 0, color="0.88", label="core side of the core tip's surface")
    for k, tip in enumerate(tips):
        rad = hist.aux[f"radial{k}"][:, j - 1]
        axi = hist.aux[f"axial{k}"][:, j - 1]
        line, = ax.plot(rad, axi, label=f"{tip.name}")
        ax.plot(rad[0], axi[0], "o", color=line.get_color(), ms=4)
        hit = parts.get(tip.name, {}).get("contact_time")
        if hit is not None:
            i = int(np.argmin(np.abs(hist.times - hit)))
            ax.plot(rad[i], axi[i], "x", color="r", ms=9)
            ax.annotate(f"hits at {hit:.3f} s", (rad[i], axi[i]), textcoords="offset points",
                        xytext=(6, 6), color="r", fontsize=8)
    allr = np.concatenate([hist.aux[f"radial{k}"][:, j - 1] for k in range(len(tips))])
    ax.set_xlim(min(allr.min(), -0.2) - 0.1, allr.max() + 0.2)
    ax.set_xlabel("Radial position of strap-on tip from core tip (m)")
    ax.set_ylabel("Axial position of strap-on tip from core tip (m)")
    ax.set_title(f"Pair of tips, strap-on {j}: {result.summary['problem']}")
    ax.grid(alpha=0.3)
    legend_outside(ax, fontsize=8)
    return show_or_save(fig, filename)
