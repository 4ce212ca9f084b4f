"""Clearance histories with the margin and the first contact."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from designer.plots.figure import coincident_groups, legend_outside, show_or_save, strapons_text

PLOTTING_PRECISION = 1e-4
"""Strap-ons whose clearance histories differ by less than this share of
the figure's range at every sample share one line and one legend entry."""

_STYLES = ["-", "--", ":", "-."]


def plot_clearance(result, *, filename=None):
    """Clearance [m] against time [s] for every criterion and separating
    strap-on: one colour per criterion, one line per group of strap-ons
    whose histories coincide to plotting precision (the copies of a
    symmetric ring: ``zone, strap-ons 1-4``), the legend beside the axes."""
    summary = result.summary
    margin = summary["margin"]
    entries = {e["number"]: e for e in summary["strapons"] if e["separating"]}
    fig, ax = plt.subplots(figsize=(7, 4))
    cols = [j - 1 for j in entries]
    every = np.concatenate([h.clearance[:, cols].ravel() for h in result.clearances.values()])
    span = float(np.ptp(every)) if every.size else 0.0
    tolerance = PLOTTING_PRECISION * max(span, abs(margin), 1e-3)
    for i, (name, hist) in enumerate(result.clearances.items()):
        groups = coincident_groups({j: hist.clearance[:, j - 1] for j in entries}, tolerance)
        for k, group in enumerate(groups):
            ax.plot(hist.times, hist.clearance[:, group[0] - 1], color=f"C{i % 10}",
                    ls=_STYLES[k % len(_STYLES)], lw=1.4, label=f"{name}, {strapons_text(group)}")
            hit = {j: entries[j]["contact"] for j in group if entries[j]["contact"] is not None
                   and entries[j]["contact"]["criterion"] == name}
            if hit:
                c = min(hit.values(), key=lambda c: c["time"])
                places = {j: h["location"] for j, h in hit.items()}
                if len(set(places.values())) == 1:
                    what = f"{c['location']} contact"
                else:  # a ring's copies each hit their own neighbour
                    what = "contact: " + ", ".join(f"{j} with {loc}" for j, loc in places.items())
                ax.plot([c["time"]], [margin], "rx")
                ax.annotate(f"{what}\n{c['time']:.3f} s", (c["time"], margin),
                            textcoords="offset points", xytext=(6, -24), color="r", fontsize=8)
    ax.axhline(margin, color="k", ls="--", lw=1, label=f"margin {margin:g} m")
    ax.set_xlabel("Time (s)")
    ax.set_ylabel("Clearance (m)")
    ax.set_title(f"{summary['problem']}: {summary['outcome']}")
    ax.grid(alpha=0.3)
    legend_outside(ax, fontsize=8)
    return show_or_save(fig, filename)
