"""The problem's numbers as one parameter vector, addressed by key path.

Every numeric leaf of a problem (``core.mass``, ``strapons.inertia.1``,
``mechanism.springs.0.stiffness``, ``mechanism.thrusters.1.burn.0``, ...) is
one entry of the vector ``p``. The symbolic model is built on a CasADi
symbol of that vector, so one compiled function serves every value of it:
simulation, batch sweeps, scenarios and design variables (which are simply
entries of ``p`` that the optimiser chooses).

Paths are dotted with 0-based indices into arrays (docs/conventions.md §4).
Structural integers (``strapons.count``, ``strapons.separating``) are not
parameters: they change the model's shape.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable
from typing import Any

from designer.problem.vehicle import MECHANISM_KEYS

STRUCTURAL = {"strapons.count", "strapons.separating"}
# sections that say what to do with the physics, not what the physics is
NOT_PARAMETERS = {"design", "scenarios", "envelope", "dispersions"}


def numeric_leaves(data: Any, prefix: str = "") -> dict[str, float]:
    """All numeric leaves of a nested dict/list, by dotted path, in order."""
    out: dict[str, float] = {}
    items: Iterable[tuple[Any, Any]]
    if isinstance(data, dict):
        items = data.items()
    elif isinstance(data, (list, tuple)):
        items = ((str(i), v) for i, v in enumerate(data))
    else:
        return out
    for key, value in items:
        path = f"{prefix}.{key}" if prefix else str(key)
        if path in STRUCTURAL or path in NOT_PARAMETERS:
            continue
        if isinstance(value, bool):
            continue
        if isinstance(value, (int, float)):
            out[path] = float(value)
        else:
            out.update(numeric_leaves(value, path))
    return out


def problem_data(problem) -> dict:
    """The problem as a plain dict (the TOML's shape, defaults filled in)."""
    return problem.model_dump(mode="python", exclude_none=True)


def get_path(data: Any, path: str) -> Any:
    """Value at a dotted path (``mechanism.thrusters.1.thrust``)."""
    node = data
    for part in path.split("."):
        if isinstance(node, (list, tuple)):
            node = node[int(part)]
        else:
            node = node[part]
    return node


def set_path(data: dict, path: str, value: Any) -> dict:
    """A deep copy of ``data`` with the value at ``path`` replaced.

    Raises
    ------
    KeyError
        The path does not exist in ``data``.
    """
    out = copy.deepcopy(data)
    parts = path.split(".")
    node: Any = out
    for part in parts[:-1]:
        if isinstance(node, (list, tuple)):
            node = node[int(part)]
        else:
            node = node[part]
    last = parts[-1]
    if isinstance(node, tuple):
        raise KeyError(path)
    if isinstance(node, list):
        node[int(last)] = value
    else:
        if last not in node:
            raise KeyError(path)
        node[last] = value
    return out


def _tuples_to_lists(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _tuples_to_lists(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_tuples_to_lists(v) for v in x]
    return x


def editable_data(problem) -> dict:
    """The problem as a dict that validates again: :func:`problem_data`
    with lists (settable) and without the defaults of the mechanism keys
    that do not belong to its type."""
    data = _tuples_to_lists(problem_data(problem))
    mech = data["mechanism"]
    data["mechanism"] = {k: v for k, v in mech.items() if k in MECHANISM_KEYS[mech["type"]]}
    return data
