"""The polish beside the re-phased NLP (designer.design.side_polish).

The solve keeps the side polish's design in place of its own polish, so
the side polish must be that polish: the same design, the same rounds, to
the last bit, whether it runs in a second process or in this one (a
multistart worker runs it in its own). A polish that fails must say so
(the solve then polishes itself), and one that is not wanted must stop.
The problem is the planted point of tests/integration/test_design_certificate.py:
the bottom thruster at 7 kN, about 1.9 kN above the least level keeping the margin.
"""

from __future__ import annotations

from designer.design.certificate import polish
from designer.design.side_polish import SidePolish
from tests.integration.test_design import one_variable

PATH = "mechanism.thrusters.1.thrust"
START = {PATH: 7.0e3}


def test_second_process_gives_this_process_polish():
    problem = one_variable()
    side = SidePolish(problem, [{}], START, start_objective=0.0)
    assert side._process is not None  # a pytest run can spawn: it really runs apart
    values, rounds = side.result()
    here_values, here_rounds = polish(problem, [{}], START)
    assert values == here_values
    assert [r.objective for r in rounds] == [r.objective for r in here_rounds]
    assert rounds[-1].certified and values[PATH] < START[PATH]
    assert side._process is None  # joined once its result came


def test_failed_polish_returns_none():
    # a scenario key that is no key path: the evaluator raises in the child
    side = SidePolish(one_variable(), [{"no.such.key": 1.0}], START, start_objective=0.0)
    assert side.result() is None


def test_close_stops_a_running_polish():
    side = SidePolish(one_variable(), [{}], START, start_objective=0.0)
    process = side._process
    side.close()
    assert not process.is_alive() and side._process is None
