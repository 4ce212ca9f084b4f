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

The folder holds at most :func:`max_bytes` of libraries (default
:data:`DEFAULT_MAX_MB` MB, ``DESIGNER_CACHE_MAX_MB`` to change it): after an
install, the least recently used entries are removed until it fits.

Environment
-----------
DESIGNER_CACHE : cache folder (default ``~/.cache/designer``).
DESIGNER_CACHE_MAX_MB : size bound [MB] (default 512).
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
import tempfile
import time
from pathlib import Path

import casadi as ca

from designer.version import __version__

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


def _trusted_file(path: Path) -> os.stat_result | None:
    """``lstat`` of a regular, non-empty file of the user that others cannot write, or None."""
    try:
        st = os.lstat(path)
    except FileNotFoundError:
        return None
    if not stat.S_ISREG(st.st_mode) or st.st_uid != os.getuid() or st.st_mode & 0o022 \
            or st.st_size == 0:
        return None
    return st


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def lookup(entry: str, suffix: str = ".so") -> Path | None:
    """The verified file of ``entry``, or None (a bad entry is removed).

    Marks the entry used (its record's mtime) for the eviction order."""
    folder = private_dir()
    lib, record = folder / f"{entry}{suffix}", folder / f"{entry}.json"
    if not lib.exists() and not record.exists():
        return None
    st = _trusted_file(lib)
    ok = st is not None and _trusted_file(record) is not None
    if st is not None and ok:
        try:
            meta = json.loads(record.read_text())
            ok = (all(meta.get(k) == v for k, v in stamp().items())
                  and meta.get("file") == lib.name and meta.get("size") == st.st_size
                  and meta.get("sha256") == _sha256(lib))
        except (OSError, ValueError):
            ok = False
    if not ok:
        remove(entry)
        return None
    os.utime(record)
    return lib


def install(entry: str, built: Path, what: str, suffix: str = ".so") -> Path:
    """Copy the file ``built`` into the cache as ``entry`` (atomically, with
    its record), evict to the size bound, return its path."""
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


SUFFIXES = (".so", ".casadi")


def remove(entry: str) -> None:
    folder = cache_dir()
    for suffix in (*SUFFIXES, ".json"):
        (folder / f"{entry}{suffix}").unlink(missing_ok=True)


def entries() -> list[dict]:
    """Every entry: ``{"entry", "bytes", "used", "what"}``, least recently used first."""
    folder = cache_dir()
    if not folder.is_dir():
        return []
    out = []
    for lib in (p for suffix in SUFFIXES for p in folder.glob(f"*{suffix}")):
        entry = lib.stem
        record = folder / f"{entry}.json"
        try:
            size = lib.lstat().st_size
            used = record.lstat().st_mtime if record.exists() else lib.lstat().st_mtime
            what = json.loads(record.read_text()).get("what", "") if record.exists() else ""
        except (OSError, ValueError):
            size, used, what = 0, 0.0, ""
        out.append({"entry": entry, "bytes": size, "used": used, "what": what})
    return sorted(out, key=lambda e: e["used"])


def evict(limit: int, keep: str | None = None) -> int:
    """Remove least recently used entries until the libraries total at most
    ``limit`` bytes (never ``keep``); the number removed."""
    listing = entries()
    total = sum(e["bytes"] for e in listing)
    removed = 0
    for e in listing:
        if total <= limit:
            break
        if e["entry"] == keep:
            continue
        remove(e["entry"])
        total -= e["bytes"]
        removed += 1
    for stale in cache_dir().glob(".*.tmp"):  # installs killed midway, older than an hour
        if time.time() - stale.lstat().st_mtime > 3600:
            stale.unlink(missing_ok=True)
    return removed


def info() -> dict:
    """The cache folder, its bound, and its entries' count and size."""
    listing = entries()
    return {"folder": str(cache_dir()), "entries": len(listing),
            "bytes": sum(e["bytes"] for e in listing), "max_bytes": max_bytes(),
            "format": FORMAT}


def clear() -> int:
    """Remove every entry (and staged files); the number of entries removed."""
    folder = cache_dir()
    if not folder.is_dir():
        return 0
    n = 0
    for path in list(folder.iterdir()):
        if path.suffix in (*SUFFIXES, ".json", ".tmp") and path.is_file():
            n += path.suffix in SUFFIXES
            path.unlink(missing_ok=True)
    return n
