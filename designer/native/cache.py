"""The on-disk cache of compiled libraries: private, verified, bounded.

An entry is a file ``<stem><suffix>`` — a shared library (``.so``) or
serialized CasADi functions (``.casadi``) — and its record ``<stem>.json``
(format, package and CasADi versions, the file's SHA-256 and size, what it
is). The stem is a name and the hash of a *key*: for the model's
functions the problem's structure, the options and a hash of the
package's source (:func:`source_hash`), so a hit needs neither the
symbolic graph nor the generated C.

Trust (an ``.so`` runs code when it is loaded):

* the folder is created private (0700); a folder or file that is not the
  user's, or that others may write, is refused;
* a library is loaded only if its record's format and versions match and
  its content has the SHA-256 recorded when it was installed; a zero-byte,
  truncated or altered entry is removed and rebuilt;
* installs are atomic (written beside, then renamed), so a concurrent
  process sees either no entry or a whole one.

Processes share the folder. Each entry has a lock, ``<stem>.lock`` (an
empty file of the user, 0600; ``fcntl.flock``, so Linux and the like —
without ``fcntl`` there is no lock, only the atomic installs): a process
loads an entry holding it shared, and builds a missing one holding it
exclusive, looking again once it has it (:func:`locked`), so when several
processes need the same missing library one builds it and the others wait
and load it. Lock files are not entries: they count for nothing and hold
nothing, and are removed (with their entry, or when they have none) only
by a holder of their exclusive lock. ``build-times.json`` keeps each
function's last build time, for the compile messages' estimates.

The folder holds at most :func:`max_bytes` of libraries (default
:data:`DEFAULT_MAX_MB` MB, ``DESIGNER_CACHE_MAX_MB`` to change it): after
each install, the least recently used entries are removed until it fits —
except the one just installed and those another process holds the lock of
(it is building or loading them), so the bound can be exceeded for as long
as they are held. A library already loaded stays loaded when its file is
removed. Files that vanish while the folder is walked (another process's
install renaming its staged file, or its eviction) are skipped.

Environment
-----------
DESIGNER_CACHE : cache folder (default ``~/.cache/designer``).
DESIGNER_CACHE_MAX_MB : size bound [MB] (default 512).
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import stat
import tempfile
import time
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import casadi as ca

from designer.version import __version__

try:
    import fcntl
except ImportError:  # not POSIX: no locks, the atomic installs still hold
    fcntl = None  # type: ignore[assignment]

FORMAT = 1
"""Version stamp of the entries' layout: a change makes every entry a miss."""
DEFAULT_MAX_MB = 512
"""Default bound of the cache's size [MB]: ten times what the whole test
suite leaves from an empty cache (218 entries, 52 MB, measured)."""
_SOURCE_HASH: list[str] = []


class UntrustedCache(OSError):
    """The cache folder is not the user's, or others may write to it."""


def cache_dir() -> Path:
    return Path(os.environ.get("DESIGNER_CACHE", Path.home() / ".cache" / "designer"))


def max_bytes() -> int:
    """The cache's size bound [bytes]."""
    return int(float(os.environ.get("DESIGNER_CACHE_MAX_MB", DEFAULT_MAX_MB)) * 2 ** 20)


MODEL_SOURCES = ("model/*.py", "criteria/*.py", "native/compile.py", "native/driver.py", "batch/*.py",
                 "simulation/dop853.py", "simulation/trajectory.py", "problem/paths.py")
"""The sources (relative to the package) that the compiled functions are
made from: the model, the criteria, the code generation, the integrators'
schemes and the parameter layout."""
NOT_MODEL_SOURCES = ("criteria/history.py",)
"""Numbers only, no function built: edits leave the cache valid."""


def source_hash() -> str:
    """SHA-256 of :data:`MODEL_SOURCES` (computed once per process): any
    change to them makes every entry of the model's functions a miss."""
    if not _SOURCE_HASH:
        root = Path(__file__).resolve().parent.parent
        h = hashlib.sha256()
        files = {p for pattern in MODEL_SOURCES for p in root.glob(pattern)}
        files -= {root / p for p in NOT_MODEL_SOURCES}
        for path in sorted(files):
            h.update(str(path.relative_to(root)).encode())
            h.update(path.read_bytes())
        _SOURCE_HASH.append(h.hexdigest())
    return _SOURCE_HASH[0]


def stamp() -> dict:
    """What an entry must have been built by to be loaded."""
    return {"format": FORMAT, "designer": __version__, "casadi": ca.__version__}  # type: ignore[attr-defined]


def stem(name: str, key) -> str:
    """Entry name of ``name`` keyed by ``key`` (any value with a stable repr)."""
    digest = hashlib.sha256(repr((stamp(), key)).encode()).hexdigest()[:24]
    return f"{name}-{digest}"


def private_dir() -> Path:
    """The cache folder, created 0700.

    Raises
    ------
    UntrustedCache
        It exists but is not the user's, is a symlink, or others may write to it.
    """
    folder = cache_dir()
    folder.mkdir(mode=0o700, parents=True, exist_ok=True)
    st = os.lstat(folder)
    if not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid():
        raise UntrustedCache(f"compile cache {folder} is not a folder of this user")
    if st.st_mode & 0o077:
        os.chmod(folder, 0o700)  # ours: made private (folders of earlier versions were 0755)
    return folder


def _lstat(path: Path) -> os.stat_result | None:
    """``lstat`` of ``path``, or None when it is gone: another process may
    rename (install) or remove (evict) a file between listing and looking."""
    try:
        return os.lstat(path)
    except FileNotFoundError:
        return None


def _glob(folder: Path, pattern: str) -> list[Path]:
    """The files of ``folder`` matching ``pattern``; none if the folder is gone."""
    try:
        return sorted(folder.glob(pattern))
    except FileNotFoundError:
        return []


def _trusted_file(path: Path) -> os.stat_result | None:
    """``lstat`` of a regular, non-empty file of the user that others cannot write, or None."""
    st = _lstat(path)
    if st is None or not stat.S_ISREG(st.st_mode) or st.st_uid != os.getuid() \
            or st.st_mode & 0o022 or st.st_size == 0:
        return None
    return st


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _verified(folder: Path, entry: str, suffix: str) -> bool | None:
    """Whether ``entry``'s file is whole and its record's (see the module's
    trust rules); None when it has neither file nor record."""
    lib, record = folder / f"{entry}{suffix}", folder / f"{entry}.json"
    if _lstat(lib) is None and _lstat(record) is None:
        return None
    st = _trusted_file(lib)
    if st is None or _trusted_file(record) is None:
        return False
    try:
        meta = json.loads(record.read_text())
        return (all(meta.get(k) == v for k, v in stamp().items())
                and meta.get("file") == lib.name and meta.get("size") == st.st_size
                and meta.get("sha256") == _sha256(lib))
    except (OSError, ValueError, AttributeError):
        return False


def lookup(entry: str, suffix: str = ".so") -> Path | None:
    """The verified file of ``entry``, or None (a bad entry is removed).

    Marks the entry used (its record's mtime) for the eviction order. Call
    it holding the entry's lock (:func:`locked`): an install seen between
    its two renames looks bad."""
    folder = private_dir()
    ok = _verified(folder, entry, suffix)
    if not ok:
        if ok is not None:
            remove(entry)
        return None
    try:
        os.utime(folder / f"{entry}.json")
    except FileNotFoundError:
        return None  # removed meanwhile (by a process that does not lock)
    return folder / f"{entry}{suffix}"


def present(entry: str, suffix: str = ".so") -> bool:
    """Whether :func:`lookup` would find ``entry``, changing nothing (no
    lock taken, so a concurrent install or eviction may change the answer)."""
    folder = cache_dir()
    st = _lstat(folder)
    if st is None or not stat.S_ISDIR(st.st_mode) or st.st_uid != os.getuid():
        return False
    return _verified(folder, entry, suffix) is True


def install(entry: str, built: Path, what: str, suffix: str = ".so") -> Path:
    """Copy the file ``built`` into the cache as ``entry`` (atomically, with
    its record), evict to the size bound, return its path. Call it holding
    the entry's lock, exclusive."""
    folder = private_dir()
    data = built.read_bytes()
    if not data:
        raise OSError(f"an empty file was built for {what}")
    lib = folder / f"{entry}{suffix}"
    _atomic_bytes(lib, data, 0o500)
    meta = {**stamp(), "file": lib.name, "sha256": hashlib.sha256(data).hexdigest(), "size": len(data),
            "what": what, "installed": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    _atomic_bytes(folder / f"{entry}.json", json.dumps(meta, indent=1).encode(), 0o600)
    evict(max_bytes(), keep=entry)
    return lib


def _atomic_bytes(path: Path, data: bytes, mode: int) -> None:
    fd, staged = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(staged, mode)
        os.replace(staged, path)
    except BaseException:
        Path(staged).unlink(missing_ok=True)
        raise


@contextmanager
def locked(entry: str, shared: bool = False, wait: bool = True) -> Iterator[None]:
    """Hold the lock of ``entry``: shared to load it, exclusive to build,
    install or remove it (without ``fcntl``, no lock).

    Raises
    ------
    BlockingIOError
        ``wait`` is False and another process (or another open of this one)
        holds it.
    UntrustedCache
        The lock file is not a regular file of the user that only the user
        may write.
    """
    if fcntl is None:
        yield
        return
    fd = _acquire(private_dir() / f"{entry}.lock", fcntl.LOCK_SH if shared else fcntl.LOCK_EX, wait)
    try:
        yield
    finally:
        os.close(fd)  # releases the lock


def _acquire(path: Path, mode: int, wait: bool) -> int:
    """A descriptor of the lock file ``path``, locked with ``mode``.

    A lock file is removed only by a holder of its exclusive lock
    (:func:`_discard`), so a lock got on a file that was removed meanwhile
    locks nothing: it is taken again on the file now at ``path``."""
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_CLOEXEC, 0o600)
        except OSError as exc:
            if exc.errno == errno.ELOOP:
                raise UntrustedCache(f"lock file {path} is a symlink") from exc
            raise
        try:
            st = os.fstat(fd)
            if not stat.S_ISREG(st.st_mode) or st.st_uid != os.getuid() or st.st_mode & 0o022:
                raise UntrustedCache(f"lock file {path} is not a private file of this user")
            fcntl.flock(fd, mode if wait else mode | fcntl.LOCK_NB)
            now = _lstat(path)
            if now is not None and (now.st_dev, now.st_ino) == (st.st_dev, st.st_ino):
                return fd
        except BaseException:
            os.close(fd)
            raise
        os.close(fd)


SUFFIXES = (".so", ".casadi")


def remove(entry: str) -> None:
    """Remove ``entry``'s files (not its lock file: see :func:`_discard`)."""
    folder = cache_dir()
    for suffix in (*SUFFIXES, ".json"):
        (folder / f"{entry}{suffix}").unlink(missing_ok=True)


def _has_files(entry: str) -> bool:
    folder = cache_dir()
    return any(_lstat(folder / f"{entry}{suffix}") is not None for suffix in (*SUFFIXES, ".json"))


def _discard(entry: str, orphan: bool = False) -> bool:
    """Remove ``entry`` and its lock file unless another process holds the
    lock (it is building or loading it); with ``orphan``, only the lock
    file, and only if the entry has no file. Whether it was removed."""
    try:
        with locked(entry, wait=False):
            if orphan and _has_files(entry):
                return False  # installed since it was listed
            remove(entry)
            (cache_dir() / f"{entry}.lock").unlink(missing_ok=True)  # under its lock: see _acquire
    except BlockingIOError:
        return False
    return True


def entries() -> list[dict]:
    """Every entry: ``{"entry", "bytes", "used", "what"}``, least recently used first."""
    folder = cache_dir()
    if not folder.is_dir():
        return []
    out = []
    for lib in (p for suffix in SUFFIXES for p in _glob(folder, f"*{suffix}")):
        st = _lstat(lib)
        if st is None:
            continue  # removed since the listing
        record = folder / f"{lib.stem}.json"
        rec = _lstat(record)
        try:
            what = json.loads(record.read_text()).get("what", "") if rec is not None else ""
        except (OSError, ValueError, AttributeError):
            what = ""
        out.append({"entry": lib.stem, "bytes": st.st_size,
                    "used": st.st_mtime if rec is None else rec.st_mtime, "what": what})
    return sorted(out, key=lambda e: e["used"])


def evict(limit: int, keep: str | None = None) -> int:
    """Remove least recently used entries until the libraries total at most
    ``limit`` bytes (never ``keep``, nor an entry whose lock another process
    holds); the number removed."""
    listing = entries()
    total = sum(e["bytes"] for e in listing)
    removed = 0
    for e in listing:
        if total <= limit:
            break
        if e["entry"] == keep or not _discard(e["entry"]):
            continue  # just installed, or being built or loaded
        total -= e["bytes"]
        removed += 1
    _sweep()
    return removed


STALE = 3600.0
"""s; a staged file older than this is of an install killed midway."""


def _sweep() -> None:
    """Remove what no entry needs: staged files of installs killed midway,
    and lock files of no entry that no process holds."""
    folder = cache_dir()
    for staged in _glob(folder, ".*.tmp"):
        st = _lstat(staged)
        if st is not None and time.time() - st.st_mtime > STALE:
            staged.unlink(missing_ok=True)
    for lock in _glob(folder, "*.lock"):
        if not _has_files(lock.stem):
            _discard(lock.stem, orphan=True)


def info() -> dict:
    """The cache folder, its bound, and its entries' count and size."""
    listing = entries()
    return {"folder": str(cache_dir()), "entries": len(listing),
            "bytes": sum(e["bytes"] for e in listing), "max_bytes": max_bytes(),
            "format": FORMAT}


def clear() -> int:
    """Remove every entry, record and lock file that no process holds (and
    stale staged files); the number of entries removed."""
    folder = cache_dir()
    if not folder.is_dir():
        return 0
    libs = {e["entry"] for e in entries()}
    stems = {p.stem for pattern in ("*.so", "*.casadi", "*.json", "*.lock")
             for p in _glob(folder, pattern)}
    n = sum(1 for s in sorted(stems) if _discard(s) and s in libs)
    _sweep()
    return n


BUILD_TIMES = "build-times"
"""Stem of the file (``.json``) of each function's last build time [s], and of its lock."""


def _build_times() -> dict:
    path = cache_dir() / f"{BUILD_TIMES}.json"
    if _trusted_file(path) is None:
        return {}
    try:
        times = json.loads(path.read_text())
    except (OSError, ValueError):
        return {}
    return times if isinstance(times, dict) else {}


def build_time(name: str) -> float | None:
    """The last recorded build time of ``name`` [s], or None."""
    t = _build_times().get(name)
    return float(t) if isinstance(t, (int, float)) and 0 < t < float("inf") else None


def note_build_time(name: str, seconds: float) -> None:
    """Record ``seconds`` as the last build time of ``name`` (atomically,
    under a lock of its own so that concurrent builds lose no record)."""
    with locked(BUILD_TIMES):
        times = _build_times()
        times[name] = round(seconds, 3)
        _atomic_bytes(private_dir() / f"{BUILD_TIMES}.json",
                      json.dumps(times, indent=1, sort_keys=True).encode(), 0o600)
