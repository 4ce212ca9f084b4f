"""Result objects a notebook shows (issue 15 item 9): a short ``repr``, an
HTML summary and the trajectory as a DataFrame (when pandas is there)."""

from __future__ import annotations

import json
from pathlib import Path
from xml.etree import ElementTree

import pytest

import designer

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def result():
    problem = designer.load_problem(REPO / "problems" / "config-a-example1-case1.toml")
    return designer.simulate(problem, estimate_error=False)


def test_repr_is_one_short_line(result):
    text = repr(result)
    assert len(text) < 300 and "\n" not in text  # was 362,195 characters
    assert text.startswith("<SimulationResult config-a-example1-case1: clear")
    assert f"{len(result.times)} samples" in text


def test_html_summary_has_one_row_per_separating_strapon(result):
    html = result._repr_html_()
    assert html.count("<tr>") == 1 + len(result.problem.separating)
    assert "CLEAR" in html and len(html) < 5000


def test_dataframe_holds_the_trajectory_rows(result):
    pd = pytest.importorskip("pandas")
    frame = result.to_dataframe()
    K, nb, _ = result.trajectory.shape
    assert isinstance(frame, pd.DataFrame) and frame.shape == (K * nb, 14)
    # row k * nb + b is body b at sample k, as in trajectory.csv
    assert frame.iloc[5 * nb + 1]["x2"] == result.trajectory[5, 1, 1]
    assert frame.iloc[5 * nb + 1]["t"] == result.times[5]


def _parsed(html: str):
    """The notebook HTML as an element tree: well formed, or ParseError."""
    return ElementTree.fromstring(f"<div>{html}</div>")


def _cells(tree) -> list[str]:
    return ["".join(c.itertext()) for c in tree.iter() if c.tag in ("td", "th")]


def test_every_result_repr_is_one_short_line(result, tmp_path):
    """DesignResult, MonteCarloResult, EnvelopeResult, ComparisonResult and
    ReliableDesign print one line each (they dumped 2k to 65k characters of
    arrays) and show a table in a notebook; the API takes a path as well as
    a Problem."""
    from designer.studies.reliability import ReliableDesign
    from tests.conftest import variant

    thruster = REPO / "problems" / "config-a-thruster-design.toml"
    design = designer.solve(thruster)
    reliable = json.loads((REPO / "results" / "config-a-thruster-reliability" / "design.json").read_text())
    results = [result, design,
               designer.montecarlo(REPO / "problems" / "config-a-thruster-montecarlo.toml", samples=200,
                                   progress=False),
               designer.envelope(variant("config-a-example2", {"envelope.axes.0.points": 5,
                                                               "envelope.axes.1.points": 5}),
                                 progress=False),
               designer.compare([designer.load_problem(thruster), str(thruster)]),
               ReliableDesign(design, reliable)]
    for r in results:
        text = repr(r)
        assert len(text) < 300 and "\n" not in text, text
        assert text.startswith(f"<{type(r).__name__} ")
        cells = _cells(_parsed(r._repr_html_()))
        assert len(cells) >= 4, (type(r).__name__, cells)
    assert "mechanism.thrusters.1.point.0" in _cells(_parsed(design._repr_html_()))
    assert "22923 N s" in repr(design) and "certified" in repr(design)
    assert "CERTIFIED P(contact) <= 0.00135" in repr(results[-1])


@pytest.mark.parametrize("path, kind, expect", [
    ("config-a-spring-design/design.json", "design", "27302.9 N/m"),
    ("config-a-thruster-reliability/design.json", "reliability", "1554.49 N"),
    ("config-a-thruster-montecarlo/montecarlo.json", "montecarlo", "254 of 20000"),
    ("config-a-example2/envelope.json", "envelope", "22.1 %"),
    ("comparison-example1/comparison.json", "comparison", "results/config-a-thruster-design/design.toml")])
def test_bundled_documents_show_their_key_numbers_with_units(path, kind, expect):
    from designer.results import summaries

    doc = json.loads((REPO / "results" / path).read_text())
    text = getattr(summaries, f"{kind}_repr")(doc)
    assert len(text) < 300 and "\n" not in text
    html = getattr(summaries, f"{kind}_html")(doc)
    cells = _cells(_parsed(html))
    assert any(expect in c for c in cells), cells
    if doc.get("requirements"):  # the requirements follow, failed first, with units
        assert sum(c in ("PASS", "FAIL", "----") for c in cells) == len(doc["requirements"])
    doc["problem"] = "x" * 400  # a name of any length: still one short line
    for d in doc.get("designs", []):
        d["name"] = "y" * 400
    long = getattr(summaries, f"{kind}_repr")(doc)
    assert len(long) < 300 and long.endswith("...>")


def test_solve_without_design_is_a_problem_error():
    with pytest.raises(designer.ProblemError) as err:
        designer.solve(REPO / "problems" / "config-a-example1-case1.toml")
    assert err.value.path == "design"
    assert "simulate" in dir(designer) and "solve" in dir(designer)


def test_html_prints_a_rings_rounding_as_zero():
    """A symmetric spring ring's moment on the core cancels to rounding
    (about 1e-13 N m, kept in summary.json): the notebook shows 0 N m."""
    ring = designer.simulate(REPO / "problems" / "config-a-springs.toml", estimate_error=False)
    assert 0 < ring.summary["core"]["peak_disturbance_moment_magnitude"] < 1e-9
    assert "peak mechanism moment on the core 0 N m)" in ring._repr_html_()
