"""Every key path has a unit, and labels name the whole key path with it."""

from __future__ import annotations

import typing

import pytest
from pydantic import BaseModel

from designer.problem.scenarios import label
from designer.problem.schema import Problem
from designer.problem.units import assignment_text, path_text, unit, value_text


def _leaf_types(annotation) -> list:
    args = typing.get_args(annotation)
    if not args:
        return [annotation]
    if typing.get_origin(annotation) is typing.Annotated:
        return _leaf_types(args[0])
    return [t for a in args for t in _leaf_types(a)]


def _numeric_fields(model, seen=()) -> set[str]:
    """Names of the numeric fields of a pydantic model and of the models in it."""
    out: set[str] = set()
    for name, info in model.model_fields.items():
        for leaf in _leaf_types(info.annotation):
            if isinstance(leaf, type) and issubclass(leaf, BaseModel):
                if leaf not in seen:
                    out |= _numeric_fields(leaf, (*seen, leaf))
            elif leaf is float:
                out.add(name)
    return out


def test_every_numeric_field_of_the_vehicle_has_a_unit():
    """Every numeric field of the physics sections has a unit in the table."""
    fields = set()
    for section in ("problem", "core", "strapons", "mechanism", "clearance", "aerodynamics"):
        for model in _leaf_types(Problem.model_fields[section].annotation):  # a section or None
            if isinstance(model, type) and issubclass(model, BaseModel):
                fields |= _numeric_fields(model)
    assert {"mass", "magnitude", "stiffness", "burn", "cant_deg", "force_polynomial", "deflection",
            "angles_deg", "margin", "q", "CN_alpha", "CN"} <= fields
    for name in fields:
        unit(f"x.{name}.0")  # raises KeyError when the table misses it


@pytest.mark.parametrize(("path", "value", "text"), [
    ("strapons.thrust.magnitude", 35000.0, "strapons.thrust.magnitude = 35 kN"),
    ("strapons.thrust.magnitude", 17500.0, "strapons.thrust.magnitude = 17.5 kN"),
    ("strapons.thrust.magnitude", 0.0, "strapons.thrust.magnitude = 0 N"),
    ("strapons.thrust_factor.0", 1.05, "strapons.thrust_factor (strap-on 1) = 1.05"),
    ("strapons.release_delay.2", 0.05, "strapons.release_delay (strap-on 3) = 0.05 s"),
    ("mechanism.springs.0.stiffness", 2.5e5, "mechanism.springs.0.stiffness = 250 kN/m"),
    ("mechanism.thrusters.1.point.0", -3.5, "mechanism.thrusters.1.point.0 = -3.5 m"),
    ("strapons.cant_error_deg.1", 0.5, "strapons.cant_error_deg (strap-on 2) = 0.5 deg"),
    ("core.mass", 2.0e4, "core.mass = 20000 kg"),
    ("mechanism.springs.0.force_polynomial.2", 3.0, "mechanism.springs.0.force_polynomial.2 = 3 N/m^2"),
])
def test_assignment_text(path, value, text):
    assert assignment_text(path, value) == text


def test_scenario_label_and_path_text():
    assert label({}) == "nominal"
    assert label({"strapons.thrust.magnitude": 35e3, "core.mass": 1e4}) == \
        "strapons.thrust.magnitude = 35 kN, core.mass = 10000 kg"
    assert path_text("strapons.inertia.1") == "strapons.inertia.1"  # a component, not a strap-on
    assert value_text("core.thrust", -4e5) == "-400 kN"
    with pytest.raises(KeyError):
        unit("core.colour")
