"""The report's rare-event section (``rare_event.json`` of
``designer montecarlo --method``): the estimate with its interval, the
FORM design point with importance factors, the subset levels, and an
unreliable estimate flagged red as certifying nothing."""

from __future__ import annotations

import json
import re

from designer.reports.html import render
from tests.conftest import PROBLEMS

BUNDLED = PROBLEMS.parent / "results" / "config-a-thruster-rare"


def _text(html: str) -> str:
    return re.sub(r"\s+", " ", re.sub(r"<[^>]+>", " ", html))


def test_bundled_subset_estimate_has_its_section():
    doc = json.loads((BUNDLED / "rare_event.json").read_text())
    text = _text(render(BUNDLED))
    assert f"P(contact) = {doc['probability']:.4g}, 95 % interval {doc['ci95'][0]:.4g} to" in text
    assert "subset simulation" in text and "Subset levels" in text
    assert text.count("clearance threshold (m)") == 1


def test_form_design_point_and_an_unreliable_estimate(tmp_path):
    doc = {"problem": "p", "criteria": ["zone"], "margin": 0.0, "seed": 1, "method": "form",
           "probability": 1.2e-7, "cov": None, "ci95": None, "status": "unreliable",
           "reason": "the limit state is not smooth at the design point", "beta": 5.16,
           "phi_minus_beta": 1.2e-7, "separations": 240,
           "design_point": {"strapons.thrust.magnitude": 33000.0},
           "importance_factors": {"strapons.thrust.magnitude": 0.93}}
    (tmp_path / "rare_event.json").write_text(json.dumps(doc))
    html = render(tmp_path)
    text = _text(html)
    assert "UNRELIABLE" in text and "certifies nothing" in text and 'class="verdict bad"' in html
    assert "FORM (first-order reliability method)" in text and "5.16" in text
    assert "33000" in text and "0.930" in text
