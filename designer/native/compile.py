"""Compiling CasADi functions to native code, cached on disk, and calling
them without per-call overhead.

A CasADi function is generated as C, compiled once with the system's C
compiler and kept in a cache folder keyed by the hash of its source, so a
new process (or a second run of a benchmark) loads it in milliseconds.
Where no compiler is available, or ``DESIGNER_JIT=0``, the function runs in
CasADi's virtual machine instead: slower, same numbers.

Environment
-----------
DESIGNER_JIT : "0" to disable native compilation.
DESIGNER_CACHE : cache folder (default ``~/.cache/designer``).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca
import numpy as np

CFLAGS = ["-O2", "-fPIC", "-shared"]


def cache_dir() -> Path:
    return Path(os.environ.get("DESIGNER_CACHE", Path.home() / ".cache" / "designer"))


def jit_enabled() -> bool:
    return os.environ.get("DESIGNER_JIT", "1") != "0" and shutil.which("gcc") is not None


def shared_library(name: str, source: str, flags: list[str]) -> Path:
    """The shared library of C ``source`` compiled with ``flags``, from the
    cache (keyed by the hash of source and flags) or compiled into it.

    Raises OSError or subprocess.CalledProcessError when it cannot be built.
    """
    digest = hashlib.sha256((source + " ".join(flags)).encode()).hexdigest()[:24]
    lib = cache_dir() / f"{name}-{digest}.so"
    if not lib.exists():
        lib.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryDirectory() as tmp:
            c_file = Path(tmp, f"{name}.c")
            c_file.write_text(source)
            out = Path(tmp, "out.so")
            subprocess.run(["gcc", *flags, str(c_file), "-o", str(out), "-lm"],
                           check=True, capture_output=True)
            # atomic: another process may be compiling the same library
            fd, staged = tempfile.mkstemp(dir=lib.parent, suffix=".so.tmp")
            os.close(fd)
            shutil.copyfile(out, staged)
            os.replace(staged, lib)
    return lib


def native_library(f: ca.Function) -> tuple[ca.Function, Path | None]:
    """``f`` compiled to a shared library (cached) and that library, or
    ``(f, None)`` when compilation is disabled or fails (``f`` then runs in
    CasADi's virtual machine)."""
    if not jit_enabled():
        return f, None
    try:
        with tempfile.TemporaryDirectory() as tmp:
            gen = ca.CodeGenerator(f"{f.name()}.c", {"with_header": False})
            gen.add(f)
            gen.generate(tmp + os.sep)
            source = Path(tmp, f"{f.name()}.c").read_text()
        lib = shared_library(f.name(), source, CFLAGS)
        return ca.external(f.name(), str(lib)), lib
    except (OSError, subprocess.CalledProcessError, RuntimeError):
        return f, None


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
