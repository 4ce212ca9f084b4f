"""The certificate of optimality on the simulator (issue 11, item 3).

The test problem is that of tests/integration/test_design.py: Example 1
case 1 with one design variable, the bottom thruster's level, chosen for
the least total impulse keeping a 0.05 m zone margin. Its optimum is the
least level whose simulated least clearance is the margin (a bisection of
forward simulations finds it independently), and the impulse grows with
the level: a level above it is feasible and improvable.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from scipy.optimize import brentq

import designer
from designer.design.certificate import IMPROVEMENT, certify, polish
from tests.integration.test_design import MARGIN, _min_zone, one_variable

PROBLEMS = Path(__file__).resolve().parents[2] / "problems"

PATH = "mechanism.thrusters.1.thrust"
BURN = 1.5  # s, both thrusters burn over the whole window


def _impulse(level):
    """Two strap-ons, the top thruster at 4 kN and the bottom one at ``level``."""
    return 2 * (4.0e3 + level) * BURN


@pytest.fixture(scope="module")
def threshold():
    return brentq(lambda T: _min_zone(T) - MARGIN, 4.0e3, 8.0e3, xtol=1e-6)


def test_planted_point_above_the_optimum_is_improvable(threshold):
    """At 7 kN (about 1.9 kN above the least level keeping the margin) the
    certificate finds a feasible design at least 0.1 % better, and says so."""
    problem = one_variable()
    cert = certify(problem, [{}], {PATH: 7.0e3})
    assert not cert.certified
    assert cert.best_improvement_found > IMPROVEMENT
    assert cert.objective == pytest.approx(_impulse(7.0e3), rel=1e-12)
    better = cert.values[PATH]
    assert threshold <= better < 7.0e3  # feasible (margin kept exactly) and lower
    assert cert.best_objective == pytest.approx(_impulse(better), rel=1e-12)
    assert cert.evaluations > 3


def test_polish_reaches_the_optimum(threshold):
    """The polish (a local search, then certificates) walks down from the
    planted point to the least level keeping the margin: the search moves
    the design, the last certificate certifies it, its level within 0.1 %
    of the impulse of the bisected threshold (the certificate's own
    resolution) and never below it (the margin is kept exactly)."""
    values, rounds = polish(one_variable(), [{}], {PATH: 7.0e3})
    assert rounds[-1].certified
    first = rounds[0].preceded_by
    assert first["start_objective"] == pytest.approx(_impulse(7.0e3), rel=1e-12)
    assert first["objective"] < first["start_objective"] * (1 - IMPROVEMENT)
    level = values[PATH]
    assert level >= threshold - 1e-6
    assert _impulse(level) <= _impulse(threshold) * (1 + IMPROVEMENT)


def test_solved_optimum_is_certified(threshold):
    """The NLP's verified optimum of the same problem is certified: no
    feasible step improves it by 0.1 %, and design.json says how it was
    checked."""
    s = designer.solve(one_variable()).summary
    assert s["status"] == "optimal" and s["verified"]
    opt = s["optimality"]
    assert opt["certified"] and opt["best_improvement_found"] <= IMPROVEMENT
    assert opt["evaluations"] > 0 and "simulator" in opt["method"]
    assert s["variables"][PATH] == pytest.approx(threshold, abs=1.0)


_PIECES_SCRIPT = """
import json, sys
import designer
from designer.design.evaluate import Evaluator
from designer.problem.scenarios import expand
p = designer.load_problem(sys.argv[1])
e = Evaluator(p, expand(p)).evaluate({v.name: v.upper for v in p.design.variables})
print(json.dumps([[s, k.hex() if isinstance(k, bytes) else k] for s, k in e.pieces]))
"""


def test_objective_pieces_do_not_depend_on_the_hash_seed():
    """The certificate's QP takes the objective's pieces (the peak moment per
    mode) in the order the evaluator lists them; that order must not come
    from a set of bytes, whose iteration order is Python's per-process hash
    seed: it made the six-strap-on polish end 0.05 % apart from run to run.
    Two processes with different seeds list the same pieces in the same
    order."""
    import os
    import subprocess
    import sys

    problem = str(PROBLEMS / "config-a-spring-design.toml")
    out = []
    for seed in ("1", "2"):
        env = {**os.environ, "PYTHONHASHSEED": seed}
        run = subprocess.run([sys.executable, "-c", _PIECES_SCRIPT, problem], env=env,
                             capture_output=True, text=True, check=True)
        out.append(run.stdout.strip().splitlines()[-1])
    assert out[0] == out[1]
    assert len(json.loads(out[0])) > 2  # several modes: an order to get wrong


def test_thruster_optimum_is_reported_as_a_family():
    """The thruster design's optimum is a line (issue 24): moving thrust
    from the top thruster to the bottom one while the bottom one slides
    keeps the impulse (their sum) and both active margins. The
    certificate reports one flat direction, with equal and opposite thrust
    components (to 1e-3 of them) and the position's unit step, and the
    objective within 1e-4 along it."""
    from designer.problem import scenarios as scenario_module
    from designer.problem.paths import numeric_leaves, problem_data
    from tests.conftest import PROBLEMS

    problem = designer.load_problem(PROBLEMS.parent / "results" / "config-a-thruster-design" / "design.toml")
    leaves = numeric_leaves(problem_data(problem))
    values = {v.name: leaves[v.paths[0]] for v in problem.design.variables}
    cert = certify(problem, scenario_module.expand(problem), values)
    assert cert.certified
    assert len(cert.flat_directions) == 1
    d = cert.flat_directions[0]["direction"]
    top, bottom = d["mechanism.thrusters.0.thrust"], d["mechanism.thrusters.1.thrust"]
    assert top == pytest.approx(-bottom, rel=1e-3) and abs(top) > 100.0
    assert abs(d["mechanism.thrusters.1.point.0"]) == pytest.approx(1.0)
    assert max(abs(x) for x in cert.flat_directions[0]["objective_change"]) <= 1e-4
    assert cert.report()["unique"] is False
