"""Parameter and seed sweeps of a scenario: many runs, one table.

Generic (knows nothing of what the scenario models):
- cases: the grid of --vary values (Cartesian product, or one parameter at a time around the
  scenario's values) times seed indices 0..N-1; the seed index reaches the FMUs through the
  --seed-param variables, each given a distinct deterministic value (seed_value) that depends
  only on the variable's name and the seed index, never on workers or scheduling;
- execution: every case in a process apart from the sweep, a long-lived worker running many
  cases (`python -m cosim.sweep --worker`, the default) or a fresh interpreter of its own
  (`python -m cosim.sweep`, --isolation process), from a thread pool (local) or from Dask
  distributed tasks (--scheduler ADDRESS); a crash or a timeout kills only its process;
- each finished case is appended to OUTDIR/cases.jsonl at once (flushed); a rerun skips the
  case ids already there (a case id hashes the scenario's results form: the scenario without
  its description and plot presentation, sweep/fingerprint.py; the fixed overrides, the
  case's parameter values and its seeds; an older sweep's ids are still found); a resume
  with other FMU bytes or another --metrics than OUTDIR/inputs.json records is refused;
- a failing case (FMU error, non-finite value, crash, timeout, metrics error) is recorded with
  its message and the sweep goes on;
- the table (results.csv), per-point aggregates (points.csv) and figures (histograms;
  metric against each varied parameter).

The metrics come from a function given by reference ("module:function", called as f(result)
in the case's process with the cosim.api.RunResult; it returns a dict of numbers). Defaults for
the options may come from a sidecar file next to the scenario, SCENARIO_STEM.sweep.json:
{"metrics": "...", "seed_params": [...], "success": [...]}.

Modules (this package re-exports their public names):
- spec: --vary and --success parsing, SweepSpec, the sidecar defaults, check_spec;
- cases: grid points, seed values, case ids, expansion into cases;
- fingerprint: what a case id hashes of the scenario (its results form; the legacy form);
- inputs: OUTDIR/inputs.json, the FMU files' SHA-256 and --metrics, checked on resume;
- execute: the local pool and Dask, one case in its own process, timeouts, signals;
- workers: the long-lived worker processes (one pool per process);
- procs: starting case processes, killing the live ones, crash and timeout records;
- store: cases.jsonl (append, read back on resume, torn lines, legacy ids);
- tables: results.csv, points.csv;
- figures: the matplotlib figures (matplotlib imported when drawing);
- run: run_sweep (resume, progress, execution, outputs).
One case itself runs in cosim.sweep.case (case.py).
"""

from .cases import Case, case_id, expand, grid_points, seed_value
from .execute import ISOLATIONS, run_in_subprocess
from .figures import write_plots
from .procs import kill_live
from .run import SWEEP_FILE, SweepOutcome, run_sweep, write_outputs
from .spec import (
    COND_RE,
    DEFAULT_METRICS,
    NAME_RE,
    OPS,
    Condition,
    SweepSpec,
    Vary,
    base_values,
    check_spec,
    parse_condition,
    parse_vary,
    sidecar,
    success_of,
)
from .store import CASES_FILE, Appender, match_records, read_records
from .tables import (
    POINTS_FILE,
    TABLE_FILE,
    metric_names,
    point_key,
    point_rows,
    table_rows,
    write_csv_rows,
)
from .workers import close_workers, run_in_worker

__all__ = [
    "CASES_FILE", "COND_RE", "DEFAULT_METRICS", "ISOLATIONS", "NAME_RE", "OPS", "POINTS_FILE",
    "SWEEP_FILE", "TABLE_FILE", "Appender", "Case", "Condition", "SweepOutcome",
    "SweepSpec", "Vary", "base_values", "case_id", "check_spec", "close_workers", "expand",
    "grid_points", "kill_live", "match_records", "metric_names", "parse_condition",
    "parse_vary", "point_key", "point_rows", "read_records", "run_in_subprocess",
    "run_in_worker", "run_sweep", "seed_value", "sidecar", "success_of", "table_rows",
    "write_csv_rows", "write_outputs", "write_plots",
]
