"""The paper's Fig. 5: the permissible attitude excursion ζ of the core,
its history and the geometry at its minimum."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon

from designer.plots.captions import add_caption
from designer.plots.figure import coincident_groups, legend_outside, show_or_save, strapons_text

AXIS_MOST_DEG = 30.0
"""The ζ axis reaches at most this far [deg], unless the least ζ or the
required excursion asks for more. An attitude-controlled core turns by a
few degrees while its strap-ons separate, and ``[design.constraints]
min_excursion_deg`` is below 90 deg: a permissible excursion of 30 deg or
more is room to spare, no design information, and a curve climbing to 150
deg (the end turning away, or a strap-on far from the core) would squeeze
the interval that matters into the bottom of the axis."""


def axis_top(hist, required_deg: float | None = None) -> float:
    """Top of the ζ axis [deg]: the largest permissible excursion ζ (the
    lesser of the two ends' excursions, the binding one) of the separating
    strap-ons over the window, capped at :data:`AXIS_MOST_DEG` (or at three
    times the least ζ, or 1.5 times ``required_deg``, when larger), with
    10 % of room; the end curves that climb above it leave the axis.

    Parameters
    ----------
    hist : dict
        The dict of :func:`designer.criteria.excursion.excursion_history`.
    required_deg : float, optional
        The permissible excursion the design requires [deg].
    """
    cols = [j - 1 for j, e in hist["strapons"].items() if e["separating"]]
    z = np.degrees(np.asarray(hist["zeta"], dtype=float)[:, cols])
    z = z[np.isfinite(z)]
    need = required_deg or 0.0
    if not z.size:
        return 1.1 * max(need, 1.0)
    cap = max(AXIS_MOST_DEG, 3.0 * float(z.min()), 1.5 * need)
    return 1.1 * max(min(float(z.max()), cap), need, 0.1)


def _rot(psi):
    c, s = math.cos(psi), math.sin(psi)
    return np.array([[c, -s], [s, c]])


def _strapon(r, h, theta3, lf, la, d):
    a = np.array([math.sin(theta3), math.cos(theta3)])
    n = np.array([math.cos(theta3), -math.sin(theta3)])
    c = np.array([r, h])
    return np.array([c - la * a - d / 2 * n, c + lf * a - d / 2 * n,
                     c + lf * a + d / 2 * n, c - la * a + d / 2 * n])


def _core(D, lf, la, psi):
    pts = np.array([[D / 2, -la], [D / 2, lf], [-D / 2, lf], [-D / 2, -la]])
    return pts @ _rot(psi).T


def _history(result_like) -> dict:
    return result_like if isinstance(result_like, dict) else result_like.excursion


def plot_excursion(result_like, *, filename=None, required_deg: float | None = None):
    """ζ(t) [deg] of every separating strap-on, and a Fig. 5-style view of
    the strap-on's radial plane at the time of the overall minimum: the
    core (grey), the core turned by ζ about its centre of mass O¹ (dashed),
    the strap-on, and the contact point Q1 reached by the core point Q.

    The ζ axis is set by ζ itself, not by the end curves, and capped
    (:func:`axis_top`); the caption says how far a curve beyond the axis
    climbs.

    Parameters
    ----------
    result_like : dict or object with an ``excursion`` attribute
        The dict of :func:`designer.criteria.excursion.excursion_history`
        (numbers only; it carries the problem's geometry).
    required_deg : float, optional
        The permissible excursion the design requires [deg]
        (``[design.constraints] min_excursion_deg``), drawn as a line.
    """
    hist = _history(result_like)
    t = hist["times"]
    fig, (ax, gx, zx) = plt.subplots(1, 3, figsize=(14, 6.5),
                                     gridspec_kw={"width_ratios": [2.2, 1, 1.1]})
    j_min = hist["min_strapon"]
    any_limited = False
    separating = [j for j, entry in hist["strapons"].items() if entry["separating"]]
    # strap-ons whose histories coincide (a symmetric ring) share one line
    curves = {j: np.nan_to_num(np.degrees(hist["zeta"][:, j - 1]), nan=-1.0, posinf=-2.0,
                               neginf=-3.0) for j in separating}
    groups = coincident_groups(curves, 1e-6)
    for group in groups:
        j = j_min if j_min in group else group[0]
        entry = hist["strapons"][j]
        z = np.degrees(hist["zeta"][:, j - 1])
        z = np.where(np.isfinite(z), z, np.nan)
        any_limited |= bool(np.isfinite(z).any())
        line, = ax.plot(t, z, lw=1.5, label=strapons_text(group))
        if j == j_min:
            for key, ls, end in (("zeta_aft", "--", "aft"), ("zeta_forward", ":", "forward")):
                zk = np.degrees(hist[key][:, j - 1])
                ax.plot(t, np.where(np.isfinite(zk), zk, np.nan), ls, color=line.get_color(),
                        lw=0.9, label=f"{strapons_text(group)}, {end} end toward it")
        if entry["min_time"] is not None:
            zm = math.degrees(entry["min"])
            ax.plot([entry["min_time"]], [zm], "o", color=line.get_color(), ms=5)
            if j == j_min:
                ax.annotate(f"min {zm:.3f}° at {entry['min_time']:.3f} s", (entry["min_time"], zm),
                            textcoords="offset points", xytext=(6, 8), fontsize=8)
    if not any_limited:
        ax.text(0.5, 0.5, "unlimited excursion throughout", transform=ax.transAxes,
                ha="center", va="center")
    if required_deg:
        ax.axhline(required_deg, color="r", ls="--", lw=1, label=f"required ≥ {required_deg:g}°")
    top = axis_top(hist, required_deg)
    ax.set_xlabel("Time (s)")
    ax.set_ylabel("Permissible core excursion ζ (deg)")
    ax.set_ylim(0, top)
    ax.set_title(f"Permissible core attitude excursion: {hist['problem']}")
    ax.grid(alpha=0.3)
    legend_outside(ax, "below", fontsize=8, ncol=2)
    _geometry_panel(gx, zx, hist, j_min)
    fig.tight_layout()
    add_caption(fig, _off_axis(ax, top))
    return show_or_save(fig, filename)


def _off_axis(ax, top: float) -> str:
    """The caption: which curves leave the ζ axis, and how far they climb."""
    out = []
    for line in ax.get_lines():
        y = np.asarray(line.get_ydata(), dtype=float)
        name = line.get_label()
        if name.startswith("_") or not np.isfinite(y).any() or np.nanmax(y) <= top:
            continue
        k = int(np.nanargmax(y))
        out.append(f"{name} up to {np.nanmax(y):.1f}° at {np.asarray(line.get_xdata())[k]:.3f} s")
    if not out:
        return ""
    return ("Off the axis (set by the permissible excursion ζ, the lesser of the two ends', "
            f"capped at {AXIS_MOST_DEG:g}°): " + "; ".join(out) + ".")


def _geometry_panel(gx, zx, hist, j):
    g = hist["geometry"]
    if j is None:
        gx.set_axis_off()
        zx.set_axis_off()
        gx.text(0.5, 0.5, "no limiting geometry\n(unlimited)", ha="center", va="center")
        return
    at = hist["strapons"][j]["at_min"]
    D, d = g["core_diameter"], g["strapon_diameter"]
    lf, la = g["strapon_forward_length"], g["strapon_aft_length"]
    s_pts = _strapon(at["r"], at["h"], at["theta3"], lf, la, d)
    # the core drawn at its full length, the view clipped to the strap-on's
    # reach: a core cut at the reach looked as if it ended there (issue 28)
    reach = np.max(np.abs(s_pts[:, 1])) + 1.5
    cf, cb = g["core_forward_length"], g["core_aft_length"]
    zeta = at["zeta"]
    psi = at["direction"] * zeta
    gx.add_patch(Polygon(_core(D, cf, cb, 0.0), closed=True, color="0.8", label="core"))
    gx.add_patch(Polygon(s_pts, closed=True, fill=False, ec="C0", lw=1.5, label=f"strap-on {j}"))
    gx.plot([0], [0], "k+", ms=8)
    gx.annotate("O¹", (0, 0), textcoords="offset points", xytext=(-14, -4), fontsize=9)
    title = f"Strap-on {j} at t = {hist['strapons'][j]['min_time']:.3f} s"
    if zeta > 0:
        gx.add_patch(Polygon(_core(D, cf, cb, psi), closed=True, fill=False, ec="k", ls="--", lw=1,
                             label=f"core turned {math.degrees(zeta):.3f}°"))
        q1 = np.array([at["contact_r"], at["contact_h"]])
        q = _rot(-psi) @ q1  # the core point that arrives at Q1
        gx.plot([0, q[0]], [0, q[1]], "k-", lw=0.7)
        gx.plot([0, q1[0]], [0, q1[1]], "r-", lw=0.7)
        gx.plot(*q1, "rx", ms=7, mew=2, label="contact Q1")
        gx.annotate("Q1", q1, textcoords="offset points", xytext=(5, 0), color="r", fontsize=9)
        end = "aft" if psi > 0 else "forward"
        title += f"\nζ = {math.degrees(zeta):.3f}°, {end} end toward the strap-on"
        _zoom(zx, D, cf, cb, psi, s_pts, q1)
    else:
        title += "\nbodies in contact: ζ = 0"
        zx.set_axis_off()
    gx.set_aspect("equal")
    gx.set_xlim(-D / 2 - 0.3, s_pts[:, 0].max() + 0.4)
    gx.set_ylim(min(-min(cb, reach), s_pts[:, 1].min()) - 0.5, max(min(cf, reach), s_pts[:, 1].max()) + 0.5)
    gx.set_xlabel("Radial distance from the core axis r (m)")
    gx.set_ylabel("Height above the core centre of mass h (m)")
    gx.set_title(title, fontsize=9)
    legend_outside(gx, "below")


def _zoom(zx, D, cf, cb, psi, s_pts, q1, half=0.2):
    """The neighbourhood of Q1, where the turned core touches the strap-on."""
    zx.add_patch(Polygon(_core(D, cf, cb, 0.0), closed=True, color="0.8", label="core"))
    zx.add_patch(Polygon(_core(D, cf, cb, psi), closed=True, fill=False, ec="k", ls="--", lw=1,
                         label="core turned by ζ"))
    zx.add_patch(Polygon(s_pts, closed=True, fill=False, ec="C0", lw=1.5, label="strap-on"))
    zx.plot(*q1, "rx", ms=8, mew=2, label="contact Q1")
    zx.set_xlim(q1[0] - half, q1[0] + half)
    zx.set_ylim(q1[1] - half, q1[1] + half)
    zx.set_aspect("equal")
    zx.set_xlabel("r (m)")
    zx.set_ylabel("h (m)")
    zx.set_title(f"Near Q1 = ({q1[0]:.3f}, {q1[1]:.3f}) m", fontsize=9)
    legend_outside(zx, "below")
