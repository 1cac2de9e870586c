"""Results as Parquet (outputs.file ending in '.parquet'; pyarrow, of the 'sweep' and 'test'
extras): the CSV's columns (time, then the recorded variables by name) in a file that
pandas, polars, DuckDB, Spark or MATLAB read directly, typed (Reals as float64, Integer and
Boolean values as int64, 64-bit integers exactly), with each column's unit in its field
metadata ("unit") and all of them in the schema metadata ("units": JSON name -> unit).

ParquetStream streams like CsvStream (one row group per tick, written by a thread; pyarrow
releases the GIL) and ParquetReader reads columns and blocks back like readback.CsvReader,
so metrics, plots and the API read either format.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .errors import BadInput, Issue
from .fmi import FLOAT_TYPES
from .results import BatchWriter, write_units

SUFFIX = ".parquet"


def wanted(results_file: str) -> bool:
    return results_file.lower().endswith(SUFFIX)


def require_pyarrow(scenario_file: str):
    """pyarrow, or BadInput (exit 2) saying how to get it."""
    try:
        import pyarrow
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        raise BadInput(Issue("a '.parquet' results file needs pyarrow, which is not installed: "
                             "pip install pyarrow (or the project's 'sweep' extra), or name "
                             "a '.csv' file", file=scenario_file,
                             json_path="$.outputs.file")) from None
    return pyarrow


def _arrow_type(pa, typ: str, exact_dtype):
    if typ in FLOAT_TYPES:
        return pa.float64()
    if exact_dtype is not None:
        return pa.from_numpy_dtype(exact_dtype)
    return pa.int64()


class ParquetStream(BatchWriter):
    """The rows of a running run appended to '<stem>.incomplete.parquet', a row group per
    flush; finish() closes the file and binds it to the StreamedRecording."""

    thread_name = "cosim-parquet"

    def __init__(self, outdir: Path, results_file: str):
        self.pa = require_pyarrow(results_file)
        import pyarrow.parquet as pq

        super().__init__(outdir, results_file)
        self.pq = pq
        self.writer = None

    def _open(self, master) -> None:
        pa = self.pa
        rec = master.recording(first=master.rows_done)
        exact = {j: master.rec[master.slot[(i, v.name)][0]].dtype
                 for j, (i, v) in enumerate(master.ck.record)
                 if master.slot[(i, v.name)][0] in ("Int64", "UInt64")}
        units = {"time": "s"} | {c: u or "" for c, u in zip(rec.columns, rec.units, strict=True)}
        fields = [pa.field("time", pa.float64(), metadata={"unit": "s"})] + [
            pa.field(c, _arrow_type(pa, t, exact.get(j)), metadata={"unit": u or ""})
            for j, (c, u, t) in enumerate(zip(rec.columns, rec.units, rec.types, strict=True))]
        self.schema = pa.schema(fields, metadata={"units": json.dumps(units)})
        self.writer = self.pq.ParquetWriter(str(self.path), self.schema)
        write_units(self.path, rec)

    def _table(self, rec):
        arrays = [rec.time]
        for j, f in enumerate(list(self.schema)[1:]):
            col = rec.exact[j] if j in rec.exact else rec.values[:, j]
            arrays.append(col if self.pa.types.is_floating(f.type) or j in rec.exact
                          else col.astype(np.int64))
        return self.pa.Table.from_arrays(arrays, schema=self.schema)

    def _write(self, rec) -> None:
        self.writer.write_table(self._table(rec))
        self.written += rec.n_rows

    def flush(self, master) -> None:
        if self.writer is None:
            self._open(master)
        self._join()
        first, last = self.rows, master.rows_done
        if last <= first or self.error is not None:
            return
        rec = master.recording(first=first)
        self.rows = last
        self._start(self._write, rec)

    def finish(self, rec, complete: bool) -> str:
        from .recording import StreamedRecording

        if self.writer is None:      # the run never reached its first row: no rows, names
            self._empty(rec)
            return self.path.name if not complete else self._rename()
        self._join()
        try:
            self.writer.close()
        except OSError as e:
            self.error = self.error or e
        if isinstance(rec, StreamedRecording) and self.error is None:
            rec.bind(ParquetReader(self.path), self.written)
        if self.error is not None:
            raise self.error
        return self._rename() if complete else self.path.name

    def _empty(self, rec) -> None:
        pa = self.pa
        fields = [pa.field("time", pa.float64(), metadata={"unit": "s"})] + [
            pa.field(c, _arrow_type(pa, t, None), metadata={"unit": u or ""})
            for c, u, t in zip(rec.columns, rec.units, rec.types, strict=True)]
        units = {"time": "s"} | {c: u or "" for c, u in zip(rec.columns, rec.units, strict=True)}
        schema = pa.schema(fields, metadata={"units": json.dumps(units)})
        self.pq.write_table(schema.empty_table(), str(self.path))
        write_units(self.path, rec)


class ParquetReader:
    """Columns and blocks of rows of a finished results Parquet file (open from here on:
    renames do not disturb it)."""

    def __init__(self, path: Path):
        import pyarrow.parquet as pq

        self.file = pq.ParquetFile(open(path, "rb"))    # noqa: SIM115 - kept for reads
        self.names = self.file.schema_arrow.names

    def column(self, j: int, n_rows: int, dtype) -> np.ndarray:
        col = self.file.read(columns=[self.names[j + 1]]).column(0)
        return col.to_numpy()[:n_rows].astype(dtype, copy=False)

    def blocks(self, columns: list[int], n_rows: int, rows: int):
        names = [self.names[j + 1] for j in columns]
        first = 0
        for batch in self.file.iter_batches(batch_size=rows, columns=names):
            n = min(batch.num_rows, n_rows - first)
            if n <= 0:
                return
            block = np.empty((n, len(columns)))
            for i, name in enumerate(names):
                block[:, i] = batch.column(batch.schema.get_field_index(name)).to_numpy()[:n]
            yield first, block
            first += n


def read_parquet(path: Path) -> tuple[list[str], dict[str, str], dict[str, np.ndarray]]:
    """(column names, units, name -> values) of a results Parquet file."""
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    units = json.loads((table.schema.metadata or {}).get(b"units", b"{}"))
    return table.schema.names, units, {n: table.column(n).to_numpy() for n in
                                       table.schema.names}


__all__ = ["ParquetStream", "ParquetReader", "read_parquet", "require_pyarrow", "wanted"]
