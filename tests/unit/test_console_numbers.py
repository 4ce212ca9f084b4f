"""Console numbers (issue 28, section 3): every number with its unit, a
value below the noise of its quantity printed as 0 (docs/conventions.md
§5, "Numbers on the console"), scenarios by their values with short key
paths, and a design and its design.toml told apart by their files."""

from __future__ import annotations

import copy
import json
import math
import re
from pathlib import Path
from types import SimpleNamespace

import pytest

from designer import cli
from designer.results import numbers, requirements
from designer.results.labels import short_label, short_path
from designer.studies import compare

RESULTS = Path(__file__).resolve().parents[2] / "results"


def _json(path: str) -> dict:
    """A bundled result document with its run times put back (as printed)."""
    from designer.results.files import merge_timings

    file = RESULTS / path
    timing = file.parent / "timing.json"
    times = json.loads(timing.read_text(encoding="utf-8")).get(file.name, {}) if timing.is_file() else {}
    return merge_timings(json.loads(file.read_text(encoding="utf-8")), times)


def test_values_below_their_noise_print_as_zero():
    assert numbers.number(2.6e-12, "N m") == "0 N m"
    assert numbers.number(-1e-17, "rad/s") == "0 rad/s"  # no "-0"
    assert numbers.number(-0.0, "m", ".4f") == "0.0000 m"
    assert numbers.number(2e-6, "N m") == "2e-06 N m"  # above the floor: a value
    assert numbers.number(3e-9, "") == "3e-09"  # a probability has no floor
    assert numbers.number(None, "J") == "n/a" and numbers.number("clear", "") == "clear"
    assert math.isnan(numbers.denoise(math.nan, "m"))


def test_floors_are_the_figures_zero_moment_and_force():
    from designer.model.metrics import ZERO_FORCE, ZERO_MOMENT

    assert numbers.NOISE["N m"] == ZERO_MOMENT and numbers.NOISE["N"] == ZERO_FORCE


def test_a_margin_within_the_verification_tolerance_prints_as_zero():
    on = requirements.requirement("radial gap", 0.5 - 9.937e-9, 0.5, "m", ">=")
    off = requirements.requirement("radial gap", 0.5 - 5.8e-3, 0.5, "m", ">=")
    big = requirements.requirement("moment", 300.0 + 2e-4, 300.0, "N m", "<=")  # 1e-6 x 300
    text = "\n".join(requirements.lines([on, off, big]))
    assert "0.4942 m  margin -0.0058 m" in text
    assert "margin 0 m" in text and "margin 0 N m" in text and "e-09" not in text
    assert on["margin"] == pytest.approx(-9.937e-9)  # the document keeps the number


def test_design_summary_has_units_and_no_noise(capsys):
    summary = _json("config-a-spring-design/design.json")
    assert summary["sensitivity"]["objective_per_margin"] == pytest.approx(2.168e-6, rel=1e-3)
    cli._print_design(summary, Path("out"))
    text = capsys.readouterr().out
    assert "objective core_moment_peak (worst scenario) = 41.7572 N m (re-simulated 41.7966 N m)" in text
    assert "d(objective)/d(margin) = 0 N m per m (no clearance condition binds)" in text
    for path in summary["variables"]:  # each variable with its unit
        unit = "N/m" if path.endswith("stiffness") else "m"
        assert re.search(rf"{re.escape(path)}\s+\S+ {re.escape(unit)}\s+\[", text), path
    assert not re.search(r"\de-(0[7-9]|1\d)", text), text  # no 1e-7 .. 1e-19 noise printed


def test_a_binding_margin_keeps_its_sensitivity_with_unit(capsys):
    cli._print_design(_json("config-a-thruster-design/design.json"), Path("out"))
    assert re.search(r"d\(objective\)/d\(margin\) = 2\.\d+e\+04 N s per m\n", capsys.readouterr().out)


def test_envelope_box_carries_the_axes_units(capsys):
    cli._print_envelope(_json("config-a-example2/envelope.json"), Path("out"))
    text = capsys.readouterr().out
    assert re.search(r"box: mechanism\.delta_velocity\.1 = [\d.]+ m/s \+/- [\d.]+ m/s", text)
    assert re.search(r"box: mechanism\.delta_rate\.2 = [\d.]+ rad/s \+/- [\d.]+ rad/s", text)


def test_short_labels_keep_the_values_and_one_name_per_quantity():
    assert short_label({}) == "nominal"
    assert short_label({"strapons.thrust.magnitude": 35e3}) == "thrust.magnitude = 35 kN"
    assert short_path("strapons.spring_force_factor.1") == "spring_force_factor (strap-on 2)"
    assert short_path("mechanism.springs.0.stiffness") == "springs.0.stiffness"
    for kept in ("strapons.mass", "core.mass", "core.inertia.1", "mechanism.delta_rate.2"):
        assert short_path(kept) == kept  # the rest alone could be another section's field


def _problem(name, source):
    return SimpleNamespace(name=name, source=source)


def test_a_design_and_its_design_toml_are_told_apart_by_their_files():
    names = compare.design_names([
        _problem("thr", "problems/thr.toml"), _problem("thr", "results/thr/design.toml"),
        _problem("thr", "problems/thr.toml"), _problem("spr", "results/spr/design.toml"),
        _problem("two", "a/design.toml"), _problem("two", "b/design.toml")])
    assert names == ["thr", "thr (design.toml)", "thr [2]", "spr", "two (a/design.toml)",
                     "two (b/design.toml)"]


def test_compare_rows_show_each_scenario_value_file_and_no_noise():
    doc = copy.deepcopy(_json("comparison-example1/comparison.json"))
    design = doc["designs"][-1]
    design["scenarios"][0]["core_moment"] = {"peak": 2.6e-12, "rms": 1.0e-13}  # a ring's rounding
    lines = compare.comparison_lines(doc)
    text = "\n".join(lines)
    for d in doc["designs"]:
        assert re.search(rf"^  {re.escape(d['name'])}\s+{d['mechanism']}\s+{re.escape(d['file'])}$",
                         text, re.M)
    labels = {short_label(sc["values"]) for sc in design["scenarios"]}
    assert len(labels) == len(design["scenarios"]) > 1  # the rows of one design differ
    for lab in labels:
        assert lab in text and "=" in lab
    row = next(line for line in lines if short_label(design["scenarios"][0]["values"]) in line)
    assert "e-1" not in row and re.search(r"\s0\s+0\s", row), row
    assert "zone (m)" in lines[len(doc["designs"]) + 1] and "impulse (N s)" in text
    design["scenarios"][0]["final"][0]["rates"] = [0.0, 0.0, -1e-17]
    markdown = compare.comparison_markdown(doc)  # the table the report renders: the same rule
    row = next(r for r in markdown.splitlines() if "thrust.magnitude = 0 N" in r)
    assert "to 0.0000 |" in row and "-0.0000" not in row, row  # w3 from -1.0073 to 0, not -0
    assert compare.ZERO_MOMENTS_NOTE in markdown  # 2.6e-12 N m is no moment: no columns of zeros
