"""The illustrative aerodynamic tables of ``problems/config-a-atmosphere.toml``,
computed, never typed: ``python -m designer.illustrative_aerodynamics``
prints the ``[aerodynamics.core.table]`` and ``[aerodynamics.strapons.table]``
blocks of that file (tests/physics/test_illustrative_aerodynamics.py checks
that the file holds exactly these numbers).

The method (docs/aerodynamics.md, "Illustrative data"): the slender-body
term of Jorgensen's method (NASA TR R-474, 1977), which carries
slender-body theory's C_N_alpha = 2 per rad on the base area (Munk 1924;
Nielsen, *Missile Aerodynamics*, 1960, ch. 3) to any incidence,

    C_N = sin 2α cos(α/2),     C_Y = −sin 2β cos(β/2),

and, with ``--crossflow``, Allen and Perkins' viscous crossflow (NACA TR
1048, 1951) in Jorgensen's form, added to both,

    ΔC_N = η C_dc (S_p/S) sin α |sin α|,   ΔC_Y = −η C_dc (S_p/S) sin β |sin β|,

with the crossflow drag coefficient C_dc of a circular cylinder (1.2,
subcritical), the crossflow efficiency η (0.65 for a fineness ratio near
10) and the body's planform area S_p over its reference area S. The
bundled file uses the slender-body term alone (``--crossflow`` off).
These are illustrative numbers of a documented method, not measurements
of any vehicle.
"""

from __future__ import annotations

import argparse
import math
import sys

ALPHA_DEG = [-180, -150, -120, -90, -60, -45, -30, -20, -10, -5, 0, 5, 10, 20, 30, 45, 60, 90, 120,
             150, 180]
"""Angle-of-attack breakpoints [deg]: 5° apart near 0, 30° beyond 60°."""
BETA_DEG = [-90, -60, -45, -30, -20, -10, -5, 0, 5, 10, 20, 30, 45, 60, 90]
"""Sideslip breakpoints [deg]."""
CROSSFLOW_DRAG = 1.2
"""C_dc of a circular cylinder in subcritical crossflow (Allen and Perkins)."""
CROSSFLOW_EFFICIENCY = 0.65
"""η for a body of fineness ratio about 10 (Allen and Perkins, Fig. 9)."""
PLANFORM_RATIO = {
    "core": (20.0 * 1.0 - 0.5 * 3.0 * 1.0) / (math.pi / 4),     # 20 m long, a 3 m cone (assumed)
    "strapons": (10.0 * 1.0 - 0.5 * 2.0 * 1.0) / (math.pi / 4),  # 10 m long, a 2 m cone (assumed)
}
"""S_p / S of Configuration A's bodies (d = 1 m, S = π d²/4), for
``--crossflow``: the planform is the body's rectangle less half its cone's."""


def normal_force(alpha_deg: float, planform_ratio: float = 0.0) -> float:
    """C_N at ``alpha_deg``: the slender-body term, plus the viscous
    crossflow when ``planform_ratio`` (S_p/S) is nonzero."""
    a = math.radians(alpha_deg)
    return math.sin(2 * a) * math.cos(a / 2) + \
        CROSSFLOW_EFFICIENCY * CROSSFLOW_DRAG * planform_ratio * math.sin(a) * abs(math.sin(a))


def side_force(beta_deg: float, planform_ratio: float = 0.0) -> float:
    """C_Y at ``beta_deg``: opposes the crossflow as C_N does."""
    return -normal_force(beta_deg, planform_ratio)


def _number(v: float) -> str:
    return f"{round(v, 6) + 0.0:.6f}"  # (+ 0.0: no "-0.000000")


def table_block(body: str, crossflow: bool = False) -> str:
    """The TOML block ``[aerodynamics.<body>.table]``: C_N per α row
    (constant along β), C_Y per β column (the same row for every α)."""
    ratio = PLANFORM_RATIO[body] if crossflow else 0.0
    method = "slender-body term, viscous crossflow" if crossflow else "slender-body term"
    cn = [_number(normal_force(a, ratio)) for a in ALPHA_DEG]
    cy = ", ".join(_number(side_force(b, ratio)) for b in BETA_DEG)
    lines = [f"[aerodynamics.{body}.table]   # ILLUSTRATIVE: C_N = sin 2a cos(a/2), "
             f"C_Y = -sin 2b cos(b/2) ({method})",
             f"alpha_deg = [{', '.join(str(a) for a in ALPHA_DEG)}]",
             f"beta_deg = [{', '.join(str(b) for b in BETA_DEG)}]",
             "CN = [  # one row per alpha_deg, one value per beta_deg (constant along beta)"]
    lines += [f"  [{', '.join([v] * len(BETA_DEG))}]," for v in cn]
    lines += ["]", "CY = [  # one row per alpha_deg (each the same), one value per beta_deg"]
    lines += [f"  [{cy}]," for _ in ALPHA_DEG]
    lines += ["]"]
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m designer.illustrative_aerodynamics",
                                     description=__doc__.split("\n\n")[0])
    parser.add_argument("--crossflow", action="store_true",
                        help="add Allen and Perkins' viscous crossflow (not in the bundled file)")
    args = parser.parse_args(argv)
    for body in PLANFORM_RATIO:
        sys.stdout.write(table_block(body, args.crossflow) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
