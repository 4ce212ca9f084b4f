"""Numbers the docs quote from the bundled results match those results
(issue 15 item 11: docs/montecarlo.md said 0.0128 where the results said
0.0127, docs/compare.md 10 and 3 um where they said 86 and 21 um)."""

from __future__ import annotations

import json
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]


def _doc(name: str) -> str:
    return (REPO / "docs" / name).read_text(encoding="utf-8")


def _json(folder: str, name: str) -> dict:
    return json.loads((REPO / "results" / folder / name).read_text(encoding="utf-8"))


def test_montecarlo_doc_quotes_the_bundled_run():
    doc = _json("config-a-thruster-montecarlo", "montecarlo.json")
    text = _doc("montecarlo.md")
    lo, hi = doc["ci95"]
    quoted = (f"P(contact) = {doc['p_collision']:.4f} ({doc['collisions']} of "
              f"{doc['samples']:,}),\n95 % interval [{lo:.4f}, {hi:.4f}]")
    assert quoted in text


def test_compare_doc_quotes_the_margins_kept():
    doc = _json("comparison-example1", "comparison.json")
    design = next(d for d in doc["designs"] if d["name"] == "config-a-thruster-design")
    kept = {sc["label"]: sc["min_clearance"]["zone"]["value"] - design["margin"]
            for sc in design["scenarios"]}
    low, high = kept["thrust.magnitude = 0"], kept["thrust.magnitude = 35000"]
    text = _doc("compare.md")
    assert f"keep it by {low * 1e6:.0f} µm (0 N) and {high * 1e6:.0f} µm (35 kN)" in text
    for label in kept:
        assert f"| `config-a-thruster-design` | {label} |" in text
