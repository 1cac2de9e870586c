"""cosim sweep: many runs of a scenario over seeds and parameter grids (see cosim/sweep/)."""

from __future__ import annotations

import math
import os
from pathlib import Path

from ..errors import BadInput, Issue
from ._common import add_override_arguments, err, overrides_from_args

NAME = "sweep"
MAX_CASES = 10**6   # more would not end in any sensible time
HELP = "run a scenario over seeds and parameter grids, in parallel; table and figures"
DESCRIPTION = """Run SCENARIO once per case: every combination of the --vary grids (or, with
--one-at-a-time, each grid alone around the scenario's values) times --seeds N seed indices.
The cases run in worker processes apart from this one (long-lived workers running many cases
each, or with --isolation process a fresh process per case), on a local pool (--workers,
default all cores) or on a Dask distributed cluster (--scheduler ADDRESS); the same seed
index gives the same numbers either way. Each finished case is appended to OUTDIR/cases.jsonl;
rerunning the same command resumes (finished cases are skipped; OUTDIR/inputs.json records
the SHA-256 of each FMU file and --metrics, and a resume with other ones is refused unless
--accept-changed is given). A failing case is recorded
with its message and the sweep goes on. Writes OUTDIR/results.csv (one row per case, from
cases.jsonl), points.csv (per grid point: success rate, median/5 %/95 %/max of each metric)
and figures.

Metrics: --metrics module:function, called in the case's process as f(result) with the
cosim.api.RunResult; returns a dict of numbers. Defaults for --metrics, --seed-param and
--success may be given in SCENARIO_STEM.sweep.json next to the scenario.

Exit codes: 0 the sweep finished (failed cases are results, counted in the output), 1 it was
interrupted (rerun to resume), 2 bad input (nothing was run)."""


def add_arguments(p) -> None:
    p.add_argument("scenario", metavar="SCENARIO", help="scenario JSON file")
    p.add_argument("--seeds", type=int, default=1, metavar="N",
                   help="seed indices 0..N-1 per grid point (default 1)")
    p.add_argument("--vary", action="append", default=[],
                   metavar="INST.VAR=START:STOP:NUM",
                   help="a parameter grid: NUM evenly spaced values from START to STOP, or a "
                        "list INST.VAR=V1,V2,... (repeatable; grids are combined)")
    p.add_argument("--one-at-a-time", action="store_true",
                   help="vary each --vary parameter alone, the others at the scenario's "
                        "values (the base point is run once)")
    p.add_argument("--seed-param", dest="seed_params", action="append", default=None,
                   metavar="INST.VAR",
                   help="an Integer parameter that receives the case's seed (repeatable; each "
                        "gets a distinct value derived from the seed index)")
    p.add_argument("--metrics", metavar="MODULE:FUNCTION",
                   help="per-case metrics function (default: from SCENARIO_STEM.sweep.json, "
                        "else the last value of every recorded variable)")
    p.add_argument("--success", action="append", default=None, metavar="METRIC<VALUE",
                   help="success condition on a metric (<, <=, >, >=, ==, != or a bare "
                        "metric name; repeatable, all must hold; a failed case never "
                        "succeeds)")
    p.add_argument("--workers", type=int, metavar="K",
                   help="local processes running at once (default: all cores)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="run on a Dask distributed cluster (e.g. tcp://host:8786)")
    p.add_argument("--isolation", choices=["worker", "process"], default="worker",
                   help="worker (default): long-lived worker processes run many cases each "
                        "(a crash or timeout kills only its worker, which is replaced); "
                        "process: a fresh process per case (same results)")
    p.add_argument("-o", "--outdir", metavar="OUTDIR",
                   help="output directory (default: sweeps/SCENARIO_STEM)")
    p.add_argument("--timeout", type=float, metavar="S",
                   help="fail a case that runs longer than S seconds")
    p.add_argument("--retry-failed", action="store_true",
                   help="on resume, run the failed cases again")
    p.add_argument("--accept-changed", action="store_true",
                   help="on resume, go on although an FMU file's bytes or --metrics differ "
                        "from those the finished cases ran with (OUTDIR/inputs.json; else "
                        "exit 2): the finished cases are kept, the new inputs recorded")
    p.add_argument("--report-only", action="store_true",
                   help="run nothing: write the table and figures of the cases already in "
                        "OUTDIR/cases.jsonl (e.g. while the sweep runs elsewhere)")
    p.add_argument("--no-plots", action="store_true", help="do not draw figures")
    p.add_argument("-q", "--quiet", action="store_true", help="no progress bar")
    add_override_arguments(p)


def build_spec(args):
    from .. import sweep
    from ..scenario import read_document

    scenario = Path(args.scenario)
    if scenario.suffix.lower() == ".ssp":
        raise BadInput(Issue("cosim sweep takes a scenario JSON file, not an SSP package "
                             "(its cases are --set values on the scenario's document)",
                             file=str(scenario), json_path="SCENARIO"))
    doc = read_document(scenario)       # as cosim run reads it: BadInput for what it refuses
    scenario = scenario.resolve()
    defaults, _ = sidecar_of(scenario)
    issues = []
    if args.seeds < 1:
        issues.append(Issue(f"--seeds must be at least 1, got {args.seeds}",
                            json_path="--seeds"))
    if args.workers is not None and args.workers < 1:
        issues.append(Issue(f"--workers must be at least 1, got {args.workers}",
                            json_path="--workers"))
    if args.workers is not None and args.scheduler:
        issues.append(Issue("--workers and --scheduler exclude each other (the cluster's "
                            "workers run the cases)", json_path="--workers"))
    if args.timeout is not None and not 0 < args.timeout < math.inf:
        issues.append(Issue(f"--timeout must be a positive number of seconds, got "
                            f"{args.timeout!r}", json_path="--timeout"))
    varies = []
    for text in args.vary:
        try:
            varies.append(sweep.parse_vary(text))
        except BadInput as e:
            issues.extend(e.issues)
    points = (1 + sum(len(v.values) for v in varies) if args.one_at_a_time
              else math.prod(len(v.values) for v in varies))
    if points * max(args.seeds, 1) > MAX_CASES:
        issues.append(Issue(f"{points} grid point(s) x {args.seeds} seed(s) = "
                            f"{points * args.seeds} cases; a sweep runs at most {MAX_CASES} "
                            "(split it over several OUTDIRs)", json_path="--seeds"))
    success = []
    for text in (args.success if args.success is not None else defaults.get("success", [])):
        try:
            success.append(sweep.parse_condition(text))
        except BadInput as e:
            issues.extend(e.issues)
    if issues:
        raise BadInput(issues)
    ov = overrides_from_args(args)
    fmus = {k: str(Path(v).resolve()) for k, v in ov.fmu.items()}
    if ov.fmu_dir is not None:          # every other FMU from that folder, by its file name
        if not Path(ov.fmu_dir).is_dir():
            raise BadInput(Issue(f"--fmu-dir {ov.fmu_dir}: not a directory",
                                 json_path="--fmu-dir"))
        for name, f in doc.get("fmus", {}).items():
            fmus.setdefault(name, str((Path(ov.fmu_dir) / Path(f["path"]).name).resolve()))
    seed_params = (args.seed_params if args.seed_params is not None
                   else list(defaults.get("seed_params", [])))
    if args.seeds > 1 and not seed_params:
        raise BadInput(Issue(f"--seeds {args.seeds} needs at least one --seed-param "
                             "INST.VAR (otherwise every seed gives the same run)",
                             json_path="--seed-param"))
    base = (sweep.base_values(doc, varies, ov.set, str(scenario)) if args.one_at_a_time
            else {})
    spec = sweep.SweepSpec(
        scenario=scenario, base_dir=scenario.parent, varies=varies, n_seeds=args.seeds,
        seed_params=seed_params, one_at_a_time=args.one_at_a_time, base=base,
        sets=dict(ov.set), fmus=fmus, stop_time=ov.stop_time, step=ov.step,
        algorithm=ov.algorithm,
        # not the scenario's own "metrics": that is a run's summary (lists, words), not the
        # numbers of a sweep's table
        metrics=args.metrics or defaults.get("metrics") or sweep.DEFAULT_METRICS,
        success=success, timeout=args.timeout)
    sweep.check_spec(spec)
    return spec


def sidecar_of(scenario: Path):
    from ..sweep import sidecar

    return sidecar(scenario)


def run(args) -> int:
    from .. import sweep
    from ..dirlock import lock_dir

    spec = build_spec(args)
    outdir = Path(args.outdir) if args.outdir else Path("sweeps") / spec.scenario.stem
    try:
        outdir.mkdir(parents=True, exist_ok=True)
        probe = outdir / f".write-test-{os.getpid()}"
        probe.write_text("")
        probe.unlink()
    except OSError as e:
        raise BadInput(Issue(f"cannot write the output directory {outdir}: {e}",
                             json_path="--outdir")) from None
    # one sweep runs in OUTDIR at a time; --report-only only reads the cases (and writes
    # the tables atomically), so it may run beside one
    lock = None if args.report_only else lock_dir(outdir, "--outdir")
    try:
        out = sweep.run_sweep(spec, outdir, workers=args.workers, scheduler=args.scheduler,
                              progress=not args.quiet, retry_failed=args.retry_failed,
                              plots=not args.no_plots, report_only=args.report_only,
                              isolation=args.isolation, accept_changed=args.accept_changed)
    except OSError as e:        # a full disk: the running cases are killed by then
        ids = {c.id for c in spec.cases()}
        kept = sum(1 for k in sweep.read_records(outdir / sweep.CASES_FILE) if k in ids)
        err(f"cannot write the sweep's files in {outdir}: {e.strerror or e}"
            + (f" ({Path(e.filename).name})" if e.filename else "")
            + f"; {sweep.CASES_FILE} holds {kept} finished case(s): rerun the same command "
              "to resume")
        return 1
    finally:
        if lock is not None:
            lock.release()
    n = len(out.cases)
    done = len(out.records)
    line = (f"sweep: {done}/{n} cases in {outdir} ({out.ran} run now in "
            f"{out.wall_time_s:.1f} s, {out.skipped} resumed), {out.failed} failed")
    if spec.success:
        ok = sum(1 for r in out.rows(spec) if r.get("success"))
        line += f", {ok} successful ({' and '.join(c.text for c in spec.success)})"
    print(line)
    print(f"table: {outdir / out.files['table']}")
    if args.report_only:
        return 0
    if out.interrupted or done < n:
        err(f"interrupted: {n - done} case(s) left; rerun the same command to resume")
        return 1
    return 0
