"""The C stepping loop (cosim/native/loop.c) and CSV writer (cosim/native/csvwrite.c):
compiled on first use into one library, cached, loaded with ctypes.

`cosim_loop` runs plans of FMI 2 calls only; `cosim_loop_mixed` (the same body compiled with
the FMI 3 ops) runs plans with FMI 3 calls; `cosim_csv_rows` writes recorded rows as CSV
lines (the bytes of cosim/results.py format_rows), `cosim_csv_columns` reads columns back
(cosim/native/csvread.c).

The library is built with the system C compiler (cc, gcc or clang; $CC first) into the user's
cache folder ($COSIM_CACHE, else $XDG_CACHE_HOME/cosim, else ~/.cache/cosim), named by a hash
of the sources, the flags and the compiler, so an edit or another compiler builds a new one.
Without a compiler (or with COSIM_LOOP=python) `library()` returns None and cosim steps with
its Python loop; both give the same results bit for bit.
"""

from __future__ import annotations

import ctypes
import hashlib
import logging
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from .fmi import WARNING
from .plan import Convert, DoStep, Move

log = logging.getLogger("cosim")

NATIVE = Path(__file__).resolve().parent / "native"
SOURCES = (NATIVE / "loop.c", NATIVE / "csvwrite.c", NATIVE / "csvread.c")
# ISO C (no contraction of a * b + c into an fma: the time grid start + k h as Python has it)
CFLAGS = ["-std=c99", "-O2", "-ffp-contract=off"]
MAX_WARNINGS = 64
OP_MOVE, OP_SET, OP_GET, OP_STEP = 0, 1, 2, 3
OP_SET3, OP_GET3, OP_STEP3, OP_BOOL_TO_INT, OP_INT_TO_BOOL = 4, 5, 6, 7, 8
FLAGGED, FLAG_TERMINATE, FLAG_EARLY_RETURN = 16, 1, 2


class Op(ctypes.Structure):
    _fields_ = [("kind", ctypes.c_int), ("fn", ctypes.c_void_p), ("component", ctypes.c_void_p),
                ("vr", ctypes.c_void_p), ("n", ctypes.c_size_t), ("ptr", ctypes.c_void_p),
                ("src", ctypes.c_void_p), ("bytes", ctypes.c_size_t), ("n_vr", ctypes.c_size_t)]


class RecordCopy(ctypes.Structure):
    _fields_ = [("base", ctypes.c_void_p), ("row_bytes", ctypes.c_size_t),
                ("src", ctypes.c_void_p)]


class LoopState(ctypes.Structure):
    _fields_ = [("k", ctypes.c_longlong), ("row", ctypes.c_longlong),
                ("next_rec", ctypes.c_longlong), ("status", ctypes.c_int), ("op", ctypes.c_int),
                ("n_warnings", ctypes.c_int),
                ("warning_k", ctypes.c_longlong * MAX_WARNINGS),
                ("warning_op", ctypes.c_int * MAX_WARNINGS),
                ("flags", ctypes.c_int), ("last_successful_time", ctypes.c_double),
                ("n_event_requests", ctypes.c_longlong),
                ("event_k", ctypes.POINTER(ctypes.c_longlong)),
                ("ring", ctypes.c_longlong)]


# csvwrite.c's value kinds, by the recording's C type
CSV_TYPE = {ctypes.c_double: 0, ctypes.c_float: 1, ctypes.c_int8: 2, ctypes.c_uint8: 3,
            ctypes.c_int16: 4, ctypes.c_uint16: 5, ctypes.c_int32: 6, ctypes.c_uint32: 7,
            ctypes.c_int64: 8, ctypes.c_uint64: 9}


class CsvColumn(ctypes.Structure):
    _fields_ = [("base", ctypes.c_void_p), ("row_bytes", ctypes.c_size_t),
                ("offset", ctypes.c_size_t), ("type", ctypes.c_int)]


_cached: dict[str, object] = {}


def cache_dir() -> Path:
    if os.environ.get("COSIM_CACHE"):
        return Path(os.environ["COSIM_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "cosim"


def _compiler() -> str | None:
    for name in filter(None, [os.environ.get("CC"), "cc", "gcc", "clang"]):
        path = shutil.which(name)
        if path:
            return path
    return None


def _build(cc: str) -> Path:
    src = b"".join(p.read_bytes() for p in SOURCES) + " ".join(CFLAGS).encode()
    digest = hashlib.sha256(src + cc.encode() + sys.platform.encode()).hexdigest()[:16]
    suffix = ".dll" if sys.platform == "win32" else ".so"
    target = cache_dir() / f"loop-{digest}{suffix}"
    if target.is_file():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
        out = Path(tmp) / target.name
        cmd = [cc, *CFLAGS, "-shared", *map(str, SOURCES), "-o", str(out)]
        if sys.platform != "win32":
            cmd[len(CFLAGS) + 1:len(CFLAGS) + 1] = ["-fPIC", "-fvisibility=hidden"]
            cmd.append("-lm")
        res = subprocess.run(cmd, capture_output=True, text=True)
        if res.returncode != 0:
            raise RuntimeError(f"{' '.join(cmd)} failed:\n{res.stderr.strip()}")
        os.replace(out, target)        # atomic: parallel first runs agree on one file
    return target


def library():
    """The loaded C loop, or None (with one warning per process) when it cannot be had."""
    if "lib" in _cached:
        return _cached["lib"]
    lib = None
    if os.environ.get("COSIM_LOOP", "c").lower() != "python":
        cc = _compiler()
        try:
            if cc is None:
                raise RuntimeError("no C compiler (cc, gcc or clang) on PATH")
            lib = ctypes.CDLL(str(_build(cc)))
            for fn in (lib.cosim_loop, lib.cosim_loop_mixed):
                fn.argtypes = [ctypes.POINTER(Op), ctypes.c_int, ctypes.POINTER(RecordCopy),
                               ctypes.c_int, ctypes.c_longlong, ctypes.c_double,
                               ctypes.c_double, ctypes.c_longlong, ctypes.POINTER(LoopState)]
                fn.restype = ctypes.c_int
            lib.cosim_csv_rows.argtypes = [
                ctypes.c_int, ctypes.POINTER(CsvColumn), ctypes.c_int, ctypes.c_longlong,
                ctypes.c_longlong, ctypes.c_longlong, ctypes.c_longlong, ctypes.c_double,
                ctypes.c_double, ctypes.POINTER(ctypes.c_longlong)]
            lib.cosim_csv_rows.restype = ctypes.c_int
            lib.cosim_repr_many.argtypes = [ctypes.c_void_p, ctypes.c_longlong,
                                            ctypes.c_char_p]
            lib.cosim_repr_many.restype = ctypes.c_longlong
            lib.cosim_csv_columns.argtypes = [
                ctypes.c_int, ctypes.c_longlong, ctypes.c_int, ctypes.POINTER(ctypes.c_int),
                ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_void_p),
                ctypes.c_longlong, ctypes.POINTER(ctypes.c_longlong)]
            lib.cosim_csv_columns.restype = ctypes.c_longlong
        except (RuntimeError, OSError) as e:
            log.warning("cosim: stepping with the Python loop (slower, same results): the C "
                        "loop is not available: %s", e)
            lib = None
    _cached["lib"] = lib
    return lib


def c_executor(m, lib):
    """The C loop behind the generated loop's signature: it runs the plan between the
    points where Python has work (events, progress ticks, a failing call)."""
    ops = m.plan.ops()
    c_ops = (Op * max(len(ops), 1))()
    for o, op in zip(c_ops, ops, strict=False):
        if isinstance(op, Move):
            o.kind, o.ptr, o.src, o.bytes = OP_MOVE, op.dst, op.src, op.nbytes
            continue
        if isinstance(op, Convert):
            o.kind = OP_INT_TO_BOOL if op.to_bool else OP_BOOL_TO_INT
            o.ptr, o.src, o.n = op.dst, op.src, op.n
            continue
        o.fn = ctypes.cast(op.fn, ctypes.c_void_p).value
        o.component = op.component
        if isinstance(op, DoStep):
            o.kind = OP_STEP3 if op.fmi3 else OP_STEP
        elif op.fmi3:
            o.kind = OP_SET3 if op.is_set else OP_GET3
            o.vr, o.n, o.n_vr = ctypes.addressof(op.vrs), op.n, op.n_vr
            o.ptr = ctypes.cast(op.ptr, ctypes.c_void_p).value
        else:
            o.kind = OP_SET if op.is_set else OP_GET
            o.vr, o.n = ctypes.addressof(op.vrs), op.n
            o.ptr = ctypes.cast(op.ptr, ctypes.c_void_p).value
    recs = (RecordCopy * max(len(m.plan.records), 1))(
        *[RecordCopy(r.base, r.row_bytes, r.src) for r in m.plan.records])
    n_ops, n_recs = len(ops), len(m.plan.records)
    state = LoopState()
    state.ring = m.ring
    event_k = (ctypes.c_longlong * max(n_ops, 1))(*([-1] * max(n_ops, 1)))
    state.event_k = event_k            # per op: the first eventHandlingNeeded (FMI 3)
    seen_event = set()
    fn = lib.cosim_loop_mixed if m.plan.fmi3 else lib.cosim_loop

    def run(k0, k1, start, h, dec, row, next_rec, nxt, special, finish):
        state.k, state.row, state.next_rec = k0, row, next_rec
        try:
            while state.k < k1:
                if state.k == nxt:
                    nxt = special(state.k, state.row)
                st = fn(c_ops, n_ops, recs, n_recs, min(nxt, k1), start, h, dec,
                        ctypes.byref(state))
                for j in range(min(state.n_warnings, MAX_WARNINGS)):
                    op = ops[state.warning_op[j]]
                    m._status(WARNING, op.instance, op.function, state.warning_k[j])
                if state.n_warnings > MAX_WARNINGS:     # counted, not located
                    last = ops[state.warning_op[MAX_WARNINGS - 1]].instance
                    m._warn_count[last] = m._warn_count.get(last, 0) + \
                        state.n_warnings - MAX_WARNINGS
                if state.n_event_requests:          # cosim_loop_mixed only
                    for i in range(n_ops):
                        if event_k[i] >= 0 and i not in seen_event:
                            seen_event.add(i)
                            m._event_request(ops[i].instance, event_k[i])
                if st == FLAGGED:
                    op = ops[state.op]
                    m._flagged(state.status, op.instance, state.k, state.flags,
                                  state.last_successful_time)
                elif st:
                    op = ops[state.op]
                    m._status(st, op.instance, op.function, state.k)
        finally:
            finish(state.k, state.row, state.next_rec)

    return run


__all__ = ["c_executor", "Op", "RecordCopy", "LoopState", "CsvColumn", "CSV_TYPE", "library",
           "cache_dir", "MAX_WARNINGS",
           "OP_MOVE", "OP_SET", "OP_GET", "OP_STEP", "OP_SET3", "OP_GET3", "OP_STEP3",
           "OP_BOOL_TO_INT", "OP_INT_TO_BOOL", "FLAGGED", "FLAG_TERMINATE",
           "FLAG_EARLY_RETURN"]
