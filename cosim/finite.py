"""NaN and infinities in FMU outputs stop a run: the first non-finite value of a recorded
Real column (exact to the row) or of a connected Real output that is not recorded (seen at
the master's ticks, about every 0.25 s of wall time) becomes a NonFiniteOutput failure
naming the FMU, the variable and the time; the rows up to and including that one are kept.
Used by every run (`cosim run`, the API, each case of `cosim sweep`)."""

from __future__ import annotations

import numpy as np

from .errors import NonFiniteOutput
from .fmi import FLOAT_KINDS, FLOAT_TYPES
from .observers import Observer


def first_non_finite(values: np.ndarray, columns: list[int]) -> tuple[int, int] | None:
    """(row, column) of the first non-finite value among `columns` of a rows x columns
    array, row-major (the earliest row first, then the leftmost column), or None."""
    if not columns or values.shape[0] == 0:
        return None
    sub = values[:, columns]
    bad = ~np.isfinite(sub)
    if not bad.any():
        return None
    row = int(np.argmax(bad.any(axis=1)))
    return row, columns[int(np.argmax(bad[row]))]


class FiniteGuard(Observer):
    """Checks the rows a running Master recorded since the last check, and the connected
    Real outputs it does not record, at every tick and at the end; raises NonFiniteOutput.
    `cut`: the rows to keep (applied to the Master's rows once they are final)."""

    def __init__(self, checked):
        self.ck = checked
        self.rows = 0           # rows checked so far
        self.cut: int | None = None
        self.columns = [j for j, (_, v) in enumerate(checked.record) if v.type in FLOAT_TYPES]
        recorded = {(i, v.name) for i, v in checked.record}
        self.connected = sorted({(c.src, c.src_var.name) for c in checked.connections
                                 if c.src_var.kind in FLOAT_KINDS
                                 and (c.src, c.src_var.name) not in recorded})

    def check(self, m) -> None:
        if self.columns and not self._all_finite(m):
            self._locate(m)
        self.rows = max(self.rows, m.rows_done)
        for inst, var in self.connected:
            kind, idx = m.slot[(inst, var)]
            x = float(m.store_np[kind][idx])
            if not np.isfinite(x):
                self.cut = m.rows_done
                raise NonFiniteOutput(inst, var, 0, self.ck.time_of(m.k), m.k, [], value=x)

    def tick(self, m, k: int) -> None:
        self.check(m)

    def stepped(self, m) -> None:
        self.check(m)

    def rows_final(self, m, ended) -> None:
        try:
            if ended is not None:       # the rows up to where the FMU ended the run
                self.check(m)
        finally:
            if self.cut is not None:    # nothing after the first non-finite row
                m.rows_done = min(m.rows_done, self.cut)

    def _all_finite(self, m) -> bool:
        """True when the new rows hold no NaN or infinity in any float store: their sum,
        read in place in the ring (no copy, no temporary), is finite. False sends the rows to
        the exact search: the float stores also hold connected outputs that are not recorded,
        and a sum of large finite values can overflow."""
        first, rows, ring = self.rows, m.rows_done, m.ring
        if rows <= first:
            return True
        if rows - first > ring:         # overwritten: recording() says so
            return False
        a, b = first % ring, first % ring + rows - first
        parts = [slice(a, b)] if b <= ring else [slice(a, ring), slice(0, b - ring)]
        with np.errstate(over="ignore", invalid="ignore"):
            return all(np.isfinite(np.add.reduce(m.rec[K][part], axis=None))
                       for K in FLOAT_KINDS if K in m.rec for part in parts)

    def _locate(self, m) -> None:
        """The exact search over a copy of the new rows: raises at the first recorded
        non-finite value (earliest row, then leftmost column)."""
        rec = m.recording(first=self.rows)
        hit = first_non_finite(rec.values, self.columns)
        if hit is not None:
            row, j = hit
            inst, var = rec.columns[j].split(".", 1)
            self.cut = self.rows + row + 1
            k = int(rec.steps[row])
            raise NonFiniteOutput(inst, var, 0, float(rec.time[row]), k, [],
                                  value=float(rec.values[row, j]))


__all__ = ["FiniteGuard", "first_non_finite"]
