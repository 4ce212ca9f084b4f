"""Figures of a comparison: clearance histories and the mechanism's moment
on the core, one line per design x scenario."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from designer.model.metrics import ZERO_MOMENT
from designer.plots.captions import add_caption, scenario_keys, scenario_labels
from designer.plots.figure import legend_outside, show_or_save
from designer.plots.zoom import mark_zoom, zoom_window
from designer.problem.units import path_text

_STYLES = ["-", "--", ":", "-."]
MARGIN_STYLES = [{"color": "k", "ls": "--"}, {"color": "tab:purple", "ls": "-."},
                 {"color": "tab:brown", "ls": (0, (1, 1.5))},
                 {"color": "tab:olive", "ls": (0, (8, 2, 1, 2, 1, 2))}]
"""One style per distinct margin of the designs compared (colour and
dashes), its value written at the right end: under the lowest line, over
the others."""


def _style(result, run) -> dict:
    """Colour by design, line style by scenario within the design."""
    names = [d["name"] for d in result.document["designs"]]
    i = names.index(run.design)
    k = [r for r in result.runs if r.design == run.design].index(run)
    return {"color": f"C{i % 10}", "ls": _STYLES[k % len(_STYLES)], "lw": 1.2}


def run_labels(result) -> tuple[dict, str]:
    """Legend label of each run, keyed by ``id(run)``, and the caption that
    names the key paths behind them.

    A run is labelled ``design: values``, the values of the key paths that
    differ between its design's own scenarios
    (:func:`designer.plots.captions.scenario_labels`), or by the design's
    name alone when the design has one scenario. The values come from the
    document's scenarios (runs are in its order, each with the same label);
    runs that do not match them keep their whole scenario labels.
    """
    entries = [sc for d in result.document["designs"] for sc in d.get("scenarios", [])]
    if len(entries) != len(result.runs) or any(sc.get("values") is None for sc in entries) or any(
            sc.get("label", r.scenario) != r.scenario for sc, r in zip(entries, result.runs)):
        return {id(r): f"{r.design}: {r.scenario}" for r in result.runs}, ""
    labels, notes = {}, []
    for name in dict.fromkeys(r.design for r in result.runs):
        mine = [(r, sc["values"]) for r, sc in zip(result.runs, entries) if r.design == name]
        if len(mine) == 1:
            labels[id(mine[0][0])] = name
            continue
        short, _ = scenario_labels([v for _, v in mine])
        labels.update({id(r): f"{name}: {text}" for (r, _), text in zip(mine, short)})
        varying, _ = scenario_keys([v for _, v in mine])
        notes.append(f"{name}: {', '.join(path_text(k) for k in varying)}")
    caption = ("Scenarios: after a design's name, the legend gives the values of the key paths "
               "its scenarios vary (in this order). " + "; ".join(notes) + "." if notes else "")
    return labels, caption


def plot_comparison_clearance(result, *, filename=None):
    """Least clearance over the separating strap-ons [m] against time [s],
    one panel per criterion, with each design's margin."""
    crit = result.document["criteria"]
    labels, caption = run_labels(result)
    fig, axes = plt.subplots(len(crit), 1, figsize=(8, 3.4 * len(crit)), squeeze=False,
                             sharex=True)
    for ax, name in zip(axes[:, 0], crit):
        runs = [r for r in result.runs if name in r.clearance]
        for run in runs:
            t, c = run.clearance[name]
            ax.plot(t, c, label=labels[id(run)], **_style(result, run))
        for k, margin in enumerate(sorted({r.margin for r in runs})):
            style = MARGIN_STYLES[k % len(MARGIN_STYLES)]
            who = [d for d in dict.fromkeys(r.design for r in runs if r.margin == margin)]
            ax.axhline(margin, color=style["color"], ls=style["ls"], lw=1.2,
                       label=f"margin {margin:g} m ("
                       + (who[0] if len(who) == 1 else f"{len(who)} designs") + ")")
            ax.annotate(f"margin {margin:g} m", (1.0, margin), xycoords=("axes fraction", "data"),
                        xytext=(-3, -2 if k == 0 else 2), textcoords="offset points", ha="right",
                        va="top" if k == 0 else "bottom", fontsize=7, color=style["color"])
        ax.set_ylabel(f"{name} clearance (m)")
        ax.grid(alpha=0.3)
        legend_outside(ax)
    axes[-1, 0].set_xlabel("Time (s)")
    axes[0, 0].set_title("Clearance, least over the separating strap-ons")
    add_caption(fig, caption)
    return show_or_save(fig, filename)


def plot_comparison_moment(result, *, filename=None):
    """Magnitude of the mechanism's moment on the core [N m] against time
    [s], with a zoomed panel when it acts over a short part of the window
    (:func:`designer.plots.zoom.zoom_window`); designs whose reaction on
    the core is not modelled (black box) are named under the axes."""
    labels, caption = run_labels(result)
    runs = [r for r in result.runs if r.moment is not None]
    window = zoom_window([r.moment for r in runs])
    if window is None:
        fig, ax = plt.subplots(figsize=(8, 4))
        row = [ax]
    else:
        fig, row = plt.subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [1.7, 1]})
        ax = row[0]
    for a in row:
        for run in runs:
            t, m = run.moment
            a.plot(t, m, label=labels[id(run)], **_style(result, run))
        a.set_xlabel("Time (s)")
    if window is not None:
        mark_zoom(ax, row[1], window)
    skipped = sorted({r.design for r in result.runs if r.moment is None})
    if skipped:
        ax.annotate("not modelled (black box): " + ", ".join(skipped), (0, 0),
                    xycoords="axes fraction", xytext=(0, -34), textcoords="offset points",
                    fontsize=7, color="0.3")
    ax.set_ylabel("Moment on the core (N m)")
    ax.set_title("Mechanism disturbance moment on the core")
    ax.grid(alpha=0.3)
    if runs:
        legend_outside(row[-1])
    add_caption(fig, caption)
    return show_or_save(fig, filename)


def has_core_moment(result) -> bool:
    """Whether any run puts a moment on the core above
    :data:`~designer.model.metrics.ZERO_MOMENT` (side thrusters put none,
    a black box's is not modelled)."""
    return any(r.moment is not None and float(np.max(r.moment[1], initial=0.0)) >= ZERO_MOMENT
               for r in result.runs)


def comparison_figures(result, directory: Path) -> list[Path]:
    """The overlay figures, written into ``directory``:
    ``comparison_clearance.png``, and ``comparison_core_moment.png`` when
    some design puts a moment on the core (not a figure of zeros)."""
    directory = Path(directory)
    out = [plot_comparison_clearance(result, filename=directory / "comparison_clearance.png")]
    if has_core_moment(result):
        out.append(plot_comparison_moment(result, filename=directory / "comparison_core_moment.png"))
    return out
