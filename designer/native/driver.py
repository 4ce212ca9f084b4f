"""The adaptive DOP853 loop in C: whole segments of steps in one call.

The single-case simulator (:func:`designer.simulation.trajectory.integrate`) spends
most of its time not in the model but in Python between steps. Here the
loop of one segment (a stretch of the window with a fixed hybrid mode) —
step-size control, rejections, recording the accepted steps — runs in a
small C function that calls the compiled DOP853 step of
:func:`designer.simulation.dop853.dop853_step` through its function pointer.

It does exactly what the Python loop does, with the same floating-point
operations in the same order, so both give identical trajectories (tested).
Spring contact changes stay in Python: the step also returns the springs'
deflections at its end, and the C loop hands back any step whose end puts
a watched deflection on the other side of zero, unrecorded, for the caller
to locate the event by Brent's method (as before).

The C source is compiled once with the system's compiler and cached like
the model's functions (:mod:`designer.native.compile`); without a compiler, or
with ``DESIGNER_JIT=0``, :func:`segment_driver` returns None and the
Python loop runs.
"""

from __future__ import annotations

import ctypes
import subprocess
from pathlib import Path

import numpy as np

from designer.native.compile import jit_enabled, shared_library, warn_fallback

SOURCE = r"""
#include <math.h>
#include <string.h>

typedef long long casadi_int;
typedef int (*casadi_fn)(const double** arg, double** res, casadi_int* iw, double* w, int mem);

/* DOP853 steps of `fptr` (inputs x, t, h, p, tol[, mode]; outputs x_new,
   error, F (7 nx), g (ng)) from t to t_end; `mode` is NULL for a step
   specialised to its mode.
   Returns 0 at t_end; 1 when an accepted step ends with a watched g on the
   other side of zero (sign[i] = +1: must stay > 0, -1: must stay <= 0,
   0: not watched): that step is not recorded, pending = {h, factor,
   to_end}; 2 when `cap` steps are recorded; -1 when the step collapsed;
   -2 when the step function failed. */
int dop853_segment(void* fptr, const double** arg, double** res, casadi_int* iw, double* w,
                   int nx, int ng, const double* p, double* x, double* state,
                   double t_end, double rtol, double merge, double safety,
                   double min_factor, double max_factor, const double* sign, int cap,
                   double* out_t0, double* out_t1, double* out_h, double* out_y0,
                   double* out_F, int* n_out, double* x_new, double* err, double* F,
                   double* g, double* pending, const double* mode)
{
    casadi_fn step = (casadi_fn)fptr;
    double t = state[0], h_try = state[1], tt, hh, tol = rtol;
    int n = 0, i;
    arg[0] = x; arg[1] = &tt; arg[2] = &hh; arg[3] = p; arg[4] = &tol;
    if (mode) arg[5] = mode;
    res[0] = x_new; res[1] = err; res[2] = F; res[3] = ng ? g : 0;
    *n_out = 0;
    while (t < t_end - merge) {
        double h = fmin(h_try, t_end - t), factor, en;
        int to_end, crossed = 0;
        if (n == cap) { state[0] = t; state[1] = h_try; *n_out = n; return 2; }
        for (;;) {
            tt = t; hh = h;
            if (step(arg, res, iw, w, 0)) return -2;
            en = err[0];
            if (en < 1) {
                factor = en == 0 ? max_factor : fmin(max_factor, safety * pow(en, -1.0 / 8));
                break;
            }
            h *= fmax(min_factor, safety * pow(en, -1.0 / 8));
            if (h < 1e-12) { state[0] = t; state[1] = h_try; *n_out = n; return -1; }
        }
        to_end = h == t_end - t;
        for (i = 0; i < ng; i++)
            if (sign[i] != 0 && ((sign[i] > 0) != (g[i] > 0))) crossed = 1;
        if (crossed) {
            pending[0] = h; pending[1] = factor; pending[2] = to_end;
            state[0] = t; state[1] = h_try; *n_out = n;
            return 1;
        }
        out_t0[n] = t; out_t1[n] = t + h; out_h[n] = h;
        memcpy(out_y0 + (size_t)n * nx, x, sizeof(double) * nx);
        {   /* F is column-major (7, nx): stored row-major, as the trajectory keeps it */
            double* o = out_F + (size_t)n * 7 * nx;
            int r, c;
            for (r = 0; r < 7; r++)
                for (c = 0; c < nx; c++) o[r * nx + c] = F[r + 7 * c];
        }
        n++;
        memcpy(x, x_new, sizeof(double) * nx);
        t = to_end ? t_end : t + h;
        if (!to_end) h_try = h * factor;  /* a step cut short by the grid says nothing of h */
    }
    state[0] = t; state[1] = h_try; *n_out = n;
    return 0;
}

/* dop853_segment with its arguments packed in three arrays (one cheap
   call from Python): pointers, doubles, ints, in the order above. */
int dop853_segment_packed(void** a, const double* d, const int* k)
{
    return dop853_segment(a[0], (const double**)a[1], (double**)a[2], (casadi_int*)a[3],
                          (double*)a[4], k[0], k[1], (const double*)a[5], (double*)a[6],
                          (double*)a[7], d[0], d[1], d[2], d[3], d[4], d[5],
                          (const double*)a[8], k[2], (double*)a[9], (double*)a[10],
                          (double*)a[11], (double*)a[12], (double*)a[13], (int*)a[14],
                          (double*)a[15], (double*)a[16], (double*)a[17], (double*)a[18],
                          (double*)a[19], (const double*)a[20]);
}

/* Cases lo..hi-1 of a function mapped over cases: input j of case i at
   in[j] + i nnz_in[j], output j at out[j] + i nnz_out[j] (the layout of
   CasADi's map). Each thread passes its own arg, res, iw, w. */
int batch_map(void* fptr, int n_in, double** in, const long long* nnz_in, int n_out,
              double** out, const long long* nnz_out, long long lo, long long hi,
              const double** arg, double** res, casadi_int* iw, double* w)
{
    casadi_fn f = (casadi_fn)fptr;
    long long i;
    int j;
    for (i = lo; i < hi; i++) {
        for (j = 0; j < n_in; j++) arg[j] = in[j] + i * nnz_in[j];
        for (j = 0; j < n_out; j++) res[j] = out[j] + i * nnz_out[j];
        if (f(arg, res, iw, w, 0)) return 1;
    }
    return 0;
}

/* Dense output of n recorded steps (t0, h, y0 (n nx), F (n 7 nx)) at m
   times t (any order), columns cols of the state (nc <= 64 at a time):
   out (m nc); idx (m) the step of each time (the last with t0 <= t,
   right-continuous at switches; the first step before it). */
void dop853_dense(const double* t0, const double* h, const double* y0, const double* F,
                  int n, int nx, const double* t, int m, const int* cols, int nc,
                  double* out, long long* idx)
{
    int i = 0, last = -1, r, c, k;
    double w[7], G[7][64], Y[64], acc[64];
    for (r = 0; r < m; r++) {
        double s, u, *o = out + (size_t)r * nc;
        while (i > 0 && t0[i] > t[r]) i--;
        while (i + 1 < n && t0[i + 1] <= t[r]) i++;
        idx[r] = i;
        if (i != last) {  /* this step's coefficients of the wanted columns, contiguous */
            const double *Fi = F + (size_t)i * 7 * nx, *yi = y0 + (size_t)i * nx;
            for (k = 0; k < 7; k++)
                for (c = 0; c < nc; c++) G[k][c] = Fi[k * nx + cols[c]];
            for (c = 0; c < nc; c++) Y[c] = yi[cols[c]];
            last = i;
        }
        s = (t[r] - t0[i]) / h[i];
        u = 1 - s;
        w[0] = s; w[1] = s * u; w[2] = w[1] * s; w[3] = w[2] * u;
        w[4] = w[3] * s; w[5] = w[4] * u; w[6] = w[5] * s;
        for (c = 0; c < nc; c++) acc[c] = Y[c];
        for (k = 0; k < 7; k++)
            for (c = 0; c < nc; c++) acc[c] += w[k] * G[k][c];
        memcpy(o, acc, sizeof(double) * nc);
    }
}
"""

DRIVER_CFLAGS = ["-O3", "-fPIC", "-shared"]
"""-O3 (vectorised loops) without any flag that changes floating-point
semantics: every element is still computed by the same operations in the
same order."""

CAP = 512
"""Steps recorded per call (a longer segment takes several calls)."""

_LIBRARY: list = []


def _library():
    """The compiled driver (cached on disk by the hash of its source), or None."""
    if _LIBRARY:
        return _LIBRARY[0]
    lib = None
    if jit_enabled():
        try:
            lib = ctypes.CDLL(str(shared_library("dop853_driver", SOURCE, DRIVER_CFLAGS)))
            lib.dop853_segment.restype = ctypes.c_int
            P, I, D = ctypes.c_void_p, ctypes.c_int, ctypes.c_double
            lib.dop853_segment.argtypes = [P, P, P, P, P, I, I, P, P, P, D, D, D, D, D, D, P, I,
                                           P, P, P, P, P, P, P, P, P, P, P, P]
            lib.dop853_segment_packed.restype = ctypes.c_int
            lib.dop853_segment_packed.argtypes = [P, P, P]
            lib.batch_map.restype = ctypes.c_int
            lib.batch_map.argtypes = [P, I, P, P, I, P, P, ctypes.c_longlong, ctypes.c_longlong,
                                      P, P, P, P]
            lib.dop853_dense.restype = None
            lib.dop853_dense.argtypes = [P, P, P, P, I, I, P, I, P, I, P, P]
        except (OSError, subprocess.CalledProcessError) as exc:
            warn_fallback("the DOP853 driver", exc)
            lib = None
    _LIBRARY.append(lib)
    return lib


def _ptr(a: np.ndarray) -> int:
    return a.ctypes.data


class SegmentDriver:
    """Runs segments of DOP853 steps of one compiled step function in C.

    Parameters
    ----------
    step : casadi.Function
        The native step (a ``ca.external`` of a compiled library); with a
        sixth input ``mode`` when it serves every mode.
    library : Path
        Its shared library.
    nx, ng : int
        State size; number of watched outputs ``g`` (deflections), 0 if none.
    """

    def __init__(self, step, library: Path, nx: int, ng: int):
        self.lib = _library()
        handle = ctypes.CDLL(str(library))
        self.fptr = ctypes.cast(getattr(handle, step.name()), ctypes.c_void_p)
        self._handle = handle  # keeps the library loaded
        self.nx, self.ng = nx, ng
        self.mode_input = step.n_in() == 6
        self.arg = (ctypes.c_void_p * max(step.sz_arg(), 6))()
        self.res = (ctypes.c_void_p * max(step.sz_res(), 4))()
        self.iw = np.zeros(max(step.sz_iw(), 1), dtype=np.int64)
        self.w = np.zeros(max(step.sz_w(), 1))
        self.t0, self.t1, self.h = np.empty(CAP), np.empty(CAP), np.empty(CAP)
        self.y0 = np.empty((CAP, nx))
        self.F = np.empty((CAP, 7 * nx))
        self.x_new, self.err = np.empty(nx), np.empty(1)
        self.F_pending, self.g = np.empty(7 * nx), np.empty(max(ng, 1))
        self.pending = np.empty(3)
        self.state = np.empty(2)
        self.n = np.zeros(1, dtype=np.intc)
        self.no_watch = np.zeros(1)
        # addresses of the buffers, fixed for the driver's life
        self._fixed = [ctypes.addressof(self.arg), ctypes.addressof(self.res), _ptr(self.iw),
                       _ptr(self.w)]
        # the packed call's pointer block: fixed entries now, p, x, the
        # watch signs and the mode (5, 6, 8, 20) per call
        self.pointers = np.zeros(21, dtype=np.uint64)
        self.pointers[:5] = [self.fptr.value, *self._fixed]
        self.pointers[7] = _ptr(self.state)
        self.pointers[8] = _ptr(self.no_watch)
        self.pointers[9:20] = [_ptr(a) for a in (self.t0, self.t1, self.h, self.y0, self.F, self.n,
                                               self.x_new, self.err, self.F_pending, self.g,
                                               self.pending)]
        self.doubles = np.zeros(6)
        self.ints = np.array([nx, ng, CAP], dtype=np.intc)
        self._block = (_ptr(self.pointers), _ptr(self.doubles), _ptr(self.ints))
        self._held = [None, None, None, None]  # arrays whose addresses are in the block

    def run(self, x: np.ndarray, t: float, t_end: float, h_try: float, p: np.ndarray,
            rtol: float, merge: float, safety: float, min_factor: float, max_factor: float,
            sign: np.ndarray, mode: np.ndarray | None = None):
        """One call: integrate from ``t`` (state ``x``, updated in place)
        toward ``t_end`` (in ``mode``, for a step that takes it as input).

        Returns
        -------
        status : int
            As the C function (0 end, 1 pending crossing, 2 buffer full,
            -1 collapse, -2 failure).
        t, h_try : float
            Where it stopped and the next step to try.
        steps : tuple of ndarray
            ``(t0, t1, h, y0, F)`` of the recorded steps (copies; ``F`` as
            (n, 7, nx)).
        """
        self.state[0], self.state[1] = t, h_try
        if not (x.flags.c_contiguous and x.dtype == np.float64):
            raise TypeError("x must be a contiguous float64 array (it is updated in place)")
        p = np.ascontiguousarray(p, dtype=float)
        held = self._held
        for slot, a in ((0, p), (1, x)):  # addresses change only with the arrays
            if held[slot] is not a:
                held[slot] = a
                self.pointers[5 + slot] = _ptr(a)
        if self.ng:
            held[2] = sign = np.ascontiguousarray(sign, dtype=float)
            self.pointers[8] = _ptr(sign)
        if self.mode_input:
            held[3] = mode = np.array(mode, dtype=float)  # a copy: the caller changes its own
            self.pointers[20] = _ptr(mode)
        d = self.doubles
        d[0], d[1], d[2], d[3], d[4], d[5] = t_end, rtol, merge, safety, min_factor, max_factor
        status = self.lib.dop853_segment_packed(*self._block)
        n = int(self.n[0])
        steps = (self.t0[:n].copy(), self.t1[:n].copy(), self.h[:n].copy(), self.y0[:n].copy(),
                 self.F[:n].reshape(n, 7, self.nx).copy())
        return status, float(self.state[0]), float(self.state[1]), steps


def dense_states(traj, t: np.ndarray, columns) -> tuple[np.ndarray, np.ndarray] | None:
    """Dense output of a trajectory's steps at times ``t`` (m,) for state
    ``columns``: states (m, len(columns)) and the step of each time, by the
    C loop; None without the compiled library.

    The addresses of the trajectory's step arrays are kept on it (they do
    not change), so a call converts only its own arguments."""
    lib = _library()
    if lib is None:
        return None
    fixed = traj.__dict__.get("_dense_pointers")
    if fixed is None:
        arrays = [np.ascontiguousarray(a, dtype=float) for a in (traj.t0, traj.h, traj.y0, traj.F)]
        fixed = (arrays, [_ptr(a) for a in arrays], len(traj.t0), traj.y0.shape[1])
        traj.__dict__["_dense_pointers"] = fixed
    _, pointers, n, nx = fixed
    m = len(t)
    t = np.ascontiguousarray(t, dtype=float)
    cols = np.ascontiguousarray(columns, dtype=np.intc)
    if len(cols) > 64:  # the C loop takes 64 columns at a time
        parts = [dense_states(traj, t, cols[a:a + 64]) for a in range(0, len(cols), 64)]
        return np.hstack([x for x, _ in parts]), parts[0][1]
    out = np.empty((m, len(cols)))
    idx = np.empty(m, dtype=np.int64)
    lib.dop853_dense(*pointers, n, nx, _ptr(t), m, _ptr(cols), len(cols), _ptr(out), _ptr(idx))
    return out, idx


class NativeMap:
    """A compiled single-case function evaluated over n cases laid out as
    CasADi's ``map`` lays them, by a C loop split over ``threads`` Python
    threads (ctypes releases the interpreter lock during the call, so the
    threads run on separate cores). Same interface as the batch
    evaluator's buffered map: ``f(args, results)`` with contiguous float64
    arrays, and ``nnz_out(i)`` for all n cases.

    Every case is evaluated by the same compiled function, alone, so the
    results are those of CasADi's map, whatever the number of threads.
    """

    def __init__(self, f, library: Path, n: int, threads: int, pool=None):
        self.lib = _library()
        handle = ctypes.CDLL(str(library))
        self._handle = handle
        self.fptr = ctypes.cast(getattr(handle, f.name()), ctypes.c_void_p).value
        self.n = n
        self.threads = max(1, min(int(threads), n))
        self.pool = pool
        self.nnz_in = np.array([f.nnz_in(i) for i in range(f.n_in())], dtype=np.int64)
        self._nnz_out = np.array([f.nnz_out(i) for i in range(f.n_out())], dtype=np.int64)
        self._in = np.zeros(f.n_in(), dtype=np.uint64)
        self._out = np.zeros(f.n_out(), dtype=np.uint64)
        self._work = []
        for _ in range(self.threads):
            arg = (ctypes.c_void_p * max(f.sz_arg(), f.n_in()))()
            res = (ctypes.c_void_p * max(f.sz_res(), f.n_out()))()
            iw = np.zeros(max(f.sz_iw(), 1), dtype=np.int64)
            w = np.zeros(max(f.sz_w(), 1))
            self._work.append((arg, res, iw, w, ctypes.addressof(arg), ctypes.addressof(res),
                               _ptr(iw), _ptr(w)))
        self._keep = None

    def nnz_out(self, i: int) -> int:
        return int(self._nnz_out[i]) * self.n

    def __call__(self, args, results) -> None:
        for j, a in enumerate(args):
            self._in[j] = _ptr(a)
        for j, r in enumerate(results):
            self._out[j] = _ptr(r)
        self._keep = (args, results)
        fixed = (self.fptr, len(self._in), _ptr(self._in), _ptr(self.nnz_in), len(self._out),
                 _ptr(self._out), _ptr(self._nnz_out))
        cuts = [self.n * k // self.threads for k in range(self.threads + 1)]

        def run(k):
            *_, arg, res, iw, w = self._work[k]
            return self.lib.batch_map(*fixed, cuts[k], cuts[k + 1], arg, res, iw, w)

        if self.threads == 1 or self.pool is None:
            codes = [run(k) for k in range(self.threads)]
        else:
            # the first part on this thread: one hand-off fewer per call
            others = [self.pool.submit(run, k) for k in range(1, self.threads)]
            codes = [run(0)] + [f.result() for f in others]
        if any(codes):
            raise RuntimeError(f"evaluation of {self.n} cases failed")


__all__ = ["SOURCE", "NativeMap", "SegmentDriver", "dense_states"]
