"""The design NLP's assembled constraint Jacobian equals CasADi's own.

designer.design.jacobian cuts the constraint graph at its mapped model
calls and applies the chain rule by hand (the glue's partial Jacobians,
each call's block diagonal, the inputs' Jacobian). A call left out of the
cut, a block multiplied on the wrong side or rows put back in the wrong
order would leave IPOPT's constraint values right and its derivatives
wrong: it would converge slowly, or to a point that is not a KKT point.
So the assembled Jacobian is compared with CasADi's automatic
differentiation of the same graph, at the NLP's start and at a perturbed
point; both evaluate the same expressions in another order, so they must
agree to rounding (1e-10 of the largest entry).
"""

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from designer.design.jacobian import sparse_jacobian
from designer.design.nlp import DesignNLP
from designer.problem import scenarios as scenario_mod
from designer.problem.load import load_problem
from designer.problem.paths import numeric_leaves, problem_data

PROBLEMS = Path(__file__).resolve().parents[2] / "problems"


def _nlp(name: str, intervals: int) -> DesignNLP:
    problem = load_problem(PROBLEMS / f"{name}.toml")
    leaves = numeric_leaves(problem_data(problem))
    start = {v.name: (v.initial if v.initial is not None else leaves[v.name])
             for v in problem.design.variables}
    return DesignNLP(problem, scenario_mod.expand(problem), start, intervals)


@pytest.mark.parametrize("name, intervals", [("config-a-spring-design", 8),
                                             ("six-strapon-spring-design", 6)])
def test_assembled_jacobian_matches_automatic_differentiation(name, intervals):
    nlp = _nlp(name, intervals)
    opti = nlp.opti
    assert nlp.jac_g is not None  # limited-memory designs use the assembled Jacobian
    reference = ca.Function("reference", [opti.x, opti.p],
                            [ca.jacobian(opti.g, opti.x), ca.jacobian(opti.g, opti.p)])
    x0 = np.asarray(opti.debug.value(opti.x, opti.initial()), dtype=float).ravel()
    p0 = np.full(opti.p.numel(), 0.05)
    rng = np.random.default_rng(11)
    for x in (x0, x0 * (1 + 0.01 * rng.normal(size=x0.size))):
        for got, want in zip(nlp.jac_g(x, p0), reference(x, p0)):
            assert got.shape == want.shape
            scale = max(np.abs(np.asarray(want.nonzeros())).max(initial=0.0), 1.0)  # sparse: 16,556 x 12,364 for six
            assert np.abs(np.asarray((got - want).nonzeros())).max(initial=0.0) <= 1e-10 * scale


def test_sparse_jacobian_puts_wide_rows_back_in_place():
    # rows 1 and 3 depend on every variable (wider than WIDE_ROW), the others on one
    x = ca.SX.sym("x", 12)
    expr = ca.vertcat(ca.sin(x[0]), ca.sum1(x**2), x[5] * x[6], ca.exp(ca.sum1(x)), x[11] ** 3)
    want = ca.Function("want", [x], [ca.jacobian(expr, x)])
    got = ca.Function("got", [x], [sparse_jacobian(expr, x)])
    point = np.linspace(-0.5, 0.7, 12)
    assert np.array_equal(np.asarray(got(point).full()), np.asarray(want(point).full()))
