"""The report's HTML checked by a parser (issue 28 §5; no headless browser
can be installed here from the package indexes the suite may use): on the
pages of a simulation, a design, an envelope and a Monte Carlo result of
the bundled ``results/``, every element is nested as HTML allows and
closed, every figure is the bytes of a figure file beside the report, every
table has as many cells in each row as it has headers, and every link
resolves. The print style sheet starts the content on page 1 and wraps
wide tables and code."""

from __future__ import annotations

import base64
import re
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlparse

import pytest

import designer

BUNDLED = Path(__file__).resolve().parents[2] / "results"
FOLDERS = {"simulation": "config-a-example1-case1", "design": "config-a-spring-reliability",
           "envelope": "config-a-example2", "montecarlo": "config-a-thruster-montecarlo"}
"""A bundled results folder of each kind (the design one with a reliability
certificate: the most tables)."""

VOID = {"meta", "img", "br", "hr", "link", "input", "wbr", "source"}
PARENTS = {"thead": {"table"}, "tbody": {"table"}, "tr": {"thead", "tbody"}, "th": {"tr"},
           "td": {"tr"}, "li": {"ul", "ol"}, "figcaption": {"figure"}, "summary": {"details"},
           "head": {"html"}, "body": {"html"}, "section": {"main"}, "h2": {"section"}}
"""The only parents each of these elements may have on the page."""
PHRASING = {"p", "h1", "h2", "h3", "th", "td", "li", "figcaption", "summary", "code", "a", "title"}
"""Elements that may hold only text and inline elements."""
INLINE = {"code", "a", "img"}


class Page(HTMLParser):
    """A report parsed: its tables, images, links and ids, with every
    nesting error recorded."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.stack: list[str] = []
        self.errors: list[str] = []
        self.ids: list[str] = []
        self.images: list[dict] = []
        self.links: list[str] = []
        self.tables: list[dict] = []  # {"headers": n, "rows": [n, ...]}
        self.style = ""
        self.doctype = False

    def handle_decl(self, decl):
        self.doctype = decl.lower() == "doctype html"

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        parent = self.stack[-1] if self.stack else None
        if tag in PARENTS and parent not in PARENTS[tag]:
            self.errors.append(f"<{tag}> in <{parent}>")
        if parent in PHRASING and tag not in INLINE:
            self.errors.append(f"<{tag}> in <{parent}>, which holds only phrasing content")
        if "colspan" in a or "rowspan" in a:
            self.errors.append(f"<{tag}> spans cells: the equal-count check would not hold")
        if "id" in a:
            self.ids.append(a["id"])
        if tag == "img":
            self.images.append(a)
        if tag == "a":
            self.links.append(a.get("href", ""))
        if tag == "table":
            self.tables.append({"headers": 0, "rows": []})
        elif tag == "tr" and parent == "tbody":
            self.tables[-1]["rows"].append(0)
        elif tag == "th":
            self.tables[-1]["headers"] += 1
        elif tag == "td":
            self.tables[-1]["rows"][-1] += 1
        if tag not in VOID:
            self.stack.append(tag)

    def handle_startendtag(self, tag, attrs):
        self.errors.append(f"<{tag}/>: self-closing syntax")

    def handle_endtag(self, tag):
        if tag in VOID or not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes {self.stack[-1:] or 'nothing'}")
            return
        self.stack.pop()

    def handle_data(self, data):
        if self.stack and self.stack[-1] == "style":
            self.style += data


def _page(path: Path) -> Page:
    page = Page()
    page.feed(path.read_text(encoding="utf-8"))
    page.close()
    return page


@pytest.fixture(scope="module", params=list(FOLDERS))
def rendered(request, tmp_path_factory) -> tuple[Path, Path, Page]:
    """(results folder, its report, the report parsed), the report written
    beside a copy of the folder's figures so that results/ is untouched."""
    folder = BUNDLED / FOLDERS[request.param]
    out = tmp_path_factory.mktemp(request.param) / "report.html"
    designer.report(folder, out=out)
    return folder, out, _page(out)


def test_the_page_is_well_formed(rendered):
    _, _, page = rendered
    assert page.doctype
    assert page.errors == []
    assert page.stack == []  # every element closed
    assert len(page.ids) == len(set(page.ids))


def test_every_figure_is_a_file_beside_the_report(rendered):
    """Each image is embedded (a data URI, the page points at no file) and
    is byte for byte the figure its caption names; every figure of the
    folder is on the page once."""
    folder, out, page = rendered
    shown = []
    for img in page.images:
        name = re.search(r"\(([^()]+\.(?:png|gif))\)$", img["alt"]).group(1)
        src = img["src"]
        if src.startswith("data:"):
            head, _, data = src.partition(",")
            assert head == {"png": "data:image/png;base64", "gif": "data:image/gif;base64"}[name[-3:]]
            assert base64.b64decode(data, validate=True) == (folder / name).read_bytes(), name
        else:  # a relative file: beside the report
            assert (out.parent / unquote(urlparse(src).path)).is_file(), src
        shown.append(name)
    figures = sorted(p.name for p in folder.iterdir() if p.suffix in (".png", ".gif"))
    assert figures and sorted(shown) == figures


def test_every_table_row_has_a_cell_per_header(rendered):
    _, _, page = rendered
    assert len(page.tables) >= 4  # requirements, the kind's own tables, files
    for k, table in enumerate(page.tables):
        assert table["headers"] > 0 and table["rows"], k
        assert set(table["rows"]) == {table["headers"]}, (k, table)


def test_every_link_resolves(rendered):
    """A fragment names an element of the page, a relative link a file
    beside the report; nothing points at another site."""
    _, out, page = rendered
    assert page.links  # the contents line
    for href in page.links:
        url = urlparse(href)
        assert not url.scheme and not url.netloc, href
        if url.path:
            assert (out.parent / unquote(url.path)).is_file(), href
        if url.fragment:
            assert url.fragment in page.ids, href
    sections = [i for i in page.ids if i != "files"]
    assert {f"#{i}" for i in sections} <= set(page.links)  # every section is in the contents


def _print_rules(css: str) -> dict[str, dict[str, str]]:
    """The rules of the style sheet's ``@media print`` block: selector ->
    {property: value}."""
    block = css[css.index("@media print"):]
    body = block[block.index("{") + 1:block.rindex("}")]
    body = re.sub(r"/\*.*?\*/", "", body, flags=re.S)
    rules: dict[str, dict[str, str]] = {}
    for selectors, declarations in re.findall(r"([^{}]+)\{([^{}]*)\}", body):
        props = dict(tuple(p.strip() for p in d.split(":", 1)) for d in declarations.split(";") if ":" in d)
        for selector in selectors.split(","):
            rules.setdefault(" ".join(selector.split()), {}).update(props)
    return rules


def test_print_starts_on_page_one_and_wraps(rendered):
    """No page break after the header nor before the first section; tables
    of the page's width whose text cells break long words (numbers never);
    code that wraps."""
    _, _, page = rendered
    rules = _print_rules(page.style)
    for selector, props in rules.items():
        if props.get("break-before") in ("page", "always") or props.get("page-break-before") == "always":
            assert re.search(r"section\s*[+~]\s*section$", selector), selector  # never the first
        assert "header" not in selector or "break-after" not in props, selector
    assert "table-layout" in rules["table"] and rules["table"]["width"] == "100%"
    assert rules["td"]["overflow-wrap"] == "anywhere"  # shrinks a column below its longest word
    assert rules["th"]["overflow-wrap"] in ("anywhere", "break-word")
    assert rules["td.num"]["white-space"] == "nowrap"
    assert rules["pre"]["white-space"] == "pre-wrap"
