"""The paper's Fig. 4: the two-plane projection of falling strap-ons, and
an animation of the separation."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle, Rectangle

from designer.model.geometry import body_dimensions, strapon_azimuth
from designer.plots.figure import legend_outside, show_or_save
from designer.results.files import atomic_write

GIF_SIZE = (10.0, 5.6)
"""Size of the animation's frames [in]; at :data:`GIF_DPI`, 1000 x 560
pixels, which read on a screen (issue 28: 630 x 350 did not). Drawing
costs in proportion to the pixels: about 0.3 s a frame on a loaded core."""

GIF_DPI = 100
"""Dots per inch of the animation's frames."""

CONTACT_HOLD = 10
"""Frames the first contact is shown for (2/3 s at 15 frames per second)."""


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


def _size(result):
    """Body sizes of the run: at its parameters, not the file's
    (:func:`designer.model.geometry.body_dimensions`)."""
    traj = result.trajectory_solution
    return body_dimensions(traj.model, traj.p)


def draw_views(result, k: int, axes, *, alpha=1.0, color=None, label=None, bodies=True):
    """Draw sample ``k`` in the radial view ``axes[0]`` and the lateral view
    ``axes[1]``: separating strap-ons as nose-to-aft segments with an arrow
    on the nose (and a dot at the centre of mass in the lateral view),
    other bodies' outlines enlarged by d/2 (dotted), the core (grey) at its
    full length."""
    p = result.problem
    s = p.strapons
    size = _size(result)
    e1, e_r, e_t = _planes(result)
    half_d = size.strapon_diameter / 2
    poses = result.poses
    if bodies:
        xc, ac = relative_pose(poses, k, 0)
        D, fwd, aft = size.core_diameter, size.core_forward_length, size.core_aft_length
        R_core = D / 2 + half_d
        axes[0].add_patch(Rectangle((-D / 2, -aft), D, aft + fwd, color="0.85", lw=0))
        for sign in (1, -1):
            axes[0].plot([sign * R_core] * 2, [fwd + half_d, -aft - half_d], "k:", lw=1)
        axes[1].add_patch(Circle((xc @ e_r, xc @ e_t), R_core, fill=False, ls=":", ec="k"))
        axes[1].add_patch(Circle((xc @ e_r, xc @ e_t), D / 2, color="0.8"))
        for b in range(1, s.count + 1):
            if b in p.separating:
                continue
            xb, _ = relative_pose(poses, k, b)
            axes[1].add_patch(Circle((xb @ e_r, xb @ e_t), 2 * half_d, fill=False, ls=":", ec="0.4"))
            axes[1].add_patch(Circle((xb @ e_r, xb @ e_t), half_d, color="0.9"))
            axes[1].annotate(str(b), (xb @ e_r, xb @ e_t), ha="center", va="center", fontsize=7)
            rad = xb @ e_r
            for sign in (1, -1):
                axes[0].plot([rad + sign * 2 * half_d] * 2,
                             [size.strapon_forward_length + half_d + xb[0],
                              xb[0] - size.strapon_aft_length - half_d],
                             ":", color="0.6", lw=0.8)
    color = "C0" if color is None else color
    for j in p.separating:
        x, a = relative_pose(poses, k, j)
        nose, aft_end = x + size.strapon_forward_length * a, x - size.strapon_aft_length * a
        for ax, (u, v) in zip(axes, ((e_r, e1), (e_r, e_t))):
            ax.annotate("", xy=(nose @ u, nose @ v), xytext=(aft_end @ u, aft_end @ v),
                        arrowprops=dict(arrowstyle="->", color=color, alpha=alpha, lw=1.4))
        # its centre of mass: along the core axis the segment is a point at first
        axes[1].plot([x @ e_r], [x @ e_t], "o", ms=3, color=color, alpha=alpha)
        if label and j == p.separating[0]:
            axes[0].plot([], [], color=color, label=label)


def _extent(result, picks):
    """Ranges (radial, axial, tangential) [m] holding every body drawn."""
    size = _size(result)
    e1, e_r, e_t = _planes(result)
    pts = []
    for k in picks:
        for j in range(1, result.problem.strapons.count + 1):
            x, a = relative_pose(result.poses, k, j)
            pts += [x + size.strapon_forward_length * a, x - size.strapon_aft_length * a]
    pts = np.array(pts)
    pad = size.strapon_diameter + 0.5
    core = size.core_diameter / 2 + size.strapon_diameter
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


def first_contact(result) -> dict | None:
    """The earliest contact of a separating strap-on (its summary entry's
    ``contact``, with ``strapon``, its number), or None."""
    hits = [{**e["contact"], "strapon": e["number"]} for e in result.summary["strapons"]
            if e["separating"] and e.get("contact")]
    return min(hits, key=lambda c: c["time"], default=None)


def contact_point(result, k: int, contact: dict) -> np.ndarray:
    """Where strap-on ``contact["strapon"]`` touches at sample ``k``,
    relative to the core's centre of mass [m]: the end of its axis (nose
    or aft) nearer the axis of the body it strikes (the core, or the
    strap-on its ``location`` names)."""
    size = _size(result)
    x, a = relative_pose(result.poses, k, contact["strapon"])
    ends = (x + size.strapon_forward_length * a, x - size.strapon_aft_length * a)
    where = str(contact.get("location", ""))
    if where.startswith("strap-on "):
        centre, axis = relative_pose(result.poses, k, int(where.split()[-1]))
    else:
        centre, axis = np.zeros(3), np.array([1.0, 0.0, 0.0])
    off = [(e - centre) - ((e - centre) @ axis) * axis for e in ends]
    return ends[int(np.argmin([np.linalg.norm(o) for o in off]))]


def animation_samples(result, frames: int) -> np.ndarray:
    """Sample indices of the animation's frames: ``frames`` evenly spaced
    over the window, and the sample of the first contact, held for
    :data:`CONTACT_HOLD` frames."""
    t = result.times
    picks = np.linspace(0, len(t) - 1, frames).astype(int)
    contact = first_contact(result)
    if contact is None:
        return picks
    k = int(np.argmin(np.abs(t - contact["time"])))
    before, after = picks[picks < k], picks[picks > k]
    return np.concatenate([before, np.full(CONTACT_HOLD, k), after]).astype(int)


def separation_figure(result, frames: int = 60):
    """The animation's figure and its frame drawer.

    The axes, their labels (in m), limits and grid are drawn once; each
    frame adds only the bodies, the time stamp and the contact.

    Returns
    -------
    fig : matplotlib.figure.Figure
        :data:`GIF_SIZE`, the radial and the lateral view side by side.
    draw : callable
        ``draw(n)`` draws frame ``n`` in place of the last one: the bodies,
        the time stamp, and from the first contact on its point (red cross,
        where it happened) and what struck what, when. It returns the
        artists it changed, for :func:`animate_separation` to paint over
        the axes drawn once.
    samples : ndarray of int
        The sample of each frame (:func:`animation_samples`).
    """
    fig, axes = plt.subplots(1, 2, figsize=GIF_SIZE, dpi=GIF_DPI,
                             gridspec_kw={"width_ratios": [1.15, 1]})
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.1, top=0.83, wspace=0.25)
    t = result.times
    samples = animation_samples(result, frames)
    (r0, r1), (a0, a1), (t0, t1) = _extent(result, samples)
    lim = max(abs(r0), abs(r1), abs(t0), abs(t1))
    e1, e_r, e_t = _planes(result)
    j = result.problem.separating[0]
    for ax in axes:
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
    axes[0].set_xlim(r0, r1)
    axes[0].set_ylim(a0, a1)
    axes[1].set_xlim(-lim, lim)
    axes[1].set_ylim(-lim, lim)
    axes[0].set_xlabel(f"Radial, along strap-on {j}'s initial direction (m)", fontsize=10)
    axes[0].set_ylabel("Axial, from the core's centre of mass (m)", fontsize=10)
    axes[0].set_title("Radial plane", fontsize=11)
    axes[1].set_xlabel("Radial (m)", fontsize=10)
    axes[1].set_ylabel("Tangential (m)", fontsize=10)
    axes[1].set_title("Lateral plane, looking along the core axis", fontsize=11)
    contact = first_contact(result)
    k_hit = int(np.argmin(np.abs(t - contact["time"]))) if contact else 0
    hit_at = contact_point(result, k_hit, contact) if contact else None
    stamp = fig.text(0.08, 0.955, "", fontsize=15, fontweight="bold", va="center")
    status = fig.text(0.08, 0.9, "", fontsize=11, va="center")
    fig.text(0.98, 0.955, f"{result.summary['problem']}: {result.summary['outcome']}",
             fontsize=10, ha="right", va="center", color="0.3")
    drawn: list = []

    def draw(n):
        k = int(samples[n])
        for artist in drawn:
            artist.remove()
        before = [set(ax.get_children()) for ax in axes]
        draw_views(result, k, axes)
        stamp.set_text(f"t = {t[k]:.3f} s")
        if contact is not None and hit_at is not None and t[k] >= t[k_hit]:
            where = str(contact["location"])
            body = where if where.startswith("strap-on") else "the core"
            status.set_text(f"CONTACT: strap-on {contact['strapon']} strikes {body} "
                            f"at {contact['time']:.3f} s ({contact['criterion']} criterion)")
            status.set_color("r")
            for ax, (u, v) in zip(axes, ((e_r, e1), (e_r, e_t))):
                ax.plot([hit_at @ u], [hit_at @ v], "x", color="r", ms=14, mew=3, zorder=5)
        else:
            status.set_text("no contact in the window" if contact is None
                            else f"first contact at {contact['time']:.3f} s")
            status.set_color("tab:green" if contact is None else "0.2")
        drawn[:] = [c for ax, old in zip(axes, before) for c in ax.get_children() if c not in old]
        return sorted(drawn, key=lambda a: a.get_zorder()) + [stamp, status]

    return fig, draw, samples


def animate_separation(result, *, filename, frames: int = 60, fps: int = 15):
    """Animated GIF of both projected views over the window
    (:func:`separation_figure`), :data:`GIF_SIZE` at :data:`GIF_DPI`.

    The axes are rendered once; each frame paints its bodies and texts over
    a copy of them (blitting), and Pillow writes the frames."""
    from PIL import Image

    fig, draw, samples = separation_figure(result, frames)
    try:
        canvas = fig.canvas
        canvas.draw()
        background = canvas.copy_from_bbox(fig.bbox)
        images = []
        for n in range(len(samples)):
            changed = draw(n)
            canvas.restore_region(background)
            for artist in changed:
                (artist.axes or fig).draw_artist(artist)
            images.append(Image.fromarray(np.asarray(canvas.buffer_rgba())).convert("RGB"))
    finally:
        plt.close(fig)
    return atomic_write(Path(filename), lambda tmp: images[0].save(
        tmp, format="GIF", save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0))
