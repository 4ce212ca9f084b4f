"""The package follows docs/architecture.md: every internal import points to
the same layer or a lower one, there is no import cycle, and function-level
imports only defer heavy optional dependencies.

The listing is read from the source with :mod:`ast`, so the test fails the
moment an upward or cyclic import is written, whether or not it runs.
"""

from __future__ import annotations

import ast
from pathlib import Path

import designer

PACKAGE = Path(designer.__file__).parent

LAYERS = ["errors", "version", "problem", "model", "results", "plots", "native", "criteria",
          "simulation", "batch", "design", "studies", "reports", "__init__", "cli", "examples",
          "illustrative_aerodynamics", "__main__"]
"""Lowest first (docs/architecture.md): a module may import its own layer
and those before it."""

DEFERRED = {"designer.plots"}
"""Internal packages a function may import late: drawing loads matplotlib,
which a run without figures never needs."""


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
        name = ".".join(parts[:-1] if parts[-1] == "__init__" else parts)
        out[name] = path
    return out


def _layer(module: str) -> int:
    parts = module.split(".")
    key = parts[1] if len(parts) > 1 else "__init__"
    return LAYERS.index(key)


def _imports(name: str, path: Path, modules: dict[str, Path]):
    """(target module, line, is_module_level) for every internal import."""
    tree = ast.parse(path.read_text())
    top = {id(n) for n in tree.body}
    for n in tree.body:  # `if TYPE_CHECKING:` and `try:` blocks at module level
        if isinstance(n, (ast.If, ast.Try)):
            top |= {id(m) for m in ast.walk(n)}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module \
                and node.module.split(".")[0] == "designer":
            targets = [f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in modules
                       else node.module for a in node.names]
        elif isinstance(node, ast.Import):
            targets = [a.name for a in node.names if a.name.split(".")[0] == "designer"]
        else:
            continue
        for target in targets:
            if target != name:
                yield target, node.lineno, id(node) in top


def test_every_module_has_a_layer():
    for name in _modules():
        _layer(name)  # raises ValueError for a module outside the drawing


def test_no_upward_imports():
    modules = _modules()
    upward = [f"{name}:{line} imports {target}"
              for name, path in modules.items()
              for target, line, _ in _imports(name, path, modules)
              if _layer(target) > _layer(name)]
    assert upward == []


def test_no_import_cycles():
    modules = _modules()
    graph = {name: {t for t, _, _ in _imports(name, path, modules) if t in modules}
             for name, path in modules.items()}
    # a package's __init__ may re-export its own submodules
    graph = {n: {t for t in ts if not (t.startswith(n + ".") and modules[n].name == "__init__.py")}
             for n, ts in graph.items()}
    state: dict[str, int] = {}
    cycles = []

    def visit(node, trail):
        state[node] = 1
        for nxt in graph[node]:
            if state.get(nxt) == 1:
                cycles.append(trail[trail.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, trail + [nxt])
        state[node] = 2

    for node in graph:
        if node not in state:
            visit(node, [node])
    assert cycles == []


def test_function_level_imports_only_defer():
    """Inside functions, only the drawing package (and, in the CLI, each
    command's own subsystem, so that ``designer check`` loads no solver)."""
    modules = _modules()
    late = [f"{name}:{line} imports {target}"
            for name, path in modules.items()
            for target, line, at_top in _imports(name, path, modules)
            if not at_top and name not in ("designer.cli",)
            and not any(target == d or target.startswith(d + ".") for d in DEFERRED)]
    assert late == []


def test_symbolic_criteria_are_named_alike_in_the_schema():
    """The schema (no CasADi) lists the criteria the batch evaluator can
    sweep; the criteria package decides it from the modules: they agree."""
    from designer.criteria import SYMBOLIC
    from designer.problem.types import SYMBOLIC_CRITERIA

    assert SYMBOLIC == SYMBOLIC_CRITERIA
