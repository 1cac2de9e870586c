"""One run of a checked scenario, start to end (run_checked): the Master steps, and the
observers around it work at its ticks (about every FLUSH_S of wall time) and at the end:
the SIGINT/SIGTERM watch, the progress bar, the non-finite guard (cosim/finite.py) and the
results sink (CSV or Parquet streaming, api.py), each a plug-in, none inside the Master.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
import time as _time
from dataclasses import dataclass, field

import numpy as np

from .checks import Checked
from .errors import RunFailure, RunInterrupted
from .fmi import ERROR, FATAL, OK, STATUS_NAMES
from .master import Master
from .recording import Recording, StreamedRecording, grid_time
from .statuses import Terminated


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

            failure = RunFailure("master", f"internal error: {type(e).__name__}: {e}", FATAL,
                                 checked.time_of(m.k), m.k,
                                 traceback.format_exc().splitlines())
        finally:
            if bar is not None:
                bar.close()
            # Error/Fatal: do not call fmi2Terminate; Discard and interruptions still allow it
            status = failure.status if isinstance(failure, RunFailure) else OK
            m.close(failed=status >= ERROR and interrupted is None)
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
