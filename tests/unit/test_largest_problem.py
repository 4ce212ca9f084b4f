"""The largest problem the limits allow runs (issue 16 item 3): the largest
ring, the longest window and the finest output grid together.

Measured on the 2-core test machine (warm compile cache): simulate 15 s,
save 3 s, peak resident memory 0.9 GB; the first compile of the 12-strap-on
model adds about 7 s (25 s before the DOP853 step called its right-hand
side). The docs (docs/problem-files.md, Limits) state these.
"""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

import designer
from designer.errors import ProblemError
from designer.problem import limits
from designer.problem.load import problem_from_dict

REPO = Path(__file__).resolve().parents[2]


def largest() -> dict:
    """Configuration A, Example 1, case 1 with 12 strap-ons on the tightest
    ring they fit (centre spacing = d + 0.1 m), a 60 s window and 20,000
    output steps; the zone criterion (one clearance per strap-on)."""
    data = tomllib.loads((REPO / "problems" / "config-a-example1-case1.toml").read_text())
    n = int(limits.STRAPONS.value)
    data["problem"]["name"] = "largest"
    data["problem"]["duration"] = limits.TIME.value
    data["problem"]["output_step"] = limits.TIME.value / limits.OUTPUT_SAMPLES.value
    data["strapons"]["count"] = n
    data["strapons"]["radius"] = (data["strapons"]["diameter"] + 0.1) / (2 * math.sin(math.pi / n))
    data["clearance"]["criteria"] = ["zone"]
    return data


def test_one_step_past_each_limit_is_refused():
    for key, value, path in [
        (("strapons", "count"), int(limits.STRAPONS.value) + 1, "strapons.count"),
        (("problem", "duration"), limits.TIME.value * 1.001, "problem.duration"),
        (("problem", "output_step"), limits.TIME.value / limits.OUTPUT_SAMPLES.value * 0.999,
         "problem.output_step"),
    ]:
        data = copy.deepcopy(largest())
        data[key[0]][key[1]] = value
        with pytest.raises(ProblemError) as info:
            problem_from_dict(data)
        assert info.value.path == path


def test_the_largest_problem_simulates(tmp_path):
    problem = problem_from_dict(largest())
    result = designer.simulate(problem)
    n = problem.strapons.count
    assert len(result.times) == int(limits.OUTPUT_SAMPLES.value) + 1
    assert result.trajectory.shape == (len(result.times), n + 1, 12)
    assert np.all(np.isfinite(result.trajectory))
    # the ring is symmetric (identical strap-ons evenly spaced, an
    # axisymmetric core held still): every strap-on sees the same minimum
    # zone clearance, to the integration error
    mins = [s["min_clearance"]["zone"] for s in result.summary["strapons"]]
    error = result.summary["integration"]["position_error_estimate_m"]
    assert max(mins) - min(mins) <= max(10 * error, 1e-9)
    written = result.save(tmp_path, figures=False)
    lines = (tmp_path / "trajectory.csv").read_text().count("\n")
    assert lines == 1 + len(result.times) * (n + 1)
    assert {p.name for p in written} == {"summary.json", "trajectory.csv"}
