"""The point-by-point Jacobian of mapped model functions equals CasADi's own.

designer.design.pointwise gives each mapped call a custom Jacobian built
from the Jacobian of one point; a wrong block, a block put on the wrong
place of the diagonal or a parameter left out would change the NLP's
derivatives but not its values, so IPOPT would only converge slowly or
wrongly. Here both Jacobians are evaluated at random points and must agree
to rounding (1e-10 relative: the same expressions evaluated in another order).
"""

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from designer.design.pointwise import PointFunctions
from designer.problem.load import load_problem
from designer.simulation.trajectory import compiled_model

PROBLEMS = Path(__file__).resolve().parents[2] / "problems"


@pytest.mark.parametrize("name", ["rhs", "disturbance", "deflection"])
def test_custom_jacobian_matches_automatic_differentiation(name):
    cm = compiled_model(load_problem(PROBLEMS / "config-a-springs.toml"))
    model = cm.model
    p_num = np.asarray(model.parameter_vector({}), dtype=float).ravel()
    rows = [model.index["mechanism.springs.0.stiffness"], model.index["mechanism.springs.1.compression"]]
    points = PointFunctions(cm.functions, rows, len(model.paths))
    M = 5
    rng = np.random.default_rng(3)
    mode = np.ones(model.modes.size)
    X = ca.MX.sym("X", model.nx, M)
    T = ca.MX.sym("T", 1, M)
    z = ca.MX.sym("z", len(rows))
    entries = [ca.MX(float(v)) for v in p_num]
    for k, i in enumerate(rows):
        entries[i] = z[k]
    p_sym = ca.vertcat(*entries)
    w = ca.vertcat(ca.vec(X), ca.vec(T), z)
    custom = ca.vec(points.at(name, mode, X, T, p_sym, p_num))
    f = cm.functions[name]
    plain = ca.vec(f.map(M)(X, T, ca.repmat(p_sym, 1, M), ca.repmat(ca.DM(mode), 1, M)))
    both = ca.Function("both", [w], [custom, ca.jacobian(custom, w), plain, ca.jacobian(plain, w)])
    x0 = np.concatenate([rng.normal(scale=0.05, size=model.nx * M), rng.uniform(0, 0.2, M),
                         p_num[rows] * (1 + 0.1 * rng.normal(size=len(rows)))])
    y_c, J_c, y_p, J_p = (np.asarray(ca.DM(v).full()) for v in both(x0))
    assert np.allclose(y_c, y_p, rtol=1e-12, atol=0)
    scale = np.abs(J_p).max()
    assert scale > 0
    assert np.abs(J_c - J_p).max() <= 1e-10 * scale
