"""What a run of the API gives back: the recorded values (in memory or read back from the
results file), the run summary and the checked scenario (RunResult)."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .checks import Checked
from .errors import RunFailure
from .recording import Recording


@dataclass
class RunResult:
    """Recorded values and the run summary of one run."""

    complete: bool
    recording: Recording
    summary: dict
    checked: Checked
    outdir: Path | None = None
    files: dict[str, str] = field(default_factory=dict)
    failure: RunFailure | None = None

    @property
    def time(self) -> np.ndarray:
        return self.recording.time

    @property
    def columns(self) -> list[str]:
        return list(self.recording.columns)

    @property
    def values(self) -> np.ndarray:
        return self.recording.values

    @property
    def units(self) -> dict[str, str | None]:
        return dict(zip(self.recording.columns, self.recording.units, strict=True))

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "time":
            return self.recording.time
        return self.recording.column(self._index(name))

    def _index(self, name: str) -> int:
        try:
            return self.recording.columns.index(name)
        except ValueError:
            raise KeyError(f"{name!r} was not recorded; recorded: "
                           f"{', '.join(self.recording.columns)}") from None

    def blocks(self, names: list[str], rows: int = 1 << 16):
        """(time, {name: float64 values}) of consecutive blocks of at most `rows` rows of the
        named columns, in row order: a walk through the run in bounded memory (a streamed
        run's rows are read back from its file a block at a time, a run kept in memory is
        sliced). The values are those of result[name], row for row."""
        cols = [self._index(name) for name in names]
        for _, t, block in self.recording.chunks(cols, rows):
            yield t, {name: block[:, i] for i, name in enumerate(names)}

    def __contains__(self, name: str) -> bool:
        return name == "time" or name in self.recording.columns

    def to_structured(self) -> np.ndarray:
        """Structured array with a 'time' field and one field per column (like fmpy)."""
        dt = np.dtype([("time", np.float64)] + [(c, np.float64) for c in self.columns])
        out = np.empty(len(self.time), dtype=dt)
        out["time"] = self.time
        for j, c in enumerate(self.columns):
            out[c] = self.values[:, j]
        return out


__all__ = ["RunResult"]
