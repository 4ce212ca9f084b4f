"""Figures. Every function reads a result (numbers only), takes a
keyword-only ``filename`` and ends in :func:`show_or_save`."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # batch and CLI runs: no screen

import matplotlib.pyplot as plt  # noqa: E402

from designer.output import atomic_savefig  # noqa: E402


def show_or_save(fig, filename: str | Path | None):
    """Save ``fig`` atomically to ``filename`` (and close it), or return it."""
    if filename is None:
        return fig
    path = atomic_savefig(fig, Path(filename))
    plt.close(fig)
    return path


def simulation_figures(result, directory: Path) -> list[Path]:
    """All figures of a simulation, written into ``directory``."""
    from designer.plots import clearance, disturbance, projection, snapshots, tips, zone

    out = [clearance.plot_clearance(result, filename=directory / "clearance.png")]
    if "zone" in result.clearances:
        out.append(zone.plot_zone(result, filename=directory / "zone.png"))
        out.append(snapshots.plot_snapshots(result, filename=directory / "snapshots.png"))
    if "tips" in result.clearances:
        out.append(tips.plot_tips(result, filename=directory / "tips.png"))
    out.append(projection.plot_projection(result, filename=directory / "projection.png"))
    if result.excursion is not None:
        from designer.plots import excursion

        out.append(excursion.plot_excursion(result.excursion, filename=directory / "excursion.png"))
    out.append(projection.animate_separation(result, filename=directory / "separation.gif"))
    if result.problem.mechanism.type == "springs":
        out.append(disturbance.plot_disturbance(result, filename=directory / "core_disturbance.png"))
    return out
