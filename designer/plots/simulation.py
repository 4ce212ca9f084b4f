"""Every figure of one simulation (``designer simulate``)."""

from __future__ import annotations

from pathlib import Path

from designer.plots import clearance, disturbance, excursion, projection, snapshots, tips, zone


def simulation_figures(result, directory: Path) -> list[Path]:
    """All figures of a simulation, written into ``directory``."""
    out = [clearance.plot_clearance(result, filename=directory / "clearance.png")]
    if "zone" in result.clearances:
        out.append(zone.plot_zone(result, filename=directory / "zone.png"))
        out.append(snapshots.plot_snapshots(result, filename=directory / "snapshots.png"))
    if "tips" in result.clearances:
        out.append(tips.plot_tips(result, filename=directory / "tips.png"))
    out.append(projection.plot_projection(result, filename=directory / "projection.png"))
    if result.excursion is not None:
        out.append(excursion.plot_excursion(result.excursion, filename=directory / "excursion.png"))
    out.append(projection.animate_separation(result, filename=directory / "separation.gif"))
    if result.problem.mechanism.type == "springs":
        out.append(disturbance.plot_disturbance(result, filename=directory / "core_disturbance.png"))
    return out
