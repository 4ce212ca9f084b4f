"""Every figure of one simulation (``designer simulate``)."""

from __future__ import annotations

from pathlib import Path

from designer.plots import (
    aerodynamic_loads,
    clearance,
    core_control,
    disturbance,
    excursion,
    projection,
    snapshots,
    tips,
    zone,
)


def simulation_figures(result, directory: Path, animate: bool = False) -> list[Path]:
    """The figures of a simulation, written into ``directory``; with
    ``animate`` also ``separation.gif`` (opt-in: it costs several seconds,
    the still figures together about 1.5 s for Example 1)."""
    jobs = [(directory / "clearance.png", lambda f: clearance.plot_clearance(result, filename=f))]
    if "zone" in result.clearances:
        jobs.append((directory / "zone.png", lambda f: zone.plot_zone(result, filename=f)))
        jobs.append((directory / "snapshots.png",
                     lambda f: snapshots.plot_snapshots(result, filename=f)))
    if "tips" in result.clearances:
        jobs.append((directory / "tips.png", lambda f: tips.plot_tips(result, filename=f)))
    jobs.append((directory / "projection.png",
                 lambda f: projection.plot_projection(result, filename=f)))
    if result.excursion is not None:
        design = result.problem.design
        required = design.constraints.min_excursion_deg if design is not None else None
        jobs.append((directory / "excursion.png",
                     lambda f: excursion.plot_excursion(result.excursion, filename=f,
                                                        required_deg=required)))
    if animate:
        jobs.append((directory / "separation.gif",
                     lambda f: projection.animate_separation(result, filename=f)))
    if result.problem.mechanism.type == "springs":
        jobs.append((directory / "core_disturbance.png",
                     lambda f: disturbance.plot_disturbance(result, filename=f)))
    if "control" in result.summary["core"]:  # the core's loop (docs/control.md)
        jobs.append((directory / "core_control.png",
                     lambda f: core_control.plot_core_control(result, filename=f)))
    if result.summary.get("aerodynamics") is not None:  # docs/aerodynamics.md
        jobs.append((directory / "aerodynamic_loads.png",
                     lambda f: aerodynamic_loads.plot_aerodynamic_loads(result, filename=f)))
    else:  # not a stale one from an earlier run with [aerodynamics]
        (directory / "aerodynamic_loads.png").unlink(missing_ok=True)
    return _draw(jobs)


def _draw(jobs: list) -> list[Path]:
    """Run the figure jobs ``(path, draw(path))`` in order. (Drawing half
    of them in a forked child was measured not to pay: 1.5 s serial
    against 1.6-2.4 s forked for Example 1, the child's copy-on-write
    faults and the machine's other load eating the second core.)"""
    return [draw(path) for path, draw in jobs]
