"""One run of a checked scenario, start to end (run_checked): the Master steps, and the
observers around it work at its ticks (about every FLUSH_S of wall time) and at the end:
the SIGINT/SIGTERM watch, the progress bar, the non-finite guard (cosim/finite.py) and the
results sink (CSV or Parquet streaming, api.py), each a plug-in, none inside the Master.
"""

from __future__ import annotations

import signal
import time as _time
from dataclasses import dataclass, field

import numpy as np

from .checks import Checked
from .errors import RunFailure, RunInterrupted
from .fmi import ERROR, FATAL, OK, STATUS_NAMES
from .master import Master
from .observers import Interrupted, Observer, ProgressBar, SignalWatch, Sink, stop_on_signals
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


def run_checked(checked: Checked, progress: bool = False, loop: str | None = None,
                sink=None, signals: dict | None = None,
                observers: list[Observer] = ()) -> Outcome:
    """Initialize, step and terminate; never raises for FMU failures (see Outcome.failure).
    loop: "c", "python" or None (the C loop when it can be had). sink(master), if given, is
    called about every FLUSH_S seconds and at the end (observers.Sink); a non-finite output
    ends the run (cosim.finite); signals: the flag dict of a caller's stop_on_signals (a
    signal before the run stops it at once). observers: further plug-ins, after those."""
    from .finite import FiniteGuard

    m = Master(checked, loop, ring_bytes=RING_BYTES if sink is not None else None)
    clocks = {}
    guard = FiniteGuard(checked)
    n = checked.n_steps
    t0 = _time.perf_counter()
    failure = None
    ended = None
    interrupted = None
    flag: dict = signals if signals is not None else {}
    obs = [SignalWatch(flag), *([ProgressBar(n)] if progress else []), guard,
           *([Sink(sink)] if sink is not None else []), *observers]
    with stop_on_signals(flag):
        try:
            m.initialize()
            clocks["init"] = _time.perf_counter()
            clock = {"t": _time.perf_counter(), "k": 0}

            def on_tick(k):
                for ob in obs:
                    ob.tick(m, k)
                # next tick after about FLUSH_S of wall time at the pace so far
                now = _time.perf_counter()
                rate = (k - clock["k"]) / max(now - clock["t"], 1e-6)
                clock.update(t=now, k=k)
                return int(min(max(rate * FLUSH_S, 16), 10**7))

            for ob in obs:
                ob.started(m)
            m.loop(0, n, on_tick, min(256, max(n, 1)))
            clocks["loop"] = _time.perf_counter()
            for ob in obs:
                ob.stepped(m)
        except Terminated as e:             # the FMU asked for it: a complete, shorter run
            ended = e
        except RunFailure as e:
            failure = e
        except (Interrupted, KeyboardInterrupt) as e:
            interrupted = e.signum if isinstance(e, Interrupted) else signal.SIGINT
            failure = RunInterrupted("master", signal.Signals(interrupted).name, OK,
                                     checked.time_of(m.k), m.k, [])
        except Exception as e:  # a bug or an FMU crashing the call: still keep what we have
            import traceback

            failure = RunFailure("master", f"internal error: {type(e).__name__}: {e}", FATAL,
                                 checked.time_of(m.k), m.k,
                                 traceback.format_exc().splitlines())
        finally:
            for ob in obs:
                ob.stopping(m)
            # Error/Fatal: do not call fmi2Terminate; Discard and interruptions still allow it
            status = failure.status if isinstance(failure, RunFailure) else OK
            m.close(failed=status >= ERROR and interrupted is None)
    wall = _time.perf_counter() - t0
    if hasattr(m, "rec"):
        for ob in obs:
            try:
                ob.rows_final(m, ended)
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
