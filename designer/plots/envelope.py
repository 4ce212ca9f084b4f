"""Figures of a specification envelope (paper Fig. 7 and more). Every
function reads an :class:`designer.studies.envelope.EnvelopeResult` (numbers
only), takes a keyword-only ``filename`` and ends in :func:`show_or_save`."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Polygon as PolygonPatch
from matplotlib.patches import Rectangle

from designer.plots.captions import add_caption, scenario_labels
from designer.plots.figure import legend_outside, show_or_save

COLOURS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


def _scenario_labels(result) -> tuple[list[str], str]:
    """Short label per scenario and the caption naming their key paths
    (:func:`designer.plots.captions.scenario_labels`); the result's own
    labels when it carries no scenario values."""
    if any(result.scenarios) and all(isinstance(v, dict) for v in result.scenarios):
        return scenario_labels(result.scenarios)
    return list(result.labels), ""


def _extent(result):
    a, b = result.axes[0]["values"], result.axes[1]["values"]
    return a, b


def _labels(ax, result):
    ax.set_xlabel(result.axes[0]["label"])
    ax.set_ylabel(result.axes[1]["label"])
    a, b = _extent(result)
    ax.set_xlim(a[0], a[-1])
    ax.set_ylim(b[0], b[-1])
    ax.grid(alpha=0.3)


def _draw_specification(ax, spec, *, points: bool = True):
    if not spec or spec.get("status") != "ok":
        return
    box, ell = spec["box"], spec["ellipse"]
    lo = box["center"] - box["half_width"]
    status = {name: " (verified)" if spec["verification"][name]["verified"] else " (NOT verified)"
              for name in ("box", "ellipse")}
    ax.add_patch(Rectangle(lo, *(2 * box["half_width"]), fill=False, ec="k", lw=1.8,
                           label="tolerance box" + status["box"]))
    u = np.linspace(0, 2 * np.pi, 200)
    e = ell["center"][:, None] + ell["shape"] @ np.vstack([np.cos(u), np.sin(u)])
    ax.plot(e[0], e[1], "k--", lw=1.5, label="tolerance ellipse" + status["ellipse"])
    ax.plot(*box["center"], "k+", ms=10)
    if points:
        for name, marker in (("box", "s"), ("ellipse", "o")):
            pts = spec["verification"][name]["points"]
            ax.plot(pts[:, 0], pts[:, 1], marker, ms=3, mfc="none", mec="0.25", lw=0)


def plot_envelope(result, *, filename=None):
    """The paper's Fig. 7: each scenario's no-collision boundary, the common
    safe region, and the specification box and ellipse; the legend beside
    the axes names the scenarios by their values, the caption the key
    paths."""
    labels, caption = _scenario_labels(result)
    fig, ax = plt.subplots(figsize=(9.5, 5.5))
    a, b = _extent(result)
    common = np.min(result.min_clearance, axis=0)
    ax.contourf(a, b, common.T, levels=[result.margin, np.inf], colors=["#cfe8cf"])
    ax.plot([], [], "s", color="#cfe8cf", ms=10, label="safe in every scenario")
    for s, lines in enumerate(result.boundaries):
        colour = COLOURS[s % len(COLOURS)]
        for k, ln in enumerate(lines):
            ax.plot(ln[:, 0], ln[:, 1], color=colour, lw=1.4,
                    label=f"boundary, {labels[s]}" if k == 0 else None)
    spec = result.specification
    if spec and spec.get("status") == "ok":
        verts = spec["polygon"]["vertices"]
        if len(verts):
            ax.add_patch(PolygonPatch(verts, closed=True, fill=False, ec="0.4", lw=0.8, ls=":",
                                      label="convex inner region"))
    _draw_specification(ax, spec)
    _labels(ax, result)
    ax.set_title(f"Specification envelope: {result.document['problem']} "
                 f"(margin {result.margin:g} m)")
    legend_outside(ax)
    fig.tight_layout()
    add_caption(fig, caption)
    return show_or_save(fig, filename)


OVERLAP_SHOWN = 10.0
"""The overlap side of ``envelope_fields.png`` is graded down to this many
times the safe side's range below the margin; deeper is one colour."""


def field_levels(lo: float, m: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
    """Evenly spaced colour levels [m] on each side of the margin ``m``:
    from ``lo`` up to ``m`` (overlap side) and from ``m`` up to ``hi`` (safe
    side), each at a round step, so that each colour bar is drawn to scale."""
    def even(a: float, b: float, most: int) -> np.ndarray:
        span = max(b - a, 1e-12)
        step = min((k * 10.0 ** e for e in range(-6, 4) for k in (1.0, 2.0, 2.5, 5.0)
                    if span / (k * 10.0 ** e) <= most), default=span)
        first = np.floor(a / step) * step
        last = np.ceil(b / step) * step
        return first + step * np.arange(int(round((last - first) / step)) + 1)

    unsafe = even(lo, m, 10)
    unsafe = np.append(unsafe[unsafe < m], m)
    safe = even(m, hi, 8)
    safe = np.insert(safe[safe > m], 0, m)
    return unsafe, safe


def plot_fields(result, *, filename=None):
    """Per scenario: the minimum clearance over the window, cell by cell
    (``pcolormesh``: the grid's values, no interpolation), with the refined
    boundary (clearance = margin). Two colour bars, each with even levels:
    the safe side (clearance >= margin, greens, a few cm) and the overlap
    side (reds), so that neither squeezes the other. Overlaps deeper than
    :data:`OVERLAP_SHOWN` times the safe side's range share the deepest red:
    there the bodies pass through each other, and the least clearance of
    the batch's samples is no design information (its sampling shows as a
    sawtooth)."""
    from matplotlib.colors import BoundaryNorm, ListedColormap

    S = len(result.scenarios)
    labels, caption = _scenario_labels(result)
    cols = min(S, 2)
    rows = int(np.ceil(S / cols))
    fig, axs = plt.subplots(rows, cols, figsize=(6.8 * cols, 4.5 * rows), squeeze=False)
    a, b = _extent(result)
    m = result.margin
    hi = max(float(np.max(result.min_clearance)), m + 1e-3)
    lo = min(float(np.min(result.min_clearance)), m - 1e-3)
    floor = max(lo, m - OVERLAP_SHOWN * (hi - m))
    unsafe_levels, safe_levels = field_levels(floor, m, hi)
    deeper = lo < unsafe_levels[0]
    # light next to the margin on both sides, but never white: the boundary stays visible
    reds = ListedColormap(plt.get_cmap("Reds")(np.linspace(0.9, 0.2, len(unsafe_levels) - 1)))
    greens = ListedColormap(plt.get_cmap("Greens")(np.linspace(0.25, 0.9, len(safe_levels) - 1)))
    if deeper:
        reds = reds.with_extremes(under=plt.get_cmap("Reds")(1.0))
    unsafe_norm = BoundaryNorm(unsafe_levels, reds.N)
    safe_norm = BoundaryNorm(safe_levels, greens.N)
    for s in range(S):
        ax = axs[s // cols][s % cols]
        field = result.min_clearance[s].T
        over = ax.pcolormesh(a, b, np.ma.masked_less(field, m), cmap=greens, norm=safe_norm,
                             shading="nearest", rasterized=True)
        under = ax.pcolormesh(a, b, np.ma.masked_greater_equal(field, m), cmap=reds,
                              norm=unsafe_norm, shading="nearest", rasterized=True)
        for ln in result.boundaries[s]:
            ax.plot(ln[:, 0], ln[:, 1], "k", lw=1.2)
        _labels(ax, result)
        ax.set_title(f"{labels[s]}: safe {100 * result.safe[s].mean():.0f} %", fontsize=9)
        fig.colorbar(over, ax=ax, ticks=safe_levels, spacing="proportional", pad=0.02,
                     label="Clearance >= margin (m)")
        fig.colorbar(under, ax=ax, ticks=unsafe_levels, spacing="proportional", pad=0.12,
                     extend="min" if deeper else "neither", label="Clearance < margin (m)")
    for k in range(S, rows * cols):
        axs[k // cols][k % cols].axis("off")
    fig.suptitle(f"Minimum clearance over the window: {result.document['problem']} "
                 f"(black: clearance = margin {result.margin:g} m)", fontsize=10)
    fig.tight_layout()
    add_caption(fig, caption)
    return show_or_save(fig, filename)


def plot_regions(result, *, filename=None):
    """Per scenario: the safe region and its boundary, with the common
    region and the specification drawn over each."""
    S = len(result.scenarios)
    labels, caption = _scenario_labels(result)
    cols = min(S, 2)
    rows = int(np.ceil(S / cols))
    fig, axs = plt.subplots(rows, cols, figsize=(6 * cols, 4.5 * rows), squeeze=False)
    a, b = _extent(result)
    for s in range(S):
        ax = axs[s // cols][s % cols]
        ax.contourf(a, b, result.min_clearance[s].T, levels=[result.margin, np.inf],
                    colors=["#dbe9f6"])
        ax.contour(a, b, np.min(result.min_clearance, axis=0).T, levels=[result.margin],
                   colors=["g"], linewidths=0.8)
        for ln in result.boundaries[s]:
            ax.plot(ln[:, 0], ln[:, 1], color=COLOURS[s % len(COLOURS)], lw=1.4)
        _draw_specification(ax, result.specification, points=False)
        _labels(ax, result)
        ax.set_title(f"{labels[s]} (blue: safe; green: safe in all)", fontsize=9)
    for k in range(S, rows * cols):
        axs[k // cols][k % cols].axis("off")
    fig.tight_layout()
    add_caption(fig, caption)
    return show_or_save(fig, filename)


def plot_verification(result, *, filename=None):
    """Worst clearance over the scenarios at each re-simulated point along
    the box and the ellipse (single-case simulator)."""
    spec = result.specification
    fig, ax = plt.subplots(figsize=(6.5, 4))
    if spec and spec.get("status") == "ok":
        for name, marker in (("box", "s-"), ("ellipse", "o-")):
            check = spec["verification"][name]
            ax.plot(np.arange(len(check["clearance"])), check["clearance"], marker, ms=4,
                    label=f"{name}: worst {check['worst_clearance']:.4f} m"
                          + (f", shrunk x{check['scale']:.3g}" if check["shrink_steps"] else ""))
    ax.axhline(result.margin, color="r", lw=1, label=f"margin {result.margin:g} m")
    ax.set_xlabel("Point along the boundary")
    ax.set_ylabel("Worst minimum clearance over scenarios (m)")
    ax.set_title("Verification by single-case re-simulation", fontsize=10)
    ax.grid(alpha=0.3)
    legend_outside(ax, fontsize=8)
    return show_or_save(fig, filename)


def envelope_figures(result, directory: Path) -> list[Path]:
    """All figures of an envelope, written into ``directory``."""
    directory = Path(directory)
    return [plot_envelope(result, filename=directory / "envelope.png"),
            plot_fields(result, filename=directory / "envelope_fields.png"),
            plot_regions(result, filename=directory / "envelope_regions.png"),
            plot_verification(result, filename=directory / "envelope_verification.png")]
