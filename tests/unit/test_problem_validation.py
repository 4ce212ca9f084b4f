"""Validation of problem files (docs/conventions.md §4; docs/problem-files.md).

Each invalid case starts from a valid problem, breaks one thing and checks
that :class:`designer.errors.ProblemError` names the key path (bracket index
style, ``strapons.inertia[1]``) and says what is wrong. The CLI tests at the
end check the contract of docs/conventions.md §5: exit code 2, the file and the key
path on standard error, nothing written.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from designer.errors import ProblemError
from designer.problem.load import load_problem, problem_from_dict
from tests.conftest import to_toml

REPO = Path(__file__).resolve().parents[2]
PROBLEMS = sorted((REPO / "problems").glob("*.toml"))
BASE_FILE = REPO / "problems" / "config-a-example1-case1.toml"


# --------------------------------------------------------------------------
# Valid problems to break


def thrusters_problem() -> dict:
    """The bundled Configuration A, Example 1, case 1 (side thrusters)."""
    return tomllib.loads(BASE_FILE.read_text(encoding="utf-8"))


def springs_problem() -> dict:
    """The base vehicle with three springs, one per force law.

    With r = 1.1 m, D = d = 1 m and h = 0 each spring spans the 0.1 m gap
    between the core's surface (e_p = [x, 0.5, 0]) and the strap-on's
    (f_p = [x, -0.5, 0]): Q = 0.1 m.
    """
    data = thrusters_problem()
    data["mechanism"] = {
        "type": "springs",
        "springs": [
            {"core_point": [1.0, 0.5, 0.0], "strapon_point": [1.0, -0.5, 0.0],
             "compression": 0.05, "stiffness": 2.0e5},
            {"core_point": [-3.0, 0.5, 0.0], "strapon_point": [-3.0, -0.5, 0.0],
             "compression": 0.05,
             "force_table": {"deflection": [0.0, 0.05], "force": [0.0, 1.0e4]}},
            {"core_point": [-1.0, 0.5, 0.0], "strapon_point": [-1.0, -0.5, 0.0],
             "compression": 0.05, "force_polynomial": [0.0, 2.0e5, 1.0e6]},
        ],
    }
    return data


def black_box_problem() -> dict:
    """The base vehicle with a black-box mechanism (paper Example 2 style)."""
    data = thrusters_problem()
    data["mechanism"] = {
        "type": "black_box",
        "duration": 0.0,
        "delta_velocity": [0.0, 1.0, 0.0],
        "delta_rate": [0.0, 0.0, 0.1],
        "delta_angle_deg": [0.0, 0.0, 0.0],
        "delta_position": [0.0, 0.0, 0.0],
    }
    return data


def expect_error(data: dict, path: str, *words: str) -> ProblemError:
    """Assert that ``data`` is rejected at ``path`` with a message holding
    every one of ``words`` (case-insensitive)."""
    with pytest.raises(ProblemError) as info:
        problem_from_dict(data, source="x.toml")
    err = info.value
    assert err.path == path, f"path {err.path!r} != {path!r} ({err.message})"
    for word in words:
        assert word.lower() in err.message.lower(), f"{word!r} not in {err.message!r}"
    assert err.file == "x.toml"
    assert str(err).startswith(f"x.toml: {path}: ")
    return err


# --------------------------------------------------------------------------
# Valid problems load


@pytest.mark.parametrize("path", PROBLEMS, ids=[p.name for p in PROBLEMS])
def test_bundled_problem_loads(path):
    problem = load_problem(path)
    assert problem.source == str(path)
    assert problem.name
    # written back by tomlkit (the tests' writer), it loads to the same problem
    again = problem_from_dict(tomllib.loads(to_toml(tomllib.loads(path.read_text()))))
    assert again.model_dump() == problem.model_dump()


@pytest.mark.parametrize("make", [springs_problem, black_box_problem])
def test_mechanism_variants_are_valid(make):
    problem = problem_from_dict(make(), source="x.toml")
    assert problem.mechanism.type == make()["mechanism"]["type"]


def test_spring_laws_are_recognised():
    springs = problem_from_dict(springs_problem()).mechanism.springs
    assert [s.law for s in springs] == ["linear", "table", "polynomial"]


def test_black_box_defaults():
    data = thrusters_problem()
    data["mechanism"] = {"type": "black_box"}
    m = problem_from_dict(data).mechanism
    assert m.duration == 0.0
    assert m.delta_velocity == m.delta_rate == m.delta_angle_deg == m.delta_position == [0.0, 0.0, 0.0]


@pytest.mark.parametrize("value", ["inf", "Infinity", math.inf])
def test_core_lengths_may_be_infinite(value):
    data = thrusters_problem()
    data["core"]["forward_length"] = value
    data["core"]["aft_length"] = value
    core = problem_from_dict(data).core
    assert core.forward_length == core.aft_length == math.inf


def test_core_lengths_default_to_infinite():
    data = thrusters_problem()
    del data["core"]["forward_length"], data["core"]["aft_length"]
    core = problem_from_dict(data).core
    assert core.forward_length == core.aft_length == math.inf


def test_strapons_touching_the_core_are_allowed():
    data = thrusters_problem()
    data["strapons"]["radius"] = 1.0  # r = (D + d)/2 exactly
    assert problem_from_dict(data).strapons.radius == 1.0


def test_separating_numbers_are_one_based():
    data = thrusters_problem()
    data["strapons"]["separating"] = [2]
    problem = problem_from_dict(data)
    assert problem.separating == (2,)
    assert not problem.is_separating(1)


def test_integers_are_accepted_for_floats():
    data = thrusters_problem()
    data["core"]["mass"] = 20000
    assert problem_from_dict(data).core.mass == 20000.0


def test_attitude_table_is_accepted():
    data = thrusters_problem()
    data["core"]["attitude_table"] = {"time": [0.0, 1.5], "angles_deg": [[0, 0, 0], [0.0, 0.0, 1.0]]}
    table = problem_from_dict(data).core.attitude_table
    assert table.angles_deg[1] == [0.0, 0.0, 1.0]


# --------------------------------------------------------------------------
# Unknown, missing and mistyped keys


def test_unknown_key_suggests_the_close_one():
    data = thrusters_problem()
    data["core"]["diamter"] = 1.0
    expect_error(data, "core.diamter", "unknown key 'diamter'", "did you mean 'diameter'")


def test_unknown_key_in_array_of_tables():
    data = thrusters_problem()
    data["mechanism"]["thrusters"][1]["thrsut"] = 1.0
    expect_error(data, "mechanism.thrusters[1].thrsut", "unknown key", "did you mean 'thrust'")


def test_unknown_key_in_spring_force_table():
    data = springs_problem()
    data["mechanism"]["springs"][1]["force_table"]["deflections"] = [0.0, 0.1]
    expect_error(data, "mechanism.springs[1].force_table.deflections",
                 "unknown key", "did you mean 'deflection'")


def test_unknown_key_without_a_close_match_lists_the_keys():
    data = thrusters_problem()
    data["core"]["colour"] = "white"
    expect_error(data, "core.colour", "unknown key 'colour'", "expected one of", "mass", "diameter")


def test_unknown_top_level_section():
    data = thrusters_problem()
    data["outputs"] = {"samples": 10}  # no such section, nothing like it
    expect_error(data, "outputs", "unknown key 'outputs'", "expected one of", "strapons")


def test_design_variable_must_be_a_numeric_key():
    data = thrusters_problem()
    data["design"] = {"objective": "total_impulse",
                      "variables": [{"path": "mechanism.thrusters.1.thrust", "lower": 0.0, "upper": 1e4},
                                    {"path": "mechanism.thruster.0.thrust", "lower": 0.0, "upper": 1e4}]}
    expect_error(data, "design.variables[1].path", "not a numeric key", "did you mean")


def test_design_variable_start_outside_bounds():
    data = thrusters_problem()
    data["design"] = {"objective": "total_impulse",
                      "variables": [{"path": "mechanism.thrusters.1.thrust", "lower": 0.0, "upper": 1e3}]}
    expect_error(data, "design.variables[0].lower", "outside")


def test_scenario_path_must_be_a_numeric_key():
    data = thrusters_problem()
    data["scenarios"] = {"strapons.thrust.magnitud": [0.0, 1.0]}
    expect_error(data, 'scenarios."strapons.thrust.magnitud"', "not a numeric key", "did you mean")


def test_misspelt_top_level_section():
    data = thrusters_problem()
    data["stapons"] = data.pop("strapons")
    # The unknown key is reported before the section it leaves missing.
    expect_error(data, "stapons", "unknown key", "did you mean 'strapons'")


def test_top_level_source_key_is_unknown():
    data = thrusters_problem()
    data["source"] = "elsewhere.toml"
    expect_error(data, "source", "unknown key")


def test_unknown_key_named_like_a_type():
    data = thrusters_problem()
    data["core"]["int"] = 1
    expect_error(data, "core.int", "unknown key 'int'")


def test_missing_required_key():
    data = thrusters_problem()
    del data["strapons"]["mass"]
    expect_error(data, "strapons.mass", "missing")


def test_missing_required_section():
    data = thrusters_problem()
    del data["mechanism"]
    expect_error(data, "mechanism", "missing")


def test_missing_key_in_array_of_tables():
    data = thrusters_problem()
    del data["mechanism"]["thrusters"][0]["burn"]
    expect_error(data, "mechanism.thrusters[0].burn", "missing")


def test_string_where_a_number_is_expected():
    data = thrusters_problem()
    data["core"]["mass"] = "heavy"
    expect_error(data, "core.mass", "number", "heavy")


def test_quoted_number_is_a_string():
    data = thrusters_problem()
    data["core"]["mass"] = "20000"
    expect_error(data, "core.mass", "number")


def test_string_where_a_length_is_expected():
    data = thrusters_problem()
    data["core"]["forward_length"] = "long"
    expect_error(data, "core.forward_length", "inf", "long")


def test_boolean_where_a_number_is_expected():
    data = thrusters_problem()
    data["core"]["mass"] = True
    expect_error(data, "core.mass", "boolean")


def test_boolean_in_a_vector():
    data = thrusters_problem()
    data["strapons"]["inertia"][1] = False
    expect_error(data, "strapons.inertia[1]", "boolean")


def test_boolean_where_a_length_is_expected():
    data = thrusters_problem()
    data["core"]["aft_length"] = True
    expect_error(data, "core.aft_length", "true")


@pytest.mark.parametrize("value", [2.0, True, "2"])
def test_count_must_be_an_integer(value):
    data = thrusters_problem()
    data["strapons"]["count"] = value
    expect_error(data, "strapons.count", "integer")


def test_table_where_a_number_is_expected():
    data = thrusters_problem()
    data["strapons"]["mass"] = {"value": 2000.0}
    expect_error(data, "strapons.mass", "number")


def test_number_where_a_table_is_expected():
    data = thrusters_problem()
    data["strapons"]["thrust"] = 35.0e3
    expect_error(data, "strapons.thrust", "dictionary")


def test_problem_name_must_suit_a_folder():
    data = thrusters_problem()
    data["problem"]["name"] = "case 1/a"
    expect_error(data, "problem.name", "pattern")


# --------------------------------------------------------------------------
# Non-finite numbers


@pytest.mark.parametrize("path, value", [
    ("core.mass", math.nan),
    ("core.mass", math.inf),
    ("core.thrust", -math.inf),
    ("strapons.height", math.inf),
    ("strapons.forward_length", math.inf),
    ("strapons.forward_length", "inf"),  # "inf" is for core lengths only
    ("problem.duration", math.inf),
])
def test_non_finite_number(path, value):
    data = thrusters_problem()
    section, key = path.split(".")
    data[section][key] = value
    expect_error(data, path, "finite")


def test_nan_in_a_vector():
    data = thrusters_problem()
    data["core"]["rates"] = [0.0, math.nan, 0.0]
    expect_error(data, "core.rates[1]", "finite", "nan")


def test_nan_core_length():
    data = thrusters_problem()
    data["core"]["aft_length"] = math.nan
    expect_error(data, "core.aft_length", "finite", "nan")


def test_nan_in_array_of_tables():
    data = thrusters_problem()
    data["mechanism"]["thrusters"][1]["thrust"] = math.nan
    expect_error(data, "mechanism.thrusters[1].thrust", "finite")


# --------------------------------------------------------------------------
# Ranges


@pytest.mark.parametrize("path, value", [
    ("core.mass", 0.0),
    ("core.mass", -20000.0),
    ("strapons.mass", 0.0),
    ("core.diameter", 0.0),
    ("strapons.diameter", -1.0),
    ("strapons.radius", 0.0),
    ("strapons.forward_length", 0.0),
    ("strapons.aft_length", -4.0),
    ("problem.duration", 0.0),
    ("problem.output_step", 0.0),
])
def test_must_be_positive(path, value):
    data = thrusters_problem()
    section, key = path.split(".")
    data[section][key] = value
    err = expect_error(data, path)
    assert "greater than 0" in err.message


@pytest.mark.parametrize("key", ["forward_length", "aft_length"])
def test_core_length_must_be_positive(key):
    data = thrusters_problem()
    data["core"][key] = -10.0
    expect_error(data, f"core.{key}", "> 0")


def test_inertia_component_must_be_positive():
    data = thrusters_problem()
    data["core"]["inertia"][2] = 0.0
    expect_error(data, "core.inertia[2]", "greater than 0")


@pytest.mark.parametrize("path, value", [
    ("strapons.release_time", -0.1),
    ("clearance.margin", -0.01),
])
def test_must_not_be_negative(path, value):
    data = thrusters_problem()
    section, key = path.split(".")
    data[section][key] = value
    expect_error(data, path, "greater than or equal to 0")


def test_negative_residual_thrust():
    data = thrusters_problem()
    data["strapons"]["thrust"]["magnitude"] = -1.0
    expect_error(data, "strapons.thrust.magnitude", "greater than or equal to 0")


def test_strapon_count_below_one():
    data = thrusters_problem()
    data["strapons"]["count"] = 0
    expect_error(data, "strapons.count", "greater than or equal to 1")


def test_output_step_longer_than_duration():
    data = thrusters_problem()
    data["problem"]["output_step"] = 2.0
    expect_error(data, "problem.output_step", "must not exceed problem.duration")


# --------------------------------------------------------------------------
# Vectors


def test_vector_too_long():
    data = thrusters_problem()
    data["strapons"]["thrust"]["point"] = [-4.0, 0.0, 0.0, 1.0]
    expect_error(data, "strapons.thrust.point", "at most 3 items")


def test_vector_too_short():
    data = thrusters_problem()
    data["mechanism"]["thrusters"][0]["point"] = [1.5, 0.0]
    expect_error(data, "mechanism.thrusters[0].point", "3")


def test_vector_too_short_is_rejected():
    # What problem.py reports today (see test_vector_too_short).
    data = black_box_problem()
    data["mechanism"]["delta_velocity"] = [0.0, 1.0]
    with pytest.raises(ProblemError) as info:
        problem_from_dict(data, source="x.toml")
    assert info.value.path.startswith("mechanism.delta_velocity")


def test_scalar_where_a_vector_is_expected():
    data = thrusters_problem()
    data["core"]["rates"] = 0.0
    expect_error(data, "core.rates", "list")


# --------------------------------------------------------------------------
# Rules across keys: bodies and geometry


def test_strapon_inertia_violates_triangle_inequality():
    data = thrusters_problem()
    data["strapons"]["inertia"] = [500.0, 60000.0, 25000.0]
    expect_error(data, "strapons.inertia[1]", "triangle inequality", "60000 > 25000 + 500")


def test_core_inertia_violates_triangle_inequality():
    data = thrusters_problem()
    data["core"]["inertia"] = [1.0e6, 4.0e5, 4.0e5]
    expect_error(data, "core.inertia[0]", "triangle inequality")


def test_strapon_overlaps_the_core():
    data = thrusters_problem()
    data["strapons"]["radius"] = 0.95  # < (D + d)/2 = 1.0
    expect_error(data, "strapons.radius", "overlaps the core at t = 0", "(D + d)/2")


def test_strapons_overlap_each_other():
    data = thrusters_problem()
    data["strapons"]["count"] = 8  # spacing 2 r sin(pi/8) = 0.84 m < d = 1 m
    expect_error(data, "strapons.count", "overlap each other")


# --------------------------------------------------------------------------
# Separating strap-ons


@pytest.mark.parametrize("separating, path, number", [
    ([1, 3], "strapons.separating[1]", "3"),
    ([0], "strapons.separating[0]", "0"),
])
def test_separating_names_a_missing_strapon(separating, path, number):
    data = thrusters_problem()
    data["strapons"]["separating"] = separating
    expect_error(data, path, f"strap-on {number} does not exist", "1..2")


def test_separating_names_no_strapon():
    data = thrusters_problem()
    data["strapons"]["separating"] = []
    expect_error(data, "strapons.separating", "names no strap-on")


def test_separating_names_a_strapon_twice():
    data = thrusters_problem()
    data["strapons"]["separating"] = [1, 1]
    expect_error(data, "strapons.separating", "twice")


def test_separating_unknown_word():
    data = thrusters_problem()
    data["strapons"]["separating"] = "both"
    expect_error(data, "strapons.separating", "'all'", "both")


# --------------------------------------------------------------------------
# Core attitude table


def _with_table(time, angles, rates=(0.0, 0.0, 0.0)) -> dict:
    data = thrusters_problem()
    data["core"]["rates"] = list(rates)
    data["core"]["attitude_table"] = {"time": time, "angles_deg": angles}
    return data


def test_attitude_table_with_rates():
    data = _with_table([0.0, 1.0], [[0, 0, 0], [1, 0, 0]], rates=(0.0, 0.0, 0.1))
    expect_error(data, "core.rates", "either core.rates or core.attitude_table")


def test_attitude_table_rows_mismatch():
    data = _with_table([0.0, 1.0, 2.0], [[0, 0, 0], [1, 0, 0]])
    expect_error(data, "core.attitude_table.angles_deg", "2 rows", "time has 3")


def test_attitude_table_does_not_start_at_zero():
    data = _with_table([0.1, 1.0], [[0, 0, 0], [1, 0, 0]])
    expect_error(data, "core.attitude_table.time[0]", "must be 0")


def test_attitude_table_first_angles_not_zero():
    data = _with_table([0.0, 1.0], [[0, 0, 1], [1, 0, 0]])
    expect_error(data, "core.attitude_table.angles_deg[0]", "[0, 0, 0]")


def test_attitude_table_times_not_increasing():
    data = _with_table([0.0, 1.0, 1.0], [[0, 0, 0], [1, 0, 0], [2, 0, 0]])
    expect_error(data, "core.attitude_table.time[2]", "increase")


def test_attitude_table_too_short():
    data = _with_table([0.0], [[0, 0, 0]])
    expect_error(data, "core.attitude_table.time", "at least 2")


# --------------------------------------------------------------------------
# Mechanism type and its keys


def test_delta_velocity_with_thrusters():
    data = thrusters_problem()
    data["mechanism"]["delta_velocity"] = [0.0, 1.0, 0.0]
    expect_error(data, "mechanism.delta_velocity", "does not fit mechanism type 'thrusters'")


def test_springs_with_black_box():
    data = black_box_problem()
    data["mechanism"]["springs"] = springs_problem()["mechanism"]["springs"]
    expect_error(data, "mechanism.springs", "does not fit mechanism type 'black_box'")


def test_thrusters_with_springs():
    data = springs_problem()
    data["mechanism"]["thrusters"] = thrusters_problem()["mechanism"]["thrusters"]
    expect_error(data, "mechanism.thrusters", "does not fit mechanism type 'springs'")


def test_black_box_duration_with_springs():
    data = springs_problem()
    data["mechanism"]["duration"] = 0.1
    expect_error(data, "mechanism.duration", "does not fit mechanism type 'springs'")


def test_unknown_mechanism_type():
    data = thrusters_problem()
    data["mechanism"]["type"] = "spring"
    expect_error(data, "mechanism.type", "'springs'", "got 'spring'")


def test_springs_type_without_springs():
    data = springs_problem()
    data["mechanism"]["springs"] = []
    expect_error(data, "mechanism.springs", "at least one")


def test_thrusters_type_without_thrusters():
    data = thrusters_problem()
    del data["mechanism"]["thrusters"]
    expect_error(data, "mechanism.thrusters", "at least one")


def test_negative_black_box_duration():
    data = black_box_problem()
    data["mechanism"]["duration"] = -0.1
    expect_error(data, "mechanism.duration", "greater than or equal to 0")


# --------------------------------------------------------------------------
# Springs


def test_spring_with_two_force_laws():
    data = springs_problem()
    data["mechanism"]["springs"][0]["force_polynomial"] = [0.0, 1.0e5]
    expect_error(data, "mechanism.springs[0]", "exactly one", "stiffness, force_polynomial")


def test_spring_without_a_force_law():
    data = springs_problem()
    del data["mechanism"]["springs"][0]["stiffness"]
    expect_error(data, "mechanism.springs[0]", "exactly one of stiffness, force_polynomial, force_table")


def test_spring_negative_compression():
    data = springs_problem()
    data["mechanism"]["springs"][1]["compression"] = -0.01
    expect_error(data, "mechanism.springs[1].compression", ">= 0")


def test_spring_points_coincide_at_t0():
    data = springs_problem()
    # f_p = e_p - (0, r, 0) puts both ends on the same point (h = 0).
    data["mechanism"]["springs"][0]["strapon_point"] = [1.0, -0.6, 0.0]
    expect_error(data, "mechanism.springs[0]", "coincide at t = 0", "Q = 0")


def test_spring_points_coincide_at_any_azimuth_and_height():
    # e_p turns with the azimuth, so Q does not depend on it; h shifts f_p.
    data = springs_problem()
    data["strapons"]["azimuth_deg"] = 37.0
    data["strapons"]["height"] = 0.5
    data["mechanism"]["springs"][2]["strapon_point"] = [-1.5, -0.6, 0.0]
    expect_error(data, "mechanism.springs[2]", "coincide")


def test_spring_negative_stiffness():
    data = springs_problem()
    data["mechanism"]["springs"][0]["stiffness"] = -2.0e5
    expect_error(data, "mechanism.springs[0].stiffness", "greater than or equal to 0")


def test_force_table_not_increasing_in_deflection():
    data = springs_problem()
    data["mechanism"]["springs"][1]["force_table"] = {
        "deflection": [0.0, 0.05, 0.04], "force": [0.0, 1.0e4, 2.0e4]}
    expect_error(data, "mechanism.springs[1].force_table.deflection[2]", "must increase")


def test_force_table_negative_deflection():
    data = springs_problem()
    data["mechanism"]["springs"][1]["force_table"]["deflection"] = [-0.01, 0.05]
    expect_error(data, "mechanism.springs[1].force_table.deflection[0]", ">= 0")


def test_force_table_lengths_differ():
    data = springs_problem()
    data["mechanism"]["springs"][1]["force_table"]["force"] = [0.0, 1.0e4, 2.0e4]
    expect_error(data, "mechanism.springs[1].force_table.force", "3 values", "deflection has 2")


def test_force_table_negative_force():
    data = springs_problem()
    data["mechanism"]["springs"][1]["force_table"]["force"] = [0.0, -1.0e4]
    expect_error(data, "mechanism.springs[1].force_table.force[1]", "greater than or equal to 0")


def test_empty_force_polynomial():
    data = springs_problem()
    data["mechanism"]["springs"][2]["force_polynomial"] = []
    expect_error(data, "mechanism.springs[2].force_polynomial", "at least 1")


# --------------------------------------------------------------------------
# Thrusters


def test_burn_ends_before_it_starts():
    data = thrusters_problem()
    data["mechanism"]["thrusters"][1]["burn"] = [1.0, 0.5]
    expect_error(data, "mechanism.thrusters[1].burn", "cut-off 0.5 s must come after ignition 1 s")


def test_burn_of_zero_length():
    data = thrusters_problem()
    data["mechanism"]["thrusters"][0]["burn"] = [0.5, 0.5]
    expect_error(data, "mechanism.thrusters[0].burn", "must come after ignition")


def test_burn_negative_ignition():
    data = thrusters_problem()
    data["mechanism"]["thrusters"][0]["burn"] = [-0.1, 1.5]
    expect_error(data, "mechanism.thrusters[0].burn[0]", "greater than or equal to 0")


def test_negative_thruster_thrust():
    data = thrusters_problem()
    data["mechanism"]["thrusters"][1]["thrust"] = -5.0e3
    expect_error(data, "mechanism.thrusters[1].thrust", "greater than or equal to 0")


# --------------------------------------------------------------------------
# Clearance


def test_unknown_criterion():
    data = thrusters_problem()
    data["clearance"]["criteria"] = ["zone", "distnce"]
    expect_error(data, "clearance.criteria[1]", "'distance'", "distnce")


def test_no_criterion():
    data = thrusters_problem()
    data["clearance"]["criteria"] = []
    expect_error(data, "clearance.criteria", "at least 1")


def test_tips_criterion_without_pairs():
    data = thrusters_problem()
    data["clearance"]["criteria"] = ["zone", "tips"]
    data["clearance"].pop("tips", None)
    expect_error(data, "clearance.tips", "at least one")


def test_tip_pair_name_used_twice():
    data = thrusters_problem()
    pair = {"name": "aft-inner-edge", "strapon_point": [-4.0, -0.5, 0.0], "core_point": [-4.0, 0.5, 0.0]}
    data["clearance"]["tips"] = [pair, dict(pair)]
    expect_error(data, "clearance.tips[1].name", "used twice")


# --------------------------------------------------------------------------
# The command line (docs/conventions.md §5): exit code 2, file and key path on
# standard error, nothing written.


def _break_unknown_key(data):
    data["core"]["diamter"] = 1.0
    return "core.diamter"


def _break_nan_mass(data):
    data["core"]["mass"] = math.nan
    return "core.mass"


def _break_triangle(data):
    data["strapons"]["inertia"] = [500.0, 60000.0, 25000.0]
    return "strapons.inertia[1]"


def _break_burn(data):
    data["mechanism"]["thrusters"][1]["burn"] = [1.0, 0.5]
    return "mechanism.thrusters[1].burn"


def _break_mechanism_key(data):
    data["mechanism"]["delta_velocity"] = [0.0, 1.0, 0.0]
    return "mechanism.delta_velocity"


def _break_spring_points(data):
    data.update(springs_problem())
    data["mechanism"]["springs"][0]["strapon_point"] = [1.0, -0.6, 0.0]
    return "mechanism.springs[0]"


CLI_CASES = [_break_unknown_key, _break_nan_mass, _break_triangle, _break_burn,
             _break_mechanism_key, _break_spring_points]


def _run_cli(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(REPO), env.get("PYTHONPATH")]))
    env["MPLBACKEND"] = "Agg"
    return subprocess.run([sys.executable, "-m", "designer", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("command", ["check", "simulate"])
@pytest.mark.parametrize("breaker", CLI_CASES, ids=[b.__name__[len("_break_"):] for b in CLI_CASES])
def test_cli_rejects_invalid_problem(tmp_path, command, breaker):
    data = thrusters_problem()
    path = breaker(data)
    problem_file = tmp_path / "broken-problem.toml"
    problem_file.write_text(to_toml(data), encoding="utf-8")
    out = tmp_path / "out"
    args = [command, str(problem_file)]
    if command == "simulate":
        args += ["--out", str(out)]

    result = _run_cli(*args, cwd=tmp_path)

    assert result.returncode == 2, result.stderr
    assert "broken-problem.toml" in result.stderr
    assert path in result.stderr
    assert "Traceback" not in result.stderr
    assert not out.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["broken-problem.toml"]


@pytest.mark.parametrize("command", ["check", "simulate"])
def test_cli_rejects_file_that_is_not_toml(tmp_path, command):
    problem_file = tmp_path / "garbled.toml"
    problem_file.write_text("[problem\nname = \n", encoding="utf-8")
    out = tmp_path / "out"
    args = [command, str(problem_file)] + (["--out", str(out)] if command == "simulate" else [])

    result = _run_cli(*args, cwd=tmp_path)

    assert result.returncode == 2, result.stderr
    assert "garbled.toml" in result.stderr
    assert not out.exists()


def test_cli_check_accepts_bundled_problem(tmp_path):
    result = _run_cli("check", str(BASE_FILE), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert list(tmp_path.iterdir()) == []
