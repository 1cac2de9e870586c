"""Running cases, started from a local thread pool or as Dask distributed tasks: each case in
a long-lived worker process that runs many (isolation "worker", cosim.sweep.workers) or in a
fresh `python -m cosim.sweep` process of its own (isolation "process"); a timeout kills
the process; killing the running cases on an interrupt, and SIGTERM handled like Ctrl-C."""

from __future__ import annotations

import json
import signal
import subprocess
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from typing import TYPE_CHECKING

from ..errors import BadInput, Issue
from .case import MARK
from .procs import crashed, forget, kill_live, start_case_process, timed_out
from .workers import close_workers, run_in_worker, start_warm

if TYPE_CHECKING:
    from .cases import Case
    from .spec import SweepSpec

ISOLATIONS = ("worker", "process")


def run_in_subprocess(spec: dict, timeout: float | None = None) -> dict:
    """Run one case in a fresh `python -m cosim.sweep`; return its record (never raises
    for a failing case). Usable as a Dask task: it only needs cosim importable."""
    t0 = time.perf_counter()
    proc = start_case_process(spec)
    try:
        out, err = proc.communicate(json.dumps(spec), timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        return timed_out(timeout, time.perf_counter() - t0)
    finally:
        forget(proc)
    for line in reversed(out.splitlines()):
        if line.startswith(MARK):
            rec = json.loads(line[len(MARK):])
            rec["process_time_s"] = time.perf_counter() - t0
            return rec
    return crashed(proc.returncode, (err or "").splitlines(), time.perf_counter() - t0)


def runner(isolation: str):
    """The function running one case (spec, timeout) -> record, for an isolation."""
    return {"worker": run_in_worker, "process": run_in_subprocess}[isolation]


def signals_as_interrupt():
    """SIGINT and SIGTERM stop the sweep alike (cases killed, table written); main thread
    only. SIGINT is set explicitly: a process started in the background of a shell without
    job control inherits SIGINT ignored, and Python then installs no KeyboardInterrupt for
    it (`kill -INT` would be lost). Returns the old handlers for restore_signals."""
    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        raise KeyboardInterrupt

    return {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}


def restore_signals(old) -> None:
    for s, h in (old or {}).items():
        signal.signal(s, h)


def run_local(spec: SweepSpec, todo: list[Case], workers: int, finish,
              isolation: str = "worker") -> None:
    pool = ThreadPoolExecutor(max_workers=max(1, workers))
    run = runner(isolation)
    futs: dict = {}
    if isolation == "worker" and todo:
        start_warm(spec.case_spec(todo[0]))
    try:
        futs = {pool.submit(run, spec.case_spec(c), spec.timeout): c for c in todo}
        for fut in as_completed(futs):
            finish(futs[fut], fut.result(), "local")
    except BaseException:
        for f in futs:
            f.cancel()
        kill_live()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        close_workers()


def run_dask(spec: SweepSpec, todo: list[Case], address: str, finish,
             isolation: str = "worker") -> None:
    try:
        from distributed import Client
        from distributed import as_completed as dask_completed
    except ImportError:
        raise BadInput(Issue("--scheduler needs Dask distributed: pip install "
                             "'dask[distributed]'", json_path="--scheduler")) from None
    try:
        client = Client(address, timeout="10s")
    except Exception as e:  # noqa: BLE001
        raise BadInput(Issue(f"cannot connect to the Dask scheduler at {address!r}: {e}",
                             json_path="--scheduler")) from None
    futs = {}
    try:
        for c in todo:
            f = client.submit(runner(isolation), spec.case_spec(c), spec.timeout,
                              key=f"cosim-case-{c.id}", pure=False, retries=0)
            futs[f] = c
        for fut in dask_completed(list(futs)):
            case = futs[fut]
            try:
                rec = fut.result()
            except Exception as e:  # noqa: BLE001 - a lost worker fails this case only
                rec = {"status": "failed", "metrics": {},
                       "error": f"dask task failed: {type(e).__name__}: {e}"}
            finish(case, rec, f"dask:{address}")
    except BaseException:
        for f in list(futs):
            f.cancel()
        raise
    finally:
        if isolation == "worker":
            try:            # the Dask workers' idle case workers end with the sweep
                client.run(close_workers)
            except Exception:  # noqa: BLE001 - a lost Dask worker took its own with it
                pass
        client.close()
