"""Observers: plug-ins around a run (in the manner of libcosim's observers), outside the
Master. run_checked (stepping.py) calls each, in its list's order, at these points:

* started(m): the FMUs are initialised, no step taken yet;
* tick(m, k): between two steps, before step k, about every FLUSH_S of wall time;
* stepped(m): every step taken (not reached when the run stopped early);
* stopping(m): in every case, before the FMUs are freed (must not raise);
* rows_final(m, ended): the FMUs freed; the rows as the run keeps them (ended: an FMU ended
  the run early, cleanly);
* finished(run): called by the writer (cosim/writing.py, from api.run_checked_scenario) once
  the results file is finished and before any of the run's files takes its final name; run
  is its RunOutput (the recording, complete, the output directory, signalled(), failed(),
  staged_plot(), warn(), result()). The plots and the metrics are such observers
  (cosim/finishing.py).

Raising in started, tick or stepped stops the run there: a RunFailure becomes the run's
failure, Interrupted its interruption. A RunFailure raised in rows_final becomes the run's
failure when it has none yet; the later observers are still called. A finished observer
handles its own errors through run (failed: the results are not written; warn: they are).
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from dataclasses import dataclass

SIGNALS = ("SIGINT", "SIGTERM")


class Observer:
    """Does nothing at every point: subclasses take the points they need."""

    def started(self, m) -> None:
        pass

    def tick(self, m, k: int) -> None:
        pass

    def stepped(self, m) -> None:
        pass

    def stopping(self, m) -> None:
        pass

    def rows_final(self, m, ended) -> None:
        pass

    def finished(self, run) -> None:
        pass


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


class SignalWatch(Observer):
    """Stops the run at the first tick after a signal noted in `flag` (stop_on_signals's),
    or before the first step when one came during the start-up."""

    def __init__(self, flag: dict):
        self.flag = flag

    def started(self, m) -> None:
        self.tick(m, m.k)

    def tick(self, m, k: int) -> None:
        if "signum" in self.flag:
            raise Interrupted(self.flag["signum"])


class ProgressBar(Observer):
    """A tqdm bar on stderr, moved at the ticks only (nothing per step)."""

    def __init__(self, n_steps: int):
        self.n = n_steps
        self.bar = None

    def started(self, m) -> None:
        from tqdm import tqdm

        self.bar = tqdm(total=self.n, unit="step", file=sys.stderr, delay=1.0,
                        mininterval=0.5, dynamic_ncols=True, leave=False)

    def tick(self, m, k: int) -> None:
        if self.bar is not None:
            self.bar.update(k - self.bar.n)

    def stepped(self, m) -> None:
        self.tick(m, self.n)

    def stopping(self, m) -> None:
        if self.bar is not None:
            self.bar.close()


class Sink(Observer):
    """sink(master) at every tick and once the rows are final: the rows recorded so far
    streamed out (a killed run keeps them); a RunFailure it raises (results that cannot be
    written) ends the run."""

    def __init__(self, sink):
        self.sink = sink

    def tick(self, m, k: int) -> None:
        self.sink(m)

    def rows_final(self, m, ended) -> None:
        self.sink(m)


__all__ = ["Observer", "Interrupted", "stop_on_signals", "SignalWatch", "ProgressBar", "Sink",
           "SIGNALS"]
