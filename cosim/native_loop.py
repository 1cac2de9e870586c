"""The C stepping loop (cosim/native/loop.c): compiled on first use, cached, loaded with ctypes.

`cosim_loop` runs plans of FMI 2 calls only; `cosim_loop_mixed` (the same body compiled with
the FMI 3 ops) runs plans with FMI 3 calls.

The library is built with the system C compiler (cc, gcc or clang; $CC first) into the user's
cache folder ($COSIM_CACHE, else $XDG_CACHE_HOME/cosim, else ~/.cache/cosim), named by a hash
of the source and the compiler, so an edit of loop.c or another compiler builds a new one.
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

log = logging.getLogger("cosim")

SOURCE = Path(__file__).resolve().parent / "native" / "loop.c"
MAX_WARNINGS = 64
OP_MOVE, OP_SET, OP_GET, OP_STEP = 0, 1, 2, 3
OP_SET3, OP_GET3, OP_STEP3, OP_BOOL_TO_INT, OP_INT_TO_BOOL = 4, 5, 6, 7, 8
FLAGGED, FLAG_TERMINATE, FLAG_EARLY_RETURN = 16, 1, 2


class Op(ctypes.Structure):
    _fields_ = [("kind", ctypes.c_int), ("fn", ctypes.c_void_p), ("component", ctypes.c_void_p),
                ("vr", ctypes.c_void_p), ("n", ctypes.c_size_t), ("ptr", ctypes.c_void_p),
                ("src", ctypes.c_void_p), ("bytes", ctypes.c_size_t)]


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
                ("event_k", ctypes.POINTER(ctypes.c_longlong))]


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
    src = SOURCE.read_bytes()
    digest = hashlib.sha256(src + cc.encode() + sys.platform.encode()).hexdigest()[:16]
    suffix = ".dll" if sys.platform == "win32" else ".so"
    target = cache_dir() / f"loop-{digest}{suffix}"
    if target.is_file():
        return target
    target.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=target.parent) as tmp:
        out = Path(tmp) / target.name
        cmd = [cc, "-std=c99", "-O2", "-shared", str(SOURCE), "-o", str(out)]
        if sys.platform != "win32":
            cmd[3:3] = ["-fPIC", "-fvisibility=hidden"]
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
        except (RuntimeError, OSError) as e:
            log.warning("cosim: stepping with the Python loop (slower, same results): the C "
                        "loop is not available: %s", e)
            lib = None
    _cached["lib"] = lib
    return lib


__all__ = ["Op", "RecordCopy", "LoopState", "library", "cache_dir", "MAX_WARNINGS",
           "OP_MOVE", "OP_SET", "OP_GET", "OP_STEP", "OP_SET3", "OP_GET3", "OP_STEP3",
           "OP_BOOL_TO_INT", "OP_INT_TO_BOOL", "FLAGGED", "FLAG_TERMINATE",
           "FLAG_EARLY_RETURN"]
