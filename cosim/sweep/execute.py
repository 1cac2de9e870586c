"""Running cases: each in a fresh `python -m cosim.sweep_case` process (a timeout kills it),
started from a local thread pool or as Dask distributed tasks; killing the running cases on an
interrupt, and SIGTERM handled like Ctrl-C."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from typing import TYPE_CHECKING

from ..errors import BadInput, Issue
from ..sweep_case import MARK, PARENT_ENV

if TYPE_CHECKING:
    from .cases import Case
    from .spec import SweepSpec

_LIVE: set = set()
_LIVE_LOCK = threading.Lock()


def run_in_subprocess(spec: dict, timeout: float | None = None) -> dict:
    """Run one case in a fresh `python -m cosim.sweep_case`; return its record (never raises
    for a failing case). Usable as a Dask task: it only needs cosim importable."""
    env = dict(os.environ)
    extra = spec.get("pythonpath") or []
    if extra:
        env["PYTHONPATH"] = os.pathsep.join([*extra, env.get("PYTHONPATH", "")]).rstrip(
            os.pathsep)
    env[PARENT_ENV] = str(os.getpid())      # the case dies with this process (sweep_case)
    cwd = spec.get("cwd")       # the submitting directory, when it exists here too
    t0 = time.perf_counter()
    proc = subprocess.Popen([sys.executable, "-m", "cosim.sweep_case"], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            cwd=cwd if cwd and os.path.isdir(cwd) else None)
    with _LIVE_LOCK:
        _LIVE.add(proc)
    try:
        out, err = proc.communicate(json.dumps(spec), timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.communicate()
        return {"status": "failed", "error": f"timed out after {timeout:g} s", "metrics": {},
                "wall_time_s": time.perf_counter() - t0}
    finally:
        with _LIVE_LOCK:
            _LIVE.discard(proc)
    for line in reversed(out.splitlines()):
        if line.startswith(MARK):
            rec = json.loads(line[len(MARK):])
            rec["process_time_s"] = time.perf_counter() - t0
            return rec
    tail = "\n".join((err or "").strip().splitlines()[-5:])
    return {"status": "failed", "metrics": {}, "wall_time_s": time.perf_counter() - t0,
            "error": f"case process exited with code {proc.returncode} without a result"
                     + (f": {tail}" if tail else "")}


def kill_live() -> None:
    with _LIVE_LOCK:
        procs = list(_LIVE)
    for p in procs:
        try:
            p.kill()
        except OSError:
            pass


def sigterm_as_interrupt():
    """SIGTERM stops the sweep like Ctrl-C (cases killed, table written); main thread only."""
    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        raise KeyboardInterrupt

    return signal.signal(signal.SIGTERM, handler)


def run_local(spec: SweepSpec, todo: list[Case], workers: int, finish) -> None:
    pool = ThreadPoolExecutor(max_workers=max(1, workers))
    try:
        futs = {pool.submit(run_in_subprocess, spec.case_spec(c), spec.timeout): c
                for c in todo}
        for fut in as_completed(futs):
            finish(futs[fut], fut.result(), "local")
    except BaseException:
        for f in futs:
            f.cancel()
        kill_live()
        raise
    finally:
        pool.shutdown(wait=True, cancel_futures=True)


def run_dask(spec: SweepSpec, todo: list[Case], address: str, finish) -> None:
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
    try:
        futs = {}
        for c in todo:
            f = client.submit(run_in_subprocess, spec.case_spec(c), spec.timeout,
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
        client.close()
