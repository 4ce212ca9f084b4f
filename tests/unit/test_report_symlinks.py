"""``designer report`` reads only regular files of the results folder
(issue 15 item 4): a symlink named like a result, or a figure linked to any
file of the machine, is neither rendered nor embedded."""

from __future__ import annotations

import base64
import shutil
from pathlib import Path

import designer

REPO = Path(__file__).resolve().parents[2]
SECRET = "s3cret-line-that-must-not-leak"


def _folder(tmp_path: Path, name: str) -> Path:
    folder = tmp_path / name
    shutil.copytree(REPO / "results" / name, folder)
    return folder


def test_symlinked_comparison_is_not_rendered(tmp_path):
    secret = tmp_path / "passwd"
    secret.write_text('{"designs": [{"name": "%s", "scenarios": []}]}\n' % SECRET)
    folder = _folder(tmp_path, "comparison-example1")
    (folder / "comparison.json").unlink()
    (folder / "comparison.json").symlink_to(secret)
    page = designer.report(folder).read_text(encoding="utf-8")
    assert SECRET not in page
    assert "comparison.csv" in page  # the regular files still are


def test_symlinked_figure_is_not_embedded(tmp_path):
    secret = tmp_path / "key.png"
    secret.write_bytes(SECRET.encode())
    folder = _folder(tmp_path, "config-a-example1-case1")
    (folder / "stolen.png").symlink_to(secret)
    page = designer.report(folder).read_text(encoding="utf-8")
    assert base64.b64encode(SECRET.encode()).decode()[:24] not in page
    assert "stolen.png" not in page


def test_symlinked_result_document_is_no_result(tmp_path):
    real = _folder(tmp_path, "config-a-example1-case1")
    folder = tmp_path / "links"
    folder.mkdir()
    (folder / "summary.json").symlink_to(real / "summary.json")
    try:
        designer.report(folder)
    except FileNotFoundError as exc:
        assert "no result of designer here" in str(exc)
    else:
        raise AssertionError("a symlinked summary.json was taken for a result")
    assert not (folder / "report.html").exists()
