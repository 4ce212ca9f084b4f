"""Tables in CSV files beside the problem file (docs/problem-files.md,
"Tables in CSV files").

Wind-tunnel coefficients, thrust-time curves and spring force tables come
as spreadsheets. A table of the problem file may name one instead of
holding its numbers::

    [aerodynamics.strapons.table]
    csv = "strapon-coefficients.csv"     # relative to the problem file

The file's first line that is not a comment (``#``) is its header: one
cell per column, each ``name [unit]`` (``alpha [deg]``, ``CN [-]``). The
rows are numbers. A gridded table (coefficients over α and β, proximity
increments over gap, axial offset and tilts) is given long: one row per
grid point, in any order, every point of the grid exactly once. A curve
(time, factor) or a force table (deflection, force) is given in order.

Units are checked against what each column is, and converted when they
are another unit of the same kind (``rad`` for ``deg``, ``mm`` for ``m``,
``ms`` for ``s``, ``kN`` for ``N``): a column in the wrong kind of unit,
or without one, is refused. The table is then written into the problem as
if it had been typed (:func:`inline_csv_tables`), so everything downstream
(the model, studies, the files a run writes) sees one problem; the
location of each CSV table is kept for the files that copy the problem's
text (``design.toml``), which inline it.
"""

from __future__ import annotations

import csv
import io
import math
import re
from pathlib import Path
from typing import Any

from designer.errors import ProblemError
from designer.problem import limits

UNITS = {
    "angle": {"deg": 1.0, "rad": 180.0 / math.pi},
    "length": {"m": 1.0, "mm": 1e-3},
    "time": {"s": 1.0, "ms": 1e-3},
    "force": {"N": 1.0, "kN": 1e3},
    "ratio": {"-": 1.0, "1": 1.0},
}
"""Accepted units per kind, with their factor to the problem file's unit."""

_COEFFICIENTS = {c: "ratio" for c in ("CA", "CY", "CN", "Cl", "Cm", "Cn")}

# where a CSV table may stand: (key-path pattern, axis columns (name -> kind),
# value columns (name -> kind), the problem's key of each column, gridded)
_KINDS = [
    (r"aerodynamics\.(core|strapons)\.table", {"alpha": "angle", "beta": "angle"}, _COEFFICIENTS,
     {"alpha": "alpha_deg", "beta": "beta_deg"}, True),
    (r"aerodynamics\.proximity", {"gap": "length", "axial": "length", "theta2": "angle", "theta3": "angle"},
     _COEFFICIENTS, {}, True),
    (r"core\.thrust_curve|strapons\.thrust\.curve|mechanism\.thrusters\.\d+\.curve", {"time": "time"},
     {"factor": "ratio"}, {}, False),
    (r"mechanism\.springs\.\d+\.force_table", {"deflection": "length"}, {"force": "force"}, {}, False),
]

_HEADER = re.compile(r"^\s*([A-Za-z][A-Za-z0-9_]*)\s*\[\s*([^\]]*?)\s*\]\s*$")


def inline_csv_tables(data: Any, base: Path | None, source: str) -> tuple[Any, dict[str, str]]:
    """``data`` with every ``csv = "file"`` table replaced by its numbers.

    Parameters
    ----------
    data : dict
        The problem file's tables, as read.
    base : Path or None
        The folder relative CSV names are found in (the problem file's);
        None: the current folder.
    source : str
        The problem file, for messages.

    Returns
    -------
    data : dict
        A copy with the tables inlined (``data`` itself when none names a file).
    files : dict
        Key path of each inlined table -> the CSV file it came from.

    Raises
    ------
    ProblemError
        A CSV table where none may stand, a missing or unreadable file, a
        header without units or in the wrong unit, a cell that is not a
        number, a grid with a point missing or twice; the key path is the
        table's ``csv`` key, the message names the file and its line.
    """
    found = list(_csv_tables(data, ""))
    if not found:
        return data, {}
    import copy

    data = copy.deepcopy(data)
    files = {}
    for path, table in found:
        kind = next((k for k in _KINDS if re.fullmatch(k[0], path)), None)
        where = re.sub(r"\.(\d+)", r"[\1]", path) + ".csv"  # the messages' form: mechanism.thrusters[1]
        if kind is None:
            raise ProblemError(where, "a CSV file can give an aerodynamic coefficient table, the proximity "
                                      "increments, a thrust-time curve or a spring force table, not this "
                                      "table (docs/problem-files.md)", source)
        name = table["csv"]
        if not isinstance(name, str) or not name.strip():
            raise ProblemError(where, f"must be the name of a CSV file (got {name!r})", source)
        file = Path(name) if Path(name).is_absolute() else (base or Path.cwd()) / name
        columns, rows = _read(file, where, source)
        node = _node(data, path)
        del node["csv"]
        _, axes, values, keys, gridded = kind
        node.update(_gridded(columns, rows, axes, values, keys, node, file, where, source) if gridded
                    else _ordered(columns, rows, axes, values, file, where, source))
        files[path] = str(file)
    return data, files


def _csv_tables(node: Any, path: str):
    """(key path, table) of every table holding a ``csv`` key."""
    if isinstance(node, dict):
        if "csv" in node and path:
            yield path, node
        for k, v in node.items():
            if isinstance(v, (dict, list)):
                yield from _csv_tables(v, f"{path}.{k}" if path else str(k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _csv_tables(v, f"{path}.{i}")


def _node(data: dict, path: str) -> dict:
    node: Any = data
    for part in path.split("."):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return node


def _read(file: Path, where: str, source: str) -> tuple[list[tuple[str, str, int]], list[tuple[int, list[float]]]]:
    """The header's (name, unit, column) and the numeric rows (line, values)."""
    try:
        if not file.is_file():
            raise ProblemError(where, f"{file}: no such file (a relative name is taken from the problem "
                                      "file's folder)", source)
        if file.stat().st_size > limits.FILE_BYTES.value:
            raise ProblemError(where, f"{file}: the file has " + limits.too_many(file.stat().st_size,
                                                                                limits.FILE_BYTES), source)
        text = file.read_text(encoding="utf-8")
    except OSError as exc:
        raise ProblemError(where, f"{file}: cannot read it ({exc.strerror})", source) from None
    except UnicodeDecodeError:
        raise ProblemError(where, f"{file}: not UTF-8 text", source) from None
    header = None
    rows = []
    for line_no, cells in enumerate(csv.reader(io.StringIO(text)), start=1):
        if not cells or not "".join(cells).strip() or cells[0].lstrip().startswith("#"):
            continue
        if header is None:
            header = []
            for i, cell in enumerate(cells):
                m = _HEADER.match(cell)
                if m is None:
                    raise ProblemError(where, f"{file.name} line {line_no}: header cell {cell.strip()!r} "
                                              "is not 'name [unit]' (e.g. 'alpha [deg]', 'CN [-]')", source)
                header.append((m.group(1), m.group(2), i))
            continue
        if len(cells) != len(header):
            raise ProblemError(where, f"{file.name} line {line_no}: {len(cells)} cells, the header has "
                                      f"{len(header)}", source)
        values = []
        for (name, _, _), cell in zip(header, cells):
            try:
                v = float(cell)
            except ValueError:
                raise ProblemError(where, f"{file.name} line {line_no}: {name} = {cell.strip()!r} is not a "
                                          "number", source) from None
            if not math.isfinite(v):
                raise ProblemError(where, f"{file.name} line {line_no}: {name} = {cell.strip()} is not a "
                                          "finite number", source)
            values.append(v)
        rows.append((line_no, values))
    if header is None or not rows:
        raise ProblemError(where, f"{file.name}: no {'header' if header is None else 'rows'}", source)
    return header, rows


def _columns(header, axes: dict, values: dict, file: Path, where: str, source: str) -> dict[str, tuple[int, float]]:
    """Column name -> (index, factor to the problem's unit), units checked."""
    out = {}
    for name, unit, i in header:
        kind = axes.get(name) or values.get(name)
        if kind is None:
            known = ", ".join([*axes, *values])
            raise ProblemError(where, f"{file.name}: column '{name}' is not one of {known}", source)
        if name in out:
            raise ProblemError(where, f"{file.name}: column '{name}' appears twice", source)
        factors = UNITS[kind]
        if unit not in factors:
            raise ProblemError(where, f"{file.name}: column '{name}' is in [{unit}], not a unit of "
                                      f"{kind} ({', '.join(factors)})", source)
        out[name] = (i, factors[unit])
    return out


def _ordered(header, rows, axes, values, file, where, source) -> dict:
    """A curve or force table: its columns as lists, in the file's order,
    the axis strictly increasing."""
    cols = _columns(header, axes, values, file, where, source)
    missing = [n for n in [*axes, *values] if n not in cols]
    if missing:
        raise ProblemError(where, f"{file.name}: no column '{missing[0]}'", source)
    out = {name: [r[1][i] * f for r in rows] for name, (i, f) in cols.items()}
    (axis,) = axes
    for (line, _), a, b in zip(rows[1:], out[axis], out[axis][1:]):
        if not b > a:
            raise ProblemError(where, f"{file.name} line {line}: {axis} {b:g} does not increase from {a:g}",
                               source)
    return out


def _gridded(header, rows, axes, values, keys, node, file, where, source) -> dict:
    """A gridded table from its long form: the axes' breakpoints (sorted,
    unique), each coefficient nested over them in the axes' order (the
    table's ``axes`` when it gives them, else the file's column order)."""
    cols = _columns(header, axes, values, file, where, source)
    axis_names = [n for n in cols if n in axes]
    if "axes" in node:  # a proximity table names its nesting order
        order = list(node["axes"]) if isinstance(node["axes"], list) else []
        if sorted(order) != sorted(axis_names):
            raise ProblemError(where, f"{file.name}: its axis columns {axis_names} are not the table's axes "
                                      f"{order}", source)
        axis_names = order
    elif keys:  # a coefficient table has both axes, alpha first
        axis_names = [n for n in keys if n in cols]
        if len(axis_names) != len(keys):
            raise ProblemError(where, f"{file.name}: needs the columns {', '.join(keys)}", source)
    else:
        node["axes"] = axis_names
    coefficient_names = [n for n in cols if n in values]
    if not axis_names or not coefficient_names:
        raise ProblemError(where, f"{file.name}: needs axis columns and at least one coefficient column",
                           source)
    breakpoints = {a: sorted({r[1][cols[a][0]] * cols[a][1] for r in rows}) for a in axis_names}
    shape = [len(breakpoints[a]) for a in axis_names]
    size = math.prod(shape)
    if len(rows) != size:
        raise ProblemError(where, f"{file.name}: {len(rows)} rows for a grid of "
                                  f"{' x '.join(map(str, shape))} = {size} points: every combination of the "
                                  "axes' values must be given exactly once", source)
    grids: dict[str, Any] = {c: _nested(shape) for c in coefficient_names}
    seen = set()
    for line, r in rows:
        index = tuple(breakpoints[a].index(r[cols[a][0]] * cols[a][1]) for a in axis_names)
        if index in seen:
            at = ", ".join(f"{a} = {breakpoints[a][k]:g}" for a, k in zip(axis_names, index))
            raise ProblemError(where, f"{file.name} line {line}: the point {at} is given twice", source)
        seen.add(index)
        for c in coefficient_names:
            cell: Any = grids[c]
            for k in index[:-1]:
                cell = cell[k]
            cell[index[-1]] = r[cols[c][0]] * cols[c][1]
    out: dict[str, Any] = {keys.get(a, a): breakpoints[a] for a in axis_names}
    out.update(grids)
    return out


def _nested(shape: list[int]) -> list:
    return [0.0] * shape[0] if len(shape) == 1 else [_nested(shape[1:]) for _ in range(shape[0])]


__all__ = ["UNITS", "inline_csv_tables"]
