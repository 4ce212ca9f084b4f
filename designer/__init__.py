"""designer: design and verification of strap-on booster separation systems.

The physics is Lochan, Adimurthy & Kumar, "Separation Dynamics of Strap-On
Boosters"; the product contract is SPEC.md.

>>> import designer
>>> problem = designer.load_problem("problems/config-a-example1-case1.toml")
>>> result = designer.simulate(problem)
>>> result.summary["outcome"]
'clear'
"""

from designer.errors import ProblemError, SolverError
from designer.problem import Problem, load_problem, problem_from_dict
from designer.design.solve import DesignResult, solve
from designer.envelope import EnvelopeResult, envelope
from designer.simulate import SimulationResult, simulate

__all__ = ["DesignResult", "EnvelopeResult", "Problem", "ProblemError", "SimulationResult",
           "SolverError", "compare", "envelope", "load_problem", "montecarlo", "problem_from_dict",
           "report", "simulate", "solve"]

_LAZY = {"compare": "designer.comparison", "ComparisonResult": "designer.comparison",
         "montecarlo": "designer.monte_carlo", "MonteCarloResult": "designer.monte_carlo",
         "report": "designer.reporting"}


def __getattr__(name):
    # imported on first use: the Monte Carlo engine pulls in Dask, which is slow to import
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'designer' has no attribute {name!r}")
__version__ = "0.1.0"
