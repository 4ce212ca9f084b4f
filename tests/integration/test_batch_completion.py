"""The completion test of the batch evaluator agrees with the simulator's
(docs/conventions.md §3, "When a separation is complete")."""

from __future__ import annotations

import numpy as np

from designer import load_problem, simulate
from designer.batch.completion import inconclusive
from designer.batch.evaluator import BatchEvaluator
from tests.conftest import PROBLEMS


def _batch(case: int, durations):
    problem = load_problem(PROBLEMS / f"config-a-example1-case{case}.toml")
    ev = BatchEvaluator(problem, ["zone"], passage=True)
    P = ev.parameter_matrix({"problem.duration": np.asarray(durations)})
    res = ev.evaluate(P, step=0.0125)
    return problem, res, inconclusive(ev, P, res)


def test_cut_windows_are_inconclusive_in_the_batch_as_in_the_simulator():
    """Example 1 cases 1 and 2, their windows cut to 0.5 and 0.4 s (still
    closing) and whole (1.5 s): the cut ones are clear in their windows but
    inconclusive, the whole case 1 is clear (complete) and the whole case
    2 a collision (not tested) — each the simulator's verdict."""
    for case, cut in ((1, 0.5), (2, 0.4)):
        problem, res, flags = _batch(case, [cut, 1.5])
        assert not res.collision[0] and flags[0]
        assert not flags[1]
        assert res.collision[1] == (case == 2)
        for k, duration in enumerate((cut, 1.5)):
            s = simulate(problem, values={"problem.duration": duration}, estimate_error=False).summary
            expected = "collision" if res.collision[k] else ("inconclusive" if flags[k] else "clear")
            assert s["outcome"] == expected == res.case(k)["outcome"]
