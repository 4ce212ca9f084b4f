"""Seeded fuzzing of every bundled problem (issues 15 and 16).

Each mutation breaks one thing of one bundled problem file: a number made a
boolean, a quoted number, NaN, inf or 1e300; a vector one entry too long or
too short; an unknown or misspelt key; a key removed. Every mutation must
give :class:`designer.errors.ProblemError` (never another exception) naming
the key: its error path is the mutated key, or an enclosing table whose
message quotes the key (``scenarios: "core.mass" must hold finite
numbers``), or, for a value a study sets, the physics key it lands on with a
message naming the study key. Removing an optional key may leave a valid
problem; that is counted, not failed.

In-process and seeded (the same mutations every run; about 2 s). A CLI
sample runs ``designer simulate`` on one mutation of each kind: exit 2, no
traceback, nothing written.
"""

from __future__ import annotations

import copy
import math
import os
import random
import subprocess
import sys
import tomllib
from collections import Counter
from pathlib import Path

import pytest
import tomlkit

from designer.errors import ProblemError
from designer.problem.load import problem_from_dict

REPO = Path(__file__).resolve().parents[2]
PROBLEMS = sorted((REPO / "problems").glob("*.toml"))
SEED = 20261215
PER_KIND = 12
"""Mutations per kind and problem (fewer when a problem has fewer sites)."""

INF_ALLOWED = {("core", "forward_length"), ("core", "aft_length")}
"""Keys where inf is a valid value (an infinitely long core)."""


def _key_text(part) -> str:
    return f'"{part}"' if isinstance(part, str) and "." in part else str(part)


def format_path(path: tuple) -> str:
    """``('strapons', 'inertia', 1)`` -> ``strapons.inertia[1]``; keys that
    are key paths themselves quoted (``scenarios."core.mass"[0]``)."""
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else ("." if out else "") + _key_text(part)
    return out


def sites(data, path=()):
    """(path, value) of every table entry and list element, depth first."""
    if isinstance(data, dict):
        for k, v in data.items():
            yield path + (k,), v
            yield from sites(v, path + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data):
            yield path + (i,), v
            yield from sites(v, path + (i,))


def _get(data, path):
    for part in path:
        data = data[part]
    return data


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _misspell(key: str, rng: random.Random) -> str:
    i = rng.randrange(len(key))
    return key[:i] + key[i + 1:] if len(key) > 3 else key + "x"


def mutations(data: dict, rng: random.Random):
    """(kind, mutated data, mutated path, new key or None) for one problem."""
    all_sites = list(sites(data))
    numbers = [p for p, v in all_sites if _number(v)]
    vectors = [p for p, v in all_sites if isinstance(v, list) and len(v) in (2, 3)
               and all(_number(x) for x in v) and p[0] not in ("scenarios", "dispersions")
               and p[-1] not in PER_STRAPON and p[-1] != "separating"]
    tables = [p for p, v in all_sites if isinstance(v, dict)] + [()]
    keys = [p for p, v in all_sites if isinstance(p[-1], str)]

    def pick(pool):
        return rng.sample(pool, min(PER_KIND, len(pool)))

    def replaced(path, value):
        out = copy.deepcopy(data)
        _get(out, path[:-1])[path[-1]] = value
        return out

    for kind, value in (("boolean", True), ("boolean", False), ("quoted number", None),
                        ("nan", math.nan), ("inf", math.inf), ("huge", 1e300)):
        for path in pick(numbers):
            if kind == "inf" and path[-2:] in INF_ALLOWED:
                continue
            v = str(_get(data, path)) if kind == "quoted number" else value
            yield kind, replaced(path, v), path, None
    for path in pick(vectors):
        v = _get(data, path)
        yield "wrong length", replaced(path, v + [v[-1]]), path, None
        yield "wrong length", replaced(path, v[:-1]), path, None
    for path in pick(tables):
        out = copy.deepcopy(data)
        table = _get(out, path)
        existing = [k for k in table if isinstance(k, str)]
        new = _misspell(rng.choice(existing), rng) if existing and rng.random() < 0.5 \
            else "mystery_key"
        if new in table:
            continue
        table[new] = 1.0
        yield "unknown key", out, path + (new,), new
    for path in pick(keys):
        out = copy.deepcopy(data)
        del _get(out, path[:-1])[path[-1]]
        yield "missing key", out, path, None


PER_STRAPON = {"release_delay", "spring_force_factor", "thrust_factor", "cant_error_deg",
               "cant_azimuth_error_deg"}


def names_the_key(err: ProblemError, path: tuple, new: str | None) -> bool:
    """The error names the mutated key: its path, or an enclosing table whose
    message quotes the key, or (a value a study sets) the study key quoted
    in the message."""
    want = format_path(path)
    text = str(err)
    if err.path == want or (new is not None and err.path.endswith(_key_text(new))):
        return True
    if err.path.startswith(want + "["):  # an entry of the mutated list (a short tuple)
        return True
    if new is None and len(path) == 1 and f"[{path[0]}]" in err.message:
        return True  # a whole section removed, named by the key that needs it ([dispersions])
    if isinstance(path[-1], int) and err.path == format_path(path[:-1]) \
            and f"[{path[-1]}]" in err.message:  # the list, naming the entry
        return True
    strings = [p for p in path if isinstance(p, str)]
    leaf = strings[-1] if strings else ""
    if err.path and want.startswith(err.path) and leaf and leaf in err.message:
        return True
    # a study section's value lands on a physics key; the message says where
    # it came from (scenarios, envelope.axes[i].range, dispersions."key", ...)
    if path[0] in ("scenarios", "dispersions") and len(path) > 1:
        if new is None and err.path == path[0]:  # its last key removed: the section names nothing
            return True
        # a removed dispersion that another entry refers to (a correlation) is quoted there
        return f'"{path[1]}"' in text or f"'{path[1]}'" in text or f"{path[1]}" in err.path
    return path[0] in ("envelope", "design") and format_path(path[:3]) in text


def run_all():
    rng = random.Random(SEED)
    counts: Counter = Counter()
    failures = []
    samples = {}
    for file in PROBLEMS:
        data = tomllib.loads(file.read_text(encoding="utf-8"))
        for kind, mutated, path, new in mutations(data, rng):
            try:
                problem_from_dict(mutated, source="fuzz.toml")
            except ProblemError as err:
                if err.file != "fuzz.toml" or not names_the_key(err, path, new):
                    failures.append(f"{file.name} {kind} {format_path(path)}: {err}")
                counts[kind, "ProblemError"] += 1
                samples.setdefault(kind, (file.name, mutated))
                continue
            except Exception as exc:  # noqa: BLE001 - what the test is looking for
                failures.append(f"{file.name} {kind} {format_path(path)}: raw {type(exc).__name__}: "
                                f"{exc}")
                counts[kind, "raw error"] += 1
                continue
            if kind == "missing key":
                counts[kind, "valid (optional key)"] += 1
            else:
                failures.append(f"{file.name} {kind} {format_path(path)}: accepted")
                counts[kind, "accepted"] += 1
    return counts, failures, samples


@pytest.fixture(scope="module")
def fuzz():
    return run_all()


def test_every_mutation_is_a_problem_error_naming_the_key(fuzz):
    counts, failures, _ = fuzz
    print("\nfuzz counts by kind of mutation:")
    for (kind, outcome), n in sorted(counts.items()):
        print(f"  {kind:<14} {outcome:<22} {n}")
    assert failures == [], "\n".join(failures[:20])
    kinds = {k for k, _ in counts}
    assert kinds == {"boolean", "quoted number", "nan", "inf", "huge", "wrong length",
                     "unknown key", "missing key"}
    assert sum(n for (k, o), n in counts.items() if o == "ProblemError") > 1000


def test_cli_sample_exits_2_without_traceback_and_writes_nothing(fuzz, tmp_path):
    _, _, samples = fuzz
    env = dict(os.environ, PYTHONPATH=str(REPO))
    for kind, (name, data) in sorted(samples.items()):
        folder = tmp_path / kind.replace(" ", "-")
        folder.mkdir()
        (folder / "p.toml").write_text(tomlkit.dumps(data), encoding="utf-8")  # nan, inf: TOML
        res = subprocess.run([sys.executable, "-m", "designer", "simulate", "p.toml"], cwd=folder,
                             env=env, capture_output=True, text=True, timeout=120)
        assert res.returncode == 2, (kind, name, res.stderr)
        assert "Traceback" not in res.stderr and res.stderr.startswith("error: p.toml: ")
        assert sorted(p.name for p in folder.iterdir()) == ["p.toml"], (kind, name)

