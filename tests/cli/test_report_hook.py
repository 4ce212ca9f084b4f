"""The commands that write results write their ``report.html`` beside
them, or with ``--no-report`` none, and never leave a stale one (issue 28
§5): a report never describes other results than those beside it."""

from __future__ import annotations

import json
from pathlib import Path

from designer.cli import main

PROBLEMS = Path(__file__).resolve().parents[2] / "problems"
STALE = "<html><body>the previous run: COLLISION</body></html>"


def _stale(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / "report.html"
    path.write_text(STALE)
    return path


def test_simulate_replaces_a_stale_report(tmp_path, capsys):
    report = _stale(tmp_path / "out")
    assert main(["simulate", str(PROBLEMS / "config-a-example1-case1.toml"), "--out",
                 str(report.parent), "--no-figures"]) == 0
    page = report.read_text(encoding="utf-8")
    assert "the previous run" not in page
    assert "<title>designer report: config-a-example1-case1</title>" in page
    assert "CLEAR: least clearance 0.0417 m" in page  # this run's result
    assert f"report written to {report}" in capsys.readouterr().out


def test_no_report_removes_a_stale_one_and_json_stays_json(tmp_path, capsys):
    report = _stale(tmp_path / "out")
    assert main(["simulate", str(PROBLEMS / "config-a-example1-case1.toml"), "--out",
                 str(report.parent), "--no-figures", "--no-report", "--json"]) == 0
    assert not report.exists()
    assert json.loads(capsys.readouterr().out)["outcome"] == "clear"  # nothing else on stdout
    assert sorted(p.name for p in report.parent.iterdir()) == ["summary.json", "trajectory.csv"]


def test_montecarlo_replaces_a_stale_report(tmp_path):
    report = _stale(tmp_path / "out")
    assert main(["montecarlo", str(PROBLEMS / "config-a-thruster-montecarlo.toml"), "--samples", "16",
                 "--out", str(report.parent), "--no-figures", "--no-progress"]) == 0
    page = report.read_text(encoding="utf-8")
    assert "the previous run" not in page and 'id="montecarlo"' in page
    doc = json.loads((report.parent / "montecarlo.json").read_text())
    assert f"in {doc['samples']} samples" in page and doc["samples"] == 16
