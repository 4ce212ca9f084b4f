"""The problem file: its schema, its key paths and its validation.

This layer knows nothing of the model (no CasADi): it turns TOML into a
typed, checked :class:`Problem` whose every number is addressable by key
path (docs/conventions.md, docs/problem-files.md).
"""

from designer.problem.load import load_problem, problem_from_dict
from designer.problem.schema import Problem

__all__ = ["Problem", "load_problem", "problem_from_dict"]
