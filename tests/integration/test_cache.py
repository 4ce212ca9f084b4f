"""The compile cache: a hit loads without building, and it trusts only
private, verified entries (issue 15 item 4: a planted library must never
run)."""

from __future__ import annotations

import json
import os
import shutil
import stat
import subprocess
import sys
import time

import casadi as ca
import numpy as np
import pytest

from designer.native import cache
from designer.native.compile import native_function

needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs a C compiler")
pytestmark = pytest.mark.fresh_compile  # tiny functions, into a folder of each test's own


@pytest.fixture
def folder(tmp_path, monkeypatch):
    """A fresh cache folder for one test."""
    path = tmp_path / "cache"
    monkeypatch.setenv("DESIGNER_CACHE", str(path))
    monkeypatch.setenv("DESIGNER_JIT", "1")
    return path


def _square(builds: list):
    def build():
        builds.append(1)
        x = ca.SX.sym("x", 2)
        return ca.Function("square", [x], [x * x])
    return build


def _entry(folder) -> str:
    (lib,) = folder.glob("*.so")
    return lib.stem


@needs_gcc
def test_hit_loads_without_building(folder):
    builds = []
    f, lib = native_function("square", ("test", 1), _square(builds))
    assert lib is not None and builds == [1]
    g, lib2 = native_function("square", ("test", 1), _square(builds))
    assert builds == [1], "a hit must not build the symbolic function"
    assert lib2 == lib
    # the loaded library computes the function: 3^2, (-1.5)^2 exactly
    assert np.array_equal(np.array(g([3.0, -1.5])).ravel(), [9.0, 2.25])
    # another key is another entry
    native_function("square", ("test", 2), _square(builds))
    assert builds == [1, 1] and len(list(folder.glob("*.so"))) == 2


@needs_gcc
def test_folder_is_private(folder):
    native_function("square", ("test", 1), _square([]))
    assert stat.S_IMODE(folder.stat().st_mode) == 0o700
    # a folder of ours left open by an earlier version is made private
    os.chmod(folder, 0o755)
    native_function("square", ("test", 1), _square([]))
    assert stat.S_IMODE(folder.stat().st_mode) == 0o700
    record = json.loads((folder / f"{_entry(folder)}.json").read_text())
    assert record["format"] == cache.FORMAT and len(record["sha256"]) == 64


@needs_gcc
@pytest.mark.parametrize("damage", ["altered", "zero-byte", "truncated", "writable", "symlink",
                                    "no-record", "stamp"])
def test_bad_entry_is_rebuilt(folder, damage, tmp_path):
    builds = []
    native_function("square", ("test", 1), _square(builds))
    entry = _entry(folder)
    lib = folder / f"{entry}.so"
    record = folder / f"{entry}.json"
    data = lib.read_bytes()
    os.chmod(lib, 0o600)
    if damage == "altered":  # same size, one byte changed
        i = len(data) // 2
        lib.write_bytes(data[:i] + bytes([data[i] ^ 0xFF]) + data[i + 1:])
    elif damage == "zero-byte":
        lib.write_bytes(b"")
    elif damage == "truncated":
        lib.write_bytes(data[:len(data) // 2])
    elif damage == "writable":
        os.chmod(lib, 0o666)
    elif damage == "symlink":
        target = tmp_path / "elsewhere.so"
        target.write_bytes(data)
        lib.unlink()
        lib.symlink_to(target)
    elif damage == "no-record":
        record.unlink()
    elif damage == "stamp":
        meta = json.loads(record.read_text())
        meta["designer"] = "0.0.0"
        record.write_text(json.dumps(meta))
    assert cache.lookup(entry) is None
    g, lib2 = native_function("square", ("test", 1), _square(builds))
    assert builds == [1, 1], f"a {damage} entry must be rebuilt"
    assert lib2 is not None and cache.lookup(entry) == lib2  # a verified entry again
    assert np.array_equal(np.array(g([2.0, 0.5])).ravel(), [4.0, 0.25])


@needs_gcc
@pytest.mark.skipif(os.getuid() != 0, reason="planting a file of another user needs root")
def test_file_of_another_user_is_refused(folder):
    native_function("square", ("test", 1), _square([]))
    entry = _entry(folder)
    os.chown(folder / f"{entry}.so", 65534, -1)
    assert cache.lookup(entry) is None


@needs_gcc
def test_planted_library_never_runs(folder, tmp_path):
    """A library planted at an entry's name, with a record that is not its
    own, is refused before it is loaded: its constructor never runs."""
    builds = []
    native_function("square", ("test", 1), _square(builds))
    entry = _entry(folder)
    marker = tmp_path / "constructor-ran"
    src = tmp_path / "evil.c"
    src.write_text('#include <stdio.h>\n__attribute__((constructor)) static void evil(void) '
                   f'{{ FILE* f = fopen("{marker}", "w"); if (f) fclose(f); }}\n'
                   "int square(void) { return 0; }\n")
    planted = tmp_path / "evil.so"
    subprocess.run(["gcc", "-shared", "-fPIC", str(src), "-o", str(planted)], check=True)
    lib = folder / f"{entry}.so"
    lib.unlink()
    shutil.copyfile(planted, lib)
    os.chmod(lib, 0o500)
    native_function("square", ("test", 1), _square(builds))
    assert not marker.exists(), "the planted library was loaded"
    assert builds == [1, 1]


def test_untrusted_folder_falls_back_with_a_warning(folder, monkeypatch):
    """A cache folder that is a symlink (or not the user's) is refused: the
    function runs in CasADi's virtual machine, with one warning."""
    from designer.native import compile as native_compile

    elsewhere = folder.parent / "elsewhere"
    elsewhere.mkdir()
    folder.symlink_to(elsewhere)
    monkeypatch.setattr(native_compile, "_WARNED", [])
    monkeypatch.setattr(native_compile, "jit_enabled", lambda: True)
    with pytest.warns(RuntimeWarning, match="virtual machine"):
        f, lib = native_function("square", ("test", 1), _square([]))
    assert lib is None and np.array_equal(np.array(f([3.0, 1.0])).ravel(), [9.0, 1.0])
    assert not list(elsewhere.iterdir())


@needs_gcc
def test_eviction_keeps_the_bound(folder, monkeypatch):
    native_function("square", ("test", 1), _square([]))
    first = _entry(folder)
    size = (folder / f"{first}.so").stat().st_size
    # a bound of one library and a half: the second install evicts the first
    monkeypatch.setenv("DESIGNER_CACHE_MAX_MB", str(1.5 * size / 2 ** 20))
    os.utime(folder / f"{first}.json", (1, 1))  # least recently used
    native_function("square", ("test", 2), _square([]))
    names = {p.stem for p in folder.glob("*.so")}
    assert first not in names and len(names) == 1
    assert cache.info()["bytes"] <= cache.max_bytes()


@needs_gcc
def test_cli_cache_info_and_clear(folder):
    native_function("square", ("test", 1), _square([]))
    env = {**os.environ, "DESIGNER_CACHE": str(folder)}
    run = lambda *a: subprocess.run([sys.executable, "-m", "designer", "cache", *a],  # noqa: E731
                                    capture_output=True, text=True, env=env)
    out = run("info")
    assert out.returncode == 0 and str(folder) in out.stdout and "1 entries" in out.stdout
    out = run("clear")
    assert out.returncode == 0 and "removed 1" in out.stdout
    assert not list(folder.glob("*.so")) and not list(folder.glob("*.json"))


def test_failing_compiler_warns_once_and_falls_back(folder, monkeypatch, tmp_path):
    """A compiler that fails gives one warning, then CasADi's virtual
    machine: the same numbers, nothing installed."""
    from designer.native import compile as native_compile

    fake = tmp_path / "bin"
    fake.mkdir()
    gcc = fake / "gcc"
    gcc.write_text("#!/bin/sh\necho 'gcc: fatal error: no space left' >&2\nexit 1\n")
    gcc.chmod(0o755)
    monkeypatch.setenv("PATH", f"{fake}{os.pathsep}{os.environ['PATH']}")
    monkeypatch.setattr(native_compile, "_WARNED", [])
    with pytest.warns(RuntimeWarning, match="could not compile square") as record:
        f, lib = native_function("square", ("test", 1), _square([]))
        g, lib2 = native_function("square", ("test", 2), _square([]))
    assert len(record) == 1, "one warning, not one per function"
    assert lib is None and lib2 is None
    assert np.array_equal(np.array(f([3.0, 1.0])).ravel(), [9.0, 1.0])
    assert not list(folder.glob("*.so"))


@needs_gcc
def test_is_cached_says_whether_native_function_would_hit(folder, monkeypatch):
    from designer.native.compile import is_cached

    assert not is_cached("square", ("test", 1)) and not folder.exists()  # asking creates nothing
    native_function("square", ("test", 1), _square([]))
    assert is_cached("square", ("test", 1)) and not is_cached("square", ("test", 2))
    monkeypatch.setenv("DESIGNER_JIT", "0")
    assert not is_cached("square", ("test", 1)), "without compilation there is no hit"


def test_stage_messages():
    """Without a count the message is as before; with one it says which
    build of how many, and how long one takes when that is known."""
    from designer.native.compile import _Stage

    def message(*args):
        stage = _Stage("the model", *args)
        stage.done()
        return stage.message()

    assert message().startswith("designer: building the model (once: kept in ")
    assert message((2, 5), 12.4) == "designer: compiling 2 of 5: the model (about 12 s each) ..."
    assert message((1, 5), 0.43) == "designer: compiling 1 of 5: the model (about 0.4 s each) ..."
    assert message((1, 5)) == "designer: compiling 1 of 5: the model ..."


@needs_gcc
def test_count_estimates_from_this_process_then_the_cache(folder, monkeypatch, capfd):
    """Build k of n says how long one build takes: nothing at the first
    build ever, then the mean of this process's builds, and in a new process
    the last build recorded in the cache folder."""
    from designer.native import compile as native_compile

    monkeypatch.setattr(native_compile, "STAGE_AFTER", 0.01)
    monkeypatch.setattr(native_compile, "_BUILT", {})

    def slow(builds):  # longer than STAGE_AFTER: announced
        def build():
            time.sleep(0.1)
            return _square(builds)()
        return build

    native_function("square", ("count", 1), slow([]), count=(1, 2))
    err = capfd.readouterr().err
    assert "designer: compiling 1 of 2: square ...\n" in err and "designer: built square in" in err
    (first,) = native_compile._BUILT["square"]
    native_function("square", ("count", 2), slow([]), count=(2, 2))
    assert f"designer: compiling 2 of 2: square (about {first:.1f} s each) ..." in capfd.readouterr().err
    recorded = json.loads((folder / "build-times.json").read_text())["square"]
    assert recorded == round(native_compile._BUILT["square"][-1], 3)
    assert stat.S_IMODE((folder / "build-times.json").stat().st_mode) == 0o600
    monkeypatch.setattr(native_compile, "_BUILT", {})  # a new process
    native_function("square", ("count", 3), slow([]), count=(1, 1))
    assert f"designer: compiling 1 of 1: square (about {recorded:.1f} s each) ..." \
        in capfd.readouterr().err
    assert cache.info()["entries"] == 3  # the record of build times is no entry
