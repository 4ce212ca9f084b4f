"""The report in a real browser (issue 28 §5), where one is installed
(Debian's ``chromium`` package; skipped otherwise, the parser checks of
test_report_html.py hold everywhere): the page's screenshot is not blank,
and printed, page 1 holds the requirements, not the header alone."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import matplotlib.image
import numpy as np
import pytest

import designer

BUNDLED = Path(__file__).resolve().parents[2] / "results"
BROWSER = next((b for b in ("chromium", "chromium-browser", "google-chrome") if shutil.which(b)), None)

pytestmark = pytest.mark.skipif(BROWSER is None, reason="no headless browser installed")


def _browser(tmp_path: Path, *args: str) -> None:
    subprocess.run([BROWSER, "--headless=new", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                    f"--user-data-dir={tmp_path / 'profile'}", *args],
                   check=True, timeout=120, capture_output=True)


@pytest.fixture(scope="module")
def page(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("browser") / "report.html"
    return designer.report(BUNDLED / "config-a-thruster-design", out=out)


def test_screenshot_is_not_blank(page, tmp_path):
    shot = tmp_path / "shot.png"
    _browser(tmp_path, "--window-size=1100,1400", f"--screenshot={shot}", page.as_uri())
    image = matplotlib.image.imread(shot)[..., :3]
    assert image.shape[:2] == (1400, 1100)
    ink = image.mean(axis=2) < 0.5  # dark pixels: text, rules, figures
    assert ink.mean() > 0.01
    assert ink[:120].any()  # the title at the top
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 50  # more than a few flat colours


@pytest.mark.skipif(shutil.which("pdftotext") is None, reason="no pdftotext (poppler-utils)")
def test_printed_page_one_holds_the_requirements(page, tmp_path):
    pdf = tmp_path / "report.pdf"
    _browser(tmp_path, "--no-pdf-header-footer", f"--print-to-pdf={pdf}", page.as_uri())
    first = subprocess.run(["pdftotext", "-f", "1", "-l", "1", "-layout", str(pdf), "-"],
                           check=True, capture_output=True, text=True, timeout=60).stdout
    assert "config-a-thruster-design" in first and "Requirements" in first
    assert "every requirement met" in first or "FAILED" in first
