"""What a run recorded: one row per recorded grid point, in memory (Recording) or streamed to
its results file and read back on demand (StreamedRecording); the time grid t_k."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Recording:
    """What the loop recorded: one row per recorded grid point."""

    steps: np.ndarray  # step index k of each row
    time: np.ndarray  # t_k = start + k * h
    columns: list[str]  # "instance.variable"
    units: list[str | None]
    types: list[str]
    values: np.ndarray  # float64, rows x columns (Integer/Boolean as numbers)
    # column index -> the exact values of a 64-bit integer column (Int64, UInt64, FMI 3
    # Enumeration), which float64 holds exactly only up to 2**53
    exact: dict[int, np.ndarray] = field(default_factory=dict)

    @property
    def n_rows(self) -> int:
        return len(self.steps)

    def column(self, j: int) -> np.ndarray:
        """Column j's values (float64, one per row)."""
        return self.values[:, j]

    def rows_before(self, t: float) -> int:
        """The number of rows recorded before time t."""
        return int(np.searchsorted(self.time, t, side="left"))

    def chunks(self, columns: list[int], rows: int = 1 << 16):
        """(first row, time, values[:, columns]) of consecutive blocks of at most `rows`
        rows: what a reader that must stay bounded in memory walks through."""
        for a in range(0, self.n_rows, rows):
            yield a, self.time[a:a + rows], self.values[a:a + rows][:, columns]


class StreamedRecording:
    """The rows of a run that streamed them to its results file (Master with ring_rows):
    the names, units and types at once, the values read back from the file when asked for
    (results.py binds the reader when the file is complete). Same interface as Recording."""

    def __init__(self, columns, units, types, n_rows: int, start: float, step: float,
                 dec: int, exact_dtypes: dict[int, np.dtype]):
        self.columns, self.units, self.types = columns, units, types
        self.exact_dtypes = exact_dtypes      # column -> int64/uint64: read exactly
        self.n_rows = n_rows
        self.start, self.step, self.dec = start, step, dec
        self.reader = None          # results.ResultsReader, bound by CsvStream.finish
        self._cache: dict = {}

    def bind(self, reader, n_rows: int) -> None:
        self.reader, self.n_rows = reader, n_rows
        self._cache.clear()

    @property
    def steps(self) -> np.ndarray:
        return np.arange(self.n_rows, dtype=np.int64) * self.dec

    @property
    def time(self) -> np.ndarray:
        return grid_time(self.start, self.step, self.steps)

    def _read(self, j: int, exact: bool = False) -> np.ndarray:
        dtype = self.exact_dtypes[j] if exact else np.dtype(np.float64)
        if (j, exact) not in self._cache:
            if self.reader is None:
                if self.n_rows:
                    raise RuntimeError("the streamed rows are not readable before the "
                                       "results file is finished")
                return np.zeros(0, dtype=dtype)
            self._cache[(j, exact)] = self.reader.column(j, self.n_rows, dtype)
        return self._cache[(j, exact)]

    def column(self, j: int) -> np.ndarray:
        return self._read(j)

    def rows_before(self, t: float) -> int:
        lo, hi = 0, self.n_rows           # bisect over the grid's own float arithmetic
        while lo < hi:
            mid = (lo + hi) // 2
            if self.start + float(mid * self.dec) * self.step < t:
                lo = mid + 1
            else:
                hi = mid
        return lo

    @property
    def values(self) -> np.ndarray:
        out = np.empty((self.n_rows, len(self.columns)), dtype=np.float64)
        for j in range(len(self.columns)):
            out[:, j] = self._read(j)
        return out

    @property
    def exact(self) -> dict[int, np.ndarray]:
        return {j: self._read(j, True) for j in self.exact_dtypes}

    def chunks(self, columns: list[int], rows: int = 1 << 16):
        if self.reader is None or not self.n_rows:
            return
        for a, block in self.reader.blocks(columns, self.n_rows, rows):
            yield a, grid_time(self.start, self.step,
                               np.arange(a, a + len(block), dtype=np.int64) * self.dec), block


def grid_time(start: float, step: float, steps: np.ndarray) -> np.ndarray:
    """t_k = start + k * h for the step indices k, as Python's float arithmetic gives it
    (float(k) * h, then + start: two roundings, no fma)."""
    return start + steps.astype(np.float64) * step


__all__ = ["Recording", "StreamedRecording", "grid_time"]
