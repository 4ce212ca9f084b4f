"""Result objects a notebook shows (issue 15 item 9): a short ``repr``, an
HTML summary and the trajectory as a DataFrame (when pandas is there)."""

from __future__ import annotations

from pathlib import Path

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


def test_every_result_repr_is_one_short_line(tmp_path):
    """DesignResult, MonteCarloResult, EnvelopeResult and ComparisonResult
    print one line each (they dumped 2k to 65k characters of arrays), and
    the API takes a path as well as a Problem."""
    from tests.conftest import variant

    thruster = REPO / "problems" / "config-a-thruster-design.toml"
    results = [designer.solve(thruster),
               designer.montecarlo(REPO / "problems" / "config-a-thruster-montecarlo.toml", samples=200,
                                   progress=False),
               designer.envelope(variant("config-a-example2", {"envelope.axes.0.points": 5,
                                                               "envelope.axes.1.points": 5}),
                                 progress=False),
               designer.compare([designer.load_problem(thruster)])]
    for r in results:
        text = repr(r)
        assert len(text) < 300 and "\n" not in text, text
        assert text.startswith(f"<{type(r).__name__} ")


def test_solve_without_design_is_a_problem_error():
    with pytest.raises(designer.ProblemError) as err:
        designer.solve(REPO / "problems" / "config-a-example1-case1.toml")
    assert err.value.path == "design"
    assert "simulate" in dir(designer) and "solve" in dir(designer)
