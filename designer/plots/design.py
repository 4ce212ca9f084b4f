"""Figures of a design: clearance per scenario with the margin, the core's
disturbance moment, the variables against their bounds, before and after."""

from __future__ import annotations

import matplotlib.pyplot as plt

from designer.model.metrics import ZERO_MOMENT, moment_magnitude
from designer.plots.captions import add_caption, scenario_labels
from designer.plots.figure import legend_outside, show_or_save
from designer.plots.zoom import mark_zoom, zoom_window
from designer.problem import units
from designer.problem.paths import get_path, problem_data


def _least(sim, name):
    """Least clearance over the separating strap-ons at the nodes [m]."""
    hist = sim.clearances[name]
    cols = [j - 1 for j in sim.problem.separating]
    return hist.times, hist.clearance[:, cols].min(axis=1)

def plot_design_clearance(result, *, filename=None):
    """Re-simulated clearance of the optimum per scenario and criterion;
    the legend names each scenario by its values, the caption their key
    paths (:func:`designer.plots.captions.scenario_labels`)."""
    crit = result.summary["criteria"]
    labels, caption = scenario_labels(result.scenarios)
    fig, axes = plt.subplots(len(crit), 1, figsize=(7, 3.2 * len(crit)), squeeze=False)
    for ax, name in zip(axes[:, 0], crit):
        for text, sim in zip(labels, result.verification):
            t, c = _least(sim, name)
            ax.plot(t, c, label=text)
        for values, (t, g) in zip(result.scenarios, [h[name] for h in result.nlp.clearance_history]):
            ax.plot(t, g, ".", ms=2, color="0.3")
        ax.axhline(result.summary["margin"], color="r", ls="--", lw=1, label="margin")
        ax.set_ylabel(f"{name} clearance (m)")
        ax.grid(alpha=0.3)
        legend_outside(ax)
    axes[-1, 0].set_xlabel("Time (s)")
    axes[0, 0].set_title(f"{result.summary['problem']}: optimum re-simulated "
                         f"({'verified' if result.summary['verified'] else 'NOT verified'}); "
                         "dots: collocation points")
    add_caption(fig, caption)
    return show_or_save(fig, filename)

def plot_design_moment(result, *, filename=None):
    """Magnitude of the mechanism's moment on the core [N m] per scenario;
    a zoomed panel beside it when the moment acts over a short part of the
    window (:func:`designer.plots.zoom.zoom_window`)."""
    labels, caption = scenario_labels(result.scenarios)
    curves = [(sim.disturbance_times, moment_magnitude(sim.disturbance)) for sim in result.verification]
    window = zoom_window(curves)
    if window is None:
        fig, ax = plt.subplots(figsize=(7, 3.5))
        row = [ax]
    else:
        fig, row = plt.subplots(1, 2, figsize=(10.5, 3.5), gridspec_kw={"width_ratios": [1.7, 1]})
        ax = row[0]
    for a in row:
        for text, (t, m) in zip(labels, curves):
            a.plot(t, m, label=text)
        for t, m in result.nlp.moment_history:
            a.plot(t, m, ".", ms=2, color="0.3")
        a.set_xlabel("Time (s)")
    if window is not None:
        mark_zoom(ax, row[1], window)
    ax.set_ylabel("Moment on the core (N m)")
    ax.set_title("Mechanism disturbance on the core (optimum; dots: collocation points)",
                 fontsize=10 if window is None else 9)
    ax.grid(alpha=0.3)
    legend_outside(row[-1])
    add_caption(fig, caption)
    return show_or_save(fig, filename)


def plot_design_variables(result, *, filename=None):
    """Each design variable's start and optimum within its bounds."""
    s = result.summary
    paths = list(s["variables"])
    fig, ax = plt.subplots(figsize=(7, 0.6 * len(paths) + 1.2))
    start = {v.name: v.initial for v in result.problem.design.variables}
    for i, path in enumerate(paths):
        lo, hi = s["bounds"][path]
        opt = s["variables"][path]
        st = start[path] if start[path] is not None else _value(result.problem, path)
        ax.plot([0, 1], [i, i], color="0.8", lw=6)
        ax.plot((st - lo) / (hi - lo), i, "o", color="0.5", label="start" if i == 0 else None)
        ax.plot((opt - lo) / (hi - lo), i, "D", color="C3", label="optimum" if i == 0 else None)
        u = units.unit(path)
        ax.annotate(f"{opt:.5g}" + (f" {u}" if u else "") + f"  [{lo:g}, {hi:g}]",
                    ((opt - lo) / (hi - lo), i),
                    textcoords="offset points", xytext=(0, 8), fontsize=7, ha="center")
    ax.set_yticks(range(len(paths)))
    ax.set_yticklabels([units.path_text(p) for p in paths], fontsize=8)
    ax.set_xlim(-0.05, 1.05)
    ax.set_ylim(-0.7, len(paths) - 0.3)
    ax.set_xlabel("Position within bounds (0 = lower, 1 = upper)")
    legend_outside(ax)
    ax.set_title(f"Design variables: {s['objective']['name']} = {s['objective']['value']:.5g}")
    return show_or_save(fig, filename)

def _value(problem, path):

    return float(get_path(problem_data(problem), path))

def plot_design_comparison(result, *, filename=None):
    """Starting design against the optimum, every scenario: least clearance
    of the first design criterion and the core moment, with a zoomed panel
    of the moment when it acts over a short part of the window
    (:func:`designer.plots.zoom.zoom_window`)."""
    name = result.summary["criteria"][0]
    moment = has_core_moment(result.start) or has_core_moment(result.verification)
    moments = [[(sim.disturbance_times, moment_magnitude(sim.disturbance)) for sim in sims]
               for sims in (result.start, result.verification)] if moment else [[], []]
    window = zoom_window(moments[0] + moments[1]) if moment else None
    row = []
    if window is not None:
        fig = plt.figure(figsize=(9.5, 6))
        grid = fig.add_gridspec(2, 2, width_ratios=[1.7, 1])
        a1 = fig.add_subplot(grid[0, :])
        row = [fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[1, 1])]
    elif moment:
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
        row = [a2]
    else:  # side thrusters: no moment on the core to compare
        fig, a1 = plt.subplots(figsize=(7, 3.5))
    labels, caption = scenario_labels(result.scenarios)
    for i, (text, before, after) in enumerate(zip(labels, result.start, result.verification)):
        col = f"C{i}"
        t, c = _least(before, name)
        a1.plot(t, c, "--", color=col, lw=1)
        t, c = _least(after, name)
        a1.plot(t, c, color=col, label=text)
        for a in row:
            (tb, mb), (ta, ma) = moments[0][i], moments[1][i]
            a.plot(tb, mb, "--", color=col, lw=1)
            a.plot(ta, ma, color=col)
    a1.axhline(result.summary["margin"], color="r", ls="--", lw=1, label="margin")
    a1.set_ylabel(f"{name} clearance (m)")
    if row:
        row[0].set_ylabel("Moment on core (N m)")
        row[0].grid(alpha=0.3)
        if window is not None:
            row[0].set_xlim(a1.get_xlim())
            mark_zoom(row[0], row[1], window)
    for a in row or [a1]:
        a.set_xlabel("Time (s)")
    a1.set_title("Start (dashed) and optimum (solid)"
                 + ("" if moment else "; the moment on the core is zero"))
    a1.grid(alpha=0.3)
    legend_outside(a1)
    if window is not None:
        fig.tight_layout()
    add_caption(fig, caption)
    return show_or_save(fig, filename)

def has_core_moment(simulations) -> bool:
    """Whether any of the simulations puts a moment on the core above
    :data:`~designer.model.metrics.ZERO_MOMENT` (side thrusters put none)."""
    return any(float(moment_magnitude(sim.disturbance).max(initial=0.0)) >= ZERO_MOMENT
               for sim in simulations)


def design_figures(result, directory) -> list:
    """Every figure of a design, written into ``directory``;
    ``design_core_moment.png`` only when the moment on the core is not zero
    (not for side thrusters)."""
    out = [plot_design_variables(result, filename=directory / "design_variables.png")]
    if result.verification:
        out.append(plot_design_clearance(result, filename=directory / "design_clearance.png"))
        if has_core_moment(result.verification):
            out.append(plot_design_moment(result, filename=directory / "design_core_moment.png"))
        out.append(plot_design_comparison(result, filename=directory / "design_comparison.png"))
    return out
