"""One PNG per plot of the scenario (matplotlib, Agg backend: works headless).

A plot shows its series in their display units (scale from the checks: mm for m, ...), an
Integer or Boolean axis with named values (`ticks`), and one extra panel per zoom window
below the whole run. A panel of more than POINTS rows is drawn from each bucket's extremes,
read from the recording in blocks (a run streamed to its file is read back from it).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .fmu import FLOAT_TYPES
from .results import marked, staged
from .scenario import PlotSpec


def _label(series, unit: str | None) -> str:
    shown = series.unit or unit
    name = series.label or series.variable
    return f"{name} [{shown}]" if shown else name


def _ylabel(p: PlotSpec, units: list[str | None]) -> str | None:
    if p.ylabel:
        return p.ylabel
    shown = {s.unit or u for s, u in zip(p.series, units, strict=True)}
    return f"[{shown.pop()}]" if len(shown) == 1 and None not in shown else None


POINTS = 2000   # buckets per panel: more rows than this are drawn by each bucket's extremes


class _Panel:
    """What one axes draws of its rows [lo, hi): every row, or, with more than POINTS
    rows, each bucket's first, lowest, highest and last point (the line a screen shows of
    all of them), built from blocks of rows so that a run of any length costs the same."""

    def __init__(self, lo: int, hi: int, columns: list[int]):
        self.lo, self.hi, self.columns = lo, hi, columns
        self.bucket = max(1, -(-(hi - lo) // POINTS))
        self.parts: list[tuple[np.ndarray, np.ndarray]] = []   # (time, rows x columns)
        self.carry: tuple[np.ndarray, np.ndarray] | None = None  # an unfinished bucket

    def feed(self, a: int, t: np.ndarray, block: np.ndarray) -> None:
        """Rows a .. a + len(t) - 1 (block: their values, one column per self.columns)."""
        i, j = max(self.lo - a, 0), min(self.hi - a, len(t))
        if i >= j:
            return
        t, v = t[i:j], block[i:j]
        if self.bucket == 1:
            self.parts.append((t, v.copy()))
            return
        if self.carry is not None:
            t, v = np.concatenate([self.carry[0], t]), np.concatenate([self.carry[1], v])
        full = len(t) // self.bucket * self.bucket
        self.carry = (t[full:], v[full:]) if full < len(t) else None
        if full:
            self._reduce(t[:full], v[:full], self.bucket)

    def _reduce(self, t: np.ndarray, v: np.ndarray, size: int) -> None:
        nb, nc = len(t) // size, v.shape[1]
        vb = v.reshape(nb, size, nc)
        pick = np.sort(np.stack([np.zeros((nb, nc), dtype=np.intp), vb.argmin(axis=1),
                                 vb.argmax(axis=1), np.full((nb, nc), size - 1)], axis=1),
                       axis=1)                                   # nb x 4 x columns
        rows = (np.arange(nb)[:, None, None] * size + pick).reshape(nb * 4, nc)
        self.parts.append((t[rows], np.take_along_axis(v, rows, axis=0)))

    def series(self, i: int) -> tuple[np.ndarray, np.ndarray]:
        """(time, values) of the panel's i-th column."""
        if self.carry is not None:
            self._reduce(*self.carry, len(self.carry[0]))
            self.carry = None
        if not self.parts:
            return np.zeros(0), np.zeros(0)
        ts = [t if t.ndim == 1 else t[:, i] for t, _ in self.parts]
        return np.concatenate(ts), np.concatenate([v[:, i] for _, v in self.parts])


def _panels(plots: list[PlotSpec], rec, index: dict) -> list[list[_Panel]]:
    """Per plot, its panels (the whole run, then each zoom window), filled in one pass over
    the recording's rows."""
    n = rec.n_rows
    out, needed = [], []
    for p in plots:
        cols = [index[s.variable] for s in p.series]
        needed.extend(c for c in cols if c not in needed)
        panels = [_Panel(0, n, cols)]
        for w in p.zoom:           # the rows inside the window and one beyond each end
            lo, hi = rec.rows_before(w.start), rec.rows_before(w.stop)
            panels.append(_Panel(max(lo - 1, 0), min(hi + 1, n), cols))
        out.append(panels)
    where = {c: i for i, c in enumerate(needed)}
    for a, t, block in rec.chunks(needed):
        for panels in out:
            for panel in panels:
                panel.feed(a, t, block[:, [where[c] for c in panel.columns]])
    return out


def _draw(ax, p: PlotSpec, rec, index: dict, panel: _Panel, window=None) -> None:
    units = []
    for i, s in enumerate(p.series):
        j = index[s.variable]
        units.append(rec.units[j])
        t, y = panel.series(i)
        y = y * (s.scale if s.scale is not None else 1.0)
        ax.plot(t, y, label=_label(s, rec.units[j]),
                drawstyle="steps-post" if rec.types[j] not in FLOAT_TYPES else "default")
    if window is not None:
        ax.set_xlim(window.start, window.stop)
    if p.ticks:
        ax.set_yticks(sorted(p.ticks))
        ax.set_yticklabels([p.ticks[k] for k in sorted(p.ticks)])
    ylabel = _ylabel(p, units)
    if ylabel:
        ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)


def write_plots(outdir: Path, plots: list[PlotSpec], rec, complete: bool) -> list[str]:
    """rec: a Recording or a StreamedRecording (read back in blocks: bounded memory)."""
    if not plots:
        return []
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    written = []
    index = {c: j for j, c in enumerate(rec.columns)}
    for p, panels in zip(plots, _panels(plots, rec, index), strict=True):
        rows = 1 + len(p.zoom)
        fig, axes = plt.subplots(rows, 1, figsize=(8, 3.2 + 2.6 * rows), dpi=100,
                                 squeeze=False)
        axes = axes[:, 0]
        _draw(axes[0], p, rec, index, panels[0])
        title = p.title or ", ".join(p.variables)
        axes[0].set_title(title if complete else f"{title} (incomplete run)")
        axes[0].legend(loc="best", fontsize="small")
        for ax, w, panel in zip(axes[1:], p.zoom, panels[1:], strict=True):
            _draw(ax, p, rec, index, panel, w)
            ax.set_title(w.title or f"{w.start:g} .. {w.stop:g} s", fontsize="medium")
        axes[-1].set_xlabel("time [s]")
        fig.tight_layout()
        name = marked(p.file, complete)             # never over a complete run's plot
        path = outdir / name
        path.parent.mkdir(parents=True, exist_ok=True)
        try:        # under its staged name: the caller renames it (never a torn PNG)
            fig.savefig(staged(path), format=path.suffix[1:] or "png")
        finally:
            plt.close(fig)
        written.append(name)
    return written
