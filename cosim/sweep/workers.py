"""Long-lived case workers: `python -m cosim.sweep --worker` processes that run many
cases each (the imports done and the FMUs unzipped and their libraries loaded once; a fresh
FMU instance per case), so that a sweep of short cases is not mostly process start-up. On
Linux a local sweep forks them from a fork server (cosim/sweep/forkserver.py, start_warm):
warm from the first case on (the sweep's imports, compiled schema and model descriptions).

Each case still runs in a process apart from the sweep: a case that crashes its worker
(segfault, abort) or outlives the timeout (the worker is killed) fails with the same record
as a case process of its own would, and the next case gets a fresh worker. The idle workers
of this process form one pool (a thread takes one, runs a case, puts it back), so the local
thread pool and a Dask worker's threads use them alike.

Protocol (text lines): the sweep writes one JSON spec per line on the worker's stdin; the
worker answers BEGIN on stdout and stderr when it has read it (the stderr tail of a crash is
then the case's own), and `MARK + JSON record` on stdout when the case is done. A worker
that ends before BEGIN never took the case: the case goes to a fresh worker.
"""

from __future__ import annotations

import json
import queue
import threading
import time
from collections import deque
from concurrent.futures import ThreadPoolExecutor

from . import forkserver
from .case import BEGIN, MARK
from .procs import crashed, forget, start_case_process, timed_out, track

STDERR_KEEP = 50            # lines of a case's stderr kept for its crash record
# A worker is retired after this many cases: pythonfmu instances are never freed
# (cosim.fmu.Instance.safe_to_free), about 0.6 MB per case of the paper's three FMUs; a
# fresh start per 100 cases costs about 1 % of a native sweep.
CASES_PER_WORKER = 100

# The workers are started from one thread that lives as long as this process: Linux's
# parent-death signal (cosim.sweep.case.die_with_parent) fires when the *thread* that
# started a process ends, and the threads of a pool come and go.
_SPAWNER = ThreadPoolExecutor(max_workers=1, thread_name_prefix="cosim-sweep-spawner")
_IDLE: list[Worker] = []
_IDLE_LOCK = threading.Lock()
_SERVERS: dict[tuple, forkserver.ForkServer] = {}     # key -> fork server (start_warm)


def _key(spec: dict) -> tuple:
    """What a worker is started with: cases of another key need another worker."""
    return spec.get("cwd"), tuple(spec.get("pythonpath") or ())


def _start(spec: dict):
    """A worker process: forked by the fork server of its key, else a fresh interpreter."""
    server = _SERVERS.get(_key(spec))
    if server is not None:
        try:
            proc = server.fork()
            track(proc)
            return proc
        except OSError:            # the server is gone: a fresh interpreter then
            pass
    return start_case_process(spec, "--worker")


def start_warm(spec: dict) -> None:
    """Start the fork server of this case's key, when this process can be its template: a
    local sweep on Linux whose cases run in this working directory with this sys.path (the
    checks done, so its imports and model descriptions are warm). Ended by close_workers."""
    import os
    import sys

    key = _key(spec)
    if key in _SERVERS or not forkserver.available():
        return
    cwd, paths = key
    if cwd != os.getcwd() or not set(paths) <= set(sys.path) | {os.getcwd()}:
        return
    from .. import native_loop

    native_loop.library()             # the C loop loaded (compiled if need be) for them all
    _SERVERS[key] = _SPAWNER.submit(forkserver.ForkServer).result()


class Worker:
    """One worker process and the threads reading its stdout (protocol lines into a queue)
    and its stderr (the current case's last lines)."""

    def __init__(self, spec: dict):
        self.key = _key(spec)
        self.proc = _SPAWNER.submit(_start, spec).result()
        self.lines: queue.Queue = queue.Queue()
        self.stderr: deque[str] = deque(maxlen=STDERR_KEEP)
        self.untaken: dict | None = None    # its end, when it ended before taking a case
        self.cases = 0                      # cases it has run
        threading.Thread(target=self._read_stdout, daemon=True).start()
        self.stderr_reader = threading.Thread(target=self._read_stderr, daemon=True)
        self.stderr_reader.start()

    def _read_stdout(self) -> None:
        for line in self.proc.stdout:
            if line.startswith(MARK):
                self.lines.put(("record", json.loads(line[len(MARK):])))
            elif line.rstrip("\n") == BEGIN:
                self.lines.put(("begin", None))
        self.lines.put(("end", None))

    def _read_stderr(self) -> None:
        for line in self.proc.stderr:
            if line.rstrip("\n") == BEGIN:
                self.stderr.clear()
            else:
                self.stderr.append(line.rstrip("\n"))

    def alive(self) -> bool:
        return self.proc.poll() is None

    def run(self, spec: dict, timeout: float | None) -> tuple[dict | None, bool]:
        """(record, worker still usable); record None: the worker ended before taking the
        case (it may be given to another worker)."""
        t0 = time.perf_counter()
        try:
            self.proc.stdin.write(json.dumps(spec) + "\n")
            self.proc.stdin.flush()
        except OSError:                 # it died while idle
            self.kill()
            return None, False
        begun = False
        while True:
            left = None if timeout is None else timeout - (time.perf_counter() - t0)
            try:
                kind, rec = self.lines.get(timeout=None if left is None else max(left, 0))
            except queue.Empty:
                self.kill()
                return timed_out(timeout, time.perf_counter() - t0), False
            if kind == "begin":
                begun = True
            elif kind == "record":
                rec["process_time_s"] = time.perf_counter() - t0
                self.cases += 1
                return rec, True
            else:                       # its stdout ended: the process is gone
                code = self.proc.wait()
                forget(self.proc)
                self.stderr_reader.join(timeout=5)     # the case's last words read
                rec = crashed(code, list(self.stderr), time.perf_counter() - t0)
                if not begun:
                    self.untaken = rec
                    return None, False
                return rec, False

    def kill(self) -> None:
        try:
            self.proc.kill()
        except OSError:
            pass
        self.proc.wait()
        forget(self.proc)

    def close(self) -> None:
        """End an idle worker: EOF on its stdin ends its loop."""
        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=5)
        except Exception:  # noqa: BLE001 - hung or already gone: killed either way
            pass
        self.kill()


def _take(spec: dict) -> Worker:
    key = _key(spec)
    with _IDLE_LOCK:
        for i, w in enumerate(_IDLE):
            if w.key == key:
                del _IDLE[i]
                if w.alive():
                    return w
                w.kill()
                break
    return Worker(spec)


def run_in_worker(spec: dict, timeout: float | None = None) -> dict:
    """Run one case in an idle worker of this process (a new one if none is idle); return
    its record (never raises for a failing case). Usable as a Dask task."""
    for _ in range(3):          # a worker that died idle did not run the case: try afresh
        w = _take(spec)
        rec, usable = w.run(spec, timeout)
        if usable and w.cases >= CASES_PER_WORKER:
            w.close()
        elif usable:
            with _IDLE_LOCK:
                _IDLE.append(w)
        if rec is not None:
            return rec
    # three fresh workers ended before taking it (e.g. cosim not importable there)
    return w.untaken or crashed(None, [], 0.0)


def close_workers() -> None:
    """End the idle workers of this process (at the end of a sweep), then the fork servers."""
    with _IDLE_LOCK:
        idle = list(_IDLE)
        _IDLE.clear()
    for w in idle:
        w.close()
    while _SERVERS:
        _SERVERS.popitem()[1].close()
