"""Objectives that cannot apply to the problem's mechanism are refused
(issue 11, item 6): exit code 2, the key path named, nothing written.

Each case would otherwise solve to a constant objective (0, or one value
for every design) and be reported "optimal" for nothing: only springs put
a load on the core in the model (Eq. 14), the impulse sums side thrusters
only, the stored energy springs only.
"""

from __future__ import annotations

import subprocess
import sys
import tomllib

import pytest

from designer.cli import main
from tests.conftest import PROBLEMS, to_toml

SPRING_VARS = [{"path": "mechanism.springs.0.stiffness", "lower": 2e4, "upper": 1e6}]
THRUSTER_VARS = [{"path": "mechanism.thrusters.1.thrust", "lower": 0.0, "upper": 2e4}]
POSITION_VAR = [{"path": "mechanism.thrusters.1.point.0", "lower": -4.0, "upper": 0.0}]
BLACK_BOX_VARS = [{"path": "mechanism.delta_velocity.1", "lower": 0.5, "upper": 3.0}]


def _black_box() -> dict:
    with open(PROBLEMS / "config-a-black-box.toml", "rb") as fh:
        data = tomllib.load(fh)
    return data


def _base(name: str) -> dict:
    if name == "black_box":
        return _black_box()
    with open(PROBLEMS / f"config-a-{name}-design.toml", "rb") as fh:
        return tomllib.load(fh)


# (mechanism problem, objective, variables, extra constraints, key path named, words in message)
CASES = [
    ("spring", "total_impulse", SPRING_VARS, {}, "design.objective", "'springs'"),
    ("black_box", "total_impulse", BLACK_BOX_VARS, {}, "design.objective", "'black_box'"),
    ("thruster", "spring_energy", THRUSTER_VARS, {}, "design.objective", "'thrusters'"),
    ("black_box", "spring_energy", BLACK_BOX_VARS, {}, "design.objective", "'black_box'"),
    ("thruster", "core_moment_peak", THRUSTER_VARS, {}, "design.objective", "strap-ons alone"),
    ("thruster", "core_moment_rms", THRUSTER_VARS, {}, "design.objective", "strap-ons alone"),
    ("black_box", "core_moment_peak", BLACK_BOX_VARS, {}, "design.objective", "no reaction"),
    ("black_box", "core_moment_rms", BLACK_BOX_VARS, {}, "design.objective", "no reaction"),
    # the right mechanism, but no variable the objective changes with
    ("thruster", "total_impulse", POSITION_VAR, {}, "design.objective", "same value"),
    ("spring", "spring_energy",
     [{"path": ["mechanism.springs.0.core_point.0", "mechanism.springs.0.strapon_point.0"],
       "lower": 3.5, "upper": 5.5}], {}, "design.objective", "same value"),
    # a moment cap on a mechanism that puts no moment on the core
    ("thruster", "total_impulse", THRUSTER_VARS, {"max_core_moment": 100.0},
     "design.constraints.max_core_moment", "never bind"),
]


def _write(tmp_path, mech, objective, variables, constraints):
    data = _base(mech)
    data["design"] = {"objective": objective, "criteria": ["zone"], "margin": 0.05,
                      "variables": variables, "constraints": constraints}
    path = tmp_path / "problem.toml"
    path.write_text(to_toml(data))
    return path


@pytest.mark.parametrize("mech, objective, variables, constraints, key, words", CASES)
def test_inapplicable_objective_exits_2_naming_the_key(tmp_path, capsys, mech, objective,
                                                       variables, constraints, key, words):
    """`designer solve` refuses the pair before any work: exit 2, the file and
    the key path in the message, no results folder."""
    path = _write(tmp_path, mech, objective, variables, constraints)
    out = tmp_path / "out"
    code = main(["solve", str(path), "--out", str(out), "--no-progress", "--no-figures"])
    err = capsys.readouterr().err
    assert code == 2
    assert key in err and words in err and str(path) in err
    assert not out.exists()


@pytest.mark.parametrize("mech, objective, variables", [
    ("spring", "core_moment_peak", SPRING_VARS),
    ("spring", "spring_energy", SPRING_VARS),
    ("thruster", "total_impulse", THRUSTER_VARS),
    ("thruster", "max_min_clearance", POSITION_VAR),
])
def test_applicable_objectives_are_accepted(tmp_path, mech, objective, variables):
    """The pairs that measure what the mechanism does still load: `check` says valid."""
    path = _write(tmp_path, mech, objective, variables, {})
    assert main(["check", str(path)]) == 0


def test_exit_code_from_the_command_line(tmp_path):
    """The real command (a new process): springs with total_impulse, which
    used to solve to "OPTIMAL, objective 0", exits 2."""
    path = _write(tmp_path, "spring", "total_impulse", SPRING_VARS, {})
    run = subprocess.run([sys.executable, "-m", "designer", "solve", str(path), "--out",
                          str(tmp_path / "out")], capture_output=True, text=True)
    assert run.returncode == 2
    assert "design.objective" in run.stderr and "'total_impulse'" in run.stderr
    assert not (tmp_path / "out").exists()
