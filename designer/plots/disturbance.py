"""Mechanism disturbance on the core (paper Eq. 14)."""

from __future__ import annotations

import matplotlib.pyplot as plt

from designer.plots.figure import show_or_save


def plot_disturbance(result, *, filename=None):
    """Force [N] and moment [N m] of the mechanism on the core, body axes."""
    t, dist = result.disturbance_times, result.disturbance
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5), sharex=True)
    for i in range(3):
        a1.plot(t, dist[:, i], label=f"F{i + 1}")
        a2.plot(t, dist[:, 3 + i], label=f"M{i + 1}")
    a1.set_ylabel("Force on core (N)")
    a2.set_ylabel("Moment on core (N m)")
    a2.set_xlabel("Time (s)")
    for a in (a1, a2):
        a.grid(alpha=0.3)
        a.legend(fontsize=8)
    a1.set_title(f"Mechanism disturbance on the core: {result.summary['problem']}")
    return show_or_save(fig, filename)
