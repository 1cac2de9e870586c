"""Public Python API of the master: check and run scenarios programmatically.

    from cosim import run_scenario
    res = run_scenario("scenarios/takeoff.json", sets={"controller.kp": 2.0},
                       fmus={"controller": "other.fmu"}, stop_time=0.5, outdir="out/x")
    res["plant.z"]          # numpy array, one value per recorded grid point
    res.time, res.complete, res.summary
"""

from __future__ import annotations

import datetime
import json
import logging
import os
import platform
import time
from pathlib import Path

from . import __version__, parquet
from .checks import Checked, check_scenario
from .errors import ResultsNotWritten, RunFailure, RunInterrupted
from .fmi import OK
from .plots import plot_progress, write_plots
from .results import (
    SUMMARY_FILE,
    CsvStream,
    commit,
    cut_to_last_row,
    marked,
    prepare_outdir,
    remove_stale,
    staged,
    units_path,
    write_summary,
)
from .runresult import RunResult
from .scenario import Overrides, Scenario, load_scenario, parse_value
from .stepping import Outcome, run_checked, stop_on_signals

log = logging.getLogger("cosim")


def make_overrides(sets=None, fmus=None, stop_time=None, step=None, algorithm=None,
                   fmu_dir=None) -> Overrides:
    """sets: {"inst.var": value} or ["inst.var=value", ...]; fmus: {"inst": "path.fmu"};
    fmu_dir: load every FMU not in `fmus` from this folder (by its file name)."""
    if sets is None:
        sets = {}
    elif not isinstance(sets, dict):
        sets = Overrides.from_cli(set_args=list(sets)).set
    fmus = {k: str(v) for k, v in (fmus or {}).items()}
    return Overrides(set=dict(sets), fmu=fmus, stop_time=stop_time, step=step,
                     algorithm=algorithm, fmu_dir=None if fmu_dir is None else str(fmu_dir))


def check(source, *, sets=None, fmus=None, stop_time=None, step=None, algorithm=None,
          base_dir=None, fmu_dir=None) -> Checked:
    """Load and check a scenario (path or dict) without stepping; raise BadInput on problems."""
    ov = make_overrides(sets, fmus, stop_time, step, algorithm, fmu_dir)
    return check_scenario(load_scenario(source, ov, base_dir=base_dir))


def signal_name(signum) -> str | None:
    import signal

    return signal.Signals(signum).name if signum else None


def summary_of(sc: Scenario, ck: Checked, out: Outcome, files: dict, started: str) -> dict:
    fail = out.failure
    return {
        "complete": out.complete,
        "status": "ok" if out.complete else "failed",
        "error": str(fail) if fail else None,
        "failure": {
            "instance": fail.instance, "function": fail.function, "status": fail.status,
            "time": fail.time, "step": fail.step, "fmu_log": fail.log,
        } if isinstance(fail, RunFailure) else None,
        "scenario": sc.file,
        "scenario_sha256": sc.sha256,
        "effective_scenario_sha256": sc.effective_sha256,
        "overrides": {
            "set": {k: v for k, v in sc.overrides.set.items()},
            "fmu": dict(sc.overrides.fmu),
            "stop_time": sc.overrides.stop_time,
            "step": sc.overrides.step,
            "algorithm": sc.overrides.algorithm,
            "fmu_dir": sc.overrides.fmu_dir,
        },
        "interrupted_by": signal_name(out.signum),
        "ended_by": {
            "instance": out.ended_by.instance, "time": out.ended_by.time,
            "step": out.ended_by.step,
            "last_successful_time": out.ended_by.last_successful_time,
            "reason": out.ended_by.reason,
        } if out.ended_by is not None else None,
        "started": started,
        "wall_time_s": out.wall_time,
        "steps_total": out.n_steps,
        "steps_done": out.steps_done,
        "rows": out.recording.n_rows,
        "experiment": {"start": sc.start, "stop": sc.stop, "step": sc.step,
                       "algorithm": sc.algorithm, "order": ck.order,
                       "order_derived": ck.order_derived, "decimation": sc.decimation},
        "fmus": {name: {"path": str(info.path), "guid": info.guid, "model_name": info.model_name,
                        "fmi_version": info.fmi_version,
                        "generation_tool": info.generation_tool}
                 for name, info in ck.infos.items()},
        "connections": [{"from": f"{c.src}.{c.src_var.name}", "to": f"{c.dst}.{c.dst_var.name}",
                         "origin": c.origin, "pattern": c.pattern} for c in ck.connections],
        "events": [{"step": e.step, "time": e.time, "variable": f"{e.instance}.{e.var.name}",
                    "value": e.value} for e in ck.events],
        "columns": [{"name": "time", "unit": "s", "type": "Real"}] + [
            {"name": c, "unit": u, "type": t} for c, u, t in
            zip(out.recording.columns, out.recording.units, out.recording.types, strict=True)],
        "files": files,
        "warnings": [w.format() for w in ck.warnings] + out.warnings,
        "master": {"cosim": __version__, "python": platform.python_version(),
                   "platform": platform.platform(), "loop": out.loop},
    }


def run_checked_scenario(ck: Checked, outdir=None, progress: bool = False,
                         plots: bool = True, signals: dict | None = None) -> RunResult:
    """Step an already checked scenario; write results to outdir (if given).

    The run owns outdir while it runs (a lock: a second run there is BadInput). The rows
    stream to '<stem>.incomplete.csv' as the run goes, the plots and the summary are written
    under staged names, and only a complete run renames them all to their final names, at
    the very end (cosim.results.commit); a run that does not complete (an FMU failed, a
    signal at any moment, a full disk) leaves only '.incomplete' files. SIGINT and SIGTERM
    only set a flag from here to the end (signals: a caller's flag of stop_on_signals)."""
    flag: dict = signals if signals is not None else {}
    outdir_p = Path(outdir) if outdir is not None else None
    # the metrics function is imported before any FMU runs: a bad name costs nothing, and
    # FMUs that put their own packages on sys.path (pythonfmu) cannot shadow its imports
    sc = ck.scenario
    metrics_fn = load_metrics(sc.doc.get("metrics"), sc.file) if sc.doc.get("metrics") else None
    if outdir_p is not None and parquet.wanted(sc.results_file):
        parquet.require_pyarrow(sc.file)          # BadInput before anything is written
    with stop_on_signals(flag):
        lock = prepare_outdir(outdir_p) if outdir_p is not None else None
        try:
            return _run_and_write(ck, outdir_p, progress, plots, flag, metrics_fn)
        finally:
            if lock is not None:
                lock.release()


class _Writing:
    """The output side of one run: what went wrong writing it, signals after stepping."""

    def __init__(self, ck: Checked, outdir: Path, out: Outcome, flag: dict):
        self.ck, self.outdir, self.out, self.flag = ck, outdir, out, flag
        # signals told already: the one that stopped the stepping (a signal after the last
        # tick of a complete stepping is honoured here)
        self.seen = flag.get("count", 0) if out.signum is not None else 0
        self.error: ResultsNotWritten | None = \
            out.failure if isinstance(out.failure, ResultsNotWritten) else None

    def failed(self, e: OSError, what: str) -> None:
        """A write failed: the run ends incomplete (the first such error is the one told)."""
        if self.error is not None:
            return
        out = self.out
        # status 0: the FMUs are fine, they are terminated as after an interrupt
        self.error = ResultsNotWritten("master", f"writing {what}: {e.strerror or e}", OK,
                                       self.ck.time_of(out.steps_done), out.steps_done, [],
                                       directory=str(self.outdir))
        if out.failure is None:
            out.failure, out.complete = self.error, False
        else:
            out.warnings.append(self.error.report())

    def signalled(self, phase: str) -> bool:
        """A signal arrived after stepping: a complete run becomes an interrupted one (its
        files stay .incomplete); True when the writing should stop."""
        if self.flag.get("count", 0) <= self.seen:
            return False
        out = self.out
        if out.complete:
            signum = self.flag["signum"]
            out.failure = RunInterrupted("master", signal_name(signum), OK,
                                         self.ck.time_of(out.steps_done), out.steps_done, [],
                                         phase=phase)
            out.complete, out.signum = False, signum
        return True


def _run_and_write(ck: Checked, outdir_p: Path | None, progress: bool, plots: bool,
                   flag: dict, metrics_fn) -> RunResult:
    sc = ck.scenario
    started = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    stream = None
    if outdir_p is not None:            # Parquet for a '.parquet' outputs.file, else CSV
        kind = parquet.ParquetStream if parquet.wanted(sc.results_file) else CsvStream
        (outdir_p / sc.results_file).parent.mkdir(parents=True, exist_ok=True)  # "sub/r.csv"
        stream = kind(outdir_p, sc.results_file)

    def sink(m) -> None:
        try:
            stream.flush(m)
            err = getattr(stream, "error", None)     # the writer thread's
            if err is not None:
                raise err
        except OSError as e:
            raise ResultsNotWritten("master", f"writing {stream.path.name}: {e.strerror or e}",
                                    OK, ck.time_of(m.k), m.k, [],
                                    directory=str(outdir_p)) from None

    out = run_checked(ck, progress=progress, sink=sink if stream else None, signals=flag)
    files: dict[str, str] = {}
    timings = {"stepping_s": out.wall_time, **out.timings}
    w = _Writing(ck, outdir_p, out, flag) if outdir_p is not None else None
    kept_rows = None
    moves: list[tuple[Path, Path]] = []      # (staged, final): a complete run's renames
    drawn: list[str] = []                    # the plot files drawn (staged while complete)
    if w is not None:
        t0 = time.perf_counter()
        csv = outdir_p / marked(sc.results_file, False)
        try:
            stream.finish(out.recording, False)      # renamed with the others at the end
        except OSError as e:
            w.failed(e, csv.name)
        files["results"] = marked(sc.results_file, False)
        if w.error is not None and csv.is_file() and not parquet.wanted(csv.name):
            # no torn row: cut to the last whole one
            kept_rows = cut_to_last_row(csv)
            w.error.kept = f"{kept_rows} complete rows in {csv.name}"
        timings["csv_s"] = time.perf_counter() - t0
        # the writer thread's own time (beside the loop), and the loop's waits for it
        timings.update(recording_s=stream.busy_s, recording_wait_s=stream.wait_s)
        w.signalled("writing the CSV")
        stepped = out.recording.n_rows > 1
        if plots and sc.plots and (out.complete or stepped) and w.error is None:
            t0 = time.perf_counter()
            complete = out.complete
            bar = plot_progress(len(sc.plots), progress)
            for p in sc.plots:
                if w.signalled("drawing the plots"):
                    break
                try:
                    write_plots(outdir_p, [p], out.recording, complete, bar)
                except OSError as e:
                    staged(outdir_p / marked(p.file, complete)).unlink(missing_ok=True)
                    w.failed(e, marked(p.file, complete))
                    break
                drawn.append(p.file)
            bar.close()
            timings["plots_s"] = time.perf_counter() - t0
            w.signalled("drawing the plots")
            if not out.complete:                     # the plots of an incomplete run
                for name in drawn:
                    src = staged(outdir_p / marked(name, complete))
                    os.replace(src, outdir_p / marked(name, False))
            if drawn:
                files["plots"] = [marked(name, out.complete) for name in drawn]
        if out.complete:
            moves = [(csv, outdir_p / sc.results_file),
                     (units_path(csv), units_path(outdir_p / sc.results_file)),
                     *((staged(outdir_p / name), outdir_p / name) for name in drawn)]
            files["results"] = sc.results_file
    summary = summary_of(sc, ck, out, files, started)
    summary["timings"] = timings
    res = RunResult(out.complete, out.recording, summary, ck, outdir_p, files, out.failure)
    if metrics_fn is not None and out.complete:
        summary["metrics"] = run_metrics(sc.doc["metrics"], metrics_fn, res)
    if w is None:
        return res
    if out.complete:
        files["summary"] = SUMMARY_FILE
        final = outdir_p / SUMMARY_FILE
        try:
            _write_staged(final, summary)
        except OSError as e:
            w.failed(e, SUMMARY_FILE)
        if not w.signalled("writing the summary") and out.complete:
            commit([*moves, (staged(final), final)])
            remove_stale(outdir_p, [sc.results_file, SUMMARY_FILE,
                                    *(p.file for p in sc.plots)])
            return res
        staged(final).unlink(missing_ok=True)
        for name in drawn:                           # drawn complete, kept as incomplete
            os.replace(staged(outdir_p / name), outdir_p / marked(name, False))
    files["results"] = marked(sc.results_file, False)
    if "plots" in files:
        files["plots"] = [marked(name, False) for name in drawn]
    files["summary"] = marked(SUMMARY_FILE, False)
    if w.error is not None and not w.error.kept:
        w.error.kept = f"{out.recording.n_rows} complete rows in {files['results']}"
    summary = summary_of(sc, ck, out, files, started) | {"timings": timings}
    if kept_rows is not None:
        summary["rows"] = kept_rows
    res = RunResult(False, out.recording, summary, ck, outdir_p, files, out.failure)
    try:
        write_summary(outdir_p / files["summary"], summary)
    except OSError as e:
        w.failed(e, files["summary"])
        del files["summary"]
    return res


def _write_staged(final: Path, summary: dict) -> None:
    """The summary of a complete run under its staged name (commit() renames it)."""
    text = json.dumps(summary, indent=2, sort_keys=False) + "\n"
    try:
        with open(staged(final), "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
    except OSError:
        staged(final).unlink(missing_ok=True)
        raise


def load_metrics(spec: str, file: str):
    """The scenario's metrics function (module:function), or BadInput saying why not."""
    from .errors import BadInput, Issue
    from .plugins import load_function

    try:
        return load_function(spec)
    except ValueError as e:
        raise BadInput(Issue(f"metrics {spec!r}: {e}", file=file, json_path="$.metrics")) \
            from None


def run_metrics(spec: str, fn, res: RunResult) -> dict:
    """The scenario's metrics function on a complete run: its results, JSON-ready; a failing
    function gives {"error": ...} (the run itself stays good)."""
    try:
        raw = fn(res)
        return json.loads(json.dumps(raw, default=float))
    except Exception as e:  # noqa: BLE001 - a metrics bug must not lose the run
        log.warning("metrics %s failed: %s: %s", spec, type(e).__name__, e)
        return {"error": f"{spec}: {type(e).__name__}: {e}"}


def run_scenario(source, *, sets=None, fmus=None, stop_time=None, step=None, algorithm=None,
                 outdir=None, base_dir=None, progress: bool = False, plots: bool = True,
                 raise_on_failure: bool = True, fmu_dir=None) -> RunResult:
    """Check and run a scenario (path or dict).

    Raises BadInput (nothing stepped, nothing written) when a check fails. When an FMU fails
    during the run, the partial results are written (if outdir) and RunFailure is raised with
    the partial RunResult as its .result attribute, unless raise_on_failure=False (then the
    returned result has complete == False and .failure set).
    """
    ck = check(source, sets=sets, fmus=fmus, stop_time=stop_time, step=step,
               algorithm=algorithm, base_dir=base_dir, fmu_dir=fmu_dir)
    res = run_checked_scenario(ck, outdir=outdir, progress=progress, plots=plots)
    if res.failure is not None and raise_on_failure:
        res.failure.result = res
        raise res.failure
    return res


__all__ = ["RunResult", "check", "run_scenario", "run_checked_scenario", "make_overrides",
           "parse_value"]
