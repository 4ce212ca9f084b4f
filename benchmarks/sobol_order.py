"""Sobol indices do not depend on the order of the dispersions (issue 23,
item 4): the bundled Monte Carlo problem with its dispersion tables
written in the file's order and in reverse, N = 2048 each. Prints how many
of the indices (first-order and total, of the least clearance and of
contact, per input group) differ by more than the sum of their two 95 %
half-widths, and the leading total indices of contact both ways.

Run: ``python benchmarks/sobol_order.py`` (about a minute on 2 cores).
"""

from __future__ import annotations

import copy
import sys
import tomllib
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))

from designer.problem.load import problem_from_dict  # noqa: E402  (after the path insert)
from designer.studies.sensitivity import sobol_indices  # noqa: E402

PROBLEM = HERE.parent / "problems" / "config-a-thruster-montecarlo.toml"


def _canonical(group: str) -> str:
    """A group's name whatever the order of its members."""
    return " + ".join(sorted(group.split(" + ")))


def main() -> None:
    data = tomllib.loads(PROBLEM.read_text())
    tables = [k for k, v in data["dispersions"].items() if isinstance(v, dict)]
    reverse = copy.deepcopy(data)
    reverse["dispersions"] = {**{k: v for k, v in data["dispersions"].items() if k not in tables},
                              **{k: data["dispersions"][k] for k in reversed(tables)}}
    runs = [sobol_indices(problem_from_dict(d, source=str(PROBLEM)), 2048, seed=2026) for d in (data, reverse)]
    compared, outside = 0, []
    for key in ("min_clearance", "contact"):
        a, b = ({_canonical(g): v for g, v in r[key].items()} for r in runs)
        for group in a:
            for s in ("S1", "ST"):
                compared += 1
                if abs(a[group][s] - b[group][s]) > a[group][f"{s}_conf"] + b[group][f"{s}_conf"]:
                    outside.append((key, group, s, a[group][s], b[group][s]))
    print(f"{compared} indices compared; {len(outside)} differ by more than their intervals' sum")
    for row in outside:
        print("  ", row)
    for name, r in zip(("file order", "reversed"), runs):
        top = sorted(r["contact"].items(), key=lambda kv: -kv[1]["ST"])[:3]
        print(f"{name}: " + "; ".join(f"{g} ST {v['ST']:.2f} +/- {v['ST_conf']:.2f}" for g, v in top))


if __name__ == "__main__":
    main()
