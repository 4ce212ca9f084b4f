"""Every figure of one simulation (``designer simulate``)."""

from __future__ import annotations

import os
from pathlib import Path

from designer.plots import clearance, disturbance, excursion, projection, snapshots, tips, zone


def simulation_figures(result, directory: Path, animate: bool = False) -> list[Path]:
    """The figures of a simulation, written into ``directory``; with
    ``animate`` also ``separation.gif`` (opt-in: it costs several seconds,
    the still figures together about one).

    With more than one core the figures are drawn by two processes (a
    fork of this one shares the result without copying it): matplotlib
    draws on one core at a time."""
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
        jobs.append((directory / "excursion.png",
                     lambda f: excursion.plot_excursion(result.excursion, filename=f)))
    if animate:
        jobs.append((directory / "separation.gif",
                     lambda f: projection.animate_separation(result, filename=f)))
    if result.problem.mechanism.type == "springs":
        jobs.append((directory / "core_disturbance.png",
                     lambda f: disturbance.plot_disturbance(result, filename=f)))
    return _draw(jobs)


def _draw(jobs: list) -> list[Path]:
    """Run the figure jobs ``(path, draw(path))``: every other one in a
    forked child when there are two cores; a job the child could not
    finish is drawn here again (so its error, if any, is raised here)."""
    if len(jobs) < 3 or not hasattr(os, "fork") or (os.cpu_count() or 1) < 2:
        return [draw(path) for path, draw in jobs]
    theirs = jobs[1::2]
    pid = os.fork()
    if pid == 0:  # the child: draw its share and leave at once (no cleanup of the parent's)
        code = 0
        try:
            for path, draw in theirs:
                draw(path)
        except BaseException:
            code = 1
        finally:
            os._exit(code)
    try:
        for path, draw in jobs[0::2]:
            draw(path)
    finally:
        _, status = os.waitpid(pid, 0)
    if status != 0:
        for path, draw in theirs:
            draw(path)
    return [path for path, _ in jobs]
