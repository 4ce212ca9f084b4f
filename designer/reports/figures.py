"""The figures of a results folder as the report embeds them: captions by
file name, the usual order, and base64 data URIs (the page points at no
file)."""

from __future__ import annotations

import base64
from pathlib import Path

from designer.reports.folder import read_bytes, regular

MIME = {".png": "image/png", ".gif": "image/gif"}
"""The figure files the page embeds, by suffix."""

CAPTIONS = {
    "clearance": "Clearance histories of every criterion, with the margin and the first contact",
    "zone": "No-collision zone in the plane of tilt and radial position (paper Fig. 2)",
    "tips": "Loci of the pairs of tips (paper Fig. 3)",
    "projection": "Two-plane projection of the falling strap-ons (paper Fig. 4)",
    "excursion": "Permissible attitude excursion of the core (paper Fig. 5)",
    "snapshots": "Planar snapshots of the falling strap-on (paper Fig. 6)",
    "separation": "Animation of the separation",
    "core_disturbance": "Force and moment of the mechanism on the core",
    "core_control": "The core under its control loop: attitude error against the permissible "
                    "excursion, and the control moment against its limits",
    "aerodynamic_loads": "Aerodynamic force and moment on each body (isolated load and proximity "
                         "increments), with their peaks",
    "design_variables": "Design variables: start and optimum within their bounds",
    "design_clearance": "Re-simulated clearance of the optimum, per scenario and criterion",
    "design_core_moment": "Moment of the mechanism on the core, per scenario",
    "design_comparison": "Starting design against the optimum, every scenario",
    "envelope": "Specification envelope: no-collision boundaries, common safe region, "
                "box and ellipse (paper Fig. 7)",
    "envelope_fields": "Minimum clearance over the window, per scenario",
    "envelope_regions": "Safe region of each scenario with the common region and the specification",
    "envelope_verification": "Verification of the box and the ellipse by single-case re-simulation",
    "comparison_clearance": "Clearance of every design and scenario, least over the separating "
                            "strap-ons, per criterion",
    "comparison_core_moment": "Moment of the mechanism on the core, every design and scenario",
    "montecarlo_sobol": "Sobol indices of the least clearance and of contact per tolerance",
}
"""Captions of the figures this tool writes, by file stem; other figures get
their file name in words."""

_ORDER = {stem: k for k, stem in enumerate(CAPTIONS)}


def caption(path: Path) -> str:
    """Caption of a figure from its file name."""
    words = CAPTIONS.get(path.stem) or path.stem.replace("_", " ").replace("-", " ").capitalize()
    return f"{words} ({path.name})"


def order(path: Path) -> tuple[int, str]:
    """Sort key of figures: the usual order of this tool's figures, then by name."""
    return _ORDER.get(path.stem, len(_ORDER)), path.name


def figure_files(folder: Path) -> list[Path]:
    """The folder's figures (regular, not hidden), by name."""
    return sorted(p for p in folder.iterdir()
                  if regular(p) and p.suffix.lower() in MIME and not p.name.startswith("."))


def embedded(path: Path) -> dict[str, str]:
    """A figure for the page's figure block: ``src`` (its bytes as a
    base64 data URI) and ``caption``."""
    data = base64.b64encode(read_bytes(path)).decode("ascii")
    return {"src": f"data:{MIME[path.suffix.lower()]};base64,{data}", "caption": caption(path)}
