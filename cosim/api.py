"""Public Python API of the master: check and run scenarios programmatically.

    from cosim import run_scenario
    res = run_scenario("scenarios/takeoff.json", sets={"controller.kp": 2.0},
                       fmus={"controller": "other.fmu"}, stop_time=0.5, outdir="out/x")
    res["plant.z"]          # numpy array, one value per recorded grid point
    res.time, res.complete, res.summary
"""

from __future__ import annotations

import datetime
from pathlib import Path

from . import parquet
from .checks import Checked, check_scenario
from .errors import ResultsNotWritten
from .finishing import load_metrics, observers_of
from .fmi import OK
from .observers import Observer
from .results import CsvStream, prepare_outdir
from .runresult import RunResult
from .scenario import Overrides, load_scenario, parse_value
from .stepping import run_checked, stop_on_signals
from .writing import RunOutput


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


def run_checked_scenario(ck: Checked, outdir=None, progress: bool = False,
                         plots: bool = True, signals: dict | None = None,
                         observers: list[Observer] = ()) -> RunResult:
    """Step an already checked scenario; write results to outdir (if given).

    The run owns outdir while it runs (a lock: a second run there is BadInput). The rows
    stream to '<stem>.incomplete.csv' as the run goes; then the finishing observers (the
    plots, the scenario's metrics: cosim/finishing.py; then `observers`) see the finished
    run, the plots and the summary are written under staged names, and only a complete run
    renames them all to their final names, at the very end (cosim/writing.py); a run that
    does not complete (an FMU failed, a signal at any moment, a full disk) leaves only
    '.incomplete' files. SIGINT and SIGTERM only set a flag from here to the end (signals: a
    caller's flag of stop_on_signals). observers: further plug-ins (cosim/observers.py),
    called at every stage of the run."""
    flag: dict = signals if signals is not None else {}
    outdir_p = Path(outdir) if outdir is not None else None
    # the metrics function is imported before any FMU runs: a bad name costs nothing, and
    # FMUs that put their own packages on sys.path (pythonfmu) cannot shadow its imports
    sc = ck.scenario
    metrics_fn = load_metrics(sc.doc.get("metrics"), sc.file) if sc.doc.get("metrics") else None
    if outdir_p is not None and parquet.wanted(sc.results_file):
        parquet.require_pyarrow(sc.file)          # BadInput before anything is written
    obs = [*observers_of(sc, outdir_p, plots, progress, metrics_fn), *observers]
    with stop_on_signals(flag):
        lock = prepare_outdir(outdir_p) if outdir_p is not None else None
        try:
            return _run_and_write(ck, outdir_p, progress, flag, obs)
        finally:
            if lock is not None:
                lock.release()


def _run_and_write(ck: Checked, outdir_p: Path | None, progress: bool, flag: dict,
                   observers: list[Observer]) -> RunResult:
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

    out = run_checked(ck, progress=progress, sink=sink if stream else None, signals=flag,
                      observers=observers)
    run = RunOutput(ck, outdir_p, out, flag, started)
    if stream is not None:
        run.finish_results(stream)
    for ob in observers:
        ob.finished(run)
    return run.close()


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
           "parse_value", "load_metrics"]
