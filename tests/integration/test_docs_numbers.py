"""The numbers the README and the docs quote are those of the bundled
results, so they cannot drift from what the tool computes.

Each claim is the text a document must contain, formatted from the result
file it quotes (``python -m designer.examples`` regenerates those files).
A stale number in a document, or a result regenerated without updating the
document, fails here.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
RESULTS = ROOT / "results"


def _doc(name: str) -> str:
    return (ROOT / name).read_text(encoding="utf-8")


def _json(path: str) -> dict:
    return json.loads((RESULTS / path).read_text(encoding="utf-8"))


def _signed(x: float, spec: str = ".4f") -> str:
    """A clearance as the docs print it: a typographic minus for negatives."""
    return f"{x:{spec}}".replace("-", "−")


def _example1_rows() -> list[str]:
    rows = []
    for case in (1, 2, 3):
        s = _json(f"config-a-example1-case{case}/summary.json")
        least = {c: min(e["min_clearance"][c] for e in s["strapons"] if e["separating"])
                 for c in ("zone", "tips", "projection", "distance")}
        cells = " | ".join(_signed(least[c]) for c in ("zone", "tips", "projection", "distance"))
        rows.append(f"| `config-a-example1-case{case}` | {{}} | {s['outcome']} | {cells} |")
    return rows


def test_readme_example1_table():
    """Outcome and least clearance of every criterion, 4 decimals [m]."""
    readme = _doc("README.md")
    for row, thrust in zip(_example1_rows(), ("5 kN", "4.5 kN", "15 kN")):
        assert row.format(thrust) in readme, row.format(thrust)


def test_readme_example1_contacts():
    """The zone criterion's first contacts of cases 2 and 3 (location, time)."""
    readme = _doc("README.md")
    for case in (2, 3):
        contact = _json(f"config-a-example1-case{case}/summary.json")["strapons"][0]["contacts"]["zone"]
        assert f"| {contact['location']} at {contact['time']:.4f} s |" in readme


def test_readme_montecarlo_probability():
    """P(contact) and its 95 % interval of the bundled Monte Carlo run."""
    doc = _json("config-a-thruster-montecarlo/montecarlo.json")
    lo, hi = doc["ci95"]
    claim = f"{doc['p_collision']:.4f}, 95 % interval [{lo:.4f}, {hi:.4f}]"
    assert claim in _doc("README.md")


@pytest.mark.parametrize("name", ["config-a-thruster-design"])
def test_readme_design_objective(name):
    """The objective line the README shows from ``designer solve``."""
    doc = _json(f"{name}/design.json")
    objective = doc["objective"]
    claim = f"objective {objective['name']} ({objective['scenario']} scenario) = {objective['value']:.5g}"
    assert claim in _doc("README.md")
