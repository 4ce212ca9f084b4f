"""The compile cache shared by processes running at once (issue 25 items 2
and 3): a library several need is built once, eviction survives files
vanishing under it, and a held entry is never evicted."""

from __future__ import annotations

import os
import shutil
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from designer.native import cache
from designer.native import compile as native_compile
from designer.native.compile import native_function

needs_gcc = pytest.mark.skipif(shutil.which("gcc") is None, reason="needs a C compiler")
needs_flock = pytest.mark.skipif(cache.fcntl is None, reason="needs fcntl.flock")
pytestmark = pytest.mark.fresh_compile  # tiny functions, into a folder of each test's own

FALLBACK = "virtual machine"
"""In the warning of :func:`designer.native.compile.warn_fallback`."""

WORKER = r'''
import sys, time, warnings
from pathlib import Path
import casadi as ca
from designer.native.compile import native_function

ready, n, me, keys, delay = Path(sys.argv[1]), int(sys.argv[2]), sys.argv[3], sys.argv[4], float(sys.argv[5])
(ready / me).touch()
deadline = time.monotonic() + 30
while len(list(ready.iterdir())) < n and time.monotonic() < deadline:
    time.sleep(0.005)  # a barrier: every process looks its entry up at once

def make(i):
    def build():
        print(f"BUILD {i}", file=sys.stderr, flush=True)
        time.sleep(delay)  # a slow build: the others look the entry up while it runs
        x = ca.SX.sym("x", 2)
        return ca.Function("square", [x], [x * x + i])
    return build

warnings.simplefilter("always")
for i in map(int, keys.split(",")):
    f, lib = native_function("square", ("concurrency", i), make(i))
    assert lib is not None, "not compiled"
    print(float(f([3.0, 1.0])[0]) - i)
'''


def _run_at_once(tmp_path: Path, folder: Path, keys: list[str], delay: float,
                 env: dict | None = None) -> list[subprocess.CompletedProcess]:
    """``WORKER`` in one process per item of ``keys`` (comma-separated
    function keys), all started together on the cache ``folder``."""
    script, ready = tmp_path / "worker.py", tmp_path / "ready"
    script.write_text(WORKER)
    ready.mkdir()
    env = {**os.environ, "DESIGNER_CACHE": str(folder), "DESIGNER_JIT": "1", **(env or {})}
    procs = [subprocess.Popen([sys.executable, str(script), str(ready), str(len(keys)), str(k), ks,
                               str(delay)], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, env=env)
             for k, ks in enumerate(keys)]
    out = []
    for p in procs:
        stdout, stderr = p.communicate(timeout=120)
        out.append(subprocess.CompletedProcess(p.args, p.returncode, stdout, stderr))
    return out


@needs_gcc
@needs_flock
def test_four_processes_build_a_missing_library_once(tmp_path, monkeypatch):
    """Four processes that need the same missing library at once: one
    builds it, the others wait and load it; none falls back."""
    folder = tmp_path / "cache"
    t0 = time.perf_counter()
    runs = _run_at_once(tmp_path, folder, ["1"] * 4, delay=1.0)
    wall = time.perf_counter() - t0
    for r in runs:
        assert r.returncode == 0, r.stderr
        assert FALLBACK not in r.stderr, r.stderr
        assert r.stdout.split() == ["9.0"]
    builds = sum(r.stderr.count("BUILD") for r in runs)
    assert builds == 1, f"built {builds} times by 4 processes ({wall:.1f} s)"
    print(f"4 processes on an empty cache: {wall:.1f} s, {builds} build")
    monkeypatch.setenv("DESIGNER_CACHE", str(folder))
    assert cache.info()["entries"] == 1  # its lock file is no entry
    assert len(list(folder.glob("*.so"))) == 1


@needs_gcc
def test_processes_building_many_libraries_under_a_small_bound(tmp_path, monkeypatch):
    """Four processes each installing four libraries into a cache bounded
    to two and a half: every build is kept until loaded, none falls back
    (no FileNotFoundError from another's staged or evicted files), and the
    bound holds but for what the others held at the last eviction."""
    folder = tmp_path / "cache"
    monkeypatch.setenv("DESIGNER_CACHE", str(folder))
    monkeypatch.setenv("DESIGNER_JIT", "1")
    x = ca.SX.sym("x", 2)
    native_function("square", ("concurrency", 0), lambda: ca.Function("square", [x], [x * x]))
    size = next(folder.glob("*.so")).stat().st_size
    bound = str(2.5 * size / 2 ** 20)
    keys = [",".join(str(10 * k + i) for i in range(1, 5)) for k in range(4)]
    runs = _run_at_once(tmp_path, folder, keys, delay=0.0, env={"DESIGNER_CACHE_MAX_MB": bound})
    for r in runs:
        assert r.returncode == 0, r.stderr
        assert FALLBACK not in r.stderr, r.stderr
        assert r.stdout.split() == ["9.0"] * 4
    monkeypatch.setenv("DESIGNER_CACHE_MAX_MB", bound)
    assert cache.info()["bytes"] <= cache.max_bytes() + 3.5 * size


@needs_gcc
def test_the_bound_holds_while_one_process_builds_many(folder, monkeypatch):
    """One process building five libraries into a cache bounded to one and
    a half: each install evicts the older ones, never the one just
    installed, and the functions already loaded keep working."""
    x = ca.SX.sym("x", 2)
    make = lambda i: (lambda: ca.Function("square", [x], [x * x + i]))  # noqa: E731
    native_function("square", ("many", 0), make(0))
    size = next(folder.glob("*.so")).stat().st_size
    monkeypatch.setenv("DESIGNER_CACHE_MAX_MB", str(1.5 * size / 2 ** 20))
    loaded = []
    for i in range(1, 6):
        f, lib = native_function("square", ("many", i), make(i))
        assert lib is not None and lib.exists(), "the library just installed was evicted"
        assert cache.info()["bytes"] <= cache.max_bytes()
        loaded.append(f)
    assert [float(f([3.0, 1.0])[0]) for f in loaded] == [9.0 + i for i in range(1, 6)]


@pytest.fixture
def folder(tmp_path, monkeypatch):
    """A fresh cache folder for one test."""
    path = tmp_path / "cache"
    monkeypatch.setenv("DESIGNER_CACHE", str(path))
    monkeypatch.setenv("DESIGNER_JIT", "1")
    monkeypatch.delenv("DESIGNER_CACHE_MAX_MB", raising=False)
    return path


def _fake_entry(folder: Path, entry: str, size: int = 1000, used: float = 1.0) -> None:
    """An entry's files (a library of ``size`` bytes and its record), last used at ``used``."""
    folder.mkdir(mode=0o700, exist_ok=True)
    lib, record = folder / f"{entry}.so", folder / f"{entry}.json"
    lib.write_bytes(b"x" * size)
    record.write_text('{"what": "a test"}')
    for path in (lib, record):
        os.chmod(path, 0o600)
        os.utime(path, (used, used))


def test_eviction_survives_files_vanishing(folder, monkeypatch):
    """A library, a record, a staged file and a lock file removed by
    another process between the listing and the ``lstat``: skipped, never
    raised (it was a FileNotFoundError, then CasADi's virtual machine)."""
    for k in range(4):
        _fake_entry(folder, f"e{k}", used=1.0 + k)
    staged = folder / ".e9.so.abc.tmp"
    staged.write_bytes(b"x")
    (folder / "gone.lock").write_bytes(b"")
    vanish = {"e0.so", "e1.json", staged.name, "gone.lock"}
    lstat = os.lstat

    def racing_lstat(path, *args, **kwargs):
        name = Path(path).name
        if name in vanish:
            vanish.discard(name)
            Path(path).unlink()  # another process renames or removes it just now
        return lstat(path, *args, **kwargs)

    monkeypatch.setattr(os, "lstat", racing_lstat)
    listing = cache.entries()
    assert "e0" not in {e["entry"] for e in listing}  # gone: not listed, not counted
    assert cache.evict(0) >= 1
    assert cache.info()["entries"] == 0 and not vanish
    assert cache.clear() == 0


def test_eviction_survives_a_real_race(folder):
    """Another process's installs (staged, then renamed) while this one
    evicts: thousands of walks, no error."""
    _fake_entry(folder, "e0")
    stop = threading.Event()

    def installs():
        while not stop.is_set():
            staged = folder / ".e1.so.race.tmp"
            staged.write_bytes(b"x")
            os.replace(staged, folder / "e1.so")

    thread = threading.Thread(target=installs, daemon=True)
    thread.start()
    try:
        deadline = time.monotonic() + 0.5
        while time.monotonic() < deadline:
            cache.evict(10 ** 9)
            cache.info()
    finally:
        stop.set()
        thread.join()


@needs_flock
def test_a_held_entry_is_not_evicted(folder):
    """Eviction skips an entry whose lock another process (here: another
    open of this one) holds, and removes it with its lock file once free."""
    _fake_entry(folder, "old", used=1.0)
    _fake_entry(folder, "new", used=2.0)
    with cache.locked("old", shared=True):
        assert cache.evict(0) == 1
        assert {e["entry"] for e in cache.entries()} == {"old"}
        assert (folder / "old.lock").exists()
    assert cache.evict(0) == 1
    assert not list(folder.iterdir())


@needs_flock
def test_orphan_lock_files_are_swept_unless_held(folder):
    _fake_entry(folder, "e0")
    (folder / "gone.lock").write_bytes(b"")
    with cache.locked("building"):  # a build under way: its entry has no file yet
        cache.evict(10 ** 9)
        assert {p.name for p in folder.iterdir()} == {"e0.so", "e0.json", "building.lock"}
    cache.evict(10 ** 9)
    assert {p.name for p in folder.iterdir()} == {"e0.so", "e0.json"}


@needs_flock
def test_lock_files_are_private_and_checked(folder, tmp_path):
    """A lock file is the user's, 0600; a symlink or one others may write
    is refused like any untrusted file of the cache."""
    with cache.locked("e0"):
        mode = (folder / "e0.lock").lstat().st_mode
    assert stat.S_ISREG(mode) and stat.S_IMODE(mode) & 0o077 == 0
    os.chmod(folder / "e0.lock", 0o666)
    with pytest.raises(cache.UntrustedCache), cache.locked("e0"):
        pass
    (folder / "e0.lock").unlink()
    (folder / "e0.lock").symlink_to(tmp_path / "elsewhere")
    with pytest.raises(cache.UntrustedCache), cache.locked("e0"):
        pass
    assert not (tmp_path / "elsewhere").exists()


@needs_gcc
def test_without_fcntl_the_cache_still_works(folder, monkeypatch):
    """Where ``fcntl`` is missing: no lock files, the same hits and builds."""
    monkeypatch.setattr(cache, "fcntl", None)
    builds = []

    def build():
        builds.append(1)
        x = ca.SX.sym("x", 2)
        return ca.Function("square", [x], [x * x])

    native_function("square", ("nolock", 1), build)
    f, lib = native_function("square", ("nolock", 1), build)
    assert builds == [1] and lib is not None and not list(folder.glob("*.lock"))
    assert np.array_equal(np.array(f([3.0, 1.0])).ravel(), [9.0, 1.0])


@needs_gcc
@needs_flock
def test_a_waiting_process_says_so(folder, monkeypatch, capfd):
    """While another holds an entry's lock (building it), the process that
    needs it waits, says so, and then builds it itself if it is still missing."""
    monkeypatch.setattr(native_compile, "STAGE_AFTER", 0.05)
    x = ca.SX.sym("x", 2)
    entry = native_compile._function_entry("square", ("wait", 1))
    held = cache.locked(entry)  # another process building it
    held.__enter__()
    release = threading.Timer(0.5, lambda: held.__exit__(None, None, None))
    release.start()
    f, lib = native_function("square", ("wait", 1), lambda: ca.Function("square", [x], [x * x]))
    release.join()
    assert lib is not None
    assert "designer: waiting for another process that builds square ..." in capfd.readouterr().err
