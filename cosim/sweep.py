"""Parameter and seed sweeps of a scenario: many runs, one table.

Generic (knows nothing of what the scenario models):
- cases: the grid of --vary values (Cartesian product, or one parameter at a time around the
  scenario's values) times seed indices 0..N-1; the seed index reaches the FMUs through the
  --seed-param variables, each given a distinct deterministic value (seed_value) that depends
  only on the variable's name and the seed index, never on workers or scheduling;
- execution: every case in a fresh interpreter (`python -m cosim.sweep_case`), started from a
  thread pool (local) or from Dask distributed tasks (--scheduler ADDRESS);
- each finished case is appended to OUTDIR/cases.jsonl at once (flushed); a rerun skips the
  case ids already there (a case id hashes the scenario file, the fixed overrides, the case's
  parameter values and its seeds);
- a failing case (FMU error, non-finite value, crash, timeout, metrics error) is recorded with
  its message and the sweep goes on;
- the table (results.csv, results.parquet if pyarrow is present), per-point aggregates
  (points.csv) and figures (histograms; metric against each varied parameter).

The metrics come from a function given by reference ("module:function", called as f(result)
in the case's process with the cosim.api.RunResult; it returns a dict of numbers). Defaults for
the options may come from a sidecar file next to the scenario, SCENARIO_STEM.sweep.json:
{"metrics": "...", "seed_params": [...], "success": [...]}.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import operator
import os
import re
import signal
import subprocess
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .errors import BadInput, Issue
from .scenario import parse_value
from .sweep_case import MARK, load_function

CASES_FILE = "cases.jsonl"
TABLE_FILE = "results.csv"
PARQUET_FILE = "results.parquet"
POINTS_FILE = "points.csv"
SWEEP_FILE = "sweep.json"
DEFAULT_METRICS = "cosim.sweep_case:final_values"
NAME_RE = re.compile(r"^[A-Za-z_][\w-]*\.[^\s=]+$")


# --- input -----------------------------------------------------------------------------------

@dataclass(frozen=True)
class Vary:
    name: str          # instance.variable
    values: tuple      # the grid values, in order
    text: str          # as given


def _number(text: str, what: str, arg: str):
    v = parse_value(text.strip())
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise BadInput(Issue(f"{what} must be a number, got {text!r} in {arg!r}",
                             json_path="--vary"))
    return v


def parse_vary(text: str) -> Vary:
    """'inst.var=start:stop:num' (num values, evenly spaced, ends included) or
    'inst.var=v1,v2,...' (a list: numbers, true/false or strings)."""
    name, eq, spec = text.partition("=")
    name = name.strip()
    if not eq or not NAME_RE.match(name) or not spec.strip():
        raise BadInput(Issue(f"expected instance.variable=start:stop:num or "
                             f"instance.variable=v1,v2,..., got {text!r}", json_path="--vary"))
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise BadInput(Issue(f"expected start:stop:num, got {spec!r} in {text!r}",
                                 json_path="--vary"))
        start = _number(parts[0], "start", text)
        stop = _number(parts[1], "stop", text)
        num = _number(parts[2], "num", text)
        if not isinstance(num, int) or num < 1:
            raise BadInput(Issue(f"num must be a positive integer, got {parts[2]!r} in "
                                 f"{text!r}", json_path="--vary"))
        if num == 1:
            vals = [start]
        else:
            grid = np.linspace(float(start), float(stop), num)
            if (isinstance(start, int) and isinstance(stop, int)
                    and all(float(g).is_integer() for g in grid)):
                vals = [int(round(float(g))) for g in grid]
            else:
                vals = [float(g) for g in grid]
                vals[0], vals[-1] = float(start), float(stop)
    else:
        vals = [parse_value(p.strip()) for p in spec.split(",")]
        if any(p.strip() == "" for p in spec.split(",")):
            raise BadInput(Issue(f"empty value in {text!r}", json_path="--vary"))
    seen: list = []
    for v in vals:
        if v not in seen:
            seen.append(v)
    return Vary(name, tuple(seen), text)


def seed_value(param: str, seed_index: int) -> int:
    """The deterministic seed given to `param` for seed index `seed_index`: a 31-bit positive
    integer from SHA-256 of 'param#index' (distinct per variable, stable everywhere)."""
    h = hashlib.sha256(f"{param}#{seed_index}".encode()).digest()
    return int.from_bytes(h[:8], "big") % (2**31 - 2) + 1


@dataclass(frozen=True)
class Case:
    id: str
    index: int
    seed_index: int
    group: str                      # varied parameter (one at a time), "base", or "grid"
    params: dict = field(hash=False)   # varied parameters: instance.variable -> value
    seeds: dict = field(hash=False)    # seed parameters: instance.variable -> value

    def sets(self) -> dict:
        return {**self.params, **self.seeds}

    def as_record(self) -> dict:
        return {"id": self.id, "index": self.index, "seed_index": self.seed_index,
                "group": self.group, "params": self.params, "seeds": self.seeds}


def _canon(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"))


def case_id(fingerprint: dict, params: dict, seeds: dict, seed_index: int) -> str:
    payload = {"fingerprint": fingerprint, "params": params, "seeds": seeds,
               "seed_index": seed_index}
    return hashlib.sha256(_canon(payload).encode()).hexdigest()[:16]


def grid_points(varies: list[Vary], one_at_a_time: bool, base: dict) -> list[tuple[str, dict]]:
    """(group, {name: value}) for each grid point, in a deterministic order."""
    if not varies:
        return [("base", {})]
    if not one_at_a_time:
        names = [v.name for v in varies]
        return [("grid", dict(zip(names, combo, strict=True)))
                for combo in itertools.product(*(v.values for v in varies))]
    points = [("base", {v.name: base[v.name] for v in varies})]
    seen = [points[0][1]]
    for v in varies:
        for val in v.values:
            p = {**points[0][1], v.name: val}
            if p not in seen:
                seen.append(p)
                points.append((v.name, p))
    return points


def expand(varies: list[Vary], n_seeds: int, seed_params: list[str], fingerprint: dict,
           one_at_a_time: bool = False, base: dict | None = None) -> list[Case]:
    """All cases: seed index outer, grid point inner (an interrupted sweep then holds every
    point with about the same number of seeds)."""
    points = grid_points(varies, one_at_a_time, base or {})
    cases = []
    for s in range(n_seeds):
        seeds = {p: seed_value(p, s) for p in seed_params}
        for group, params in points:
            cid = case_id(fingerprint, params, seeds, s)
            cases.append(Case(cid, len(cases), s, group, dict(params), seeds))
    return cases


# --- success conditions ----------------------------------------------------------------------

OPS = {"<=": operator.le, ">=": operator.ge, "==": operator.eq, "!=": operator.ne,
       "<": operator.lt, ">": operator.gt}
COND_RE = re.compile(r"^\s*([A-Za-z_][\w.]*)\s*(<=|>=|==|!=|<|>)?\s*(.*?)\s*$")


@dataclass(frozen=True)
class Condition:
    metric: str
    op: str | None
    value: float | None
    text: str

    def holds(self, metrics: dict) -> bool:
        v = metrics.get(self.metric)
        if v is None:
            return False
        if self.op is None:
            return bool(v) and not (isinstance(v, float) and math.isnan(v))
        try:
            return bool(OPS[self.op](float(v), self.value))
        except (TypeError, ValueError):
            return False


def parse_condition(text: str) -> Condition:
    """'metric<value' (<, <=, >, >=, ==, !=) or a bare metric name (true when truthy)."""
    m = COND_RE.match(text)
    if not m or (m.group(2) is None) != (m.group(3) == ""):
        raise BadInput(Issue(f"expected metric<value (or <=, >, >=, ==, !=) or a metric name, "
                             f"got {text!r}", json_path="--success"))
    if m.group(2) is None:
        return Condition(m.group(1), None, None, text)
    try:
        value = float(m.group(3))
    except ValueError:
        raise BadInput(Issue(f"threshold must be a number, got {m.group(3)!r} in {text!r}",
                             json_path="--success")) from None
    return Condition(m.group(1), m.group(2), value, text)


def success_of(rec: dict, conditions: list[Condition]) -> bool | None:
    if not conditions:
        return None
    return rec.get("status") == "ok" and all(c.holds(rec.get("metrics", {}))
                                              for c in conditions)


# --- running one case ------------------------------------------------------------------------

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


# --- results file ----------------------------------------------------------------------------

def read_records(path: Path) -> dict[str, dict]:
    """Finished cases of cases.jsonl by id; a torn last line (killed writer) is dropped."""
    done: dict[str, dict] = {}
    if not path.is_file():
        return done
    with open(path, encoding="utf-8") as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(rec, dict) and "id" in rec:
                done[rec["id"]] = rec
    return done


def _repair_tail(path: Path) -> None:
    """Cut a torn last line so that appended records start on a fresh line."""
    if not path.is_file() or path.stat().st_size == 0:
        return
    with open(path, "rb+") as f:
        f.seek(-1, os.SEEK_END)
        if f.read(1) == b"\n":
            return
        data = f.seek(0) or f.read()
        cut = data.rfind(b"\n") + 1
        f.truncate(cut)


class Appender:
    def __init__(self, path: Path):
        path.parent.mkdir(parents=True, exist_ok=True)
        _repair_tail(path)
        self.f = open(path, "a", encoding="utf-8")  # noqa: SIM115
        self.lock = threading.Lock()

    def write(self, rec: dict) -> None:
        line = json.dumps(rec) + "\n"
        with self.lock:
            self.f.write(line)
            self.f.flush()
            os.fsync(self.f.fileno())

    def close(self) -> None:
        self.f.close()


# --- the sweep -------------------------------------------------------------------------------

@dataclass
class SweepSpec:
    scenario: Path
    base_dir: Path
    varies: list[Vary]
    n_seeds: int = 1
    seed_params: list[str] = field(default_factory=list)
    one_at_a_time: bool = False
    base: dict = field(default_factory=dict)    # base values (one at a time)
    sets: dict = field(default_factory=dict)    # fixed --set values
    fmus: dict = field(default_factory=dict)
    stop_time: float | None = None
    step: float | None = None
    algorithm: str | None = None
    metrics: str = DEFAULT_METRICS
    success: list[Condition] = field(default_factory=list)
    timeout: float | None = None

    def fingerprint(self) -> dict:
        sha = hashlib.sha256(self.scenario.read_bytes()).hexdigest()
        return {"scenario_sha256": sha, "sets": self.sets, "fmus": self.fmus,
                "stop_time": self.stop_time, "step": self.step, "algorithm": self.algorithm}

    def cases(self) -> list[Case]:
        return expand(self.varies, self.n_seeds, self.seed_params, self.fingerprint(),
                      self.one_at_a_time, self.base)

    def case_spec(self, case: Case) -> dict:
        return {"scenario": str(self.scenario), "base_dir": str(self.base_dir),
                "sets": {**self.sets, **case.sets()}, "fmus": self.fmus,
                "stop_time": self.stop_time, "step": self.step, "algorithm": self.algorithm,
                "metrics": self.metrics, "pythonpath": [os.getcwd()], "cwd": os.getcwd()}

    def describe(self) -> dict:
        return {"scenario": str(self.scenario), "varies": [v.text for v in self.varies],
                "values": {v.name: list(v.values) for v in self.varies},
                "one_at_a_time": self.one_at_a_time, "base": self.base,
                "seeds": self.n_seeds, "seed_params": self.seed_params,
                "sets": self.sets, "fmus": self.fmus, "stop_time": self.stop_time,
                "step": self.step, "algorithm": self.algorithm, "metrics": self.metrics,
                "success": [c.text for c in self.success], "fingerprint": self.fingerprint()}


@dataclass
class SweepOutcome:
    cases: list[Case]
    records: dict[str, dict]     # id -> record, for the cases of this sweep
    ran: int                     # cases run by this invocation
    skipped: int                 # cases found finished in the results file
    interrupted: bool
    wall_time_s: float
    files: dict[str, str] = field(default_factory=dict)

    @property
    def failed(self) -> int:
        return sum(1 for r in self.records.values() if r.get("status") != "ok")

    def rows(self, spec: SweepSpec) -> list[dict]:
        return table_rows(spec, self.cases, self.records)


def run_sweep(spec: SweepSpec, outdir: Path, *, workers: int | None = None,
              scheduler: str | None = None, progress: bool = True,
              retry_failed: bool = False, plots: bool = True,
              report_only: bool = False) -> SweepOutcome:
    """Run the cases not yet in OUTDIR/cases.jsonl; write the table and figures.
    report_only: run nothing, only write the table and figures of the finished cases (also
    while another invocation is still running the sweep)."""
    t0 = time.perf_counter()
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    cases = spec.cases()
    (outdir / SWEEP_FILE).write_text(json.dumps(spec.describe(), indent=2) + "\n")
    if report_only:
        done = read_records(outdir / CASES_FILE)
        records = {c.id: done[c.id] for c in cases if c.id in done}
        out = SweepOutcome(cases, records, 0, len(records), False, time.perf_counter() - t0)
        out.files = write_outputs(spec, out, outdir, plots=plots)
        return out
    path = outdir / CASES_FILE
    done = read_records(path)
    if retry_failed:
        done = {k: v for k, v in done.items() if v.get("status") == "ok"}
    todo = [c for c in cases if c.id not in done]
    skipped = len(cases) - len(todo)
    records = {c.id: done[c.id] for c in cases if c.id in done}
    interrupted = False
    app = Appender(path)
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(cases), initial=skipped, desc="sweep", unit="case",
                   file=sys.stderr, dynamic_ncols=True, smoothing=0.1)
    n_failed = sum(1 for r in records.values() if r.get("status") != "ok")

    def finish(case: Case, rec: dict, where: str) -> None:
        nonlocal n_failed
        full = {**case.as_record(), **rec, "worker": where}
        app.write(full)
        records[case.id] = full
        if full.get("status") != "ok":
            n_failed += 1
        if bar is not None:
            bar.set_postfix(failed=n_failed, refresh=False)
            bar.update(1)

    old_term = _sigterm_as_interrupt()
    try:
        if todo and scheduler:
            _run_dask(spec, todo, scheduler, finish)
        elif todo:
            _run_local(spec, todo, workers or os.cpu_count() or 1, finish)
    except KeyboardInterrupt:
        interrupted = True
        kill_live()
    finally:
        app.close()
        if bar is not None:
            bar.close()
        if old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
    out = SweepOutcome(cases, records, len(records) - skipped, skipped, interrupted,
                       time.perf_counter() - t0)
    out.files = write_outputs(spec, out, outdir, plots=plots)
    return out


def _sigterm_as_interrupt():
    """SIGTERM stops the sweep like Ctrl-C (cases killed, table written); main thread only."""
    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        raise KeyboardInterrupt

    return signal.signal(signal.SIGTERM, handler)


def _run_local(spec: SweepSpec, todo: list[Case], workers: int, finish) -> None:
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


def _run_dask(spec: SweepSpec, todo: list[Case], address: str, finish) -> None:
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


# --- table and figures -----------------------------------------------------------------------

def metric_names(records) -> list[str]:
    names: list[str] = []
    for r in records:
        for k in r.get("metrics", {}):
            if k not in names:
                names.append(k)
    return names


def table_rows(spec: SweepSpec, cases: list[Case], records: dict[str, dict]) -> list[dict]:
    recs = [records[c.id] for c in cases if c.id in records]
    mnames = metric_names(recs)
    rows = []
    for c in cases:
        r = records.get(c.id)
        if r is None:
            continue
        row: dict[str, Any] = {"case_id": c.id, "index": c.index, "group": c.group,
                               "seed_index": c.seed_index}
        for v in spec.varies:
            row[v.name] = c.params.get(v.name)
        row.update(c.seeds)
        row["status"] = r.get("status")
        s = success_of(r, spec.success)
        if s is not None:
            row["success"] = s
        m = r.get("metrics", {})
        for k in mnames:
            row[k] = m.get(k)
        row["wall_time_s"] = r.get("wall_time_s")
        row["error"] = (r.get("error") or "").replace("\n", " | ")
        rows.append(row)
    return rows


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def write_csv_rows(path: Path, rows: list[dict]) -> None:
    import csv

    cols: list[str] = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(cols)
        for r in rows:
            w.writerow([_fmt(r.get(k)) for k in cols])
    os.replace(tmp, path)


def write_parquet(path: Path, rows: list[dict]) -> bool:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return False
    cols: list[str] = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    data = {}
    for k in cols:
        vals = [r.get(k) for r in rows]
        kinds = {type(v) for v in vals if v is not None}
        if kinds <= {int, float} and float in kinds:
            vals = [None if v is None else float(v) for v in vals]
        elif len(kinds) > 1:
            vals = [None if v is None else _fmt(v) for v in vals]
        data[k] = vals
    pq.write_table(pa.table(data), path)
    return True


def point_key(row: dict, spec: SweepSpec) -> tuple:
    return tuple(row.get(v.name) for v in spec.varies)


def point_rows(spec: SweepSpec, rows: list[dict]) -> list[dict]:
    """Per grid point: counts, success rate, median / 5 % / 95 % / max of each metric."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(point_key(r, spec), []).append(r)
    numeric = _numeric_metrics(spec, rows)
    out = []
    for key, rs in groups.items():
        row: dict[str, Any] = {"group": rs[0]["group"]}
        row.update({v.name: k for v, k in zip(spec.varies, key, strict=True)})
        ok = [r for r in rs if r["status"] == "ok"]
        row.update(cases=len(rs), ok=len(ok), failed=len(rs) - len(ok))
        if spec.success:
            n_s = sum(1 for r in rs if r.get("success"))
            row["successes"] = n_s
            row["success_rate"] = n_s / len(rs)
        for m in numeric:
            vals = np.array([r[m] for r in ok if r.get(m) is not None], float)
            vals = vals[np.isfinite(vals)]
            for stat, fn in (("median", np.median), ("p05", lambda x: np.quantile(x, 0.05)),
                             ("p95", lambda x: np.quantile(x, 0.95)), ("max", np.max)):
                row[f"{m}_{stat}"] = float(fn(vals)) if len(vals) else None
        fails = sorted({r["error"] for r in rs if r["status"] != "ok" and r["error"]})
        row["first_error"] = fails[0][:300] if fails else ""
        out.append(row)
    return out


def _numeric_metrics(spec: SweepSpec, rows: list[dict]) -> list[str]:
    fixed = {"case_id", "index", "group", "seed_index", "status", "success", "wall_time_s",
             "error", *(v.name for v in spec.varies), *spec.seed_params}
    names = []
    for r in rows:
        for k, v in r.items():
            if k in fixed or k in names:
                continue
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                names.append(k)
    return names


def write_outputs(spec: SweepSpec, out: SweepOutcome, outdir: Path, plots: bool = True) -> dict:
    rows = out.rows(spec)
    files = {"cases": CASES_FILE, "sweep": SWEEP_FILE}
    write_csv_rows(outdir / TABLE_FILE, rows)
    files["table"] = TABLE_FILE
    if write_parquet(outdir / PARQUET_FILE, rows):
        files["parquet"] = PARQUET_FILE
    if rows:
        write_csv_rows(outdir / POINTS_FILE, point_rows(spec, rows))
        files["points"] = POINTS_FILE
    if plots and rows:
        files["plots"] = ",".join(write_plots(spec, rows, outdir))
    return files


def write_plots(spec: SweepSpec, rows: list[dict], outdir: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    ok = [r for r in rows if r["status"] == "ok"]
    numeric = _numeric_metrics(spec, rows)
    points = sorted({point_key(r, spec) for r in ok}, key=lambda k: tuple(map(str, k)))
    for m in numeric:
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        allv = np.array([r[m] for r in ok if r.get(m) is not None], float)
        allv = allv[np.isfinite(allv)]
        bins = np.histogram_bin_edges(allv, bins=40) if len(allv) else 10
        for key in points[:12]:
            vals = np.array([r[m] for r in ok if point_key(r, spec) == key
                             and r.get(m) is not None], float)
            vals = vals[np.isfinite(vals)]
            if len(vals):
                shown = [(v, k) for v, k in zip(spec.varies, key, strict=True)
                         if not spec.one_at_a_time or k != spec.base.get(v.name)]
                label = ", ".join(f"{v.name}={k:g}" if isinstance(k, (int, float)) else
                                  f"{v.name}={k}" for v, k in shown) or (
                                      "base" if spec.one_at_a_time else "all")
                ax.hist(vals, bins=bins, histtype="step", label=label)
        ax.set_xlabel(m)
        ax.set_ylabel("cases")
        ax.set_title(f"{m}: {len(allv)} values from {len(ok)} completed runs")
        if len(points) > 1:
            ax.legend(fontsize=6)
        name = f"hist_{_safe(m)}.png"
        fig.tight_layout()
        fig.savefig(outdir / name, dpi=100)
        plt.close(fig)
        written.append(name)
    for v in spec.varies:
        others = [w for w in spec.varies if w is not v]
        sel = [r for r in rows if not spec.one_at_a_time
               or all(r.get(w.name) == spec.base.get(w.name) for w in others)]
        xs = sorted({r[v.name] for r in sel}, key=str)
        if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in xs):
            continue
        xs = sorted(xs)
        panels = numeric + (["success_rate"] if spec.success else [])
        fig, axes = plt.subplots(len(panels), 1, figsize=(6.4, 2.2 * len(panels) + 0.6),
                                 sharex=True, squeeze=False)
        for ax, m in zip(axes[:, 0], panels, strict=True):
            if m == "success_rate":
                rate = [np.mean([bool(r.get("success")) for r in sel if r[v.name] == x])
                        for x in xs]
                ax.plot(xs, rate, "o-")
                ax.set_ylim(-0.05, 1.05)
            else:
                for x in xs:
                    ys = np.array([r[m] for r in sel if r[v.name] == x and r["status"] == "ok"
                                   and r.get(m) is not None], float)
                    ys = ys[np.isfinite(ys)]
                    if len(ys):
                        ax.plot(np.full(len(ys), x), ys, ".", color="C0", alpha=0.3, ms=3)
                        ax.plot([x], [np.median(ys)], "s", color="C1")
            nfail = [sum(1 for r in sel if r[v.name] == x and r["status"] != "ok") for x in xs]
            if m == panels[0] and any(nfail):
                ax.set_title("failed cases: " + ", ".join(
                    f"{x:g}: {n}" for x, n in zip(xs, nfail, strict=True) if n), fontsize=8)
            ax.set_ylabel(m, fontsize=8)
            ax.grid(True, alpha=0.3)
        axes[-1, 0].set_xlabel(v.name)
        if min(xs) > 0 and max(xs) / min(xs) > 20:
            axes[-1, 0].set_xscale("log")
        fig.tight_layout()
        name = f"vs_{_safe(v.name)}.png"
        fig.savefig(outdir / name, dpi=100)
        plt.close(fig)
        written.append(name)
    return written


def _safe(name: str) -> str:
    return re.sub(r"[^\w.-]", "_", name)


# --- building a spec from the command line -----------------------------------------------------

def sidecar(scenario: Path) -> tuple[dict, Path | None]:
    """Defaults from SCENARIO_STEM.sweep.json next to the scenario (if present)."""
    p = scenario.with_name(scenario.stem + ".sweep.json")
    if not p.is_file():
        return {}, None
    try:
        doc = json.loads(p.read_text())
    except json.JSONDecodeError as e:
        raise BadInput(Issue(f"not valid JSON: {e}", file=str(p))) from None
    if not isinstance(doc, dict):
        raise BadInput(Issue("expected an object", file=str(p)))
    known = {"metrics", "seed_params", "success", "description"}
    unknown = sorted(set(doc) - known)
    if unknown:
        raise BadInput(Issue(f"unknown key(s) {', '.join(unknown)}; known: "
                             f"{', '.join(sorted(known))}", file=str(p)))
    return doc, p


def base_values(doc: dict, varies: list[Vary], sets: dict, file: str) -> dict:
    """The scenario's value of each varied parameter (one-at-a-time sweeps)."""
    base, issues = {}, []
    for v in varies:
        if v.name in sets:
            base[v.name] = sets[v.name]
            continue
        inst, _, var = v.name.partition(".")
        params = (doc.get("fmus", {}).get(inst) or {}).get("parameters") or {}
        if var in params:
            base[v.name] = params[var]
        else:
            issues.append(Issue(f"--one-at-a-time needs the base value of {v.name}: give it "
                                f"in the scenario's parameters or with --set", file=file,
                                json_path=f"$.fmus.{inst}.parameters"))
    if issues:
        raise BadInput(issues)
    return base


def check_spec(spec: SweepSpec) -> None:
    """Bad input before anything runs: the scenario, the variables, the metrics function."""
    from .api import check

    issues = []
    for name in spec.seed_params:
        if not NAME_RE.match(name):
            issues.append(Issue(f"expected instance.variable, got {name!r}",
                                json_path="--seed-param"))
    clash = sorted({v.name for v in spec.varies} & set(spec.seed_params))
    if clash:
        issues.append(Issue(f"{', '.join(clash)} is both varied and a seed parameter",
                            json_path="--vary"))
    names = [v.name for v in spec.varies]
    dup = sorted({n for n in names if names.count(n) > 1})
    if dup:
        issues.append(Issue(f"{', '.join(dup)} varied twice", json_path="--vary"))
    try:
        load_function(spec.metrics)
    except ValueError as e:
        issues.append(Issue(f"metrics function: {e}", json_path="--metrics"))
    if issues:
        raise BadInput(issues)
    first = spec.cases()[0] if spec.n_seeds > 0 else None
    sets = {**spec.sets, **(first.sets() if first else {})}
    for v in spec.varies:        # every varied variable, with its first grid value
        sets.setdefault(v.name, v.values[0])
    check(spec.scenario, sets=sets, fmus=spec.fmus, stop_time=spec.stop_time, step=spec.step,
          algorithm=spec.algorithm, base_dir=spec.base_dir)
