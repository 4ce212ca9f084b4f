"""The paper's Fig. 4: the two-plane projection of falling strap-ons, and
an animation of the separation."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle

from designer.model.geometry import strapon_azimuth
from designer.plots.figure import legend_outside, show_or_save
from designer.results.files import atomic_write


def relative_pose(poses, k, b):
    """Centre of mass relative to the core's [m] and axis of body b at sample k
    (the paper's Method 3 looks at the motion relative to the core)."""
    x = poses[k, b, 0:3] - poses[k, 0, 0:3]
    R = poses[k, b, 3:12].reshape(3, 3, order="F")
    return x, R[:, 0]


def _planes(result):
    """Axes of the first separating strap-on's initial radial plane (axial,
    radial) and of the lateral plane (radial, tangential), C frame."""
    s = result.problem.strapons
    j = result.problem.separating[0]
    phi = strapon_azimuth(np.radians(s.azimuth_deg), s.count, j)
    e_r = np.array([0.0, np.cos(phi), np.sin(phi)])
    e_t = np.array([0.0, -np.sin(phi), np.cos(phi)])
    return np.array([1.0, 0.0, 0.0]), e_r, e_t


def draw_views(result, k: int, axes, *, alpha=1.0, color=None, label=None, bodies=True):
    """Draw sample ``k`` in the radial view ``axes[0]`` and the lateral view
    ``axes[1]``: separating strap-ons as nose-to-aft segments with an arrow
    on the nose, other bodies' outlines enlarged by d/2 (dotted)."""
    p = result.problem
    s = p.strapons
    e1, e_r, e_t = _planes(result)
    half_d = s.diameter / 2
    poses = result.poses
    if bodies:
        xc, ac = relative_pose(poses, k, 0)
        R_core = p.core.diameter / 2 + half_d
        reach = min(p.core.forward_length, 12.0), min(p.core.aft_length, 12.0)
        for sign in (1, -1):
            axes[0].plot([sign * R_core] * 2, [reach[0] + half_d, -reach[1] - half_d], "k:", lw=1)
        axes[1].add_patch(Circle((xc @ e_r, xc @ e_t), R_core, fill=False, ls=":", ec="k"))
        axes[1].add_patch(Circle((xc @ e_r, xc @ e_t), p.core.diameter / 2, color="0.8"))
        for b in range(1, s.count + 1):
            if b in p.separating:
                continue
            xb, _ = relative_pose(poses, k, b)
            axes[1].add_patch(Circle((xb @ e_r, xb @ e_t), s.diameter, fill=False, ls=":", ec="0.4"))
            axes[1].add_patch(Circle((xb @ e_r, xb @ e_t), half_d, color="0.9"))
            axes[1].annotate(str(b), (xb @ e_r, xb @ e_t), ha="center", va="center", fontsize=7)
            rad = xb @ e_r
            for sign in (1, -1):
                axes[0].plot([rad + sign * s.diameter] * 2,
                             [s.forward_length + half_d + xb[0], xb[0] - s.aft_length - half_d],
                             ":", color="0.6", lw=0.8)
    color = "C0" if color is None else color
    for j in p.separating:
        x, a = relative_pose(poses, k, j)
        nose, aft = x + s.forward_length * a, x - s.aft_length * a
        for ax, (u, v) in zip(axes, ((e_r, e1), (e_r, e_t))):
            ax.annotate("", xy=(nose @ u, nose @ v), xytext=(aft @ u, aft @ v),
                        arrowprops=dict(arrowstyle="->", color=color, alpha=alpha, lw=1.4))
        if label and j == p.separating[0]:
            axes[0].plot([], [], color=color, label=label)


def _extent(result, picks):
    """Ranges (radial, axial, tangential) [m] holding every body drawn."""
    p = result.problem
    s = p.strapons
    e1, e_r, e_t = _planes(result)
    pts = []
    for k in picks:
        for j in range(1, s.count + 1):
            x, a = relative_pose(result.poses, k, j)
            pts += [x + s.forward_length * a, x - s.aft_length * a]
    pts = np.array(pts)
    pad = s.diameter + 0.5
    core = p.core.diameter / 2 + s.diameter
    r = (min((pts @ e_r).min(), -core) - pad, max((pts @ e_r).max(), core) + pad)
    a = ((pts @ e1).min() - pad, (pts @ e1).max() + pad)
    t = (min((pts @ e_t).min(), -core) - pad, max((pts @ e_t).max(), core) + pad)
    return r, a, t


def plot_projection(result, *, filename=None, count: int = 6):
    """Sequence of projected strap-on centre lines (paper Fig. 4): a) the
    radial plane of the first separating strap-on, b) the lateral plane."""
    fig, axes = plt.subplots(1, 2, figsize=(11, 6), gridspec_kw={"width_ratios": [1, 1.3]})
    t = result.times
    picks = [int(i) for i in np.linspace(0, len(t) - 1, count)]
    colors = plt.cm.viridis(np.linspace(0, 0.9, count))
    for n, (k, col) in enumerate(zip(picks, colors)):
        draw_views(result, k, axes, color=col, label=f"t = {t[k]:.2f} s", bodies=n == 0)
    axes[0].set_xlabel("Radial (m)")
    axes[0].set_ylabel("Axial (m)")
    axes[0].set_title("a) Projection on the radial plane")
    axes[1].set_xlabel("Radial (m)")
    axes[1].set_ylabel("Tangential (m)")
    axes[1].set_title("b) Projection on a lateral plane")
    for ax in axes:
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.autoscale_view()
    (r0, r1), (a0, a1), (t0, t1) = _extent(result, picks)
    axes[0].set_xlim(r0, r1)
    axes[0].set_ylim(a0, a1)
    lim = max(abs(r0), abs(r1), abs(t0), abs(t1))
    axes[1].set_xlim(-lim, lim)
    axes[1].set_ylim(-lim, lim)
    legend_outside(axes[0], "below", ncol=2)
    fig.suptitle(f"Two-plane projection: {result.summary['problem']} ({result.summary['outcome']})")
    return show_or_save(fig, filename)


def animate_separation(result, *, filename, frames: int = 60, fps: int = 15):
    """Animated GIF of both projected views over the window."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    fig, axes = plt.subplots(1, 2, figsize=(9, 5))
    t = result.times
    picks = np.linspace(0, len(t) - 1, frames).astype(int)
    (r0, r1), (a0, a1), (t0, t1) = _extent(result, picks)
    lim = max(abs(r0), abs(r1), abs(t0), abs(t1))

    def draw(n):
        for ax in axes:
            ax.clear()
            ax.set_aspect("equal")
        draw_views(result, picks[n], axes)
        axes[0].set_xlim(r0, r1)
        axes[0].set_ylim(a0, a1)
        axes[1].set_xlim(-lim, lim)
        axes[1].set_ylim(-lim, lim)
        axes[0].set_title(f"radial plane, t = {t[picks[n]]:.2f} s")
        axes[1].set_title("lateral plane")
        return []

    anim = FuncAnimation(fig, draw, frames=len(picks), blit=False)
    try:
        return atomic_write(Path(filename), lambda tmp: anim.save(tmp, writer=PillowWriter(fps=fps), dpi=70))
    finally:
        plt.close(fig)
