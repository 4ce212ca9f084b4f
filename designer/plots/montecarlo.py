"""Figures of a Monte Carlo run: the distribution of the minimum clearance
with the margin, its lower tail, the clearance against each dispersed
quantity (what drives the collisions), and the core moment's distribution."""

from __future__ import annotations

import math

import matplotlib.pyplot as plt
import numpy as np

from designer.plots.figure import legend_outside, show_or_save
from designer.problem import units

SCATTER_POINTS = 5000
"""Most samples drawn in a scatter panel (evenly thinned beyond)."""


def histogram_bins(values: np.ndarray):
    """Bins of a histogram of ``values``: about sqrt(n) of them (10 to 80),
    or one bin around them when they agree to rounding (every sample keeps
    the initial gap to the last few bits: numpy cannot split a range of
    1e-17 m into 40 bins)."""
    lo, hi = float(np.min(values)), float(np.max(values))
    if hi - lo <= 1e-9 * max(abs(lo), abs(hi), 1e-300):
        pad = max(1e-6 * max(abs(lo), abs(hi)), 1e-12)
        return np.array([lo - pad, hi + pad])
    return min(80, max(10, int(math.sqrt(len(values)))))


def plot_clearance_distribution(result, *, filename=None):
    """Histogram of the least minimum clearance per sample, counts on a log
    scale (so that the tail of a few samples shows under the spike of those
    that keep the initial gap), and its empirical distribution function on a
    log scale (the tail that decides)."""
    doc = result.document
    worst = result.arrays["worst"]
    margin = doc["margin"]
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4))
    ax.hist(worst, bins=histogram_bins(worst), color="tab:blue", alpha=0.8)
    ax.set_yscale("log")
    ax.set_ylim(bottom=0.5)
    ax.axvline(margin, color="r", ls="--", lw=1, label=f"margin {margin:g} m")
    ax.set_xlabel("Least minimum clearance over criteria and strap-ons (m)")
    ax.set_ylabel("Samples per bin (log scale)")
    lo, hi = doc["ci95"]
    ax.set_title(f"{doc['problem']}: P(collision) = {doc['p_collision']:.3g} "
                 f"[{lo:.2g}, {hi:.2g}] (95 %), n = {doc['samples']}", fontsize=9)
    legend_outside(ax, "below", fontsize=8)
    ax.grid(alpha=0.3)
    s = np.sort(worst)
    F = (np.arange(len(s)) + 1) / len(s)
    bx.semilogy(s, F, color="tab:blue")
    bx.axvline(margin, color="r", ls="--", lw=1)
    bx.set_xlabel("Least minimum clearance (m)")
    bx.set_ylabel("Fraction of samples at or below")
    bx.grid(alpha=0.3, which="both")
    return show_or_save(fig, filename)


def plot_sensitivity(result, *, filename=None):
    """Least minimum clearance against each dispersed quantity; collisions red."""
    values = result.values
    paths = list(values)
    worst = result.arrays["worst"]
    margin = result.document["margin"]
    n = len(worst)
    keep = np.arange(n) if n <= SCATTER_POINTS else np.linspace(0, n - 1, SCATTER_POINTS).astype(int)
    bad = keep[worst[keep] < margin]
    cols = min(3, len(paths))
    rows = math.ceil(len(paths) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3 * rows), squeeze=False)
    for ax, path in zip(axes.ravel(), paths):
        v = values[path]
        unit = units.unit(path)
        ax.plot(v[keep], worst[keep], ".", ms=2, color="tab:blue", alpha=0.5)
        ax.plot(v[bad], worst[bad], ".", ms=3, color="tab:red")
        ax.axhline(margin, color="r", ls="--", lw=1)
        r = np.corrcoef(v, worst)[0, 1] if np.std(v) > 0 else float("nan")
        ax.set_title(f"{units.path_text(path)}  (r = {r:+.2f})", fontsize=8)
        ax.set_xlabel(unit or "factor", fontsize=8)
        ax.grid(alpha=0.3)
        ax.tick_params(labelsize=7)
    for ax in axes.ravel()[len(paths):]:
        ax.axis("off")
    for ax in axes[:, 0]:
        ax.set_ylabel("min clearance (m)", fontsize=8)
    fig.tight_layout()
    return show_or_save(fig, filename)


def plot_core_moment(result, *, filename=None):
    """Histogram of the peak mechanism moment on the core per sample."""
    m = result.arrays["core_moment_peak"]
    fig, ax = plt.subplots(figsize=(6, 3.5))
    ax.hist(m, bins=histogram_bins(m), color="tab:green", alpha=0.8)
    ax.set_xlabel("Peak disturbance moment on the core (N m)")
    ax.set_ylabel("Samples")
    q = result.document["core_moment_peak"]["quantiles"]
    ax.set_title(f"median {q['0.5']:.4g} N m, 99 % {q['0.99']:.4g} N m", fontsize=9)
    ax.grid(alpha=0.3)
    return show_or_save(fig, filename)


def plot_sobol(doc: dict, *, filename=None):
    """Total (bars) and first-order (dots) Sobol indices with their 95 %
    intervals, of the least clearance and of contact, per dispersed
    quantity (``montecarlo.json`` ``sensitivity``)."""
    sens = doc["sensitivity"]
    panels = [(key, title) for key, title in (("min_clearance", "least clearance"), ("contact", "contact"))
              if sens.get(key)]
    fig, axes = plt.subplots(1, len(panels), figsize=(6 * len(panels), 5), squeeze=False)
    for ax, (key, title) in zip(axes[0], panels):
        rows = sorted(sens[key].items(), key=lambda kv: kv[1]["ST"])
        y = np.arange(len(rows))
        ax.barh(y, [r["ST"] for _, r in rows], xerr=[r["ST_conf"] for _, r in rows], color="tab:blue",
                alpha=0.6, label="total ST")
        ax.errorbar([r["S1"] for _, r in rows], y, xerr=[r["S1_conf"] for _, r in rows], fmt="o",
                    color="k", ms=4, label="first order S1")
        ax.set_yticks(y, [units.path_text(path) for path, _ in rows], fontsize=8)
        ax.set_xlim(left=min(0.0, min(r["S1"] - r["S1_conf"] for _, r in rows)))
        ax.set_xlabel("Sobol index (share of the variance)")
        ax.set_title(f"Sensitivity of the {title}")
        ax.grid(axis="x", alpha=0.3)
        legend_outside(ax, "below", fontsize=8, ncol=2)
    fig.suptitle(f"{doc['problem']}: which tolerance matters ({sens['separations']} separations)")
    fig.tight_layout()
    return show_or_save(fig, filename)


def montecarlo_figures(result, directory) -> list:
    """Every Monte Carlo figure, written into ``directory``."""
    out = [plot_clearance_distribution(result, filename=directory / "montecarlo_clearance.png"),
           plot_sensitivity(result, filename=directory / "montecarlo_sensitivity.png")]
    if result.document.get("sensitivity"):
        out.append(plot_sobol(result.document, filename=directory / "montecarlo_sobol.png"))
    if np.any(result.arrays["core_moment_peak"] > 0):
        out.append(plot_core_moment(result, filename=directory / "montecarlo_core_moment.png"))
    return out
