"""Tables in CSV files beside the problem file (issue 26;
designer/problem/tables.py, docs/problem-files.md "Tables in CSV files"):
the same problem as the inline tables, units checked and converted, and
every bad file refused with the table's key path, the file and its line."""

from __future__ import annotations

import random
import subprocess
import sys

import pytest
import tomlkit

import designer
from designer.design.solve import design_toml
from designer.errors import ProblemError
from designer.problem.paths import problem_data
from tests.conftest import PROBLEMS

ATMOSPHERE = PROBLEMS / "config-a-atmosphere.toml"


def _with_csv_table(tmp_path, csv_text: str, name: str = "strapons.csv"):
    """config-a-atmosphere.toml with its strap-ons' table in a CSV file."""
    doc = tomlkit.parse(ATMOSPHERE.read_text())
    doc["aerodynamics"]["strapons"]["table"] = {"csv": name}
    (tmp_path / name).write_text(csv_text)
    path = tmp_path / "problem.toml"
    path.write_text(tomlkit.dumps(doc))
    return path


def _long_form(table, alpha_unit="deg", shuffle=True) -> str:
    scale = 3.141592653589793 / 180 if alpha_unit == "rad" else 1.0
    rows = [(a * scale, b, table["CN"][i][k], table["CY"][i][k])
            for i, a in enumerate(table["alpha_deg"]) for k, b in enumerate(table["beta_deg"])]
    if shuffle:
        random.Random(4).shuffle(rows)
    lines = ["# illustrative slender-body coefficients (designer.illustrative_aerodynamics)",
             f"alpha [{alpha_unit}],beta [deg],CN [-],CY [-]"]
    lines += [",".join(repr(v) for v in row) for row in rows]
    return "\n".join(lines) + "\n"


def _strapon_table(problem) -> dict:
    return problem_data(problem)["aerodynamics"]["strapons"]["table"]


def test_a_coefficient_table_from_csv_is_the_inline_table(tmp_path):
    """Rows in any order give the same grid, bit for bit (deg stays deg)."""
    inline = designer.load_problem(ATMOSPHERE)
    table = _strapon_table(inline)
    loaded = designer.load_problem(_with_csv_table(tmp_path, _long_form(table)))
    assert _strapon_table(loaded) == table
    assert loaded.csv_tables == {"aerodynamics.strapons.table": str(tmp_path / "strapons.csv")}


def test_units_are_converted(tmp_path):
    """alpha in rad converts to deg (to rounding: 1e-12 deg); a curve's
    time in ms to s; a spring table's mm and kN to m and N."""
    table = _strapon_table(designer.load_problem(ATMOSPHERE))
    loaded = _strapon_table(designer.load_problem(_with_csv_table(tmp_path, _long_form(table, "rad"))))
    assert loaded["alpha_deg"] == pytest.approx(table["alpha_deg"], abs=1e-12)
    doc = tomlkit.parse((PROBLEMS / "config-a-springs.toml").read_text())
    doc["strapons"]["thrust"]["curve"] = {"csv": "tailoff.csv"}
    del doc["mechanism"]["springs"][1]["stiffness"]
    doc["mechanism"]["springs"][1]["force_table"] = {"csv": "spring.csv"}
    (tmp_path / "tailoff.csv").write_text("time [ms],factor [-]\n0,1\n300,0.6\n800,0\n")
    (tmp_path / "spring.csv").write_text("deflection [mm],force [kN]\n0,0\n50,10\n")
    path = tmp_path / "springs.toml"
    path.write_text(tomlkit.dumps(doc))
    data = problem_data(designer.load_problem(path))
    assert data["strapons"]["thrust"]["curve"]["time"] == pytest.approx([0.0, 0.3, 0.8], abs=1e-15)
    assert data["mechanism"]["springs"][1]["force_table"] == {"deflection": pytest.approx([0.0, 0.05]),
                                                               "force": [0.0, 10000.0]}


def test_a_proximity_table_keeps_its_axes_order(tmp_path):
    doc = tomlkit.parse(ATMOSPHERE.read_text())
    doc["aerodynamics"]["proximity"] = {"axes": ["gap", "theta3"], "csv": "prox.csv"}
    (tmp_path / "prox.csv").write_text("theta3 [deg],gap [m],CN [-]\n0,0,0.1\n0,1,0\n10,0,0.2\n10,1,0\n")
    path = tmp_path / "p.toml"
    path.write_text(tomlkit.dumps(doc))
    prox = problem_data(designer.load_problem(path))["aerodynamics"]["proximity"]
    assert prox["gap"] == [0.0, 1.0] and prox["theta3"] == [0.0, 10.0]
    assert prox["CN"] == [[0.1, 0.2], [0.0, 0.0]]  # CN[gap][theta3]


def test_design_toml_writes_the_table_out(tmp_path):
    """design.toml lives in a results folder: it holds the numbers, not
    the CSV's name, and reloads to the same problem."""
    table = _strapon_table(designer.load_problem(ATMOSPHERE))
    problem = designer.load_problem(_with_csv_table(tmp_path, _long_form(table)))
    text = design_toml(problem, {})
    assert "csv" not in tomlkit.parse(text)["aerodynamics"]["strapons"]["table"]
    (tmp_path / "elsewhere").mkdir()
    out = tmp_path / "elsewhere" / "design.toml"
    out.write_text(text)
    assert _strapon_table(designer.load_problem(out)) == table


@pytest.mark.parametrize("csv_text, words", [
    (None, "no such file"),
    ("alpha,beta [deg],CN [-]\n0,0,0\n", "is not 'name [unit]'"),
    ("alpha [m],beta [deg],CN [-]\n0,0,0\n", "column 'alpha' is in [m], not a unit of angle"),
    ("alpha [deg],beta [deg],CN [-]\n0,0,0\n5,0,abc\n", "strapons.csv line 3: CN = 'abc' is not a number"),
    ("alpha [deg],beta [deg],CN [-]\n0,0,0\n5,0,1\n0,5,1\n", "3 rows for a grid of 2 x 2 = 4 points"),
    ("alpha [deg],beta [deg],CN [-]\n0,0,0\n0,0,1\n", "2 rows for a grid of 1 x 1 = 1 points"),
    ("alpha [deg],beta [deg],CN [-]\n0,0,0\n0,5,0\n5,0,0\n0,0,1\n",
     "line 5: the point alpha = 0, beta = 0 is given twice"),
    ("alpha [deg],beta [deg],CN [-],Cq [-]\n0,0,0,0\n", "column 'Cq' is not one of"),
    ("alpha [deg],beta [deg],CN [-]\n0,0\n", "line 2: 2 cells, the header has 3"),
], ids=["missing", "no unit", "wrong unit", "not a number", "grid hole", "too many", "twice", "unknown column",
         "short row"])
def test_bad_files_name_the_key_the_file_and_the_line(tmp_path, csv_text, words):
    path = _with_csv_table(tmp_path, csv_text or "", name="strapons.csv")
    if csv_text is None:
        (tmp_path / "strapons.csv").unlink()
    with pytest.raises(ProblemError) as err:
        designer.load_problem(path)
    assert err.value.path == "aerodynamics.strapons.table.csv"
    assert words in str(err.value)


def test_a_csv_where_no_table_stands_exits_2(tmp_path):
    doc = tomlkit.parse((PROBLEMS / "config-a-example1-case1.toml").read_text())
    doc["mechanism"]["thrusters"][1]["burn"] = {"csv": "burn.csv"}  # not a table that may be a CSV
    path = tmp_path / "p.toml"
    path.write_text(tomlkit.dumps(doc))
    run = subprocess.run([sys.executable, "-m", "designer", "check", str(path)], capture_output=True, text=True)
    assert run.returncode == 2 and "Traceback" not in run.stderr
    assert "mechanism.thrusters[1].burn.csv" in run.stderr
