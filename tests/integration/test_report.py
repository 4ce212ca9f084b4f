"""``designer report``: one self-contained HTML page of a results folder,
built from copies of the committed results and from synthetic Monte Carlo
and comparison files."""

from __future__ import annotations

import base64
import io
import json
import shutil
from html.parser import HTMLParser
from pathlib import Path

import matplotlib.image
import pytest

import designer
from designer.cli import main
from designer.studies import compare
from tests.conftest import PROBLEMS

MONTECARLO = {
    "problem": "config-a-example1-case1",
    "samples": 20000,
    "seed": 7,
    "criteria": ["zone", "distance"],
    "margin": 0.0,
    "collisions": 246,
    "p_collision": 0.0123,
    "ci95": [0.01083, 0.01393],
    "per_criterion": {"zone": {"collisions": 246, "p_collision": 0.0123, "ci95": [0.01083, 0.01393]},
                      "distance": {"collisions": 231, "p_collision": 0.01155,
                                   "ci95": [0.01014, 0.01313]}},
    "min_clearance_quantiles": {"0.5": 0.04012, "0.001": -0.02731, "0.01": -0.00342},
    "core_moment_peak": {"mean": 12.5, "std": 3.25, "quantiles": {"0.99": 21.75}},
    "dispersions": [{"path": "mechanism.thrusters.1.thrust", "distribution": "normal",
                     "mean": 5000.0, "std": 250.0},
                    {"path": "strapons.thrust.magnitude", "distribution": "uniform",
                     "low": 0.0, "high": 35000.0}],
    "worst_cases": [{"sample": 4711, "file": "worst/sample-4711.toml", "batch_min_clearance": -0.0412,
                     "simulated_min_clearance": {"zone": -0.04118, "distance": -0.04117},
                     "outcome": "collision"}],
    "timing_s": {"sampling": 0.02, "batch": 3.5, "total": 4.1},
    "a_key_of_a_later_version": {"nested": [1, 2, 3]},
}



_VOID = {"meta", "img", "br", "hr", "link", "input", "wbr", "source"}


class _Page(HTMLParser):
    """Collects a page's tags, attributes, images and text, and checks that
    every element is closed in order."""

    def __init__(self):
        super().__init__()
        self.open: list[str] = []
        self.tags: list[str] = []
        self.attrs: list[tuple[str, str, str | None]] = []
        self.images: list[str] = []
        self.text: list[str] = []
        self._in_style = False

    def handle_starttag(self, tag, attrs):
        self.tags.append(tag)
        if tag not in _VOID:
            self.open.append(tag)
        self.attrs += [(tag, k, v) for k, v in attrs]
        if tag == "img":
            self.images.append(dict(attrs)["src"])
        self._in_style = tag == "style"

    def handle_endtag(self, tag):
        assert self.open and self.open[-1] == tag, (tag, self.open[-3:])
        self.open.pop()
        if tag == "style":
            self._in_style = False

    def handle_data(self, data):
        if not self._in_style:
            self.text.append(data)

    @property
    def plain(self) -> str:
        return " ".join(" ".join(self.text).split())


def _parse(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    page.close()
    assert not page.open
    return page


@pytest.fixture(scope="session")
def results(tmp_path_factory) -> Path:
    """Results folders made by the commands in this run (not the committed
    ``results/``, which a stale commit would let drift from the code)."""
    root = tmp_path_factory.mktemp("results")
    for command, name in (("simulate", "config-a-example1-case1"), ("simulate", "config-a-example1-case2"),
                          ("solve", "config-a-thruster-design"), ("envelope", "config-a-example2")):
        extra = ["--no-progress"] if command != "simulate" else []
        if name == "config-a-example1-case2":
            extra = ["--animate"]  # a GIF among the figures: embedded too
        assert main([command, str(PROBLEMS / f"{name}.toml"), "--out", str(root / name), *extra]) in (0, 1)
    assert main(["compare", str(PROBLEMS / "config-a-example1-case2.toml"),
                 str(PROBLEMS / "config-a-thruster-design.toml"), "--out", str(root / "comparison")]) == 0
    return root


@pytest.fixture
def copy(results):
    """``copy(name, dest)``: a fresh copy of a results folder of this run."""
    def copy_folder(name: str, dest: Path) -> Path:
        shutil.copytree(results / name, dest, dirs_exist_ok=True)
        return dest
    return copy_folder


def _self_contained(page: _Page) -> None:
    """Every image is an embedded valid PNG or GIF; nothing points outside."""
    assert page.images
    for src in page.images:
        head, _, data = src.partition(",")
        raw = base64.b64decode(data, validate=True)
        if head == "data:image/png;base64":
            image = matplotlib.image.imread(io.BytesIO(raw), format="png")
            assert image.ndim == 3 and image.shape[0] > 50 and image.shape[1] > 50
        else:
            assert head == "data:image/gif;base64"
            assert raw[:6] in (b"GIF87a", b"GIF89a") and raw.endswith(b";")
    ids = {value for _, name, value in page.attrs if name == "id"}
    for tag, name, value in page.attrs:
        if name in ("src", "href", "srcset", "data", "action", "poster"):
            assert value.startswith(("data:image/", "#")), (tag, name, value[:60])
        if name == "href":
            assert value[1:] in ids
    assert not {"script", "link", "iframe", "object", "embed"} & set(page.tags)


def _figure_count(folder: Path) -> int:
    return sum(1 for p in folder.iterdir() if p.suffix in (".png", ".gif"))


def test_simulation_with_collision(tmp_path, copy):
    folder = copy("config-a-example1-case2", tmp_path / "case2")
    summary = json.loads((folder / "summary.json").read_text())
    path = designer.report(folder)
    assert path == folder / "report.html"
    page = _parse(path)
    _self_contained(page)
    assert len(page.images) == _figure_count(folder)
    text = page.plain
    assert "config-a-example1-case2" in text and designer.__version__ in text
    first = min((s["contact"] for s in summary["strapons"] if s["contact"]), key=lambda c: c["time"])
    assert f"COLLISION: first contact at t = {first['time']:.4f} s" in text
    zone_contact = summary["strapons"][0]["contacts"]["zone"]["time"]
    assert f"{zone_contact:.4f}" in text  # every criterion's first contact is tabled
    assert f"{summary['strapons'][0]['min_clearance']['zone']:.4f}" in text
    for name in ("summary.json", "trajectory.csv", "separation.gif"):
        assert name in text
    assert "No-collision zone in the plane of tilt and radial position (paper Fig. 2) (zone.png)" in text
    assert "could not be summarised" not in text


def test_clear_simulation_names_its_least_clearance(tmp_path, copy):
    folder = copy("config-a-example1-case1", tmp_path / "case1")
    text = _parse(designer.report(folder)).plain
    assert "CLEAR: least clearance 0.0417 m (projection criterion" in text


def test_design(tmp_path, copy):
    folder = copy("config-a-thruster-design", tmp_path / "design")
    doc = json.loads((folder / "design.json").read_text())
    page = _parse(designer.report(folder))
    _self_contained(page)
    assert len(page.images) == 3  # no core-moment figure: side thrusters put none on the core
    assert not (folder / "design_core_moment.png").exists()
    text = page.plain
    assert "OPTIMAL, verified by simulation" in text
    assert f"total_impulse (worst scenario) = {doc['objective']['value']:.6g} N s" in text
    assert "least total impulse keeping a 0.05 m zone margin" in text  # description of design.toml
    for path, value in doc["variables"].items():
        assert path in text and f"{value:.6g}" in text


def test_envelope(tmp_path, copy):
    folder = copy("config-a-example2", tmp_path / "envelope")
    spec = json.loads((folder / "envelope.json").read_text())["specification"]
    page = _parse(designer.report(folder))
    _self_contained(page)
    assert len(page.images) == 4
    text = page.plain
    assert text.count("Specification verified") == 1
    box = spec["box"]
    assert f"mechanism.delta_velocity.1 = {box['center'][0]:.4g} ± {box['half_width'][0]:.4g}" in text
    assert f"{spec['ellipse']['center'][0]:.4g}" in text
    assert f"{spec['verification']['box']['worst_clearance']:.4f}" in text
    assert "Radial velocity increment Δv2 (m/s)" in text


def test_every_kind_in_one_folder(tmp_path, copy, results):
    """A simulation folder that also holds a Monte Carlo run (with a figure
    of its own and a worst case) and a comparison."""
    folder = copy("config-a-example1-case1", tmp_path / "mixed")
    (folder / "report.html").unlink()  # the simulation's own, written by the command
    (folder / "montecarlo.json").write_text(json.dumps(MONTECARLO))
    (folder / "worst").mkdir()
    shutil.copy(PROBLEMS / "config-a-thruster-design.toml",
                folder / "worst" / "sample-4711.toml")
    shutil.copy(folder / "zone.png", folder / "montecarlo_histogram.png")
    for name in ("comparison.json", "comparison.csv"):
        shutil.copy(results / "comparison" / name, folder / name)
    comparison = json.loads((folder / "comparison.json").read_text())
    out = tmp_path / "elsewhere" / "page.html"
    assert designer.report(folder, out=out) == out
    assert not (folder / "report.html").exists()
    page = _parse(out)
    _self_contained(page)
    assert len(page.images) == _figure_count(folder)
    text = page.plain
    assert "P(collision) = 0.0123, 95 % interval 0.01083 to 0.01393: 246 collisions in 20000 samples" \
        in text
    assert "0.01155" in text and "-0.0273" in text and "21.75" in text  # criterion, quantile, moment
    assert "worst/sample-4711.toml" in text and "(missing)" not in text
    assert "Montecarlo histogram (montecarlo_histogram.png)" in text
    assert "2 designs compared: config-a-example1-case2, config-a-thruster-design" in text
    for design in comparison["designs"]:  # the same margins comparison.md gives
        name, margin = compare.robustness_text(design).split("`: ")
        assert f"{name.strip('`')} : {margin}" in text
    assert text.count("tail-off") >= 3 or text.count("thrust.magnitude") >= 3  # the design's scenarios
    assert "CLEAR: least clearance" in text
    assert "could not be summarised" not in text
    html_ = out.read_text()
    # the Monte Carlo section comes after the simulation's and holds its own figure
    assert html_.index('id="simulation"') < html_.index('id="montecarlo"') \
        < html_.index("montecarlo_histogram.png") < html_.index('id="files"')


def test_montecarlo_missing_keys(tmp_path):
    """Only the documented required keys, some of them odd: a page, not a crash."""
    doc = {k: MONTECARLO[k] for k in ("problem", "samples", "seed", "collisions", "p_collision",
                                      "ci95", "min_clearance_quantiles")}
    doc["ci95"] = None
    doc["min_clearance_quantiles"] = {"median": 0.1, "0.01": None}
    (tmp_path / "montecarlo.json").write_text(json.dumps(doc))
    text = _parse(designer.report(tmp_path)).plain
    assert "P(collision) = 0.0123: 246 collisions in 20000 samples" in text
    assert "could not be summarised" not in text


def test_unreadable_document_is_reported_on_the_page(tmp_path):
    (tmp_path / "summary.json").write_text("{not json")
    text = _parse(designer.report(tmp_path)).plain
    assert "The simulation files could not be summarised (JSONDecodeError" in text


def test_text_is_escaped(tmp_path):
    doc = dict(MONTECARLO, problem="<script>alert(1)</script>", description="a & b <i>")
    (tmp_path / "montecarlo.json").write_text(json.dumps(doc))
    (tmp_path / "comparison.csv").write_text("design,note\n<b>x</b>,<img src=x>\n")
    page = _parse(designer.report(tmp_path))
    assert {"script", "b", "i", "img"}.isdisjoint(page.tags)
    assert "<script>alert(1)</script>" in page.plain and "a & b <i>" in page.plain


def test_comparison_csv_without_markdown(tmp_path):
    (tmp_path / "comparison.csv").write_text("design,impulse_Ns\nstart,27000\noptimum,22922\n")
    page = _parse(designer.report(tmp_path))
    assert "Comparison design impulse_Ns start 27000 optimum 22922 Files" in page.plain


def test_cli(tmp_path, capsys, copy):
    folder = copy("config-a-example2", tmp_path / "envelope")
    assert main(["report", str(folder)]) == 0
    page = (folder / "report.html").read_text()
    figures = sorted(folder.glob("*.png"))
    assert figures and page.count("data:image/png;base64,") >= len(figures)  # every figure embedded
    assert "report.html" in capsys.readouterr().out


def test_empty_folder_fails_and_writes_nothing(tmp_path, capsys, results):
    (tmp_path / "figure.png").write_bytes((results / "config-a-example2" / "envelope.png").read_bytes())
    before = sorted(tmp_path.iterdir())
    assert main(["report", str(tmp_path)]) != 0
    assert "no result of designer" in capsys.readouterr().err
    assert sorted(tmp_path.iterdir()) == before
    with pytest.raises(FileNotFoundError, match="summary.json"):
        designer.report(tmp_path)
    with pytest.raises(FileNotFoundError):
        designer.report(tmp_path / "absent")
    assert main(["report", str(tmp_path / "absent")]) != 0


def test_design_with_reliability(tmp_path, copy):
    """A reliability-based design's page states the requirement, whether it
    is certified and by what, the price and the loop's history."""
    folder = copy("config-a-thruster-design", tmp_path / "reliable")
    doc = json.loads((folder / "design.json").read_text())
    doc["reliability"] = {
        "max_probability": 1.35e-3, "confidence": 0.9, "certified": True,
        "certificate": {"samples": 20000, "seed": 7, "failures": 5, "estimate": 2.5e-4,
                        "upper_bound": 4.6e-4, "certified": True},
        "price": {"objective": 24882.2, "scenario_robust": 22923.0, "relative": 0.0855},
        "history": [{"iteration": 1, "beta": None, "objective": 22923.0, "samples": 5115,
                     "failures": 67, "estimate": 0.0131, "upper_bound": 0.0154}]}
    (folder / "design.json").write_text(json.dumps(doc))
    text = _parse(designer.report(folder)).plain
    assert "P(contact) <= 0.00135 at 90 % confidence: CERTIFIED by 5 contacts in 20000 fresh samples" in text
    assert "price of reliability" in text and "24882.2" in text and "0.0154" in text


def test_rates_per_second_and_no_column_of_zero_moments(tmp_path):
    """The Monte Carlo run's rate reads "samples per second" (not "samples
    per s (s)"); a thruster design's scenario table has no peak core moment
    column (zero in every scenario) but says so, and labels its scenarios by
    the whole key path with the unit."""
    bundled = Path(__file__).resolve().parents[2] / "results"
    doc = json.loads((bundled / "config-a-thruster-montecarlo" / "montecarlo.json").read_text())
    doc["timing_s"] = {"total": 10.0, "samples_per_s": 2000.0}  # run times live in timing.json
    folder = tmp_path / "mc"
    folder.mkdir()
    (folder / "montecarlo.json").write_text(json.dumps(doc))
    page = designer.report(folder).read_text()
    assert "samples per second" in page and "samples per s (s)" not in page
    assert "time: total (s)" in page
    page = designer.report(bundled / "config-a-thruster-design", out=tmp_path / "d.html").read_text()
    scenarios = page[page.index("Scenarios: least clearance of the optimum"):]
    scenarios = scenarios[:scenarios.index("</table>") + 200]
    assert "peak core moment" not in scenarios
    assert "zero in every scenario" in scenarios
    assert "strapons.thrust.magnitude = 35 kN" in scenarios


def test_rounding_noise_on_the_core_reads_zero(tmp_path):
    """A symmetric ring's 1e-13 N m on the core reads "zero", a real moment its number."""
    doc = {"problem": "p", "outcome": "clear", "criteria": ["zone"], "margin": 0.0, "strapons": [],
           "core": {"peak_disturbance_moment_magnitude": 1.4e-13, "peak_disturbance_force_magnitude": 4100.0}}
    (tmp_path / "summary.json").write_text(json.dumps(doc))
    text = _parse(designer.report(tmp_path)).plain
    assert "peak mechanism moment on the core (N m) zero (below 1e-6)" in text
    assert "1.4e-13" not in text and "4100" in text


def test_new_results_remove_a_stale_report(tmp_path):
    """A report never describes other results than those beside it (issue
    28): saving new results into a folder removes its old report.html."""
    stale = tmp_path / "report.html"
    stale.write_text("<html>the previous run</html>")
    problems = Path(__file__).resolve().parents[2] / "problems"
    designer.simulate(problems / "config-a-example1-case1.toml").save(tmp_path, figures=False)
    assert not stale.exists()
    assert (tmp_path / "summary.json").is_file()
