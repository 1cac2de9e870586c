"""The output side of one run, after its stepping: the results file finished, the
`finished` observers (plots, metrics: cosim/finishing.py) called on a RunOutput, the
summary written, and a complete run's files renamed to their final names together at the
very end (cosim.results.commit); a run that does not complete keeps '.incomplete' names.

What this guarantees, whatever an observer does: a signal at any moment, a write that
fails or a plot that cannot be drawn never leaves a file of this run under a final name
beside an older run's files (the older complete run stays whole); a file under a final
name is never torn.
"""

from __future__ import annotations

import json
import logging
import os
from pathlib import Path

from . import parquet
from .checks import Checked
from .errors import ResultsNotWritten, RunInterrupted
from .fmi import OK
from .results import (
    SUMMARY_FILE,
    commit,
    cut_to_last_row,
    marked,
    remove_stale,
    staged,
    units_path,
    write_summary,
)
from .runresult import RunResult
from .summary import signal_name, summary_of

log = logging.getLogger("cosim")


class RunOutput:
    """What the `finished` observers see of a stepped run and may add to: the recording,
    whether the run is complete, the output directory (None: in memory), the files and
    timings so far, `extra` (summary keys: "metrics"), and the rules of writing: signalled()
    before each piece of work, failed() when a write fails, staged_plot() for each plot file
    drawn (renamed with the others at the end), warn() for what went wrong but leaves the
    results good."""

    def __init__(self, ck: Checked, outdir: Path | None, out, flag: dict, started: str):
        self.ck, self.outdir, self.out, self.flag, self.started = ck, outdir, out, flag, started
        # signals told already: the one that stopped the stepping (a signal after the last
        # tick of a complete stepping is honoured here)
        self.seen = flag.get("count", 0) if out.signum is not None else 0
        self.error: ResultsNotWritten | None = \
            out.failure if isinstance(out.failure, ResultsNotWritten) else None
        self.files: dict = {}
        self.timings = {"stepping_s": out.wall_time, **out.timings}
        self.extra: dict = {}
        self.plots: list[tuple[str, Path]] = []      # (plot file, where it was drawn)
        self.kept_rows: int | None = None

    @property
    def recording(self):
        return self.out.recording

    @property
    def complete(self) -> bool:
        return self.out.complete

    @property
    def stepped(self) -> bool:
        """Rows beyond the first: something to plot even when the run did not complete."""
        return self.out.recording.n_rows > 1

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

    def warn(self, text: str) -> None:
        """Something an observer could not do that leaves the results good (logged, and in
        the summary's warnings)."""
        log.warning("%s", text)
        self.out.warnings.append(text)

    def staged_plot(self, file: str, path: Path) -> None:
        """A plot file drawn at `path` (its staged name): renamed at the end."""
        self.plots.append((file, path))

    def result(self) -> RunResult:
        """The RunResult as things stand (what a metrics function is given); the files of a
        complete run by the names the commit gives them."""
        self._final_names()
        summary = summary_of(self.ck.scenario, self.ck, self.out, self.files, self.started)
        summary["timings"] = self.timings
        summary.update(self.extra)
        return RunResult(self.out.complete, self.out.recording, summary, self.ck,
                         self.outdir, self.files, self.out.failure)

    def _final_names(self) -> None:
        if self.outdir is not None and self.out.complete:
            self.files["results"] = self.ck.scenario.results_file
            if self.plots:
                self.files["plots"] = [name for name, _ in self.plots]

    # --- the writer's own steps, before and after the observers -------------------------
    def finish_results(self, stream) -> None:
        """The results file finished (under its '.incomplete' name until the commit)."""
        import time

        sc = self.ck.scenario
        t0 = time.perf_counter()
        csv = self.outdir / marked(sc.results_file, False)
        try:
            stream.finish(self.out.recording, False)
        except OSError as e:
            self.failed(e, csv.name)
        self.files["results"] = marked(sc.results_file, False)
        if self.error is not None and csv.is_file() and not parquet.wanted(csv.name):
            self.kept_rows = cut_to_last_row(csv)     # no torn row: cut to the last whole one
            self.error.kept = f"{self.kept_rows} complete rows in {csv.name}"
        self.timings["csv_s"] = time.perf_counter() - t0
        # the writer thread's own time (beside the loop), and the loop's waits for it
        self.timings.update(recording_s=stream.busy_s, recording_wait_s=stream.wait_s)
        self.signalled("writing the CSV")

    def close(self) -> RunResult:
        """After the observers: a complete run's files renamed to their final names, the
        summary's last; otherwise everything kept under '.incomplete' names."""
        if self.outdir is None:
            return self.result()
        sc, outdir = self.ck.scenario, self.outdir
        csv = outdir / marked(sc.results_file, False)
        if self.out.complete:
            self._final_names()
            self.files["summary"] = SUMMARY_FILE
            res = self.result()
            final = outdir / SUMMARY_FILE
            try:
                _write_staged(final, res.summary)
            except OSError as e:
                self.failed(e, SUMMARY_FILE)
            if not self.signalled("writing the summary") and self.out.complete:
                commit([(csv, outdir / sc.results_file),
                        (units_path(csv), units_path(outdir / sc.results_file)),
                        *((path, outdir / name) for name, path in self.plots),
                        (staged(final), final)])
                remove_stale(outdir, [sc.results_file, SUMMARY_FILE,
                                      *(p.file for p in sc.plots)])
                return res
            staged(final).unlink(missing_ok=True)
        for name, path in self.plots:        # drawn staged, kept as incomplete
            os.replace(path, outdir / marked(name, False))
        self.files["results"] = marked(sc.results_file, False)
        if self.plots:
            self.files["plots"] = [marked(name, False) for name, _ in self.plots]
        self.files["summary"] = marked(SUMMARY_FILE, False)
        if self.error is not None and not self.error.kept:
            self.error.kept = f"{self.out.recording.n_rows} complete rows in " \
                              f"{self.files['results']}"
        res = self.result()
        if self.kept_rows is not None:
            res.summary["rows"] = self.kept_rows
        try:
            write_summary(outdir / self.files["summary"], res.summary)
        except OSError as e:
            self.failed(e, self.files["summary"])
            del self.files["summary"]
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


__all__ = ["RunOutput"]
