"""A native (C) host loop over a cosim Master's call plan: the cost of the FMUs' own functions.

`NativePlan(master)` takes the plan cosim built for a scenario (the same instances, the same
fmi2Set*/fmi2DoStep/fmi2Get* calls in the same order, the same value-reference arrays and the
same store buffers) and runs it from a C loop compiled on the fly with `cc`: per call one
`clock_gettime` before and after, nothing else (no recording, no status handling beyond a
stop on Error/Fatal). So

  * its wall time is what a zero-overhead native host would spend, and
  * the sum of the per-call times is the time spent inside the FMUs' own functions;

per FMU the doStep durations of every step are kept (medians of item 3 in run_all.py).
`NativePlan(master, timed=False)` makes the same calls without the clocks (run_plan_bare):
the bare C loop that cosim's own loop is compared with in run_all.py (item 6, no-op FMI
functions in place of the FMUs').
Events are applied between segments by the master's own event code.
"""

from __future__ import annotations

import ctypes
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

C_SOURCE = r"""
#include <stddef.h>
#include <string.h>
#include <time.h>

typedef int (*io_fn)(void *, const unsigned *, size_t, void *);
typedef int (*step_fn)(void *, double, double, int);

typedef struct {
    long kind;               /* 0 set, 1 doStep, 2 get */
    long fmu;                /* index of the instance (for the doStep samples) */
    void *fn;
    void *comp;
    const unsigned *vr;
    size_t n;
    void *buf;
    long n_mm;
    const long *mm;          /* n_mm triples: dst, src, bytes */
} op_t;

static double now_ns(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e9 + ts.tv_nsec;
}

/* Steps k0..k1-1; returns the step reached (k1 unless a call returned > Warning, whose
   status goes to *status). op_ns[i] accumulates the time inside op i; samples (if not NULL)
   gets the doStep time of FMU f at step k in samples[k * n_fmus + f]. */
long run_plan(const op_t *ops, long n_ops, long k0, long k1, double start, double h,
              double *op_ns, double *samples, long n_fmus, int *status) {
    for (long k = k0; k < k1; k++) {
        double t = start + k * h;
        for (long i = 0; i < n_ops; i++) {
            const op_t *o = &ops[i];
            for (long j = 0; j < o->n_mm; j++)
                memmove((void *)o->mm[3 * j], (const void *)o->mm[3 * j + 1],
                        (size_t)o->mm[3 * j + 2]);
            double a = now_ns();
            int st = o->kind == 1 ? ((step_fn)o->fn)(o->comp, t, h, 1)
                                  : ((io_fn)o->fn)(o->comp, o->vr, o->n, o->buf);
            double d = now_ns() - a;
            op_ns[i] += d;
            if (o->kind == 1 && samples) samples[k * n_fmus + o->fmu] = d;
            if (st > 1) { *status = st; return k; }
        }
    }
    return k1;
}

/* What one clock pair adds to a call's measured time: the mean of n empty pairs [ns]. The
   time inside the FMUs' functions is the per-call sum less this per call. */
double clock_pair_ns(long n) {
    double sum = 0.0;
    for (long i = 0; i < n; i++) {
        double a = now_ns();
        sum += now_ns() - a;
    }
    return sum / (double)n;
}

/* The same calls without the clocks: a bare native host (no timing, no recording). */
long run_plan_bare(const op_t *ops, long n_ops, long k0, long k1, double start, double h,
                   int *status) {
    for (long k = k0; k < k1; k++) {
        double t = start + k * h;
        for (long i = 0; i < n_ops; i++) {
            const op_t *o = &ops[i];
            for (long j = 0; j < o->n_mm; j++)
                memmove((void *)o->mm[3 * j], (const void *)o->mm[3 * j + 1],
                        (size_t)o->mm[3 * j + 2]);
            int st = o->kind == 1 ? ((step_fn)o->fn)(o->comp, t, h, 1)
                                  : ((io_fn)o->fn)(o->comp, o->vr, o->n, o->buf);
            if (st > 1) { *status = st; return k; }
        }
    }
    return k1;
}
"""


class Op(ctypes.Structure):
    _fields_ = [("kind", ctypes.c_long), ("fmu", ctypes.c_long), ("fn", ctypes.c_void_p),
                ("comp", ctypes.c_void_p), ("vr", ctypes.c_void_p), ("n", ctypes.c_size_t),
                ("buf", ctypes.c_void_p), ("n_mm", ctypes.c_long), ("mm", ctypes.c_void_p)]


_LIB = None


def library(dest: Path | None = None):
    """The compiled runner (cached per process); RuntimeError without a C compiler."""
    global _LIB
    if _LIB is not None:
        return _LIB
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise RuntimeError("no C compiler (cc/gcc): the native host loop needs one")
    dest = Path(dest or tempfile.mkdtemp(prefix="native-host-"))
    src, so = dest / "native_host.c", dest / "libnativehost.so"
    src.write_text(C_SOURCE)
    subprocess.run([cc, "-O2", "-shared", "-fPIC", "-o", str(so), str(src)], check=True)
    lib = ctypes.CDLL(str(so))  # CDLL: the GIL is released, the FMUs take it per call
    lib.run_plan.restype = ctypes.c_long
    lib.run_plan.argtypes = [ctypes.POINTER(Op), ctypes.c_long, ctypes.c_long, ctypes.c_long,
                             ctypes.c_double, ctypes.c_double, ctypes.c_void_p,
                             ctypes.c_void_p, ctypes.c_long, ctypes.POINTER(ctypes.c_int)]
    lib.clock_pair_ns.restype = ctypes.c_double
    lib.clock_pair_ns.argtypes = [ctypes.c_long]
    lib.run_plan_bare.restype = ctypes.c_long
    lib.run_plan_bare.argtypes = [ctypes.POINTER(Op), ctypes.c_long, ctypes.c_long,
                                  ctypes.c_long, ctypes.c_double, ctypes.c_double,
                                  ctypes.POINTER(ctypes.c_int)]
    _LIB = lib
    return lib


def _addr(obj) -> int:
    if obj is None:
        return 0
    if isinstance(obj, int):
        return obj
    if isinstance(obj, ctypes.c_void_p):
        return obj.value or 0
    return ctypes.cast(obj, ctypes.c_void_p).value or 0


class NativePlan:
    """The master's plan (after master.initialize()) as an array of C call descriptors."""

    def __init__(self, master, samples: bool = True, timed: bool = True):
        """timed=False: run the calls bare (run_plan_bare: no clocks, so no per-call
        times and no doStep samples), the wall time of a zero-overhead native host."""
        self.m = master
        self.timed = timed
        samples = samples and timed
        order = list(master.ck.order)
        self.names = order
        self._keep = []
        ops: list[tuple] = []  # (kind, fmu index, label)
        descr = []

        def add(kind, f, fn, comp, vr=None, n=0, buf=None, mm=()):
            flat = [x for tri in mm for x in tri]
            arr = (ctypes.c_long * max(len(flat), 1))(*flat)
            self._keep.append(arr)
            descr.append(Op(kind, f, _addr(fn), _addr(comp), _addr(vr), n, _addr(buf),
                            len(mm), ctypes.addressof(arr)))

        from cosim.plan import DoStep, Move

        index = {name: f for f, name in enumerate(order)}
        for op in master.plan.ops():       # the same calls, in the same order, as cosim
            if isinstance(op, Move):
                continue                    # carried by the Transfer they precede
            f = index[op.instance]
            if isinstance(op, DoStep):
                add(1, f, op.fn, op.component)
                ops.append((1, f, f"{op.instance}.fmi2DoStep"))
            elif op.is_set:
                add(0, f, op.fn, op.component, op.vrs, op.n, op.ptr,
                    [(mv.dst, mv.src, mv.nbytes) for mv in op.moves])
                ops.append((0, f, f"{op.instance}.{op.function}"))
            else:
                add(2, f, op.fn, op.component, op.vrs, op.n, op.ptr)
                ops.append((2, f, f"{op.instance}.{op.function}"))
        self.ops = ops
        self.c_ops = (Op * len(descr))(*descr)
        self.op_ns = np.zeros(len(descr))
        self.calls = 0                      # timed calls made (for clock_s)
        n = master.ck.n_steps
        self.samples = np.full((n, len(order)), np.nan) if samples else None

    def run(self, k0: int = 0, k1: int | None = None) -> float:
        """Step k0..k1 (events at their steps, as the master applies them); wall seconds of
        the C loop segments (event application excluded)."""
        import time

        lib = library()
        m = self.m
        k1 = m.ck.n_steps if k1 is None else k1
        cuts = sorted({k for k in m.event_sched if k0 <= k < k1} | {k0, k1})
        st = ctypes.c_int(0)
        wall = 0.0
        sp = self.samples.ctypes.data if self.samples is not None else None
        for a, b in zip(cuts[:-1], cuts[1:], strict=True):
            if a in m.event_sched:
                m._apply_events(a)
            t0 = time.perf_counter()
            if self.timed:
                k = lib.run_plan(self.c_ops, len(self.ops), a, b, m.sc.start, m.sc.step,
                                 self.op_ns.ctypes.data, sp, len(self.names),
                                 ctypes.byref(st))
            else:
                k = lib.run_plan_bare(self.c_ops, len(self.ops), a, b, m.sc.start,
                                      m.sc.step, ctypes.byref(st))
            wall += time.perf_counter() - t0
            if self.timed:
                self.calls += (k - a) * len(self.ops)
            if k != b:
                raise RuntimeError(f"{self.ops[0][2]}..: a call returned status {st.value} "
                                   f"at step {k}")
        return wall

    def inside_s(self) -> float:
        """Seconds spent inside the FMUs' functions so far."""
        return float(self.op_ns.sum()) * 1e-9

    def clock_s(self, pairs: int = 1_000_000) -> float:
        """Seconds the clock pairs themselves added to inside_s() so far (calibrated now:
        the mean empty pair times the calls made; ~20-90 ns per pair on these machines,
        11 calls per paper step, i.e. up to ~0.1 s per simulated second)."""
        calls = self.calls
        return library().clock_pair_ns(pairs) * 1e-9 * calls

    def per_fmu_inside_s(self) -> dict[str, float]:
        out = dict.fromkeys(self.names, 0.0)
        for (_kind, f, _label), ns in zip(self.ops, self.op_ns, strict=True):
            out[self.names[f]] += ns * 1e-9
        return out

    def step_median_us(self) -> dict[str, float]:
        """Median doStep time per FMU over the recorded steps [us]."""
        s = self.samples
        return {name: float(np.nanmedian(s[:, f])) * 1e-3 for f, name in enumerate(self.names)}
