"""Reading a results folder for the report. A results folder is untrusted
input: only its regular files are read (a symlink named comparison.md
could point at any file of the machine)."""

from __future__ import annotations

import json
import os
import stat
import tomllib
from pathlib import Path

from designer.results.files import TIMING_FILE, merge_timings


def regular(path: Path) -> bool:
    """True for a regular file of the results folder itself: not a symlink,
    nor in a symlinked subfolder."""
    try:
        return stat.S_ISREG(os.lstat(path).st_mode) and not path.parent.is_symlink()
    except OSError:
        return False


def read_bytes(path: Path) -> bytes:
    """The bytes of a regular file, refusing a symlink even if one is put
    in its place after :func:`regular` said yes (O_NOFOLLOW).

    Raises
    ------
    FileNotFoundError
        When ``path`` is not a regular file of the folder.
    """
    if not regular(path):
        raise FileNotFoundError(f"{path}: not a regular file of the results folder")
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    with os.fdopen(fd, "rb") as fh:
        if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):
            raise FileNotFoundError(f"{path}: not a regular file")
        return fh.read()


def read_text(path: Path) -> str:
    """The UTF-8 text of a regular file (:func:`read_bytes`)."""
    return read_bytes(path).decode("utf-8")


def read_json(path: Path) -> dict:
    """A JSON document of the folder with its run times (``timing.json``)
    merged back; {} when the file does not exist.

    Raises
    ------
    TypeError
        When the document is not a JSON object.
    ValueError
        When it is not JSON.
    """
    if not regular(path):
        return {}
    doc = json.loads(read_text(path))
    if not isinstance(doc, dict):
        raise TypeError(f"{path.name}: not a JSON object")
    timing = path.parent / TIMING_FILE  # the run times, kept apart from the document
    if regular(timing):
        try:
            times = json.loads(read_text(timing)).get(path.name)
        except (ValueError, AttributeError):
            times = None
        if isinstance(times, dict):
            doc = merge_timings(doc, times)
    return doc


def toml_description(folder: Path) -> str | None:
    """``[problem] description`` of the first problem file in the folder
    (``design.toml``, or a Monte Carlo run's ``worst/*.toml``)."""
    for path in sorted(folder.glob("*.toml")) + sorted(folder.glob("*/*.toml")):
        try:
            desc = tomllib.loads(read_text(path)).get("problem", {}).get("description")
        except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError, AttributeError):
            continue
        if isinstance(desc, str) and desc.strip():
            return desc.strip()
    return None


def listing(folder: Path, skip: Path) -> list[tuple[str, int]]:
    """(relative path, size in bytes) of the folder's regular files,
    subfolders included, hidden files and ``skip`` left out."""
    rows = []
    for path in sorted(folder.rglob("*")):
        rel = path.relative_to(folder)
        if not regular(path) or any(part.startswith(".") for part in rel.parts):
            continue
        if path.resolve() == skip:
            continue
        rows.append((rel.as_posix(), path.stat().st_size))
    return rows
