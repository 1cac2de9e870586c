"""Result files: the CSV of recorded values and the run summary (JSON).

CSV form (read back by fmpy.util.read_csv with the exact column names):
    time,plant.x,plant.v,controller.mode
    0.0,0.0,1.5,1
    ...
The first line holds only the names: fmpy's read_csv takes every character of a header
field (after stripping double quotes) as the column name and parses every later line as
numbers, so units cannot go into the CSV without breaking the names. The units are written
in the summary ("columns": name, unit, type) and, for humans, in '<results>.units.csv', a
two-line CSV (names, then units; 's' for time). Reals are written with repr() (shortest
round-trip form, so identical runs give byte-identical files), Integer and Boolean values as
integers.

Nothing a complete run wrote is damaged by a later run that does not complete: such a run
writes only files marked '.incomplete' ('<stem>.incomplete.csv' and its units,
'summary.incomplete.json', plots '<name>.incomplete.png', and plots only when it stepped).
While a run goes, its rows stream to '<stem>.incomplete.csv' (CsvStream, flushed every
tick; the run keeps only a bounded ring of rows in memory), so a killed run keeps what it had
computed; a complete run renames that file to
'<stem>.csv' and removes stale '.incomplete' files of the same names.
"""

from __future__ import annotations

import ctypes
import json
import os
import threading
import time
from pathlib import Path

import numpy as np

from . import native_loop
from .fmi import FLOAT_TYPES
from .plan import C_TYPE
from .readback import CsvReader
from .recording import Recording, StreamedRecording

SUMMARY_FILE = "summary.json"
INCOMPLETE_SUFFIX = ".incomplete"


def marked(name: str, complete: bool) -> str:
    """The file name a run writes: as given when complete, else with '.incomplete'."""
    if complete:
        return name
    stem, ext = os.path.splitext(name)
    return stem + INCOMPLETE_SUFFIX + ext


csv_name = marked


STAGED_SUFFIX = ".cosim-tmp"   # a file being written; it gets its name by one rename


def staged(path: Path) -> Path:
    """Where `path` is written before it takes its name (never a torn file under a name)."""
    return path.with_name(path.name + STAGED_SUFFIX)


def prepare_outdir(outdir: Path):
    """Create the output directory, take its lock (one run owns it, see dirlock) and make
    sure files can be written there, before the run, so that a bad -o costs nothing and says
    so (BadInput, exit 2). Returns the held DirLock; files a killed run left half-written are
    removed."""
    from .dirlock import lock_dir
    from .errors import BadInput, Issue

    try:
        outdir.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise BadInput(Issue(f"cannot write results there: {e.strerror or e}",
                             file=str(outdir), json_path="-o/--outdir")) from None
    lock = lock_dir(outdir)
    try:
        probe = outdir / f".cosim-write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
        for left in outdir.glob("*" + STAGED_SUFFIX):
            left.unlink()
    except OSError as e:
        lock.release()
        raise BadInput(Issue(f"cannot write results there: {e.strerror or e}",
                             file=str(outdir), json_path="-o/--outdir")) from None
    return lock


def _write_atomic(path: Path, text: str) -> None:
    """Write a file whole or not at all: to its staged name, then renamed (an error, e.g. a
    full disk, removes the staged file and is raised)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = staged(path)
    try:
        with open(tmp, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
        os.replace(tmp, path)
    except OSError:
        tmp.unlink(missing_ok=True)
        raise


def cut_to_last_row(path: Path) -> int:
    """Cut a CSV after its last complete line (a write that failed half way leaves a torn
    row); returns the number of data rows kept (the header not counted)."""
    chunk = 1 << 20
    with open(path, "rb+") as f:
        end = f.seek(0, os.SEEK_END)
        pos = end
        while pos > 0:
            start = max(pos - chunk, 0)
            f.seek(start)
            nl = f.read(pos - start).rfind(b"\n")
            if nl >= 0:
                pos = start + nl + 1
                break
            pos = start
        if pos != end:
            f.truncate(pos)
        f.seek(0)
        lines = 0
        while block := f.read(chunk):
            lines += block.count(b"\n")
    return max(lines - 1, 0)


def csv_header(rec: Recording) -> str:
    return ",".join(["time", *rec.columns]) + "\n"


def format_rows(rec: Recording) -> str:
    cols = [list(map(repr, rec.time.tolist()))]
    for j, typ in enumerate(rec.types):
        col = rec.values[:, j]
        if typ in FLOAT_TYPES:
            cols.append(list(map(repr, col.tolist())))
        elif j in rec.exact:           # 64-bit integers: their own digits, not float64's
            cols.append(list(map(str, rec.exact[j].tolist())))
        else:
            cols.append(list(map(str, col.astype(np.int64).tolist())))
    return "".join(",".join(row) + "\n" for row in zip(*cols, strict=True))


def format_csv(rec: Recording) -> str:
    return csv_header(rec) + format_rows(rec)


def units_path(csv: Path) -> Path:
    return csv.with_suffix(".units.csv")


def write_units(path: Path, rec: Recording) -> None:
    units = ["s"] + [u or "" for u in rec.units]
    _write_atomic(units_path(path), csv_header(rec) + ",".join(units) + "\n")


def write_csv(path: Path, rec: Recording) -> None:
    _write_atomic(path, format_csv(rec))
    write_units(path, rec)


class BatchWriter:
    """What the result streams (CsvStream, parquet.ParquetStream) share: the file
    '<stem>.incomplete<ext>' and its final name, one batch of rows in flight on a writer
    thread (the next flush first waits for it), and the writer's and the waiting time."""

    thread_name = "cosim-writer"

    def __init__(self, outdir: Path, results_file: str):
        self.path = outdir / marked(results_file, False)
        self.final = outdir / results_file
        self.rows = 0               # rows handed to the writer
        self.written = 0            # rows whose bytes are all in the file
        self.thread: threading.Thread | None = None
        self.error: Exception | None = None     # OSError: a write failed
        self.busy_s = 0.0           # the writer's time (formatting, writing)
        self.wait_s = 0.0           # flush() waiting for the writer: the ring was full

    def _run(self, fn, *args) -> None:
        t0 = time.perf_counter()
        try:
            fn(*args)
        except Exception as e:  # noqa: BLE001 - a bug: reported by the next flush or finish
            self.error = e
        self.busy_s += time.perf_counter() - t0

    def _join(self) -> None:
        if self.thread is not None:
            t0 = time.perf_counter()
            self.thread.join()
            self.wait_s += time.perf_counter() - t0
            self.thread = None

    def _start(self, fn, *args) -> None:
        """fn(*args) on the writer thread."""
        self.thread = threading.Thread(target=self._run, args=(fn, *args),
                                       name=self.thread_name, daemon=True)
        self.thread.start()

    def _rename(self) -> str:
        """A complete run's file and its units take their final names."""
        os.replace(self.path, self.final)
        os.replace(units_path(self.path), units_path(self.final))
        return self.final.name


class CsvStream(BatchWriter):
    """A running run's rows, appended to '<stem>.incomplete.csv' at every flush (a tick).

    flush() hands the rows recorded since the last one to a writer thread and returns; the
    next flush first waits for that thread, so a Master's ring of rows (master.py,
    ring_bytes) is never overwritten before its rows are written, and one batch at most is
    in flight. With the C loop the thread formats the rows straight from the ring in C
    (native/csvwrite.c, the GIL released: on a second core the CSV costs the stepping
    nothing); with the Python loop it formats a copy with format_rows. Both give the same
    bytes. finish() binds the file, opened for reading, to a StreamedRecording: its values
    are read back from the file (readback.py) when asked for."""

    thread_name = "cosim-csv"

    def __init__(self, outdir: Path, results_file: str):
        super().__init__(outdir, results_file)
        self.fd: int | None = None
        self._native = None         # (library, columns, ring, decimation, start, step)

    def _open(self, master) -> None:
        rec = master.recording(first=master.rows_done)       # the names, no rows
        self.fd = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC
                          | getattr(os, "O_BINARY", 0), 0o666)
        _write_fd(self.fd, csv_header(rec).encode())
        write_units(self.path, rec)
        lib = native_loop.library() if master.loop_kind == "c" else None
        if lib is not None:
            cols = (native_loop.CsvColumn * max(len(master.ck.record), 1))()
            for c, (inst, v) in zip(cols, master.ck.record, strict=False):
                K, idx = master.slot[(inst, v.name)]
                arr = master.rec[K]
                c.base, c.row_bytes = arr.ctypes.data, arr.strides[0]
                c.offset, c.type = idx * arr.itemsize, native_loop.CSV_TYPE[C_TYPE[K]]
            sc = master.sc
            self._native = (lib, cols, len(master.ck.record), master.ring, sc.decimation,
                            sc.start, sc.step)

    def _write_native(self, first: int, n: int) -> None:
        lib, cols, n_cols, ring, dec, start, step = self._native
        done = ctypes.c_longlong(0)
        err = lib.cosim_csv_rows(self.fd, cols, n_cols, first, n, ring, dec, start, step,
                                 ctypes.byref(done))
        self.written += done.value
        if err:
            self.error = OSError(err, os.strerror(err), str(self.path))

    def _write_python(self, rec: Recording) -> None:
        try:
            _write_fd(self.fd, format_rows(rec).encode())
            self.written += rec.n_rows
        except OSError as e:
            self.error = e

    def flush(self, master) -> None:
        if self.fd is None:
            self._open(master)
        self._join()                # the batch before is written: its ring rows are free
        first, last = self.rows, master.rows_done
        if last <= first or self.error is not None:
            return
        if self._native is not None:
            job = (self._write_native, first, last - first)
        else:
            job = (self._write_python, master.recording(first=first))
        self.rows = last
        self._start(*job)

    def finish(self, rec, complete: bool) -> str:
        """Wait for the writer, close; a complete run's file takes the final name. A
        StreamedRecording `rec` gets the file to read its values from (the rows wholly
        written). Returns the name written; raises the OSError of a failed write."""
        if self.fd is None:           # the run never reached its first row
            write_csv(self.path, rec)
        else:
            self._join()
            os.close(self.fd)
            if isinstance(rec, StreamedRecording):
                rec.bind(CsvReader(self.path), self.written)
            if self.error is not None:
                raise self.error
        return self._rename() if complete else self.path.name


def _write_fd(fd: int, data: bytes) -> None:
    view = memoryview(data)
    while view:
        view = view[os.write(fd, view):]


def remove_stale(outdir: Path, names: list[str]) -> None:
    """After a complete run: the '.incomplete' files an earlier failed run left beside it."""
    for name in names:
        stale = outdir / marked(name, False)
        for p in (stale, units_path(stale)) if name.endswith(".csv") else (stale,):
            if p.exists():
                p.unlink()


def write_summary(path: Path, summary: dict) -> None:
    _write_atomic(path, json.dumps(summary, indent=2, sort_keys=False) + "\n")


def commit(moves: list[tuple[Path, Path]]) -> None:
    """The renames that make a run's files final, the summary's last; SIGINT and SIGTERM wait
    until they are all done (a run is final in all its files or in none of them)."""
    import signal

    mask = getattr(signal, "pthread_sigmask", None)         # POSIX
    old = mask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM}) if mask else None
    try:
        for src, dst in moves:
            os.replace(src, dst)
    finally:
        if mask:
            mask(signal.SIG_SETMASK, old)
