"""A finished results file read back, a column or a block of rows at a time: what a
StreamedRecording (recording.py) gives the metrics, the plots and API users of a run whose
rows went to the file instead of memory.

The file is opened once, when the run's writing ends (CsvStream.finish), and read through
that descriptor: the renames that make the run's files final do not disturb it. Doubles read
back exactly (the CSV holds repr(), which strtod and numpy read as the same double), 64-bit
integer columns as integers. The C reader (native/csvread.c) parses only the fields asked
for; without the C library numpy's loadtxt does it.
"""

from __future__ import annotations

import ctypes
import itertools
import os
import weakref
from pathlib import Path

import numpy as np

from . import native_loop

KIND = {np.dtype(np.float64): 0, np.dtype(np.int64): 1, np.dtype(np.uint64): 2}


class CsvReader:
    """The data rows of a results CSV (column j of the recording is field j + 1: field 0 is
    the time, which a StreamedRecording computes instead)."""

    def __init__(self, path: Path):
        self.path = path
        self.fd = os.open(path, os.O_RDONLY | getattr(os, "O_BINARY", 0))
        weakref.finalize(self, os.close, self.fd)
        with open(path, "rb") as f:
            self.data_offset = len(f.readline())          # after the header
        self.lib = native_loop.library()

    def _read(self, fields: list[int], dtypes: list[np.dtype], first_offset: int,
              n: int) -> tuple[list[np.ndarray], int]:
        """n rows of the fields (ascending) from a byte offset: the arrays and the offset
        of the next row."""
        outs = [np.empty(n, dtype=d) for d in dtypes]
        if self.lib is None:
            return self._read_numpy(fields, dtypes, first_offset, n, outs)
        want = (ctypes.c_int * len(fields))(*fields)
        kinds = (ctypes.c_int * len(fields))(*(KIND[np.dtype(d)] for d in dtypes))
        ptrs = (ctypes.c_void_p * len(fields))(*(o.ctypes.data for o in outs))
        nxt = ctypes.c_longlong(0)
        got = self.lib.cosim_csv_columns(self.fd, first_offset, len(fields), want, kinds,
                                         ptrs, n, ctypes.byref(nxt))
        if got == -2:
            raise ValueError(f"{self.path}: a row that is not numbers")
        if got < 0:
            raise OSError(f"{self.path}: cannot read the results back")
        return [o[:got] for o in outs], nxt.value

    def _read_numpy(self, fields, dtypes, first_offset, n, outs):
        with open(os.dup(self.fd), encoding="utf-8", newline="\n") as f:
            f.seek(first_offset)
            lines = list(itertools.islice(f, n))
            nxt = first_offset + sum(len(line.encode()) for line in lines)
        lines = [line for line in lines if line.endswith("\n")]      # no torn last row
        if not lines:
            return [o[:0] for o in outs], nxt
        for j, (field, d) in enumerate(zip(fields, dtypes, strict=True)):
            col = np.loadtxt(lines, delimiter=",", usecols=[field], dtype=d, ndmin=1)
            outs[j] = col
        return outs, nxt

    def column(self, j: int, n_rows: int, dtype) -> np.ndarray:
        """Column j of the first n_rows rows."""
        (col,), _ = self._read([j + 1], [np.dtype(dtype)], self.data_offset, n_rows)
        return col

    def blocks(self, columns: list[int], n_rows: int, rows: int):
        """(first row, float64 block rows x len(columns)) over the first n_rows rows."""
        order = sorted(set(columns))
        where = [order.index(j) for j in columns]
        offset, first = self.data_offset, 0
        while first < n_rows:
            n = min(rows, n_rows - first)
            cols, offset = self._read([j + 1 for j in order], [np.dtype(np.float64)] * len(order),
                                      offset, n)
            got = len(cols[0]) if cols else n
            block = np.empty((got, len(columns)))
            for i, w in enumerate(where):
                block[:, i] = cols[w]
            yield first, block
            if got < n:
                return
            first += got


__all__ = ["CsvReader"]
