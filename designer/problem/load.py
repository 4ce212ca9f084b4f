"""Reading a problem: TOML text or a dictionary to a validated :class:`Problem`,
with the first error reported by key path."""

from __future__ import annotations

import tomllib
import typing
from pathlib import Path
from typing import Any

from pydantic import BaseModel, ValidationError

from designer.errors import ProblemError
from designer.problem import limits
from designer.problem import values as value_sets
from designer.problem.checks import check_semantics
from designer.problem.paths import NOT_PARAMETERS, editable_data, numeric_leaves, problem_data, set_path
from designer.problem.schema import Problem
from designer.problem.suggest import did_you_mean, not_a_key
from designer.problem.tables import inline_csv_tables


def load_problem(path: str | Path) -> Problem:
    """Read and validate a problem file.

    Parameters
    ----------
    path : str or Path
        A TOML file following docs/conventions.md §4.

    Returns
    -------
    Problem

    Raises
    ------
    ProblemError
        The file is unreadable, not TOML, or violates the schema; the
        message names the file and the key path.
    """
    path = Path(path)
    source = str(path)
    try:
        if not path.is_file():
            what = "a directory" if path.is_dir() else "missing" if not path.exists() else "special"
            raise ProblemError("", f"not a file ({what}); give a TOML problem file", source)
        size = path.stat().st_size
        if size > limits.FILE_BYTES.value:
            raise ProblemError("", "the file has " + limits.too_many(size, limits.FILE_BYTES),
                               source)
        raw = path.read_bytes()
    except OSError as exc:
        raise ProblemError("", f"cannot read the file ({exc.strerror})", source) from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ProblemError("", f"not UTF-8 text (byte {exc.start} is 0x{raw[exc.start]:02x}); "
                               "TOML files are UTF-8", source) from None
    if not text.strip():
        raise ProblemError("", "the file is empty; a problem needs [problem], [core], "
                               "[strapons] and [mechanism] (docs/problem-files.md)", source)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProblemError("", f"not valid TOML: {exc}", source) from None
    except RecursionError:
        raise ProblemError("", "not a problem file: tables or arrays nested too deeply", source) \
            from None
    return problem_from_dict(data, source=source, base=path.parent)


def problem_from_dict(data: dict, source: str = "<dict>", base: Path | None = None) -> Problem:
    """Validate a problem given as a (TOML-like) dictionary.

    See :func:`load_problem`. ``base`` is the folder of the CSV files its
    tables name (:mod:`designer.problem.tables`; default the current one).
    """
    data, csv_files = inline_csv_tables(data, base, source)
    problem = _validated(data, source)
    problem._csv_tables = csv_files
    # every value a study sets passes the same checks, before any work
    for where, values in (*value_sets.scenario_sets(problem), *value_sets.axis_sets(problem),
                          *value_sets.dispersion_sets(problem, problem.dispersion_spec()),
                          *value_sets.design_sets(problem)):
        with_values(problem, values, where)
    return problem


def _validated(data: Any, source: str) -> Problem:
    """Both validation passes of one problem dictionary."""
    if not isinstance(data, dict):
        raise ProblemError("", "a problem must be a table", source)
    try:
        problem = Problem.model_validate(data)
    except ValidationError as exc:
        raise _first_error(exc, data, source) from None
    problem._source = source
    check_semantics(problem, data)
    return problem


def as_problem(problem) -> Problem:
    """A :class:`Problem`, or the problem file at a path (``str`` or
    ``Path``) loaded and validated: the API's functions take either."""
    if isinstance(problem, (str, Path)):
        return load_problem(problem)
    return problem


def with_values(problem: Problem, values: dict | None, where: str = "values=") -> Problem:
    """The problem's physics with some numbers replaced, validated like a file.

    Parameters
    ----------
    problem : Problem
    values : dict
        Key path (docs/conventions.md §4) -> number in the key's unit, e.g.
        ``{"mechanism.thrusters.1.thrust": 4.5e3}``.
    where : str
        Where the values come from, for messages (``values`` for the API,
        ``scenarios (scenario 2: ...)`` for a study).

    Returns
    -------
    Problem
        Without the study sections (design, scenarios, envelope,
        dispersions).

    Raises
    ------
    ProblemError
        A path that is not a numeric key (with "did you mean"), a value that
        is not a finite number, or values that break a rule of the file; the
        message names the key path and where the values come from.
    """
    values = values or {}
    leaves = numeric_leaves(problem_data(problem))
    data = {k: v for k, v in editable_data(problem).items() if k not in NOT_PARAMETERS}
    base = where.rstrip("=")
    for path, value in values.items():
        if path not in leaves:
            raise ProblemError(base, not_a_key(str(path), leaves), problem.source)
        if not value_sets.is_number(value):
            raise ProblemError(f'{base}."{path}"', f"must be a finite number (got {value!r})",
                               problem.source)
        data = set_path(data, path, float(value))
    if not values:
        return problem
    try:
        out = _validated(data, problem.source)
        out._csv_tables = problem.csv_tables  # its tables still came from those files
        return out
    except ProblemError as exc:
        raise ProblemError(exc.path, f"{exc.message} (the value comes from {where})",
                           problem.source) from None


def format_path(loc: tuple) -> str:
    """``('strapons', 'inertia', 1)`` -> ``strapons.inertia[1]``."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def _clean_loc(loc: tuple, data: Any, keep_last: bool) -> tuple:
    """The part of a pydantic location that names real keys and indices of
    ``data`` (pydantic adds union-branch and validator tags to locations)."""
    out: list[str | int] = []
    node = data
    for n, part in enumerate(loc):
        if isinstance(node, dict) and isinstance(part, str) and part in node:
            out.append(part)
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and 0 <= part < len(node):
            out.append(part)
            node = node[part]
        elif keep_last and n == len(loc) - 1:
            out.append(part)
    return tuple(out)


def _model_at(loc: tuple) -> type[BaseModel] | None:
    """The pydantic model class whose fields live at ``loc`` (for suggestions)."""
    model: Any = Problem
    for part in loc:
        if isinstance(part, int):
            continue
        field = model.model_fields.get(part)
        if field is None:
            return None
        ann = field.annotation
        candidates = [ann, *typing.get_args(ann)]
        nxt = None
        for c in candidates:
            for cc in [c, *typing.get_args(c)]:
                if isinstance(cc, type) and issubclass(cc, BaseModel):
                    nxt = cc
        if nxt is None:
            return None
        model = nxt
    return model


def _first_error(exc: ValidationError, data: dict, source: str) -> ProblemError:
    errors = exc.errors()
    # Report unknown keys and missing keys before type errors they may cause.
    order = {"extra_forbidden": 0, "missing": 1}
    errors.sort(key=lambda e: order.get(e["type"], 2))
    err = errors[0]
    kind = err["type"]
    loc = _clean_loc(err["loc"], data, keep_last=kind == "missing")
    path = format_path(loc)
    if kind == "extra_forbidden":
        parent = _model_at(loc[:-1])
        message = f"unknown key '{loc[-1]}'"
        if parent is not None:
            fields = list(parent.model_fields)
            hint = did_you_mean(str(loc[-1]), fields, cutoff=0.6)
            message += hint or f"; expected one of: {', '.join(fields)}"
    elif kind == "missing" and loc and isinstance(loc[-1], int):  # a short fixed-length list
        message = f"entry {loc[-1]} is missing: the list is too short"
    elif kind == "missing":
        message = "missing required key"
    elif kind == "finite_number":
        message = f"must be a finite number (got {err.get('input')!r})"
    elif kind == "too_long" and err["ctx"]["max_length"] > 3:  # a list, not a vector
        n = len(err["input"]) if hasattr(err.get("input"), "__len__") else "more"
        message = (f"has {n} entries: more than the limit of {err['ctx']['max_length']} "
                   "(docs/problem-files.md, Limits)")
    else:
        message = err["msg"]
        if "input" in err and not isinstance(err["input"], dict):
            message += f" (got {_short(repr(err['input']))})"
        if kind == "less_than_equal":
            message += " (docs/problem-files.md, Limits)"
        if err.get("ctx", {}).get("error") is not None and kind == "value_error":
            message = str(err["ctx"]["error"])
    more = len(errors) - 1
    if more:
        message += f" [and {more} more problem{'s' if more > 1 else ''} in the file]"
    return ProblemError(path, message, source)


def _short(text: str, most: int = 80) -> str:
    """``text`` cut to ``most`` characters (a message quotes the input)."""
    return text if len(text) <= most else text[:most - 4] + " ..."
