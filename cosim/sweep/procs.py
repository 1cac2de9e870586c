"""Case processes, whichever the isolation: how one is started (its environment, working
directory, and the sweep's pid it dies with), the registry of live ones (killed on an
interrupt), and the failure records of a case whose process crashed or timed out."""

from __future__ import annotations

import os
import subprocess
import sys
import threading

from .case import PARENT_ENV

_LIVE: set = set()
_LIVE_LOCK = threading.Lock()


def start_case_process(spec: dict, *args: str) -> subprocess.Popen:
    """`python -m cosim.sweep ARGS` with the spec's PYTHONPATH and working directory
    (the submitting directory, when it exists here too), registered as live."""
    env = dict(os.environ)
    extra = spec.get("pythonpath") or []
    if extra:
        env["PYTHONPATH"] = os.pathsep.join([*extra, env.get("PYTHONPATH", "")]).rstrip(
            os.pathsep)
    env[PARENT_ENV] = str(os.getpid())      # the case dies with this process (case.py)
    cwd = spec.get("cwd")
    proc = subprocess.Popen([sys.executable, "-m", "cosim.sweep", *args],
                            stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env,
                            cwd=cwd if cwd and os.path.isdir(cwd) else None)
    with _LIVE_LOCK:
        _LIVE.add(proc)
    return proc


def track(proc) -> None:
    """Register a live case process started otherwise (a forked worker)."""
    with _LIVE_LOCK:
        _LIVE.add(proc)


def forget(proc: subprocess.Popen) -> None:
    with _LIVE_LOCK:
        _LIVE.discard(proc)


def kill_live() -> None:
    """SIGKILL every live case process (an interrupted or failing sweep)."""
    with _LIVE_LOCK:
        procs = list(_LIVE)
    for p in procs:
        try:
            p.kill()
        except OSError:
            pass


def timed_out(timeout: float, wall: float) -> dict:
    return {"status": "failed", "error": f"timed out after {timeout:g} s", "metrics": {},
            "wall_time_s": wall}


def crashed(returncode: int | None, stderr_lines: list[str], wall: float) -> dict:
    """A case process that ended without writing its record (segfault, abort, exit)."""
    tail = "\n".join("\n".join(stderr_lines).strip().splitlines()[-5:])
    return {"status": "failed", "metrics": {}, "wall_time_s": wall,
            "error": f"case process exited with code {returncode} without a result"
                     + (f": {tail}" if tail else "")}
