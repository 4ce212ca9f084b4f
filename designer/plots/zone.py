"""The paper's Fig. 2: the no-collision zone in the plane of θ3 and radial
position, with the strap-on's trajectory on it."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np

from designer.plots.figure import show_or_save


def plot_zone(result, *, filename=None):
    """Radial position r [m] against tilt θ3 [deg]: the boundary of Eq. 18
    (``result.zone_boundary``) and the locus of each separating strap-on."""
    hist = result.clearances["zone"]
    theta_b, r_b = result.zone_boundary
    fig, ax = plt.subplots(figsize=(6, 4.5))
    ax.fill_between(np.degrees(theta_b), 0, r_b, color="0.85", label="collision")
    ax.plot(np.degrees(theta_b), r_b, "k", lw=1.2, label="zone boundary (Eq. 18)")
    for entry in result.summary["strapons"]:
        if not entry["separating"]:
            continue
        j = entry["number"]
        th = np.degrees(hist.aux["theta3"][:, j - 1])
        r = hist.aux["r"][:, j - 1]
        ax.plot(th, r, label=f"strap-on {j}")
        ax.plot(th[0], r[0], "ko", ms=4)
        ax.annotate("t = 0", (th[0], r[0]), textcoords="offset points", xytext=(4, -10), fontsize=8)
    ax.set_xlabel("Tilt θ3 (deg), nose outward > 0")
    ax.set_ylabel("Radial position r (m)")
    lo = min(r_b.min(), hist.aux["r"].min()) - 0.05
    hi = max(hist.aux["r"].max(), r_b.min()) + 0.1
    ax.set_ylim(lo, hi)
    ax.set_title(f"No-collision zone: {result.summary['problem']}")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    return show_or_save(fig, filename)
