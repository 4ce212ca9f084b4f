"""The paper's Fig. 6: planar snapshots of a falling strap-on in its radial
plane, next to the core."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon, Rectangle

from designer.model.geometry import body_dimensions
from designer.plots.figure import show_or_save


def _outline(r, h, theta3, l_fwd, l_aft, d):
    a = np.array([np.sin(theta3), np.cos(theta3)])  # axis (r, h), nose direction
    n = np.array([np.cos(theta3), -np.sin(theta3)])
    c = np.array([r, h])
    nose, aft = c + l_fwd * a, c - l_aft * a
    return np.array([nose + d / 2 * n, aft + d / 2 * n, aft - d / 2 * n, nose - d / 2 * n])


def plot_snapshots(result, *, filename=None, count: int = 6):
    """Outlines of the first separating strap-on at ``count`` times, in the
    (radial, axial) plane of the core [m]."""
    problem = result.problem
    hist = result.clearances["zone"]
    traj = result.trajectory_solution
    size = body_dimensions(traj.model, traj.p)  # the bodies simulated, not the file's
    j = problem.separating[0]
    t = hist.times
    end = result.summary["strapons"][j - 1]["contact"]
    t_last = end["time"] if end else t[-1]
    picks = np.linspace(0, t_last, count)
    idx = [int(np.argmin(np.abs(t - tp))) for tp in picks]
    fig, ax = plt.subplots(figsize=(5, 7))
    D = size.core_diameter
    h_lo = -min(size.core_aft_length, size.strapon_aft_length + 2)
    h_hi = min(size.core_forward_length, size.strapon_forward_length + 2)
    ax.add_patch(Rectangle((-D / 2, h_lo), D, h_hi - h_lo, color="0.7", label="core"))
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(idx)))
    extent = []
    for k, col in zip(idx, colors):
        pts = _outline(hist.aux["r"][k, j - 1], hist.aux["h"][k, j - 1], hist.aux["theta3"][k, j - 1],
                       size.strapon_forward_length, size.strapon_aft_length, size.strapon_diameter)
        extent.append(pts)
        ax.add_patch(Polygon(pts, closed=True, fill=False, ec=col, lw=1.5, label=f"t = {t[k]:.2f} s"))
    extent = np.concatenate(extent)
    ax.set_aspect("equal")
    ax.set_xlim(-D / 2 - 0.2, extent[:, 0].max() + 0.3)
    ax.set_ylim(min(h_lo, extent[:, 1].min() - 0.5), max(h_hi, extent[:, 1].max() + 0.5))
    ax.set_xlabel("Radial distance from the core axis (m)")
    ax.set_ylabel("Height above the core centre of mass (m)")
    ax.set_title(f"Strap-on {j}: {result.summary['outcome']}")
    ax.legend(fontsize=7, loc="lower right")
    return show_or_save(fig, filename)
