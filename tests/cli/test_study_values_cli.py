"""Scenario, axis, dispersion and design values that the file could not
hold give exit 2 before any work (issue 15 item 3): once, "core.mass" =
[-20000] made compare report CLEAR, solve report optimal and envelope
succeed."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import pytest
import tomlkit

from designer import cli

REPO = Path(__file__).resolve().parents[2]


def bundled(name: str) -> dict:
    return tomllib.loads((REPO / "problems" / f"{name}.toml").read_text(encoding="utf-8"))


def _negative_scenario(name):
    data = copy.deepcopy(bundled(name))
    data["scenarios"] = {"core.mass": [-20000.0]}
    return data


def _axis(data):
    data = copy.deepcopy(data)
    axis = data["envelope"]["axes"][0]
    axis.update(path="strapons.mass", range=[-10.0, 2000.0])
    axis.pop("linked", None)
    return data


def _dispersion(data):
    data = copy.deepcopy(data)
    data["dispersions"]["strapons.mass"] = {"distribution": "normal", "sigma": 300.0}
    return data


def _spring_point(data):
    data = copy.deepcopy(data)
    data["mechanism"]["springs"][0]["strapon_point"][0] = 1e308
    return data


CASES = [
    ("compare", _negative_scenario("config-a-example1-case1"), "core.mass", "scenario 1"),
    ("solve", _negative_scenario("config-a-thruster-design"), "core.mass", "scenario 1"),
    ("envelope", _negative_scenario("config-a-springs-envelope"), "core.mass", "scenario 1"),
    ("envelope", _axis(bundled("config-a-springs-envelope")), "strapons.mass",
     "envelope.axes[0].range (low end -10)"),
    ("montecarlo", _dispersion(bundled("config-a-thruster-montecarlo")), "strapons.mass",
     'dispersions."strapons.mass"'),
    ("simulate", _spring_point(bundled("config-a-springs")),
     "mechanism.springs[0].strapon_point[0]", "1000"),
]


@pytest.mark.parametrize("command, data, key, where", CASES,
                         ids=[f"{c[0]}-{c[2]}" for c in CASES])
def test_invalid_study_values_exit_2_before_any_work(command, data, key, where, tmp_path,
                                                      monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "p.toml").write_text(tomlkit.dumps(data), encoding="utf-8")
    assert cli.main([command, "p.toml"]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: p.toml: {key}: ") and where in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p.toml"]
