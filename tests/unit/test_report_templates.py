"""The report's markup lives in its Jinja2 templates, which ship with the
package (issue 28 §5): Python in designer/reports shapes the numbers only."""

from __future__ import annotations

import ast
import fnmatch
import re
import tomllib
from pathlib import Path

import jinja2

from designer.reports import html

REPO = Path(__file__).resolve().parents[2]
REPORTS = REPO / "designer" / "reports"
TAG = re.compile(r"</?(html|head|body|header|main|nav|section|h[1-6]|p|table|thead|tbody|tr|th|td|ul|li|"
                 r"figure|figcaption|img|pre|code|details|summary|div|span|a|style)\b[^>]*>")


def test_the_templates_are_package_data():
    """A non-editable install (``pip install .``) ships every template and
    the style sheet."""
    config = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    patterns = config["tool"]["setuptools"]["package-data"]["designer.reports"]
    files = sorted(p.name for p in REPORTS.iterdir() if p.suffix in (".j2", ".css"))
    assert "page.html.j2" in files and "macros.html.j2" in files and "report.css" in files
    for name in files:
        assert any(fnmatch.fnmatch(name, pattern) for pattern in patterns), name


def test_every_kind_has_its_template():
    """Each kind of result has a body template, and every template compiles."""
    for kind in html.KINDS:
        source = (REPORTS / f"{kind.key}.html.j2").read_text(encoding="utf-8")
        assert "{%- macro body(d) -%}" in source, kind.key
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(REPORTS), autoescape=True)
    for path in sorted(REPORTS.glob("*.html.j2")):
        env.get_template(path.name)  # a syntax error raises


def test_no_markup_in_python_strings():
    """No string literal of the report's Python modules holds an HTML tag."""
    for path in sorted(REPORTS.glob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        docstrings = {id(n.body[0].value) for n in ast.walk(tree)
                      if isinstance(n, (ast.Module, ast.FunctionDef, ast.ClassDef)) and n.body
                      and isinstance(n.body[0], ast.Expr) and isinstance(n.body[0].value, ast.Constant)}
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
                assert not TAG.search(node.value), (path.name, node.lineno, node.value[:60])
            if isinstance(node, ast.JoinedStr):
                text = "".join(v.value for v in node.values if isinstance(v, ast.Constant))
                assert not TAG.search(text), (path.name, node.lineno)


def test_html_module_is_small():
    assert len((REPORTS / "html.py").read_text(encoding="utf-8").splitlines()) < 400
