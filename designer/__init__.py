"""designer: design and verification of strap-on booster separation systems.

The physics is Lochan, Adimurthy & Kumar, "Separation Dynamics of Strap-On
Boosters"; its conventions (frames, signs, units, key paths,
outputs, exit codes) are docs/conventions.md.

>>> import designer
>>> problem = designer.load_problem("problems/config-a-example1-case1.toml")
>>> result = designer.simulate(problem)
>>> result.summary["outcome"]
'clear'
"""

from designer.errors import ProblemError, SolverError
from designer.problem import Problem, load_problem, problem_from_dict
from designer.version import __version__

__all__ = ["ComparisonResult", "DesignResult", "EnvelopeResult", "MonteCarloResult", "Problem",
           "ProblemError", "ReliableDesign", "SimulationResult", "SolverError", "__version__", "compare",
           "envelope", "load_problem", "montecarlo", "problem_from_dict", "reliable_solve", "report",
           "simulate", "solve"]

_LAZY = {"simulate": "designer.simulation.run", "SimulationResult": "designer.simulation.run",
         "solve": "designer.design.solve", "DesignResult": "designer.design.solve",
         "envelope": "designer.studies.envelope", "EnvelopeResult": "designer.studies.envelope",
         "compare": "designer.studies.compare", "ComparisonResult": "designer.studies.compare",
         "montecarlo": "designer.studies.montecarlo", "MonteCarloResult": "designer.studies.montecarlo",
         "report": "designer.reports.html", "reliable_solve": "designer.studies.reliability",
         "ReliableDesign": "designer.studies.reliability"}
"""Public names imported on first use: ``designer check`` needs only the
problem layer, not CasADi, the design solver, Dask or matplotlib."""


def __dir__() -> list[str]:
    """The public names, the lazy ones included (``dir(designer)``)."""
    return sorted(set(globals()) | set(__all__))


def __getattr__(name: str):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'designer' has no attribute {name!r}")
