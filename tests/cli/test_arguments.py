"""One exit-code rule for the command line (issue 15 items 6, 8, 9;
docs/conventions.md §5): invalid arguments, missing sections and unusable
output paths exit 2 with a message, before any work and writing nothing.

Most cases run :func:`designer.cli.main` in-process (argparse's own errors
are ``SystemExit(2)``); one sample runs the real command to check that no
traceback reaches the user.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from designer import cli
from designer.version import __version__

REPO = Path(__file__).resolve().parents[2]
SIMPLE = REPO / "problems" / "config-a-example1-case1.toml"   # no design, envelope, dispersions
MC = REPO / "problems" / "config-a-thruster-montecarlo.toml"


@pytest.fixture(autouse=True)
def in_tmp(tmp_path, monkeypatch):
    """Every command runs in an empty folder: whatever it writes shows."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


def run(*argv) -> int:
    try:
        return cli.main([str(a) for a in argv])
    except SystemExit as exc:  # argparse
        return int(exc.code)


def written(folder: Path, keep=()) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name not in keep)


@pytest.mark.parametrize("argv", [
    [],
    ["frobnicate"],
    ["check"],
    ["simulate"],
    ["solve"],
    ["envelope"],
    ["compare"],
    ["montecarlo"],
    ["report"],
    ["simulate", SIMPLE, "--no-such-flag"],
    ["montecarlo", MC, "--samples", "0"],
    ["montecarlo", MC, "--samples", "-5"],
    ["montecarlo", MC, "--samples", "ten"],
    ["montecarlo", MC, "--samples", "1e3"],
    ["montecarlo", MC, "--samples", str(10 ** 12)],
    ["montecarlo", MC, "--threads", "0"],
    ["montecarlo", MC, "--workers", "0"],
    ["montecarlo", MC, "--seed", "-1"],
    ["montecarlo", MC, "--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"],
    ["envelope", SIMPLE, "--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"],
    ["envelope", SIMPLE, "--threads", "0"],
    ["envelope", SIMPLE, "--threads", "two"],
], ids=lambda a: " ".join(str(x) for x in a)[-60:] or "none")
def test_bad_arguments_are_usage_errors(argv, in_tmp, capsys):
    assert run(*argv) == 2
    err = capsys.readouterr().err
    assert "usage: designer" in err and "Traceback" not in err
    assert written(in_tmp) == []


def test_version(capsys):
    assert run("--version") == 0
    assert capsys.readouterr().out.strip() == f"designer {__version__}"


@pytest.mark.parametrize("command, section", [
    ("solve", "design"), ("envelope", "envelope"), ("montecarlo", "dispersions")])
def test_missing_section_exits_2(command, section, in_tmp, capsys):
    assert run(command, SIMPLE) == 2
    err = capsys.readouterr().err
    assert f"no [{section}] section" in err and str(SIMPLE) in err
    assert written(in_tmp) == []


@pytest.mark.parametrize("argv", [["check", "."], ["simulate", "missing.toml"],
                                  ["compare", SIMPLE, "missing.toml"]])
def test_files_that_are_not_problems_exit_2(argv, in_tmp, capsys):
    assert run(*argv) == 2
    assert capsys.readouterr().err.startswith("error: ")
    assert written(in_tmp) == []


def test_report_on_a_folder_without_results(in_tmp, capsys):
    (in_tmp / "empty").mkdir()
    assert run("report", "empty") == 2
    err = capsys.readouterr().err
    assert "no result of designer here" in err
    assert written(in_tmp / "empty") == []
    assert run("report", "nowhere") == 2


def test_out_at_an_existing_file(in_tmp, capsys):
    (in_tmp / "taken").write_text("mine\n")
    assert run("simulate", SIMPLE, "--out", "taken") == 2
    assert "is a file, not a folder" in capsys.readouterr().err
    assert (in_tmp / "taken").read_text() == "mine\n"
    assert written(in_tmp) == ["taken"]


def test_out_below_a_file(in_tmp, capsys):
    (in_tmp / "taken").write_text("mine\n")
    assert run("simulate", SIMPLE, "--out", "taken/sub") == 2
    assert "taken is a file, not a folder" in capsys.readouterr().err
    assert written(in_tmp) == ["taken"]


@pytest.mark.skipif(os.geteuid() == 0, reason="root may write into any folder")
def test_out_in_a_read_only_folder(in_tmp, capsys):
    ro = in_tmp / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        assert run("simulate", SIMPLE, "--out", "ro/run") == 2
        assert "is not writable" in capsys.readouterr().err
        assert written(ro) == []
    finally:
        ro.chmod(0o700)


def test_report_out_at_a_folder(in_tmp, capsys):
    (in_tmp / "res").mkdir()
    (in_tmp / "res" / "summary.json").write_text("{}")
    (in_tmp / "page").mkdir()
    assert run("report", "res", "--out", "page") == 2
    assert "is a folder, not a file" in capsys.readouterr().err
    assert written(in_tmp / "page") == []


@pytest.mark.parametrize("name", ["..", ".", "a" * 300])
def test_problem_names_that_leave_results_are_refused(name, in_tmp, capsys):
    text = SIMPLE.read_text(encoding="utf-8").replace(
        'name = "config-a-example1-case1"', f'name = "{name}"')
    (in_tmp / "p.toml").write_text(text)
    assert run("simulate", "p.toml") == 2
    assert "problem.name" in capsys.readouterr().err
    assert written(in_tmp) == ["p.toml"]


def test_cli_sample_has_no_traceback(in_tmp):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    res = subprocess.run([sys.executable, "-m", "designer", "solve", str(SIMPLE)], cwd=in_tmp,
                         env=env, capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert res.stderr.startswith("error: ") and written(in_tmp) == []
