"""The documented limits (issue 16; docs/problem-files.md, Limits).

Every case below once hung, exhausted memory or ended in a raw Python
error (issue 16's fuzz campaign); each must now be a
:class:`designer.errors.ProblemError` naming the key path, raised at
validation in milliseconds, before any work.
"""

from __future__ import annotations

import copy
import os
import subprocess
import sys
import time
import tomllib
from pathlib import Path

import pytest

import designer
from designer.errors import ProblemError
from designer.problem import limits
from designer.problem.load import load_problem, problem_from_dict
from designer.simulation import trajectory

REPO = Path(__file__).resolve().parents[2]


def bundled(name: str) -> dict:
    return tomllib.loads((REPO / "problems" / name).read_text(encoding="utf-8"))


THRUSTERS = bundled("config-a-example1-case1.toml")
SPRINGS = bundled("config-a-springs.toml")


def _set(data: dict, path: tuple, value) -> dict:
    data = copy.deepcopy(data)
    node = data
    for part in path[:-1]:
        node = node[part]
    node[path[-1]] = value
    return data


def _tips(n: int) -> list:
    return [{"name": f"t{k}", "strapon_point": [0.0, 0.0, 0.0], "core_point": [0.0, 0.0, 0.0]}
            for k in range(n)]


def _table(n: int) -> dict:
    return {"time": [float(k) * 1e-4 for k in range(n)], "angles_deg": [[0.0, 0.0, 0.0]] * n}


CASES = [
    # (id, base, key path in the data, value, expected error path, words)
    ("tip pairs", THRUSTERS, ("clearance", "tips"), _tips(10_000), "clearance.tips", "limit of 64"),
    ("attitude rows", THRUSTERS, ("core", "attitude_table"), _table(100_000),
     "core.attitude_table.time", "limit of 1000"),
    ("grid 5e5 samples", _set(THRUSTERS, ("problem", "duration"), 50.0),
     ("problem", "output_step"), 1e-4, "problem.output_step", "limit of 20,000"),
    ("grid 1e15 samples", _set(THRUSTERS, ("problem", "duration"), 1e9),
     ("problem", "output_step"), 1e-6, "problem.duration", "60"),
    ("duration 1e308", THRUSTERS, ("problem", "duration"), 1e308, "problem.duration", "60"),
    ("output step 1e-300", THRUSTERS, ("problem", "output_step"), 1e-300, "problem.output_step",
     "limit of 20,000"),
    ("huge release time", THRUSTERS, ("strapons", "release_time"), 1e300,
     "strapons.release_time", "60"),
    ("10,000 thrusters", THRUSTERS, ("mechanism", "thrusters"),
     THRUSTERS["mechanism"]["thrusters"][:1] * 10_000, "mechanism.thrusters", "limit of 16"),
    ("2,000 springs", SPRINGS, ("mechanism", "springs"),
     SPRINGS["mechanism"]["springs"][:1] * 2000, "mechanism.springs", "limit of 16"),
    ("100,000 strap-ons", _set(THRUSTERS, ("strapons", "radius"), 2e4), ("strapons", "count"),
     100_000, "strapons.count", "less than or equal to 12"),
    ("2**63-1 strap-ons", THRUSTERS, ("strapons", "count"), 2 ** 63 - 1, "strapons.count",
     "less than or equal to 12"),
    ("thrust point 1e20 m", THRUSTERS, ("strapons", "thrust", "point"), [1e20, 0.0, 0.0],
     "strapons.thrust.point[0]", "1000"),
    ("spring point 1e308 m", SPRINGS, ("mechanism", "springs", 0, "strapon_point"),
     [1e308, -0.5, 0.0], "mechanism.springs[0].strapon_point[0]", "1000"),
    ("mass 1e30 kg", THRUSTERS, ("core", "mass"), 1e30, "core.mass", "1e+13"),
    ("thrust 1e12 N", THRUSTERS, ("mechanism", "thrusters", 0, "thrust"), 1e12,
     "mechanism.thrusters[0].thrust", "1e+08"),
    ("polynomial force", SPRINGS, ("mechanism", "springs", 0),
     {"core_point": [3.0, 0.5, 0.0], "strapon_point": [3.0, -0.5, 0.0], "compression": 0.05,
      "force_polynomial": [0.0, 1e300]}, "mechanism.springs[0].force_polynomial", "100,000,000"),
    ("scenario product 1e6", THRUSTERS, ("scenarios",),
     {"core.mass": [20000.0] * 1000, "strapons.mass": [2000.0] * 1000}, "scenarios", "1,000"),
    ("montecarlo samples 1e12", bundled("config-a-thruster-montecarlo.toml"),
     ("dispersions", "samples"), 10 ** 12, "dispersions.samples", "1,000,000"),
    ("envelope step 1e-9", bundled("config-a-springs-envelope.toml"), ("envelope", "step"), 1e-9,
     "envelope.step", "steps"),
    ("envelope cases", _set(bundled("config-a-springs-envelope.toml"), ("scenarios",),
                            {"strapons.thrust.magnitude": [float(k) for k in range(200)]}),
     ("envelope", "axes", 0, "points"), 2001, "envelope.axes", "5,000,000"),
    ("distance over a long window", _set(THRUSTERS, ("problem", "duration"), 60.0),
     ("problem", "output_step"), 0.005, "clearance.criteria", "24,000 strap-on samples"),
    ("final gap 1e300 m", bundled("six-strapon-spring-design.toml"),
     ("design", "constraints", "final_radial_gap"), 1e300, "design.constraints.final_radial_gap", "1000"),
    ("design intervals 1e9", bundled("config-a-spring-design.toml"),
     ("design", "transcription", "intervals"), 10 ** 9, "design.transcription.intervals", "1,000"),
    ("design bound 1e308", bundled("config-a-spring-design.toml"),
     ("design", "variables", 0, "upper"), 1e308, None, "design.variables[0].upper"),
]


@pytest.mark.parametrize("name, base, key, value, path, words", CASES, ids=[c[0] for c in CASES])
def test_absurd_sizes_and_magnitudes_are_refused_fast(name, base, key, value, path, words):
    data = _set(base, key, value)
    t0 = time.perf_counter()
    with pytest.raises(ProblemError) as info:
        problem_from_dict(data, source="x.toml")
    elapsed = time.perf_counter() - t0
    err = info.value
    if path is not None:
        assert err.path == path, str(err)
    assert words in str(err), str(err)
    assert elapsed < 2.0, f"validation took {elapsed:.2f} s"  # never the run's work


def test_every_bundled_problem_is_within_the_limits():
    for path in sorted((REPO / "problems").glob("*.toml")):
        load_problem(path)


def test_limits_are_documented():
    # every limit's value appears in the problem-file docs' Limits section
    text = (REPO / "docs" / "problem-files.md").read_text(encoding="utf-8")
    section = text[text.index("## 5. Limits"):]
    for name in dir(limits):
        limit = getattr(limits, name)
        if isinstance(limit, limits.Limit):
            assert f"{limit.value:g}" in section or f"{int(limit.value):,}" in section, name


# --------------------------------------------------------------------------
# byte streams that are not a TOML problem (issue 16 item 2)


def _cli(*args, cwd):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    return subprocess.run([sys.executable, "-m", "designer", *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=120)


STREAMS = {
    "not UTF-8": b"[problem]\nname = \"\xff\xfe\"\n",
    "deep tables": b"x = " + b"[" * 100_000 + b"]" * 100_000 + b"\n",
    "deep inline tables": b"x = " + b"{a = " * 50_000 + b"1" + b"}" * 50_000 + b"\n",
    "empty": b"",
    "only a comment": b"# nothing\n",
    "NUL bytes": b"\x00" * 64,
}


@pytest.mark.parametrize("kind", list(STREAMS))
def test_byte_streams_are_problem_errors(kind, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_bytes(STREAMS[kind])
    with pytest.raises(ProblemError) as info:
        load_problem(f)
    assert info.value.file == str(f)


def test_a_file_past_the_size_limit_is_refused_unread(tmp_path):
    f = tmp_path / "big.toml"
    with open(f, "wb") as fh:  # sparse: no 10 MB written
        fh.truncate(int(limits.FILE_BYTES.value) + 1)
    with pytest.raises(ProblemError) as info:
        load_problem(f)
    assert "10,000,001 bytes" in info.value.message


def test_a_directory_is_a_problem_error(tmp_path):
    with pytest.raises(ProblemError) as info:
        load_problem(tmp_path)
    assert "not a file" in info.value.message


@pytest.mark.parametrize("kind", ["not UTF-8", "deep tables", "empty"])
def test_cli_byte_streams_exit_2_and_write_nothing(kind, tmp_path):
    f = tmp_path / "bad.toml"
    f.write_bytes(STREAMS[kind])
    res = _cli("simulate", str(f), cwd=tmp_path)
    assert res.returncode == 2, res.stderr
    assert "Traceback" not in res.stderr and str(f) in res.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.toml"]


def test_a_run_that_needs_too_many_steps_is_refused():
    # within every limit, but a 1 kg strap-on of 1e-3 kg m^2 under 1e8 N of
    # canted thrust spins up at once: the integrator's steps shrink without
    # end. It hung (killed after 90 s); now the step budget stops it.
    data = copy.deepcopy(THRUSTERS)
    data["strapons"].update(mass=1.0, inertia=[1e-3, 1e-3, 1e-3])
    data["strapons"]["thrust"]["magnitude"] = 1e8
    data["clearance"]["criteria"] = ["zone"]
    problem = problem_from_dict(data, source="x.toml")
    t0 = time.perf_counter()
    with pytest.raises(ProblemError) as info:
        designer.simulate(problem, estimate_error=False)
    assert info.value.path == "problem.duration" and "steps" in info.value.message
    budget = trajectory.STEP_MEMORY // (8 * 8 * 32)  # 32 states: core and two strap-ons
    assert f"{budget:,} steps" in info.value.message
    assert time.perf_counter() - t0 < 60
