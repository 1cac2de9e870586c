"""The master of one run: instantiates and initialises the FMUs, lays out the value stores
and the call plan (plan.py), and steps the plan with an executor: the C loop (native_loop.py,
cosim/native/loop.c, compiled on first use) or, without a C compiler, Python source generated
for the plan (python_loop.py). Both make the same calls in the same order: the same bits.

Everything is prepared before the first step so that the loop only makes ctypes calls; events
are a schedule of step indices; recording copies the store's get-region into a preallocated
numpy row (one memmove per kind) every `decimation` steps: of the whole run, or of a ring of
rows (row r at r % ring) when the rows stream to a file (ring_bytes); the time grid is
t_k = start + k * h with integer k (no accumulation). What a status means is statuses.py's;
what runs around the loop (progress, streamed rows, signals, the non-finite guard) is
stepping.py's observers.
"""

from __future__ import annotations

import ctypes
import logging

import numpy as np

from . import native_loop
from .checks import Checked
from .errors import RunFailure
from .fmi import DISCARD, ERROR, KINDS, WARNING, io_functions
from .fmu import Instance
from .plan import NP_DTYPE, Convert, DoStep, Layout, Move, RecordRow, vr_array
from .python_loop import call, compile_loop, converter, pre
from .recording import Recording, StreamedRecording, grid_time
from .statuses import StatusRules, Terminated

log = logging.getLogger("cosim")


class Master(StatusRules):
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
        self._converters: dict = {}   # the Python-side Converts of the plan, by op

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
                pre(self._converters, op)
                continue
            if isinstance(op, DoStep) and op.fmi3:
                ev, te, er = ctypes.c_bool(), ctypes.c_bool(), ctypes.c_bool()
                last = ctypes.c_double(t)
                st = op.fn(op.component, t, h, True, ctypes.byref(ev), ctypes.byref(te),
                           ctypes.byref(er), ctypes.byref(last))
                if er.value or (st > WARNING and not (te.value and self._reached(k, last.value))):
                    return
            elif isinstance(op, DoStep):
                st = op.fn(op.component, t, h, 1)
                if st > WARNING and not (st == DISCARD and self._asks_to_terminate(self.instances[
                        op.instance]) and self._reached(k, self._last_successful_time(
                            self.instances[op.instance]))):
                    return
            else:
                st = call(op)
                if st > WARNING:
                    return
            if st == WARNING:
                self._status(WARNING, op.instance, op.function, k)
        k1 = k + 1
        dec = self.sc.decimation
        if k1 % dec == 0 and k1 // dec < self.n_rows:
            self._record(k1 // dec)
        self.k = k1
        e.step, e.time = k1, self.sc.start + k1 * h

    # -- setup --------------------------------------------------------------------------------

    def _instantiate(self):
        for name in self.ck.order:
            info = self.ck.infos[name]
            try:
                inst = Instance(name, info)
            except Exception as e:  # fmpy: the library does not load or lacks a function
                raise RunFailure(name, f"loading {info.path.name}", ERROR, self.sc.start, 0,
                                 [f"cannot load the FMU's library {info.binary}: {e}"]) from None
            self.instances[name] = inst
            try:
                inst.instantiate()
            except Exception as e:
                raise RunFailure(name, "fmi2Instantiate", ERROR, self.sc.start, 0,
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
                args = (inst.component, vr_array([v.vr]), 1, buf) + ((1,) if v.fmi == 3 else ())
                st = inst.raw(fset)(*args)
                if st:
                    self._status(st, name, f"{fset}({v.name})", 0)


    def _layout(self):
        """The value stores and the call plan over them (plan.Layout)."""
        lay = Layout(self.ck, self.instances)
        self.plan, self.stores, self.store_np = lay.plan, lay.stores, lay.store_np
        self.n_get, self.slot, self._keep = lay.n_get, lay.slot, lay._keep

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
            args = (inst.component, vr_array([v.vr]), 1, buf) + ((1,) if v.fmi == 3 else ())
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
                        pre(self._converters, mv)
                    st = call(tr)
                    if st:
                        self._status(st, name, tr.function, k)
            if do_get:
                for tr in self.plan.gets[name]:
                    st = call(tr)
                    if st:
                        self._status(st, name, tr.function, k)
                    for cv in tr.after:
                        converter(self._converters, cv)()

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

    def _runner(self):
        lib = None if self.loop_wanted == "python" else native_loop.library()
        if lib is None and self.loop_wanted == "c":
            raise RuntimeError("the C loop was asked for but is not available (no C compiler, "
                               "or COSIM_LOOP=python)")
        self.loop_kind = "c" if lib is not None else "python"
        return native_loop.c_executor(self, lib) if lib is not None else \
            compile_loop(self)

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
        m.close(failed=failure is not None and failure.status >= ERROR)
    return failure


__all__ = ["Master", "initialise_only"]
