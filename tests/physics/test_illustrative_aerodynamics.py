"""The bundled illustrative coefficients are the generator's output
(designer/illustrative_aerodynamics.py, issue 26: "generate it with a
script in the repo"), and the generator's formulas have the properties
docs/aerodynamics.md states."""

from __future__ import annotations

import math

import pytest

from designer.illustrative_aerodynamics import main, normal_force, side_force, table_block
from tests.conftest import PROBLEMS


@pytest.mark.parametrize("body", ["core", "strapons"])
def test_bundled_tables_are_the_generators(body):
    """Character for character: no number in the file was typed by hand."""
    assert table_block(body) in (PROBLEMS / "config-a-atmosphere.toml").read_text()


def test_slender_body_slope_and_zeros():
    """C_N_alpha = 2 per rad at 0 (slender-body theory; the central
    difference over ±1e-5 rad errs by C_N'''(0) h²/6 ≈ 1.6e-10), and C_N vanishes at 0,
    ±90° and ±180° (the body along or across the flow); C_Y = -C_N."""
    h = math.degrees(1e-5)
    assert (normal_force(h) - normal_force(-h)) / 2e-5 == pytest.approx(2.0, abs=1e-9)
    for a in (0.0, 90.0, -90.0, 180.0, -180.0):
        assert abs(normal_force(a)) < 1e-15
    assert side_force(20.0) == -normal_force(20.0)


def test_crossflow_adds_allen_perkins_term():
    """The viscous crossflow adds η C_dc (S_p/S) sin²α at α in (0°, 90°]:
    at 90° with S_p/S = 1, 0.65 × 1.2 = 0.78 exactly over the zero
    slender-body term."""
    assert normal_force(90.0, 1.0) == pytest.approx(0.78, abs=1e-15)
    assert normal_force(-90.0, 1.0) == pytest.approx(-0.78, abs=1e-15)


def test_command_prints_both_blocks(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    assert out.count("[aerodynamics.") == 2 and "slender-body term)" in out
