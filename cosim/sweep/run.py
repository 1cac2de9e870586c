"""A sweep from start to end: write sweep.json, skip the cases already in cases.jsonl, run
the others (progress bar, Ctrl-C or SIGTERM stops it), then write the tables and figures."""

from __future__ import annotations

import json
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from .execute import kill_live, restore_signals, run_dask, run_local, signals_as_interrupt
from .figures import write_plots
from .inputs import check_inputs, current_inputs
from .store import CASES_FILE, Appender, match_records, read_records
from .tables import (
    POINTS_FILE,
    TABLE_FILE,
    point_rows,
    table_rows,
    write_csv_rows,
)

if TYPE_CHECKING:
    from .cases import Case
    from .spec import SweepSpec

SWEEP_FILE = "sweep.json"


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
              report_only: bool = False, isolation: str = "worker",
              accept_changed: bool = False) -> SweepOutcome:
    """Run the cases not yet in OUTDIR/cases.jsonl; write the table and figures.
    isolation: "worker" (long-lived worker processes running many cases each) or "process"
    (a fresh process per case); the records are the same either way.
    report_only: run nothing, only write the table and figures of the finished cases (also
    while another invocation is still running the sweep); never checks the inputs.
    accept_changed: resume although the FMU files or the metrics differ from those recorded
    in OUTDIR/inputs.json (sweep/inputs.py; else BadInput before anything runs)."""
    t0 = time.perf_counter()
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    cases = spec.cases()
    path = outdir / CASES_FILE
    if not report_only:     # before any file is written: a refused resume changes nothing
        done = read_records(path)
        check_inputs(outdir, current_inputs(spec), len(done), accept_changed)
    tmp = outdir / f"{SWEEP_FILE}.{os.getpid()}.tmp"
    tmp.write_text(json.dumps(spec.describe(), indent=2) + "\n")
    os.replace(tmp, outdir / SWEEP_FILE)
    if report_only:         # reads only: another invocation may be appending
        records, _ = match_records(cases, read_records(path))
        out = SweepOutcome(cases, records, 0, len(records), False, time.perf_counter() - t0)
        out.files = write_outputs(spec, out, outdir, plots=plots)
        return out
    if retry_failed:
        done = {k: v for k, v in done.items() if v.get("status") == "ok"}
    records, migrated = match_records(cases, done)
    todo = [c for c in cases if c.id not in records]
    skipped = len(cases) - len(todo)
    interrupted = False
    app = Appender(path)
    for rec in migrated:        # once: the next resume finds them by their new ids
        app.write(rec)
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

    old_handlers = signals_as_interrupt()
    try:
        if todo and scheduler:
            run_dask(spec, todo, scheduler, finish, isolation)
        elif todo:
            run_local(spec, todo, workers or os.cpu_count() or 1, finish, isolation)
    except KeyboardInterrupt:
        interrupted = True
        kill_live()
    finally:
        app.close()
        if bar is not None:
            bar.close()
        restore_signals(old_handlers)
    # the counts are cases.jsonl's: an interrupt may have landed between a record's append
    # and its bookkeeping here
    records, _ = match_records(cases, read_records(path))
    out = SweepOutcome(cases, records, len(records) - skipped, skipped, interrupted,
                       time.perf_counter() - t0)
    out.files = write_outputs(spec, out, outdir, plots=plots)
    return out


def write_outputs(spec: SweepSpec, out: SweepOutcome, outdir: Path, plots: bool = True) -> dict:
    rows = out.rows(spec)
    files = {"cases": CASES_FILE, "sweep": SWEEP_FILE}
    write_csv_rows(outdir / TABLE_FILE, rows)
    files["table"] = TABLE_FILE
    if rows:
        write_csv_rows(outdir / POINTS_FILE, point_rows(spec, rows))
        files["points"] = POINTS_FILE
    if plots and rows:
        files["plots"] = ",".join(write_plots(spec, rows, outdir))
    return files
