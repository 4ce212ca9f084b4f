"""The paper's Fig. 6: planar snapshots of a falling strap-on in its radial
plane, next to the core; when it strikes another strap-on (an attached
neighbour of a six-strap-on ring), a lateral view that shows the one hit."""

from __future__ import annotations

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, Polygon, Rectangle

from designer.model.geometry import body_dimensions, strapon_azimuth
from designer.plots.figure import legend_outside, show_or_save
from designer.plots.projection import relative_pose


def _outline(r, h, theta3, l_fwd, l_aft, d):
    a = np.array([np.sin(theta3), np.cos(theta3)])  # axis (r, h), nose direction
    n = np.array([np.cos(theta3), -np.sin(theta3)])
    c = np.array([r, h])
    nose, aft = c + l_fwd * a, c - l_aft * a
    return np.array([nose + d / 2 * n, aft + d / 2 * n, aft - d / 2 * n, nose - d / 2 * n])


def _stadium(a, b, radius, points: int = 24):
    """Outline of the two discs of ``radius`` about ``a`` and ``b`` and the
    band between them (2-D): a cylinder seen along a direction close to its
    axis, as the lateral view of Method 3 draws it."""
    u = b - a
    length = float(np.hypot(*u))
    u = u / length if length > 1e-9 else np.array([1.0, 0.0])
    n = np.array([-u[1], u[0]])
    s = np.linspace(-np.pi / 2, np.pi / 2, points)
    cap_b = b + radius * (np.cos(s)[:, None] * u + np.sin(s)[:, None] * n)
    cap_a = a - radius * (np.cos(s)[:, None] * u + np.sin(s)[:, None] * n)
    return np.vstack([cap_b, cap_a])


def hit_strapons(entry: dict) -> list[int]:
    """Numbers of the strap-ons a strap-on's contacts name (``"strap-on k"``)."""
    out = set()
    for c in (entry.get("contacts") or {}).values():
        loc = str(c.get("location", ""))
        if loc.startswith("strap-on "):
            out.add(int(loc.split()[-1]))
    return sorted(out)


def plot_snapshots(result, *, filename=None, count: int = 6):
    """Outlines of the first separating strap-on at ``count`` times, in the
    (radial, axial) plane of the core [m]; when it strikes another
    strap-on, a second panel, the lateral view (looking along the core
    axis), draws the core, the other strap-ons (the one hit in red) and the
    strap-on at the same times. Legends sit beside the panels."""
    problem = result.problem
    hist = result.clearances["zone"]
    traj = result.trajectory_solution
    size = body_dimensions(traj.model, traj.p)  # the bodies simulated, not the file's
    j = problem.separating[0]
    t = hist.times
    entry = result.summary["strapons"][j - 1]
    end = entry["contact"]
    t_last = end["time"] if end else t[-1]
    picks = np.linspace(0, t_last, count)
    idx = [int(np.argmin(np.abs(t - tp))) for tp in picks]
    hit = hit_strapons(entry)
    if hit:
        fig, (ax, lx) = plt.subplots(1, 2, figsize=(10.5, 7), gridspec_kw={"width_ratios": [1, 1.5]})
    else:
        fig, ax = plt.subplots(figsize=(5, 7))
    D = size.core_diameter
    # the core at its full length (issue 28: cut at the strap-on's aft end
    # + 2 m, a 15 m aft core ended at -7 m, and a strap-on still alongside
    # it looked clear); the view keeps its aft end, where strap-ons pass
    h_lo = -size.core_aft_length - 0.5
    h_hi = min(size.core_forward_length, size.strapon_forward_length + 2)
    ax.add_patch(Rectangle((-D / 2, -size.core_aft_length), D,
                           size.core_aft_length + size.core_forward_length, color="0.7", label="core"))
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
    if hit:
        _lateral(lx, result, size, j, hit, idx, colors, t)
        when = f" (first contact {end['time']:.3f} s)" if end else ""
        fig.suptitle(f"Strap-on {j} strikes " + ", ".join(f"strap-on {k}" for k in hit) + when,
                     fontsize=10)
        handles, labels = ax.get_legend_handles_labels()
        more, more_labels = lx.get_legend_handles_labels()
        legend_outside(lx, handles=handles + more, labels=labels + more_labels)
        fig.tight_layout()
    else:
        legend_outside(ax)
    return show_or_save(fig, filename)


def _lateral(lx, result, size, j, hit, idx, colors, t):
    """The lateral view of sample times ``idx``: coordinates relative to the
    core's centre of mass along strap-on j's initial radial and tangential
    directions [m]."""
    s = result.problem.strapons
    phi = strapon_azimuth(np.radians(s.azimuth_deg), s.count, j)
    e_r = np.array([0.0, np.cos(phi), np.sin(phi)])
    e_t = np.array([0.0, -np.sin(phi), np.cos(phi)])
    poses = result.poses
    d = size.strapon_diameter
    k_end = idx[-1]
    lx.add_patch(Circle((0.0, 0.0), size.core_diameter / 2, color="0.7"))
    pts = [np.zeros(2)]
    for b in range(1, s.count + 1):
        if b == j:
            continue
        x, _ = relative_pose(poses, k_end, b)
        c = np.array([x @ e_r, x @ e_t])
        pts.append(c)
        struck = b in hit
        state = "separating" if b in result.problem.separating else "attached"
        lx.add_patch(Circle(c, d / 2, fc="#f4cccc" if struck else "0.9", ec="r" if struck else "0.5",
                            lw=1.5 if struck else 0.8,
                            label=f"strap-on {b} ({state}, hit)" if struck else None))
        lx.annotate(str(b), c, ha="center", va="center", fontsize=8, color="r" if struck else "0.3")
    for k, col in zip(idx, colors):
        x, a = relative_pose(poses, k, j)
        nose, aft = x + size.strapon_forward_length * a, x - size.strapon_aft_length * a
        outline = _stadium(np.array([aft @ e_r, aft @ e_t]), np.array([nose @ e_r, nose @ e_t]), d / 2)
        pts.append(outline)
        lx.add_patch(Polygon(outline, closed=True, fill=False, ec=col, lw=1.2))
    lx.annotate(str(j), (np.array([relative_pose(poses, 0, j)[0] @ e_r, 0.0])),
                ha="center", va="center", fontsize=8)
    allp = np.vstack([np.atleast_2d(p) for p in pts])
    pad = d / 2 + 0.3
    lx.set_xlim(allp[:, 0].min() - pad, allp[:, 0].max() + pad)
    lx.set_ylim(allp[:, 1].min() - pad, allp[:, 1].max() + pad)
    lx.set_aspect("equal")
    lx.grid(alpha=0.3)
    lx.set_xlabel(f"Radial, along strap-on {j}'s initial direction (m)")
    lx.set_ylabel("Tangential (m)")
    lx.set_title(f"Lateral view along the core axis (other strap-ons at t = {t[k_end]:.2f} s)",
                 fontsize=9)
