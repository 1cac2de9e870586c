"""Sweep cases in a process apart from the sweep: `python -m cosim.sweep < spec.json`
runs one case; `python -m cosim.sweep --worker` runs one case per line of stdin until
its end (a long-lived worker, cosim.sweep.workers: the imports and the FMUs' unzipping and
library loading done once, a fresh FMU instance per case).

The spec (JSON) holds the scenario path, its base directory, the --set values, the --fmu
swaps, the stop time and the metrics function reference ("module:function"). Each case
prints one line `MARK + JSON record` on stdout:
{"status": "ok" | "failed", "error": message or null, "metrics": {...}, "wall_time_s": s};
a worker first prints BEGIN on stdout and stderr once it has read the case's line.

Generic: the metrics function (called as f(result) with a cosim.api.RunResult, returning a
dict of numbers/booleans) is the only place that knows what the scenario models.
"""

from __future__ import annotations

import json
import os
import sys
import time
import traceback

import numpy as np

from ..errors import shorten
from ..plugins import load_function

MARK = "@@cosim-sweep-record@@ "
BEGIN = "@@cosim-sweep-begin@@"
PARENT_ENV = "COSIM_SWEEP_PARENT"   # pid of the sweep process that started this case
PR_SET_PDEATHSIG = 1


def die_with_parent() -> None:
    """Linux: SIGKILL this process when the sweep that started it dies, however it dies
    (SIGKILL included: no case runs on unattended); a parent already gone ends it now."""
    parent = os.environ.get(PARENT_ENV)
    if not parent or not sys.platform.startswith("linux"):
        return
    import ctypes
    import signal

    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0) != 0:
        return                          # not allowed here: the sweep's own kill still works
    if os.getppid() != int(parent):     # it died before the prctl
        os._exit(1)


def final_values(result) -> dict:
    """Generic default metrics: the last recorded value of every column."""
    return {c: float(result[c][-1]) for c in result.columns} if len(result.time) else {}


def clean_metrics(raw: dict) -> dict:
    """A metrics dict as the table takes it: numbers and booleans (ValueError naming the
    first metric that is something else, e.g. a run summary's list or words)."""
    import numbers

    out = {}
    for k, v in dict(raw).items():
        if isinstance(v, (bool, np.bool_)):
            out[str(k)] = bool(v)
        elif isinstance(v, numbers.Integral):
            out[str(k)] = int(v)
        elif isinstance(v, numbers.Real):
            out[str(k)] = float(v)
        else:
            raise ValueError(f"metric {shorten(str(k))!r} is {shorten(repr(v))} "
                             f"({type(v).__name__}): a sweep metric is a number or a boolean")
    return out


def run_case(spec: dict) -> dict:
    """Run one case in this process and compute its metrics; never raises."""
    t0 = time.perf_counter()
    rec = {"status": "failed", "error": None, "metrics": {}}
    try:
        from ..api import run_scenario

        metrics = load_function(spec.get("metrics") or "cosim.sweep.case:final_values")
        res = run_scenario(spec["scenario"], sets=spec.get("sets") or {},
                           fmus=spec.get("fmus") or {}, stop_time=spec.get("stop_time"),
                           step=spec.get("step"), algorithm=spec.get("algorithm"),
                           base_dir=spec.get("base_dir"), plots=False, raise_on_failure=False)
        if res.failure is not None:         # a non-finite output too (cosim.finite)
            rec["error"] = str(res.failure)
        else:
            try:
                rec["metrics"] = clean_metrics(metrics(res))
                rec["status"] = "ok"
            except Exception as e:  # noqa: BLE001 - any metrics error fails this case only
                rec["error"] = f"metrics: {type(e).__name__}: {e}"
    except Exception as e:  # noqa: BLE001
        rec["error"] = f"{type(e).__name__}: {e}"
        rec["traceback"] = traceback.format_exc(limit=5)
    rec["wall_time_s"] = time.perf_counter() - t0
    return rec


def write_record(rec: dict) -> None:
    # json writes NaN/Infinity literally (read back by json.loads): metrics may be NaN
    sys.stdout.write("\n" + MARK + json.dumps(rec) + "\n")
    sys.stdout.flush()


def serve() -> None:
    """The worker's loop: one case per line of stdin, until its end."""
    for line in sys.stdin:
        if not line.strip():
            continue
        for stream in (sys.stderr, sys.stdout):
            stream.write(BEGIN + "\n")
            stream.flush()
        write_record(run_case(json.loads(line)))


def main(argv: list[str] | None = None) -> int:
    die_with_parent()
    if (sys.argv[1:] if argv is None else argv) == ["--worker"]:
        serve()
    else:
        write_record(run_case(json.loads(sys.stdin.read())))
    from ..fmu import hard_exit, needs_hard_exit

    if needs_hard_exit():   # PythonFMU's exit-time destructor can abort the process
        hard_exit(0)
    return 0

