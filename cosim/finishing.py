"""Observers of a finished run (the `finished` stage of cosim/observers.py): the scenario's
plots and its metrics function, plug-ins like the others, given the run's output side
(cosim.writing.RunOutput) once the results file is finished and before any file takes its
final name.

- Plots draws each plot under its staged name (the writer renames it with the others), stops
  at a signal, turns a write that fails into an incomplete run (a full disk: exit 1), and a
  plot that cannot be drawn otherwise into a warning (the results stay good, exit 0).
- Metrics calls the scenario's metrics function on a complete run and keeps what it returns
  in the summary ("metrics", printed by `cosim run`); a function that raises gives
  {"error": ...} there and a warning (the run stays good, exit 0). Its import is done
  before any FMU runs (load_metrics: a bad name is bad input, exit 2).
"""

from __future__ import annotations

import json
import time

from .observers import Observer
from .plots import plot_progress, write_plots
from .results import marked, staged


class Plots(Observer):
    """The scenario's plots (PNG files) of a complete run, or of one that stepped."""

    def __init__(self, plots: list, progress: bool):
        self.plots, self.progress = plots, progress

    def finished(self, run) -> None:
        if run.error is not None or not (run.complete or run.stepped):
            return
        t0 = time.perf_counter()
        complete = run.complete         # the names drawn under (a signal may change it)
        bar = plot_progress(len(self.plots), self.progress)
        for p in self.plots:
            if run.signalled("drawing the plots"):
                break
            path = run.outdir / marked(p.file, complete)
            try:
                write_plots(run.outdir, [p], run.recording, complete, bar)
            except OSError as e:
                staged(path).unlink(missing_ok=True)
                run.failed(e, marked(p.file, complete))
                break
            except Exception as e:  # noqa: BLE001 - a plot that cannot be drawn loses no result
                staged(path).unlink(missing_ok=True)
                run.warn(f"plot {p.file} not drawn: {type(e).__name__}: {e}")
                continue
            run.staged_plot(p.file, staged(path))
        bar.close()
        run.timings["plots_s"] = time.perf_counter() - t0
        run.signalled("drawing the plots")


class Metrics(Observer):
    """The scenario's metrics function (module:function) on a complete run."""

    def __init__(self, spec: str, fn):
        self.spec, self.fn = spec, fn

    def finished(self, run) -> None:
        if run.complete:
            run.extra["metrics"] = run_metrics(self.spec, self.fn, run)


def load_metrics(spec: str, file: str):
    """The scenario's metrics function (module:function), or BadInput saying why not."""
    from .errors import BadInput, Issue
    from .plugins import load_function

    try:
        return load_function(spec)
    except ValueError as e:
        raise BadInput(Issue(f"metrics {spec!r}: {e}", file=file, json_path="$.metrics")) \
            from None


def run_metrics(spec: str, fn, run) -> dict:
    """fn on the run's RunResult, JSON-ready; a failing function gives {"error": ...} and a
    warning (a metrics bug must not lose the run)."""
    try:
        raw = fn(run.result())
        return json.loads(json.dumps(raw, default=float))
    except Exception as e:  # noqa: BLE001 - a metrics bug must not lose the run
        run.warn(f"metrics {spec} failed: {type(e).__name__}: {e}")
        return {"error": f"{spec}: {type(e).__name__}: {e}"}


def observers_of(scenario, outdir, plots: bool, progress: bool, metrics_fn) -> list:
    """The finishing observers a run of `scenario` takes (plots only with an outdir)."""
    obs: list[Observer] = []
    if plots and scenario.plots and outdir is not None:
        obs.append(Plots(scenario.plots, progress))
    if metrics_fn is not None:
        obs.append(Metrics(scenario.doc["metrics"], metrics_fn))
    return obs


__all__ = ["Plots", "Metrics", "load_metrics", "run_metrics", "observers_of"]
