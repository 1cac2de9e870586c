"""cosim run: check a scenario, step it, write CSV, plots and summary."""

from __future__ import annotations

import signal
import sys
from pathlib import Path

from ._common import add_override_arguments, overrides_from_args

NAME = "run"
HELP = "run a scenario (checks first; writes CSV, plots, summary.json)"
DESCRIPTION = """Run a co-simulation scenario.

Every check of `cosim check` runs first; nothing is written when one fails (exit 2).
Results go to OUTDIR (default: results/<scenario name>): the CSV (outputs.file, default
results.csv), <name>.units.csv, one PNG per plot, summary.json; the rows stream to disk as
the run goes, and a complete run's files take their names together at the very end. One run
at a time owns OUTDIR (OUTDIR/.cosim.lock; a second one is refused, exit 2). A run that does
not complete (an FMU failed, a non-finite output, a full disk, SIGINT or SIGTERM at any
moment) leaves a complete run's files alone: it writes <name>.incomplete.csv (whole rows),
summary.incomplete.json ("complete": false) and plots marked .incomplete; exit code 1 or
128 + the signal (130 SIGINT, 143 SIGTERM). An FMU that asks to end the simulation early
(fmi2Discard with fmi2Terminated, or fmi3DoStep's terminateSimulation) ends it cleanly:
complete results up to there, exit 0."""


def add_arguments(p) -> None:
    p.add_argument("scenario", metavar="SCENARIO",
                   help="scenario JSON file, or an SSP 1.0 package (.ssp)")
    p.add_argument("-o", "--outdir", metavar="OUTDIR",
                   help="output directory (default: results/<scenario name>)")
    add_override_arguments(p)
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress bar, no summary lines (warnings and errors still shown)")
    p.add_argument("--no-plots", action="store_true", help="do not write the PNG plots")


def format_value(v) -> str:
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list):
        return " / ".join(format_value(x) for x in v)
    return str(v)


def run(args) -> int:
    from ..observers import stop_on_signals

    flag: dict = {}
    with stop_on_signals(flag):     # honoured from here to the exit, writing included
        return _run(args, flag)


def _run(args, flag: dict) -> int:
    from .. import api
    from ..checks import check_scenario
    from ..errors import EXIT_OK, EXIT_RUN_FAILED, ResultsNotWritten
    from ..scenario import load_scenario

    sc = load_scenario(args.scenario, overrides_from_args(args))
    ck = check_scenario(sc)
    for w in ck.warnings:
        print(w.format(), file=sys.stderr)
    if "signum" in flag:
        name = signal.Signals(flag["signum"]).name
        print(f"interrupted by {name} before the run started: nothing written",
              file=sys.stderr)
        return 128 + flag["signum"]
    outdir = Path(args.outdir) if args.outdir else Path("results") / Path(args.scenario).stem
    progress = not args.quiet and sys.stderr.isatty()
    res = api.run_checked_scenario(ck, outdir=outdir, progress=progress,
                                   plots=not args.no_plots, signals=flag)
    s = res.summary
    if res.failure is not None:
        print(str(res.failure), file=sys.stderr)
        summary = (f"summary in {outdir / res.files['summary']}" if "summary" in res.files
                   else "no summary (it could not be written)")
        if not isinstance(res.failure, ResultsNotWritten):
            print(f"partial results ({s['rows']} rows, {s['steps_done']} of "
                  f"{s['steps_total']} steps) in {outdir / res.files['results']}, {summary}",
                  file=sys.stderr)
        else:
            print(summary, file=sys.stderr)
        for w in s["warnings"]:
            if w.startswith("cannot write the results"):
                print(w, file=sys.stderr)
        if s["interrupted_by"]:      # the shell's convention: 128 + the signal's number
            return 128 + int(getattr(signal, s["interrupted_by"]))
        return EXIT_RUN_FAILED
    if s["ended_by"] is not None:
        e = s["ended_by"]
        print(f"{e['instance']} ended the simulation at t={e['time']!r} (step {e['step']} of "
              f"{s['steps_total']}): {e['reason']}", file=sys.stderr)
    if not args.quiet:
        print(f"{s['steps_done']} steps in {s['wall_time_s']:.3f} s ({s['master']['loop']} "
              f"loop); {s['rows']} rows -> {outdir / res.files['results']}")
        for name, value in (s.get("metrics") or {}).items():
            print(f"  {name}: {format_value(value)}")
        for p in res.files.get("plots", []):
            print(f"plot -> {outdir / p}")
        print(f"summary -> {outdir / res.files['summary']}")
    return EXIT_OK
