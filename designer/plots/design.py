"""Figures of a design: clearance per scenario with the margin, the core's
disturbance moment, the variables against their bounds, before and after."""

from __future__ import annotations

import matplotlib.pyplot as plt

from designer.model.metrics import ZERO_MOMENT, moment_magnitude
from designer.plots.figure import legend_outside, show_or_save
from designer.problem import units
from designer.problem.paths import get_path, problem_data
from designer.problem.scenarios import label


def _least(sim, name):
    """Least clearance over the separating strap-ons at the nodes [m]."""
    hist = sim.clearances[name]
    cols = [j - 1 for j in sim.problem.separating]
    return hist.times, hist.clearance[:, cols].min(axis=1)

def plot_design_clearance(result, *, filename=None):
    """Re-simulated clearance of the optimum per scenario and criterion."""
    crit = result.summary["criteria"]
    fig, axes = plt.subplots(len(crit), 1, figsize=(7, 3.2 * len(crit)), squeeze=False)
    for ax, name in zip(axes[:, 0], crit):
        for values, sim in zip(result.scenarios, result.verification):
            t, c = _least(sim, name)
            ax.plot(t, c, label=label(values))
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
    return show_or_save(fig, filename)

def plot_design_moment(result, *, filename=None):
    """Magnitude of the mechanism's moment on the core [N m] per scenario."""
    fig, ax = plt.subplots(figsize=(7, 3.5))
    for values, sim in zip(result.scenarios, result.verification):
        ax.plot(sim.disturbance_times, moment_magnitude(sim.disturbance),
                label=label(values))
    for t, m in result.nlp.moment_history:
        ax.plot(t, m, ".", ms=2, color="0.3")
    ax.set_xlabel("Time (s)")
    ax.set_ylabel("Moment on the core (N m)")
    ax.set_title("Mechanism disturbance on the core (optimum; dots: collocation points)")
    ax.grid(alpha=0.3)
    legend_outside(ax)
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
    of the first design criterion and the core moment."""
    name = result.summary["criteria"][0]
    moment = has_core_moment(result.start) or has_core_moment(result.verification)
    if moment:
        fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True)
    else:  # side thrusters: no moment on the core to compare
        fig, a1 = plt.subplots(figsize=(7, 3.5))
    for i, (values, before, after) in enumerate(zip(result.scenarios, result.start, result.verification)):
        col = f"C{i}"
        t, c = _least(before, name)
        a1.plot(t, c, "--", color=col, lw=1)
        t, c = _least(after, name)
        a1.plot(t, c, color=col, label=label(values))
        if moment:
            a2.plot(before.disturbance_times, moment_magnitude(before.disturbance), "--",
                    color=col, lw=1)
            a2.plot(after.disturbance_times, moment_magnitude(after.disturbance), color=col)
    a1.axhline(result.summary["margin"], color="r", ls="--", lw=1, label="margin")
    a1.set_ylabel(f"{name} clearance (m)")
    last = a2 if moment else a1
    if moment:
        a2.set_ylabel("Moment on core (N m)")
        a2.grid(alpha=0.3)
    last.set_xlabel("Time (s)")
    a1.set_title("Start (dashed) and optimum (solid)"
                 + ("" if moment else "; the moment on the core is zero"))
    a1.grid(alpha=0.3)
    legend_outside(a1)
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
