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
happens once and where the cache is (``DESIGNER_PROGRESS=0`` silences it).

Environment
-----------
DESIGNER_JIT : "0" to disable native compilation.
DESIGNER_CACHE, DESIGNER_CACHE_MAX_MB : see :mod:`designer.native.cache`.
DESIGNER_PROGRESS : "0" for no stage messages.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import threading
import time
import warnings
from collections.abc import Callable
from pathlib import Path

import casadi as ca
import numpy as np

from designer.native import cache

CFLAGS = ["-O2", "-fPIC", "-shared"]
STAGE_AFTER = 1.0
"""s; a compilation still running after this long is announced on stderr."""
_WARNED: list[bool] = []


def cache_dir() -> Path:
    return cache.cache_dir()


def jit_enabled() -> bool:
    return os.environ.get("DESIGNER_JIT", "1") != "0" and shutil.which("gcc") is not None


def warn_fallback(what: str, exc: BaseException) -> None:
    """One warning per process: the compiler failed, the functions run in
    CasADi's virtual machine (same numbers, slower)."""
    if not _WARNED:
        _WARNED.append(True)
        detail = getattr(exc, "stderr", b"") or b""
        detail = detail.decode(errors="replace").strip().splitlines()[:1] if detail else [str(exc)]
        warnings.warn(f"designer: could not compile {what} ({' '.join(detail)}); running in "
                      "CasADi's virtual machine instead (same results, slower)",
                      RuntimeWarning, stacklevel=3)


class _Stage:
    """Announces a compilation on stderr once it has taken longer than
    :data:`STAGE_AFTER`, and its end."""

    def __init__(self, what: str):
        self.what = what
        self.said = False
        self.t0 = time.perf_counter()
        self._timer = None
        if os.environ.get("DESIGNER_PROGRESS", "1") != "0":
            self._timer = threading.Timer(STAGE_AFTER, self._say)
            self._timer.daemon = True
            self._timer.start()

    def _say(self) -> None:
        self.said = True
        print(f"designer: building {self.what} (once: kept in {cache_dir()}) ...",
              file=sys.stderr, flush=True)

    def done(self) -> None:
        if self._timer is not None:
            self._timer.cancel()
        if self.said:
            print(f"designer: built {self.what} in {time.perf_counter() - self.t0:.1f} s",
                  file=sys.stderr, flush=True)


def _gcc(name: str, source: str, flags: list[str], out_dir: str) -> Path:
    c_file = Path(out_dir, f"{name}.c")
    c_file.write_text(source)
    out = Path(out_dir, "out.so")
    subprocess.run(["gcc", *flags, str(c_file), "-o", str(out), "-lm"],
                   check=True, capture_output=True)
    return out


def shared_library(name: str, source: str, flags: list[str]) -> Path:
    """The shared library of C ``source`` compiled with ``flags``, from the
    cache (keyed by the hash of source and flags) or compiled into it.

    Raises OSError or subprocess.CalledProcessError when it cannot be built.
    """
    entry = cache.stem(name, hashlib.sha256((source + " ".join(flags)).encode()).hexdigest())
    lib = cache.lookup(entry)
    if lib is None:
        stage = _Stage(name)
        try:
            with tempfile.TemporaryDirectory() as tmp:
                lib = cache.install(entry, _gcc(name, source, flags, tmp), name)
        finally:
            stage.done()
    return lib


def native_function(name: str, key, build: Callable[[], ca.Function],
                    what: str | None = None) -> tuple[ca.Function, Path | None]:
    """The compiled function ``name`` keyed by ``key``, and its library.

    On a cache hit the library is loaded (``casadi.external``) and ``build``
    is not called: ``key`` must determine the function completely (the
    problem's structure and the options it is built with; the package
    version and source hash are added here). On a miss ``build()`` makes
    the symbolic function (named ``name``), which is generated as C,
    compiled and installed. Without a compiler, or when it fails (one
    warning), returns ``(build(), None)``: CasADi's virtual machine.
    """
    if not jit_enabled():
        return build(), None
    entry = cache.stem(name, (key, cache.source_hash(), CFLAGS))
    try:
        lib = cache.lookup(entry)
    except OSError as exc:
        warn_fallback(what or name, exc)
        return build(), None
    if lib is not None:
        return ca.external(name, str(lib)), lib
    stage = _Stage(what or name)
    f = build()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            source = _c_source(f, name, tmp)
            lib = cache.install(entry, _gcc(name, source, CFLAGS, tmp), what or name)
        return ca.external(name, str(lib)), lib
    except (OSError, subprocess.CalledProcessError, RuntimeError) as exc:
        warn_fallback(what or name, exc)
        return f, None
    finally:
        stage.done()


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
    serialized into it. Returns the functions by name and whether they
    were loaded. ``key`` must determine them completely (the package
    version and source hash are added here)."""
    entry = cache.stem(name, (key, cache.source_hash()))
    try:
        path = cache.lookup(entry, ".casadi")
    except OSError:
        path = None  # an untrusted folder: build, and keep nothing
    if path is not None:
        try:
            d = ca.FileDeserializer(str(path))
            names = d.unpack()
            functions = d.unpack()
            if len(names) == len(functions):
                return dict(zip(names, functions)), True
        except RuntimeError:
            pass
        cache.remove(entry)
    stage = _Stage(what or name)
    try:
        functions = build()
    finally:
        stage.done()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            staged = Path(tmp, "functions.casadi")
            s = ca.FileSerializer(str(staged))
            s.pack(list(functions))
            s.pack(list(functions.values()))
            del s  # closes the file
            cache.install(entry, staged, what or name, suffix=".casadi")
    except (OSError, RuntimeError):
        pass  # not kept: the next process builds them again
    return functions, False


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
