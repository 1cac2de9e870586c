"""Fixed-step master algorithms (Gauss-Seidel, Jacobi) over raw fmi2 calls.

Everything is prepared before the first step so that the loop only makes ctypes calls:

* per value kind (Real, Integer, Boolean) one ctypes "store" array holds every value the
  master reads from the FMUs.  Each instance's fmi2Get<Kind> writes one contiguous block of it;
  outputs are laid out grouped by consumer, so a consumer's inputs usually are one contiguous
  run of the store and its fmi2Set<Kind> reads straight from it (zero copy); otherwise the runs
  are memmove'd into a small input buffer at the end of the store first;
* value-reference arrays and buffer pointers are ctypes objects made once;
* events are a schedule of step indices; recording copies the store's get-region into a
  preallocated numpy row (one memmove per kind) every `decimation` steps: of the whole run,
  or of a ring of rows (row r at r % ring) when the rows stream to a file (ring_rows);
* the calls of one macro step are a named plan (cosim/plan.py), executed by the C loop
  (cosim/native/loop.c, compiled on first use) or, without a C compiler, by Python source
  generated for the plan (Master._compile): calls unrolled, every object a local, one
  status test per call. Both make the same calls in the same order: the same bits;
* the time grid is t_k = start + k * h with integer k (no accumulation).

Statuses as FMI 2.0 says: fmi2Warning is logged and the run goes on; fmi2Discard from
fmi2DoStep with fmi2GetBooleanStatus(fmi2Terminated) true ends the run cleanly (the FMU asked
for it: Terminated): at t_k, or at t_k+1 when the FMU took that step (lastSuccessfulTime at
t_k + h): the step's remaining calls are made and the row at t_k+1 is recorded, as FMPy keeps
it; any other Discard, fmi2Error, fmi2Fatal and fmi2Pending (no
asynchronous steps here) stop it with a RunFailure carrying the FMU's recent log messages.

FMI 3.0 FMUs run in the same plan (mixed with FMI 2 ones or not): the same statuses, and
fmi3DoStep's out-flags: terminateSimulation ends the run cleanly like fmi2Terminated (the
step taken when the status is OK or Warning, or lastSuccessfulTime is at t_k + h),
earlyReturn (never allowed: earlyReturnAllowed = false) is a RunFailure, eventHandlingNeeded
(eventModeUsed = false) is logged once per instance and stepping goes on.
"""

from __future__ import annotations

import contextlib
import ctypes
import logging
import signal
import sys
import threading
import time as _time
from dataclasses import dataclass, field

import numpy as np

from . import native_loop
from .checks import Checked
from .errors import STATUS_NAMES, RunFailure, RunInterrupted
from .fmu import KIND_CTYPE, Instance, io_functions
from .plan import Convert, DoStep, Move, Plan, RecordRow, Transfer

log = logging.getLogger("cosim")

KINDS = tuple(KIND_CTYPE)          # Real, Integer, Boolean first: the FMI 2 kinds
C_TYPE = dict(KIND_CTYPE)
NP_DTYPE = {K: np.dtype(c) for K, c in C_TYPE.items()}
SET_FN = {"Real": "fmi2SetReal", "Integer": "fmi2SetInteger", "Boolean": "fmi2SetBoolean"}
GET_FN = {"Real": "fmi2GetReal", "Integer": "fmi2GetInteger", "Boolean": "fmi2GetBoolean"}
# kind -> the <Type> of fmi3Set<Type>/fmi3Get<Type> (Enumerations are Int64 in FMI 3)
FMI3_TYPE = {K: K for K in KINDS} | {"Real": "Float64", "Integer": "Int32"}
WARN_LOG_LIMIT = 10  # master-side warning lines per instance
FMI2_TERMINATED, FMI2_LAST_SUCCESSFUL_TIME = 3, 2   # fmi2StatusKind
FMI2_REASON = "fmi2DoStep returned Discard with fmi2Terminated = true"
# a terminating step counts as taken when lastSuccessfulTime is t_k + h within this many steps:
# an FMU that sums its own time carries rounding far below it, one that stopped inside the
# step stopped at least one of its internal steps short
STEP_REACHED_TOL = 1e-6


@dataclass
class Terminated(Exception):
    """An FMU asked to end the simulation (fmi2Discard from fmi2DoStep, fmi2Terminated)."""

    instance: str
    time: float          # t_k: the last grid point every FMU reached
    step: int
    last_successful_time: float | None
    reason: str = FMI2_REASON
    reached: bool = False   # the FMU took its step to t_k + h (the master completes the step)

    def __str__(self):
        return (f"{self.instance} ended the simulation at t={self.time!r} (step {self.step}): "
                f"{self.reason}")


@dataclass
class Recording:
    """What the loop recorded: one row per recorded grid point."""

    steps: np.ndarray  # step index k of each row
    time: np.ndarray  # t_k = start + k * h
    columns: list[str]  # "instance.variable"
    units: list[str | None]
    types: list[str]
    values: np.ndarray  # float64, rows x columns (Integer/Boolean as numbers)
    # column index -> the exact values of a 64-bit integer column (Int64, UInt64, FMI 3
    # Enumeration), which float64 holds exactly only up to 2**53
    exact: dict[int, np.ndarray] = field(default_factory=dict)

    @property
    def n_rows(self) -> int:
        return len(self.steps)

    def column(self, j: int) -> np.ndarray:
        """Column j's values (float64, one per row)."""
        return self.values[:, j]

    def rows_before(self, t: float) -> int:
        """The number of rows recorded before time t."""
        return int(np.searchsorted(self.time, t, side="left"))

    def chunks(self, columns: list[int], rows: int = 1 << 16):
        """(first row, time, values[:, columns]) of consecutive blocks of at most `rows`
        rows: what a reader that must stay bounded in memory walks through."""
        for a in range(0, self.n_rows, rows):
            yield a, self.time[a:a + rows], self.values[a:a + rows][:, columns]


class StreamedRecording:
    """The rows of a run that streamed them to its results file (Master with ring_rows):
    the names, units and types at once, the values read back from the file when asked for
    (results.py binds the reader when the file is complete). Same interface as Recording."""

    def __init__(self, columns, units, types, n_rows: int, start: float, step: float,
                 dec: int, exact_dtypes: dict[int, np.dtype]):
        self.columns, self.units, self.types = columns, units, types
        self.exact_dtypes = exact_dtypes      # column -> int64/uint64: read exactly
        self.n_rows = n_rows
        self.start, self.step, self.dec = start, step, dec
        self.reader = None          # results.ResultsReader, bound by CsvStream.finish
        self._cache: dict = {}

    def bind(self, reader, n_rows: int) -> None:
        self.reader, self.n_rows = reader, n_rows
        self._cache.clear()

    @property
    def steps(self) -> np.ndarray:
        return np.arange(self.n_rows, dtype=np.int64) * self.dec

    @property
    def time(self) -> np.ndarray:
        return grid_time(self.start, self.step, self.steps)

    def _read(self, j: int, exact: bool = False) -> np.ndarray:
        dtype = self.exact_dtypes[j] if exact else np.dtype(np.float64)
        if (j, exact) not in self._cache:
            if self.reader is None:
                if self.n_rows:
                    raise RuntimeError("the streamed rows are not readable before the "
                                       "results file is finished")
                return np.zeros(0, dtype=dtype)
            self._cache[(j, exact)] = self.reader.column(j, self.n_rows, dtype)
        return self._cache[(j, exact)]

    def column(self, j: int) -> np.ndarray:
        return self._read(j)

    def rows_before(self, t: float) -> int:
        lo, hi = 0, self.n_rows           # bisect over the grid's own float arithmetic
        while lo < hi:
            mid = (lo + hi) // 2
            if self.start + float(mid * self.dec) * self.step < t:
                lo = mid + 1
            else:
                hi = mid
        return lo

    @property
    def values(self) -> np.ndarray:
        out = np.empty((self.n_rows, len(self.columns)), dtype=np.float64)
        for j in range(len(self.columns)):
            out[:, j] = self._read(j)
        return out

    @property
    def exact(self) -> dict[int, np.ndarray]:
        return {j: self._read(j, True) for j in self.exact_dtypes}

    def chunks(self, columns: list[int], rows: int = 1 << 16):
        if self.reader is None or not self.n_rows:
            return
        for a, block in self.reader.blocks(columns, self.n_rows, rows):
            yield a, grid_time(self.start, self.step,
                               np.arange(a, a + len(block), dtype=np.int64) * self.dec), block


def grid_time(start: float, step: float, steps: np.ndarray) -> np.ndarray:
    """t_k = start + k * h for the step indices k, as Python's float arithmetic gives it
    (float(k) * h, then + start: two roundings, no fma)."""
    return start + steps.astype(np.float64) * step


@dataclass
class Outcome:
    recording: Recording
    complete: bool
    steps_done: int
    n_steps: int
    wall_time: float
    failure: Exception | None = None
    warnings: list[str] = field(default_factory=list)
    ended_by: Terminated | None = None    # an FMU ended the run early, cleanly
    loop: str = "python"                  # which loop stepped: "c" or "python"
    signum: int | None = None             # SIGINT/SIGTERM that stopped the run
    # wall seconds: "initialisation_s" (instantiate, start values, initialisation mode),
    # "loop_s" (the steps, with the ticks that stream the rows)
    timings: dict = field(default_factory=dict)


def _vr_array(vrs):
    return (ctypes.c_uint * max(len(vrs), 1))(*vrs)


class Master:
    """Builds the call plan for a checked scenario and runs it."""

    def __init__(self, checked: Checked, loop: str | None = None,
                 ring_bytes: int | None = None):
        """loop: "c", "python", or None for the C loop when it can be had. ring_bytes: keep
        only the recorded rows that fit this many bytes (they stream to a file and are read
        out at every tick; see recording())."""
        self.ring_bytes = ring_bytes
        if loop not in (None, "c", "python"):
            raise ValueError(f"loop must be 'c' or 'python', not {loop!r}")
        self.loop_wanted = loop
        self.loop_kind = None       # what stepped: "c" or "python"
        self.ck = checked
        self.sc = checked.scenario
        self.instances: dict[str, Instance] = {}
        self.warnings: list[str] = []
        self._warn_count: dict[str, int] = {}
        self._event_requests: set[str] = set()   # FMI 3 eventHandlingNeeded was logged
        self.k = 0  # current step (for error reports)

    # -- status handling ----------------------------------------------------------------------
    def _status(self, st: int, inst: str, fname: str, k: int):
        """Called only when a call returned non-OK. Warnings are logged; worse raises."""
        t = self.sc.start + k * self.sc.step
        inst_obj = self.instances.get(inst)
        if st == 1:
            n = self._warn_count.get(inst, 0) + 1
            self._warn_count[inst] = n
            text = f"{inst}: {fname} returned Warning at t={t!r} (step {k})"
            if n <= WARN_LOG_LIMIT:
                log.warning(text)
                if len(self.warnings) < 100:
                    self.warnings.append(text)
            elif n == WARN_LOG_LIMIT + 1:
                log.warning("%s: further warnings are counted, not shown", inst)
            return
        msgs = inst_obj.failure_messages() if inst_obj else []
        if st == 2 and fname == "fmi2DoStep" and inst_obj is not None:
            if self._asks_to_terminate(inst_obj):
                last = self._last_successful_time(inst_obj)
                raise Terminated(inst, t, k, last, reached=self._reached(k, last))
            msgs = msgs + ["(fmi2Discard from fmi2DoStep without fmi2Terminated: the FMU could "
                           "not take the step; cosim does not retry or shorten steps)"]
        elif st == 5:
            msgs = msgs + ["(fmi2Pending: asynchronous steps are not supported; cosim calls "
                           "fmi2DoStep synchronously and never asked for one)"]
        elif st == 2 and fname == "fmi3DoStep":
            msgs = msgs + ["(fmi3DoStep returned Discard without terminateSimulation: the FMU "
                           "could not take the step; cosim does not retry or shorten steps)"]
        raise RunFailure(inst, fname, st, t, k, msgs)

    def _flagged(self, st: int, inst: str, k: int, flags: int, last: float):
        """An fmi3DoStep at step k set terminateSimulation (flags & 1) or earlyReturn (2)
        with status st <= Discard. Always raises."""
        t = self.sc.start + k * self.sc.step
        if st == 1:
            self._status(1, inst, "fmi3DoStep", k)
        if flags & native_loop.FLAG_TERMINATE:
            raise Terminated(inst, t, k, last, "fmi3DoStep returned terminateSimulation = true"
                             + (f" (status {STATUS_NAMES[st]})" if st else ""),
                             reached=st <= 1 or self._reached(k, last))
        inst_obj = self.instances.get(inst)
        msgs = inst_obj.failure_messages() if inst_obj else []
        raise RunFailure(inst, "fmi3DoStep [earlyReturn = true]", st, t, k, msgs + [
            f"(fmi3DoStep returned earlyReturn = true, lastSuccessfulTime = {last!r}: cosim "
            "instantiates FMI 3 FMUs with earlyReturnAllowed = false and does not handle early "
            "returns)"])

    def _event_request(self, inst: str, k: int):
        """fmi3DoStep returned eventHandlingNeeded = true: logged once per instance (cosim
        instantiates with eventModeUsed = false, so the FMU handles its events itself)."""
        if inst not in self._event_requests:
            self._event_requests.add(inst)
            t = self.sc.start + k * self.sc.step
            text = (f"{inst}: fmi3DoStep returned eventHandlingNeeded = true at t={t!r} "
                    f"(step {k}); cosim does not use event mode (eventModeUsed = false), so it "
                    "goes on stepping (further requests of this FMU are not shown)")
            log.warning(text)
            if len(self.warnings) < 100:
                self.warnings.append(text)

    def _reached(self, k: int, last: float | None) -> bool:
        """lastSuccessfulTime `last` is the end of step k, t_k + h."""
        h = self.sc.step
        return last is not None and abs(last - (self.sc.start + (k + 1) * h)) <= \
            STEP_REACHED_TOL * h

    def _finish_step(self, e: Terminated) -> None:
        """The FMU that ended the run at step k took that step: make the step's remaining
        calls (the other FMUs' steps, the transfers after it) and record the row at t_k+1.
        Anything in them worse than Warning, other than a further FMU that asks to end after
        taking its step, leaves the run ending at t_k."""
        ops = self.plan.ops()
        i = next(j for j, op in enumerate(ops)
                 if isinstance(op, DoStep) and op.instance == e.instance)
        k, h = e.step, self.sc.step
        t = self.sc.start + k * h
        for op in ops[i + 1:]:
            if isinstance(op, Move | Convert):
                self._pre(op)
                continue
            if isinstance(op, DoStep) and op.fmi3:
                ev, te, er = ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool()
                last = ctypes.c_double(t)
                st = op.fn(op.component, t, h, True, ctypes.byref(ev), ctypes.byref(te),
                           ctypes.byref(er), ctypes.byref(last))
                if er.value or (st > 1 and not (te.value and self._reached(k, last.value))):
                    return
            elif isinstance(op, DoStep):
                st = op.fn(op.component, t, h, 1)
                if st > 1 and not (st == 2 and self._asks_to_terminate(self.instances[
                        op.instance]) and self._reached(k, self._last_successful_time(
                            self.instances[op.instance]))):
                    return
            else:
                st = self._call(op)
                if st > 1:
                    return
            if st == 1:
                self._status(1, op.instance, op.function, k)
        k1 = k + 1
        dec = self.sc.decimation
        if k1 % dec == 0 and k1 // dec < self.n_rows:
            self._record(k1 // dec)
        self.k = k1
        e.step, e.time = k1, self.sc.start + k1 * h

    @staticmethod
    def _asks_to_terminate(inst: Instance) -> bool:
        flag = ctypes.c_int(0)
        st = inst.raw("fmi2GetBooleanStatus")(inst.component, FMI2_TERMINATED,
                                               ctypes.byref(flag))
        return st == 0 and bool(flag.value)

    @staticmethod
    def _last_successful_time(inst: Instance) -> float | None:
        t = ctypes.c_double(0.0)
        st = inst.raw("fmi2GetRealStatus")(inst.component, FMI2_LAST_SUCCESSFUL_TIME,
                                            ctypes.byref(t))
        return t.value if st == 0 else None

    # -- setup --------------------------------------------------------------------------------
    def _instantiate(self):
        for name in self.ck.order:
            info = self.ck.infos[name]
            try:
                inst = Instance(name, info)
            except Exception as e:  # fmpy: the library does not load or lacks a function
                raise RunFailure(name, f"loading {info.path.name}", 3, self.sc.start, 0,
                                 [f"cannot load the FMU's library {info.binary}: {e}"]) from None
            self.instances[name] = inst
            try:
                inst.instantiate()
            except Exception as e:
                raise RunFailure(name, "fmi2Instantiate", 3, self.sc.start, 0,
                                 inst.recent_messages() + [str(e)]) from None
            if inst.fmi == 3:       # start and stop go to fmi3EnterInitializationMode
                continue
            st = inst.raw("fmi2SetupExperiment")(inst.component, 0, 0.0, self.sc.start, 1,
                                                 self.sc.stop)
            if st:
                self._status(st, name, "fmi2SetupExperiment", 0)

    def _set_start_values(self):
        for name, values in self.ck.start_values.items():
            inst = self.instances[name]
            for v, value in values:
                ctype, fset, _ = io_functions(v)
                if v.type == "String":
                    buf = (ctypes.c_char_p * 1)(value.encode("utf-8"))
                else:
                    buf = (ctype * 1)(value)
                args = (inst.component, _vr_array([v.vr]), 1, buf) + ((1,) if v.fmi == 3 else ())
                st = inst.raw(fset)(*args)
                if st:
                    self._status(st, name, f"{fset}({v.name})", 0)

    def _layout(self):
        """Assign store slots, build get/set call tuples and the recording map."""
        ck = self.ck
        order = ck.order
        pos = {n: i for i, n in enumerate(order)}
        conns_by_kind = {K: [c for c in ck.connections if c.src_var.kind == K] for K in KINDS}
        connected_inputs = {(c.dst, c.dst_var.name): c for c in ck.connections}
        self.stores = {}
        self.store_np = {}
        self.n_get = {}
        self.slot: dict[tuple[str, str], tuple[str, int]] = {}  # (inst, var) -> (kind, index)
        plan = Plan(list(order), self.sc.algorithm,
                    sets={n: [] for n in order}, gets={n: [] for n in order})
        self._keep = []     # FMI 3 bool buffers (referenced by address from the plan)
        for name in order:
            inst = self.instances[name]
            plan.steps[name] = DoStep(name, inst.raw(inst.fn("DoStep")), inst.component,
                                      inst.fn("DoStep"))
        for K in KINDS:
            conns = conns_by_kind[K]
            # what each instance must get, in store order
            get_lists: dict[str, list] = {n: [] for n in order}
            for f in order:
                seen = set()
                for c in sorted((c for c in conns if c.src == f), key=lambda c: pos[c.dst]):
                    if c.src_var.name not in seen:
                        seen.add(c.src_var.name)
                        get_lists[f].append(c.src_var)
            for inst, v in ck.record:
                if v.kind != K or (inst, v.name) in connected_inputs:
                    continue
                if all(x.name != v.name for x in get_lists[inst]):
                    get_lists[inst].append(v)
            index = {}
            off = 0
            for f in order:
                for v in get_lists[f]:
                    index[(f, v.name)] = off
                    self.slot[(f, v.name)] = (K, off)
                    off += 1
            n_get = off
            # consumers' inputs: ordered by (source position, slot)
            in_plan = {}
            for d in order:
                cs = sorted((c for c in conns if c.dst == d),
                            key=lambda c: index[(c.src, c.src_var.name)])
                if not cs:
                    continue
                src_idx = [index[(c.src, c.src_var.name)] for c in cs]
                runs = []  # (dst_offset_in_block, src_index, length)
                j = 0
                while j < len(src_idx):
                    L = 1
                    while j + L < len(src_idx) and src_idx[j + L] == src_idx[j] + L:
                        L += 1
                    runs.append((j, src_idx[j], L))
                    j += L
                buf_off = None
                if len(runs) > 1:
                    buf_off = off
                    off += len(cs)
                in_plan[d] = (cs, runs, buf_off)
            size = max(off, 1)
            store = (C_TYPE[K] * size)()
            self.stores[K] = store
            self.store_np[K] = np.frombuffer(store, dtype=NP_DTYPE[K])
            self.n_get[K] = n_get
            base = ctypes.addressof(store)
            esz = ctypes.sizeof(C_TYPE[K])
            for f in order:
                gl = get_lists[f]
                if gl:
                    start = index[(f, gl[0].name)]
                    plan.gets[f].append(self._transfer(
                        self.instances[f], K, False, [v.vr for v in gl], base + start * esz))
            for d, (cs, runs, buf_off) in in_plan.items():
                vrs = [c.dst_var.vr for c in cs]
                if buf_off is None:
                    moves = ()
                    addr = base + runs[0][1] * esz
                else:
                    moves = tuple(Move(base + (buf_off + j) * esz, base + s * esz, L * esz)
                                  for j, s, L in runs)
                    addr = base + buf_off * esz
                plan.sets[d].append(self._transfer(self.instances[d], K, True, vrs, addr,
                                                   moves))
            for (d, var), c in connected_inputs.items():
                if c.src_var.kind == K:
                    self.slot[(d, var)] = (K, index[(c.src, c.src_var.name)])
        self.plan = plan

    def _transfer(self, inst: Instance, K: str, is_set: bool, vrs: list[int], addr: int,
                  moves: tuple = ()) -> Transfer:
        """The set or get call of n values of kind K at store address addr: fmi2Set/Get<Kind>,
        or fmi3Set/Get<Type> (an FMI 3 Boolean through a bool buffer and a Convert)."""
        n = len(vrs)
        after: tuple = ()
        if inst.fmi == 3:
            fname = f"fmi3{'Set' if is_set else 'Get'}{FMI3_TYPE[K]}"
        else:
            fname = (SET_FN if is_set else GET_FN)[K]
        if inst.fmi == 3 and K == "Boolean":
            buf = (ctypes.c_bool * n)()
            self._keep.append(buf)
            baddr = ctypes.addressof(buf)
            if is_set:
                moves = moves + (Convert(baddr, addr, n, True),)
            else:
                after = (Convert(addr, baddr, n, False),)
            ptr = ctypes.cast(baddr, ctypes.POINTER(ctypes.c_bool))
        else:
            ptr = ctypes.cast(addr, ctypes.POINTER(C_TYPE[K]))
        return Transfer(inst.name, fname, inst.raw(fname), inst.component, _vr_array(vrs), n,
                        ptr, moves, after)

    def _converter(self, op: Convert):
        """A no-argument function doing `op` (numpy over the two buffers), cached per op."""
        cache = self.__dict__.setdefault("_converters", {})
        fn = cache.get(op)
        if fn is None:
            ints = np.frombuffer((ctypes.c_int * op.n).from_address(
                op.src if op.to_bool else op.dst), dtype=np.intc)
            bools = np.frombuffer((ctypes.c_uint8 * op.n).from_address(
                op.dst if op.to_bool else op.src), dtype=np.uint8)
            src, dst = (ints, bools) if op.to_bool else (bools, ints)
            fn = cache[op] = lambda: np.not_equal(src, 0, out=dst)
        return fn

    def _pre(self, op):
        if isinstance(op, Move):
            ctypes.memmove(op.dst, op.src, op.nbytes)
        else:
            self._converter(op)()

    @staticmethod
    def _call(tr: Transfer) -> int:
        if tr.fmi3:
            return tr.fn(tr.component, tr.vrs, tr.n, tr.ptr, tr.n)
        return tr.fn(tr.component, tr.vrs, tr.n, tr.ptr)

    def _step3_status(self, st: int, inst: str, k: int, event: bool, terminate: bool,
                      early: bool, last: float):
        """After an fmi3DoStep that returned non-OK or set a flag (the Python loop)."""
        if event and st <= 1:
            self._event_request(inst, k)
        if (terminate or early) and st <= 2:
            self._flagged(st, inst, k, (native_loop.FLAG_TERMINATE if terminate else 0)
                          | (native_loop.FLAG_EARLY_RETURN if early else 0), last)
        if st:
            self._status(st, inst, "fmi3DoStep", k)

    def _prepare_events(self):
        sched: dict[int, list] = {}
        for ev in self.ck.events:
            inst = self.instances[ev.instance]
            v = ev.var
            ctype, fset, _ = io_functions(v)
            if v.type == "String":
                buf = (ctypes.c_char_p * 1)(ev.value.encode("utf-8"))
            else:
                buf = (ctype * 1)(ev.value)
            slot = self.slot.get((ev.instance, v.name))
            store_np, idx = (self.store_np[slot[0]], slot[1]) if slot else (None, -1)
            args = (inst.component, _vr_array([v.vr]), 1, buf) + ((1,) if v.fmi == 3 else ())
            sched.setdefault(ev.step, []).append(
                (inst.raw(fset), args, store_np, idx,
                 ev.value, ev.instance, f"{fset}({v.name}) [event {ev.origin}]"))
        self.event_sched = sched

    def _prepare_recording(self):
        ck = self.ck
        d = self.sc.decimation
        self.n_rows = ck.n_steps // d + 1
        self.ring = self.n_rows
        if self.ring_bytes:
            row_bytes = sum(self.n_get[K] * NP_DTYPE[K].itemsize for K in KINDS) or 1
            self.ring = min(self.n_rows, max(self.ring_bytes // row_bytes, 64))
        self.rec = {}
        for K in KINDS:
            if self.n_get[K]:
                self.rec[K] = np.zeros((self.ring, self.n_get[K]), dtype=NP_DTYPE[K])
                arr = self.rec[K]
                self.plan.records.append(RecordRow(arr.ctypes.data, arr.strides[0],
                                                   ctypes.addressof(self.stores[K])))
        self.rows_done = 0

    # -- per-step helpers ---------------------------------------------------------------------
    def _propagate(self, inst_names, k, do_get=True, do_set=True):
        for name in inst_names:
            if do_set:
                for tr in self.plan.sets[name]:
                    for mv in tr.moves:
                        self._pre(mv)
                    st = self._call(tr)
                    if st:
                        self._status(st, name, tr.function, k)
            if do_get:
                for tr in self.plan.gets[name]:
                    st = self._call(tr)
                    if st:
                        self._status(st, name, tr.function, k)
                    for cv in tr.after:
                        self._converter(cv)()

    def _apply_events(self, k):
        for fn, args, store_np, idx, value, name, label in self.event_sched.get(k, ()):
            st = fn(*args)
            if st:
                self._status(st, name, label, k)
            if idx >= 0:
                store_np[idx] = value

    def _record(self, row):
        for K, arr in self.rec.items():
            arr[row % self.ring] = self.store_np[K][: self.n_get[K]]
        self.rows_done = row + 1

    # -- the run ------------------------------------------------------------------------------
    def initialize(self):
        self._instantiate()
        self._set_start_values()
        for name in self.ck.order:
            inst = self.instances[name]
            fname = inst.fn("EnterInitializationMode")
            if inst.fmi == 3:   # no tolerance; start and stop time as fmi2SetupExperiment's
                st = inst.raw(fname)(inst.component, False, 0.0, self.sc.start, True,
                                     self.sc.stop)
            else:
                st = inst.raw(fname)(inst.component)
            if st:
                self._status(st, name, fname, 0)
        self._layout()
        self._prepare_events()
        self._prepare_recording()
        # propagate start values through the connections once, in stepping order
        self._propagate(self.ck.order, 0)
        for name in self.ck.order:
            inst = self.instances[name]
            st = inst.raw(inst.fn("ExitInitializationMode"))(inst.component)
            if st:
                self._status(st, name, inst.fn("ExitInitializationMode"), 0)
        self._propagate(self.ck.order, 0, do_set=False)

    def _compile(self):
        """Generate the hot loop as Python source, unrolled over the plan's calls, with every
        function pointer, component, value-reference array and buffer bound as a local."""
        env: dict = {"memmove": ctypes.memmove, "status": self._status,
                     "step3": self._step3_status}
        lines: list[str] = []
        n = 0

        def bind(obj) -> str:
            nonlocal n
            n += 1
            env[f"o{n}"] = obj
            return f"o{n}"

        comps = {name: bind(ctypes.c_void_p(self.instances[name].component))
                 for name in self.ck.order}
        ind = " " * 12
        for op in self.plan.ops():
            if isinstance(op, Move):
                lines.append(f"{ind}memmove({op.dst}, {op.src}, {op.nbytes})")
                continue
            if isinstance(op, Convert):
                lines.append(f"{ind}{bind(self._converter(op))}()")
                continue
            if isinstance(op, DoStep) and op.fmi3:
                # out-flags reset before each call (as the C loop's locals), checked after
                ev, te, er, last = (bind(x) for x in (ctypes.c_bool(), ctypes.c_bool(),
                                                      ctypes.c_bool(), ctypes.c_double()))
                ptrs = ", ".join(bind(ctypes.pointer(env[x])) for x in (ev, te, er, last))
                lines.append(f"{ind}{ev}.value = {te}.value = {er}.value = False")
                lines.append(f"{ind}{last}.value = t")
                lines.append(f"{ind}st = {bind(op.fn)}({comps[op.instance]}, t, h, True, "
                             f"{ptrs})")
                lines.append(f"{ind}if st or {te}.value or {er}.value or {ev}.value:")
                lines.append(f"{ind}    step3(st, {op.instance!r}, k, {ev}.value, {te}.value, "
                             f"{er}.value, {last}.value)")
                continue
            if isinstance(op, DoStep):
                args = [comps[op.instance], "t", "h", "1"]
            else:
                args = [comps[op.instance], bind(op.vrs), str(op.n), bind(op.ptr)]
                if op.fmi3:
                    args.append(str(op.n))
            lines.append(f"{ind}st = {bind(op.fn)}({', '.join(args)})")
            lines.append(f"{ind}if st:")
            lines.append(f"{ind}    status(st, {op.instance!r}, {op.function!r}, k)")
        body = lines
        lines = []
        rec = [f"                memmove({r.base} + (row % {self.ring}) * {r.row_bytes}, "
               f"{r.src}, {r.row_bytes})" for r in self.plan.records]
        bound = ", ".join(f"{k}={k}" for k in env)  # defaults: locals, not globals
        head = [
            f"def loop(k0, k1, start, h, dec, row, next_rec, nxt, special, finish, {bound}):",
            "    k = k0",
            "    try:",
            "        for k in range(k0, k1):",
            "            if k == nxt:",
            "                nxt = special(k, row)",
            "            if k == next_rec:",
            *(rec or ["                pass"]),
            "                row += 1",
            "                next_rec += dec",
            "            t = start + k * h",
        ]
        tail = [
            "        k = k1",
            "    finally:",
            "        finish(k, row, next_rec)",
        ]
        src = "\n".join(head + body + tail) + "\n"
        code = compile(src, f"<cosim loop {self.sc.file}>", "exec")
        exec(code, env)
        self.loop_source = src
        return env["loop"]

    def _c_runner(self, lib):
        """The C loop behind the generated loop's signature: it runs the plan between the
        points where Python has work (events, progress ticks, a failing call)."""
        nl = native_loop
        ops = self.plan.ops()
        c_ops = (nl.Op * max(len(ops), 1))()
        for o, op in zip(c_ops, ops, strict=False):
            if isinstance(op, Move):
                o.kind, o.ptr, o.src, o.bytes = nl.OP_MOVE, op.dst, op.src, op.nbytes
                continue
            if isinstance(op, Convert):
                o.kind = nl.OP_INT_TO_BOOL if op.to_bool else nl.OP_BOOL_TO_INT
                o.ptr, o.src, o.n = op.dst, op.src, op.n
                continue
            o.fn = ctypes.cast(op.fn, ctypes.c_void_p).value
            o.component = op.component
            if isinstance(op, DoStep):
                o.kind = nl.OP_STEP3 if op.fmi3 else nl.OP_STEP
            elif op.fmi3:
                o.kind = nl.OP_SET3 if op.is_set else nl.OP_GET3
                o.vr, o.n = ctypes.addressof(op.vrs), op.n
                o.ptr = ctypes.cast(op.ptr, ctypes.c_void_p).value
            else:
                o.kind = nl.OP_SET if op.is_set else nl.OP_GET
                o.vr, o.n = ctypes.addressof(op.vrs), op.n
                o.ptr = ctypes.cast(op.ptr, ctypes.c_void_p).value
        recs = (nl.RecordCopy * max(len(self.plan.records), 1))(
            *[nl.RecordCopy(r.base, r.row_bytes, r.src) for r in self.plan.records])
        n_ops, n_recs = len(ops), len(self.plan.records)
        state = nl.LoopState()
        state.ring = self.ring
        event_k = (ctypes.c_longlong * max(n_ops, 1))(*([-1] * max(n_ops, 1)))
        state.event_k = event_k            # per op: the first eventHandlingNeeded (FMI 3)
        seen_event = set()
        fn = lib.cosim_loop_mixed if self.plan.fmi3 else lib.cosim_loop

        def run(k0, k1, start, h, dec, row, next_rec, nxt, special, finish):
            state.k, state.row, state.next_rec = k0, row, next_rec
            try:
                while state.k < k1:
                    if state.k == nxt:
                        nxt = special(state.k, state.row)
                    st = fn(c_ops, n_ops, recs, n_recs, min(nxt, k1), start, h, dec,
                            ctypes.byref(state))
                    for j in range(min(state.n_warnings, nl.MAX_WARNINGS)):
                        op = ops[state.warning_op[j]]
                        self._status(1, op.instance, op.function, state.warning_k[j])
                    if state.n_warnings > nl.MAX_WARNINGS:     # counted, not located
                        last = ops[state.warning_op[nl.MAX_WARNINGS - 1]].instance
                        self._warn_count[last] = self._warn_count.get(last, 0) + \
                            state.n_warnings - nl.MAX_WARNINGS
                    if state.n_event_requests:          # cosim_loop_mixed only
                        for i in range(n_ops):
                            if event_k[i] >= 0 and i not in seen_event:
                                seen_event.add(i)
                                self._event_request(ops[i].instance, event_k[i])
                    if st == nl.FLAGGED:
                        op = ops[state.op]
                        self._flagged(state.status, op.instance, state.k, state.flags,
                                      state.last_successful_time)
                    elif st:
                        op = ops[state.op]
                        self._status(st, op.instance, op.function, state.k)
            finally:
                finish(state.k, state.row, state.next_rec)

        return run

    def _runner(self):
        lib = None if self.loop_wanted == "python" else native_loop.library()
        if lib is None and self.loop_wanted == "c":
            raise RuntimeError("the C loop was asked for but is not available (no C compiler, "
                               "or COSIM_LOOP=python)")
        self.loop_kind = "c" if lib is not None else "python"
        return self._c_runner(lib) if lib is not None else self._compile()

    def loop(self, k0: int, n_steps: int, on_tick=None, tick: int = 0):
        """Step from grid point k0 to n_steps (events, recording and progress included).
        on_tick(k) is called every `tick` steps, before step k; it may return the number of
        steps to its next call."""
        if getattr(self, "_loop_fn", None) is None:
            self._loop_fn = self._runner()
            self._next_rec = 0
        dec = self.sc.decimation
        ev_steps = sorted(s for s in self.event_sched if s >= k0)
        # a ring of rows is read out at every tick: at most half of it between two ticks
        most = max((self.ring // 2 - 2) * dec, 1) if self.ring < self.n_rows else n_steps + 1
        state = {"ev_i": 0, "next_tick": k0 + min(tick, most) if tick else n_steps + 1,
                 "tick": tick}
        never = n_steps + 1

        def next_special():
            e = ev_steps[state["ev_i"]] if state["ev_i"] < len(ev_steps) else never
            return min(e, state["next_tick"])

        def special(k, row):
            self.k, self.rows_done = k, row      # where the run is (for on_tick's readers)
            if state["ev_i"] < len(ev_steps) and ev_steps[state["ev_i"]] == k:
                self._apply_events(k)
                state["ev_i"] += 1
            if k == state["next_tick"]:
                state["tick"] = on_tick(k) or state["tick"]   # it may say when to call next
                state["next_tick"] += min(state["tick"], most)
            return next_special()

        def finish(k, row, next_rec):
            self.k = k
            self.rows_done = row
            self._next_rec = next_rec

        if self._next_rec < k0:  # restart later on the grid (benchmarks)
            self._next_rec = ((k0 + dec - 1) // dec) * dec
        row = self._next_rec // dec
        try:
            self._loop_fn(k0, n_steps, self.sc.start, self.sc.step, dec, row, self._next_rec,
                          next_special(), special, finish)
        except Terminated as e:
            if e.reached:
                self._finish_step(e)
            raise
        # final grid point
        k = n_steps
        if n_steps in self.event_sched:
            self._apply_events(k)
        if k % dec == 0 and k // dec < self.n_rows:
            self._record(k // dec)
            self._next_rec = k + dec

    def recording(self, first: int | None = None):
        """The rows recorded so far, from row `first` on (a copy). With a ring (ring_rows)
        only the rows of the last ring are there: recording() without `first` is then a
        StreamedRecording of all rows, whose values come back from the results file."""
        ck = self.ck
        rows = self.rows_done
        dec = self.sc.decimation
        cols = [f"{inst}.{v.name}" for inst, v in ck.record]
        units = [v.unit for _, v in ck.record]
        types = [v.type for _, v in ck.record]
        if first is None:
            if self.ring < self.n_rows:
                exact = {j: NP_DTYPE[self.slot[(inst, v.name)][0]]
                         for j, (inst, v) in enumerate(ck.record)
                         if self.slot[(inst, v.name)][0] in ("Int64", "UInt64")}
                return StreamedRecording(cols, units, types, rows, self.sc.start,
                                         self.sc.step, dec, exact)
            first = 0
        if first < rows - self.ring:
            raise RuntimeError(f"rows {first}..{rows - self.ring - 1} were overwritten in the "
                               f"ring of {self.ring} rows before they were read")
        steps = np.arange(first, max(rows, first), dtype=np.int64) * dec
        a, b = first % self.ring, (first % self.ring) + len(steps)
        # the ring's rows first..rows-1: one slice, or two where they wrap round its end
        slots = slice(a, b) if b <= self.ring else np.arange(a, b) % self.ring
        values = np.empty((len(steps), len(ck.record)), dtype=np.float64)
        exact = {}
        for j, (inst, v) in enumerate(ck.record):
            K, idx = self.slot[(inst, v.name)]
            col = self.rec[K][slots, idx]
            values[:, j] = col
            if K in ("Int64", "UInt64"):
                exact[j] = col.copy()
        return Recording(steps, grid_time(self.sc.start, self.sc.step, steps), cols, units,
                         types, values, exact)

    def close(self, failed: bool = False):
        for inst in self.instances.values():
            inst.free(terminate=not failed)
        self.instances = {}


def initialise_only(checked: Checked) -> RunFailure | None:
    """Instantiate and initialise every FMU with the scenario's values, then free them: what
    `cosim check` does so that an FMU refusing a parameter says so before any run."""
    m = Master(checked)
    failure = None
    try:
        m.initialize()
    except RunFailure as e:
        failure = e
    finally:
        m.close(failed=failure is not None and failure.status >= 3)
    return failure


FLUSH_S = 0.25   # wall seconds between ticks: progress, streamed rows, signals
RING_BYTES = 8 << 20   # the recorded rows a streaming run (a sink) keeps in memory
SIGNALS = ("SIGINT", "SIGTERM")


@dataclass
class Interrupted(Exception):
    """SIGINT or SIGTERM arrived; the run stops between two steps."""

    signum: int

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name


@contextlib.contextmanager
def stop_on_signals(flag: dict):
    """SIGINT and SIGTERM only set flag["signum"] and count flag["count"] (a handler that
    raised would land inside an FMU's own Python code, or between two renames of the
    results); the loop looks at it every tick, the writing of the results between its
    steps. Nested uses with one flag share it. Main thread only."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def note(signum, frame):
        flag["signum"] = signum
        flag["count"] = flag.get("count", 0) + 1

    old = {}
    for name in SIGNALS:
        sig = getattr(signal, name)
        old[sig] = signal.signal(sig, note)
    try:
        yield
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)


def run_checked(checked: Checked, progress: bool = False, loop: str | None = None,
                sink=None, signals: dict | None = None) -> Outcome:
    """Initialize, step and terminate; never raises for FMU failures (see Outcome.failure).
    loop: "c", "python" or None (the C loop when it can be had). sink(master), if given, is
    called about every FLUSH_S seconds and at the end: the rows recorded so far can be
    streamed out (a killed run keeps them); a RunFailure it raises (results that cannot be
    written) ends the run. A non-finite output ends it too (cosim.finite). signals: the flag
    dict of a caller's stop_on_signals (a signal before the run stops it at once)."""
    from .finite import FiniteGuard

    m = Master(checked, loop, ring_bytes=RING_BYTES if sink is not None else None)
    clocks = {}
    guard = FiniteGuard(checked)
    n = checked.n_steps
    t0 = _time.perf_counter()
    failure = None
    ended = None
    interrupted = None
    bar = None
    flag: dict = signals if signals is not None else {}
    with stop_on_signals(flag):
        try:
            m.initialize()
            clocks["init"] = _time.perf_counter()
            if progress:
                from tqdm import tqdm

                bar = tqdm(total=n, unit="step", file=sys.stderr, delay=1.0, mininterval=0.5,
                           dynamic_ncols=True, leave=False)
            clock = {"t": _time.perf_counter(), "k": 0}

            def on_tick(k):
                if "signum" in flag:
                    raise Interrupted(flag["signum"])
                if bar is not None:
                    bar.update(k - bar.n)
                guard.check(m)
                if sink is not None:
                    sink(m)
                # next tick after about FLUSH_S of wall time at the pace so far
                now = _time.perf_counter()
                rate = (k - clock["k"]) / max(now - clock["t"], 1e-6)
                clock.update(t=now, k=k)
                return int(min(max(rate * FLUSH_S, 16), 10**7))

            if "signum" in flag:
                raise Interrupted(flag["signum"])
            m.loop(0, n, on_tick, min(256, max(n, 1)))
            clocks["loop"] = _time.perf_counter()
            guard.check(m)
            if bar:
                bar.update(n - bar.n)
        except Terminated as e:             # the FMU asked for it: a complete, shorter run
            ended = e
        except RunFailure as e:
            failure = e
        except (Interrupted, KeyboardInterrupt) as e:
            interrupted = e.signum if isinstance(e, Interrupted) else signal.SIGINT
            failure = RunInterrupted("master", signal.Signals(interrupted).name, 0,
                                     checked.time_of(m.k), m.k, [])
        except Exception as e:  # a bug or an FMU crashing the call: still keep what we have
            import traceback

            failure = RunFailure("master", f"internal error: {type(e).__name__}: {e}", 4,
                                 checked.time_of(m.k), m.k,
                                 traceback.format_exc().splitlines())
        finally:
            if bar is not None:
                bar.close()
            # Error/Fatal: do not call fmi2Terminate; Discard and interruptions still allow it
            status = failure.status if isinstance(failure, RunFailure) else 0
            m.close(failed=status >= 3 and interrupted is None)
    wall = _time.perf_counter() - t0
    if hasattr(m, "rec"):
        if ended is not None:           # the rows up to where the FMU ended the run
            try:
                guard.check(m)
            except RunFailure as e:
                failure = e
        if guard.cut is not None:       # nothing after the first non-finite row
            m.rows_done = min(m.rows_done, guard.cut)
        if sink is not None:
            try:
                sink(m)
            except RunFailure as e:
                failure = failure or e
    rec = m.recording() if hasattr(m, "rec") else Recording(
        np.zeros(0, np.int64), np.zeros(0), [f"{i}.{v.name}" for i, v in checked.record],
        [v.unit for _, v in checked.record], [v.type for _, v in checked.record],
        np.zeros((0, len(checked.record))))
    steps_done = n if failure is None and ended is None else m.k
    t_init = clocks.get("init", t0 + wall)
    timings = {"initialisation_s": t_init - t0,
               "loop_s": clocks.get("loop", t0 + wall) - t_init}
    return Outcome(rec, failure is None, steps_done, n, wall, failure, m.warnings, ended,
                   m.loop_kind or "python", interrupted, timings)


__all__ = ["Master", "Outcome", "Recording", "StreamedRecording", "Terminated", "grid_time",
           "run_checked", "STATUS_NAMES"]
