"""Compiling CasADi functions to native code, cached on disk, and calling
them without per-call overhead.

A CasADi function is generated as C, compiled once with the system's C
compiler and kept in the compile cache (:mod:`designer.native.cache`). The
model's functions are keyed on what determines them — the problem's
structure and options, the package version and a hash of its source — so a
new process loads the library without building the symbolic graph or
generating C (:func:`native_function`). Where no compiler is available, or
``DESIGNER_JIT=0``, the function runs in CasADi's virtual machine instead:
slower, same numbers; a compiler that fails says so once.

Compilation longer than a second says on stderr what it compiles, that it
happens once and where the cache is (``DESIGNER_PROGRESS=0`` silences it);
a caller that knows it needs n builds (:func:`is_cached` counts them) passes
``count=(k, n)`` and the message says "compiling k of n" and how long one
build takes: the mean of this process's builds of that function, else the
last one recorded in the cache folder.

Processes share the cache: a library that several need at once is built by
one, under the entry's lock, while the others wait (saying so after a
second) and then load it (see :mod:`designer.native.cache`).

Environment
-----------
DESIGNER_JIT : "0" to disable native compilation.
DESIGNER_CACHE, DESIGNER_CACHE_MAX_MB : see :mod:`designer.native.cache`.
DESIGNER_PROGRESS : "0" for no stage messages.
"""

from __future__ import annotations

import contextlib
import ctypes
import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path

import casadi as ca
import numpy as np

from designer.native import cache

CFLAGS = ["-O2", "-fPIC", "-shared"]
STAGE_AFTER = 1.0
"""s; a compilation still running after this long is announced on stderr."""
_WARNED: list[bool] = []
_BUILT: dict[str, list[float]] = {}
"""This process's build times [s] by function name: the estimate of the next."""
_PINNED: dict[str, ctypes.CDLL] = {}


def cache_dir() -> Path:
    return cache.cache_dir()


def jit_enabled() -> bool:
    return os.environ.get("DESIGNER_JIT", "1") != "0" and shutil.which("gcc") is not None


def warn_fallback(what: str, exc: BaseException, stacklevel: int = 3) -> None:
    """One warning per process: the compiler failed, the functions run in
    CasADi's virtual machine (same numbers, slower). ``stacklevel`` is
    :func:`warnings.warn`'s (3: the line that called this function's caller)."""
    if not _WARNED:
        _WARNED.append(True)
        detail = getattr(exc, "stderr", b"") or b""
        detail = detail.decode(errors="replace").strip().splitlines()[:1] if detail else [str(exc)]
        warnings.warn(f"designer: could not compile {what} ({' '.join(detail)}); running in "
                      "CasADi's virtual machine instead (same results, slower)",
                      RuntimeWarning, stacklevel=stacklevel)


class _Stage:
    """Announces a compilation on stderr once it has taken longer than
    :data:`STAGE_AFTER`, and its end. With ``count`` (build k of n) it says
    so, and ``each`` [s], how long one build takes, when known; ``waiting``
    announces a wait for another process that builds it instead."""

    def __init__(self, what: str, count: tuple[int, int] | None = None,
                 each: float | None = None, waiting: bool = False):
        self.what, self.count, self.each, self.waiting = what, count, each, waiting
        self.said = False
        self.seconds = 0.0
        self.t0 = time.perf_counter()
        self._timer = None
        if os.environ.get("DESIGNER_PROGRESS", "1") != "0":
            self._timer = threading.Timer(STAGE_AFTER, self._say)
            self._timer.daemon = True
            self._timer.start()

    def message(self) -> str:
        if self.waiting:
            return f"designer: waiting for another process that builds {self.what} ..."
        if self.count is None:
            return f"designer: building {self.what} (once: kept in {cache_dir()}) ..."
        k, n = self.count
        about = "" if self.each is None else f" (about {_seconds(self.each)} s each)"
        return f"designer: compiling {k} of {n}: {self.what}{about} ..."

    def _say(self) -> None:
        self.said = True
        print(self.message(), file=sys.stderr, flush=True)

    def done(self) -> float:
        """Stop; the seconds it took."""
        if self._timer is not None:
            self._timer.cancel()
        self.seconds = time.perf_counter() - self.t0
        if self.said and not self.waiting:
            print(f"designer: built {self.what} in {self.seconds:.1f} s", file=sys.stderr, flush=True)
        return self.seconds


def _seconds(t: float) -> str:
    return f"{t:.1f}" if t < 10 else f"{t:.0f}"


def _estimate(name: str) -> float | None:
    """How long a build of ``name`` takes [s]: the mean of this process's
    builds of it, else the last one recorded in the cache folder, else None."""
    done = _BUILT.get(name)
    if done:
        return sum(done) / len(done)
    try:
        return cache.build_time(name)
    except OSError:
        return None


def _record(name: str, seconds: float) -> None:
    _BUILT.setdefault(name, []).append(seconds)
    try:
        cache.note_build_time(name, seconds)
    except OSError:
        pass  # an estimate for a message: not worth failing a build


def _building(name: str, what: str, count: tuple[int, int] | None) -> _Stage:
    return _Stage(what, count, _estimate(name) if count is not None else None)


@contextlib.contextmanager
def _held(entry: str, what: str, shared: bool = False) -> Iterator[None]:
    """The lock of ``entry``; waiting for it (another process builds it) is
    announced like a compilation."""
    with contextlib.ExitStack() as held:
        try:
            held.enter_context(cache.locked(entry, shared, wait=False))
        except BlockingIOError:
            stage = _Stage(what, waiting=True)
            try:
                held.enter_context(cache.locked(entry, shared))
            finally:
                stage.done()
        yield


@contextlib.contextmanager
def _entry(entry: str, what: str, suffix: str = ".so") -> Iterator[Path | None]:
    """The cache's file of ``entry``, or None: a miss, that the block builds
    and installs. Held meanwhile: the entry's lock, shared for a hit (loading
    it), exclusive for a miss — taken once the process that builds it, if
    any, is done, and the cache looked up again: it may have installed it."""
    with _held(entry, what, shared=True):
        lib = cache.lookup(entry, suffix)
        if lib is not None:
            yield lib
            return
    with _held(entry, what):
        yield cache.lookup(entry, suffix)


def _gcc(name: str, source: str, flags: list[str], out_dir: str) -> Path:
    c_file = Path(out_dir, f"{name}.c")
    c_file.write_text(source)
    out = Path(out_dir, "out.so")
    subprocess.run(["gcc", *flags, str(c_file), "-o", str(out), "-lm"],
                   check=True, capture_output=True)
    return out


def _pin(lib: Path) -> Path:
    """``lib``, loaded into this process (while its lock is still held) so
    that the caller's load finds it even if another process evicts the file."""
    if str(lib) not in _PINNED:
        _PINNED[str(lib)] = ctypes.CDLL(str(lib))
    return lib


def shared_library(name: str, source: str, flags: list[str],
                   count: tuple[int, int] | None = None) -> Path:
    """The shared library of C ``source`` compiled with ``flags``, from the
    cache (keyed by the hash of source and flags) or compiled into it;
    ``count=(k, n)``: this is build k of the n this command needs (for the
    stage message). The library is loaded into the process before it is
    returned (the caller's ``dlopen`` of it returns that).

    Raises OSError or subprocess.CalledProcessError when it cannot be built.
    """
    entry = cache.stem(name, hashlib.sha256((source + " ".join(flags)).encode()).hexdigest())
    with _entry(entry, name) as lib:
        if lib is None:
            stage = _building(name, name, count)
            try:
                with tempfile.TemporaryDirectory() as tmp:
                    lib = cache.install(entry, _gcc(name, source, flags, tmp), name)
            finally:
                stage.done()
            _record(name, stage.seconds)
        return _pin(lib)


def _function_entry(name: str, key) -> str:
    return cache.stem(name, (key, cache.source_hash(), CFLAGS))


def is_cached(name: str, key) -> bool:
    """Whether :func:`native_function` ``(name, key, ...)`` would load its
    library from the cache rather than build it (so a caller can count the
    builds it needs before it starts them). False when nothing is compiled
    (no compiler, ``DESIGNER_JIT=0``). Takes no lock: another process may
    install or evict it meanwhile."""
    return jit_enabled() and cache.present(_function_entry(name, key))


def native_function(name: str, key, build: Callable[[], ca.Function], what: str | None = None,
                    count: tuple[int, int] | None = None) -> tuple[ca.Function, Path | None]:
    """The compiled function ``name`` keyed by ``key``, and its library.

    On a cache hit the library is loaded (``casadi.external``) and ``build``
    is not called: ``key`` must determine the function completely (the
    problem's structure and the options it is built with; the package
    version and source hash are added here). On a miss ``build()`` makes
    the symbolic function (named ``name``), which is generated as C,
    compiled and installed — by one process when several need it at once,
    the others waiting for it. Without a compiler, or when it fails (one
    warning), returns ``(build(), None)``: CasADi's virtual machine.
    ``count=(k, n)``: this is build k of the n this command needs (for the
    stage message; :func:`is_cached` tells which are needed).
    """
    if not jit_enabled():
        return build(), None
    what = what or name
    entry = _function_entry(name, key)
    with contextlib.ExitStack() as held:
        try:
            lib = held.enter_context(_entry(entry, what))
        except OSError as exc:
            warn_fallback(what, exc)
            return build(), None
        if lib is not None:
            return ca.external(name, str(lib)), lib
        return _compiled(entry, name, build, what, count)


def _compiled(entry: str, name: str, build: Callable[[], ca.Function], what: str,
              count: tuple[int, int] | None) -> tuple[ca.Function, Path | None]:
    """:func:`native_function` on a miss, the entry's lock held: build,
    generate, compile, install and load it (or fall back, warning)."""
    stage = _building(name, what, count)
    try:
        f = build()
        try:
            with tempfile.TemporaryDirectory() as tmp:
                source = _c_source(f, name, tmp)
                lib = cache.install(entry, _gcc(name, source, CFLAGS, tmp), what)
            loaded = ca.external(name, str(lib))
        except (OSError, subprocess.CalledProcessError, RuntimeError) as exc:
            warn_fallback(what, exc, stacklevel=4)  # the caller of native_function
            return f, None
    finally:
        stage.done()
    _record(name, stage.seconds)
    return loaded, lib


def _c_source(f: ca.Function, name: str, folder: str) -> str:
    """The C source of ``f`` as CasADi generates it into ``folder`` (``name``.c)."""
    gen = ca.CodeGenerator(f"{name}.c", {"with_header": False})
    gen.add(f)
    gen.generate(folder + os.sep)
    return Path(folder, f"{name}.c").read_text()


def native_library(f: ca.Function) -> tuple[ca.Function, Path | None]:
    """``f`` compiled to a shared library (cached, keyed by its generated
    C) and that library, or ``(f, None)`` when compilation is disabled or
    fails (``f`` then runs in CasADi's virtual machine). Prefer
    :func:`native_function`, which skips the code generation on a hit."""
    if not jit_enabled():
        return f, None
    try:
        with tempfile.TemporaryDirectory() as tmp:
            source = _c_source(f, f.name(), tmp)
        lib = shared_library(f.name(), source, CFLAGS)
        return ca.external(f.name(), str(lib)), lib
    except (OSError, subprocess.CalledProcessError, RuntimeError) as exc:
        warn_fallback(f.name(), exc)
        return f, None


def serialized_functions(name: str, key, build: Callable[[], dict],
                         what: str | None = None) -> tuple[dict, bool]:
    """Symbolic functions keyed by ``key``, from the cache (deserialized:
    ``casadi.FileDeserializer``, no graph built) or built by ``build()`` and
    serialized into it (by one process when several need them at once).
    Returns the functions by name and whether they were loaded. ``key``
    must determine them completely (the package version and source hash
    are added here)."""
    what = what or name
    entry = cache.stem(name, (key, cache.source_hash()))
    with contextlib.ExitStack() as held:
        try:
            path = held.enter_context(_entry(entry, what, ".casadi"))
        except OSError:
            return _built(build, what), False  # an untrusted folder: build, and keep nothing
        if path is not None:
            functions = _deserialized(path)
            if functions is not None:
                return functions, True
            cache.remove(entry)  # verified yet unreadable: the next process builds it again
            return _built(build, what), False
        functions = _built(build, what)
        try:
            with tempfile.TemporaryDirectory() as tmp:
                staged = Path(tmp, "functions.casadi")
                s = ca.FileSerializer(str(staged))
                s.pack(list(functions))
                s.pack(list(functions.values()))
                del s  # closes the file
                cache.install(entry, staged, what, suffix=".casadi")
        except (OSError, RuntimeError):
            pass  # not kept: the next process builds them again
        return functions, False


def _built(build: Callable[[], dict], what: str) -> dict:
    stage = _Stage(what)
    try:
        return build()
    finally:
        stage.done()


def _deserialized(path: Path) -> dict | None:
    """The functions serialized in ``path`` by name, or None if unreadable."""
    try:
        d = ca.FileDeserializer(str(path))
        names = d.unpack()
        functions = d.unpack()
    except RuntimeError:
        return None
    return dict(zip(names, functions)) if len(names) == len(functions) else None


class FastCall:
    """Call a CasADi function through preallocated buffers.

    ``fast(*args)`` copies the arguments into the function's input buffers,
    evaluates, and returns the output buffers as numpy arrays (dense,
    column-major flattened): views that the next call overwrites, so copy
    what you keep.
    """

    def __init__(self, f: ca.Function):
        self.function = f
        self._buf, self._eval = f.buffer()
        self._args = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
        self._res = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
        for i, a in enumerate(self._args):
            self._buf.set_arg(i, memoryview(a))
        for i, r in enumerate(self._res):
            self._buf.set_res(i, memoryview(r))

    def __call__(self, *args) -> list[np.ndarray]:
        for dst, src in zip(self._args, args):
            dst[:] = src
        self._eval()
        return self._res
