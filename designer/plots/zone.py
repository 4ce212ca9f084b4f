"""The paper's Fig. 2: the no-collision zone in the plane of θ3 and radial
position, with the strap-on's trajectory on it."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from designer.plots.figure import coincident_groups, legend_outside, show_or_save, strapons_text

TIME_MARKS = 8
"""Most time marks along a locus (at a round step: 0.1, 0.2, 0.25, 0.5 s, ...)."""


LABEL_SPACING = 16.0
"""Least distance between two time labels along a locus [points]."""


def mark_step(duration: float, most: int = TIME_MARKS) -> float:
    """The roundest step [s] that puts at most ``most`` marks in ``duration``."""
    for decade in 10.0 ** np.arange(-3, 3):
        for m in (1.0, 2.0, 2.5, 5.0):
            if duration / (m * decade) <= most:
                return float(m * decade)
    return float(duration)


def plot_zone(result, *, filename=None):
    """Radial position r [m] against tilt θ3 [deg]: the boundary of Eq. 18
    (``result.zone_boundary``) and the locus of each separating strap-on
    (strap-ons whose loci coincide share one line), with time marks at a
    round step along it."""
    hist = result.clearances["zone"]
    theta_b, r_b = result.zone_boundary
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.fill_between(np.degrees(theta_b), 0, r_b, color="0.85", label="collision")
    ax.plot(np.degrees(theta_b), r_b, "k", lw=1.2, label="zone boundary (Eq. 18)")
    t = hist.times
    step = mark_step(float(t[-1] - t[0]))
    marks = np.arange(t[0], t[-1] + 1e-9, step)
    js = [e["number"] for e in result.summary["strapons"] if e["separating"]]
    loci = {j: np.concatenate([np.degrees(hist.aux["theta3"][:, j - 1]), hist.aux["r"][:, j - 1]])
            for j in js}
    labelled: list = []
    for n, group in enumerate(coincident_groups(loci, 1e-6)):
        j = group[0]
        th = np.degrees(hist.aux["theta3"][:, j - 1])
        r = hist.aux["r"][:, j - 1]
        line, = ax.plot(th, r, label=strapons_text(group))
        th_m, r_m = np.interp(marks, t, th), np.interp(marks, t, r)
        ax.plot(th_m, r_m, "o", ms=3.5, color=line.get_color(), mfc="white",
                label=f"every {step:g} s" if n == 0 else None)
        labelled.append((marks, th_m, r_m, line.get_color()))
    ax.set_xlabel("Tilt θ3 (deg), nose outward > 0")
    ax.set_ylabel("Radial position r (m)")
    lo = min(r_b.min(), hist.aux["r"].min()) - 0.05
    hi = max(hist.aux["r"].max(), r_b.min()) + 0.1
    ax.set_ylim(lo, hi)
    ax.autoscale_view()
    for marks_j, th_m, r_m, colour in labelled:  # a label where it does not crowd the last one
        last = None
        for tm, x, y in zip(marks_j, th_m, r_m):
            here = ax.transData.transform((x, y))
            if last is not None and np.hypot(*(here - last)) < LABEL_SPACING * fig.dpi / 72:
                continue
            last = here
            ax.annotate(f"{tm:g} s", (x, y), textcoords="offset points", xytext=(5, -3),
                        fontsize=6.5, color=colour)
    ax.set_title(f"No-collision zone: {result.summary['problem']}")
    ax.grid(alpha=0.3)
    legend_outside(ax, fontsize=8)
    return show_or_save(fig, filename)
