"""Clearance histories with the margin and the first contact."""

from __future__ import annotations

import matplotlib.pyplot as plt

from designer.plots.figure import show_or_save


def plot_clearance(result, *, filename=None):
    """Clearance [m] against time [s] for every criterion and separating strap-on."""
    summary = result.summary
    margin = summary["margin"]
    fig, ax = plt.subplots(figsize=(7, 4))
    for name, hist in result.clearances.items():
        for entry in summary["strapons"]:
            if not entry["separating"]:
                continue
            j = entry["number"]
            ax.plot(hist.times, hist.clearance[:, j - 1], label=f"{name}, strap-on {j}")
            c = entry["contact"]
            if c is not None and c["criterion"] == name:
                ax.plot([c["time"]], [margin], "rx")
                ax.annotate(f"{c['location']} contact\n{c['time']:.3f} s", (c["time"], margin),
                            textcoords="offset points", xytext=(6, -24), color="r", fontsize=8)
    ax.axhline(margin, color="k", ls="--", lw=1, label=f"margin {margin:g} m")
    ax.set_xlabel("Time (s)")
    ax.set_ylabel("Clearance (m)")
    ax.set_title(f"{summary['problem']}: {summary['outcome']}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return show_or_save(fig, filename)
