"""One PNG per plot of the scenario (matplotlib, Agg backend: works headless).

A plot shows its series in their display units (scale from the checks: mm for m, ...), an
Integer or Boolean axis with named values (`ticks`), and one extra panel per zoom window
below the whole run.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .fmu import FLOAT_TYPES
from .results import marked, staged
from .scenario import PlotSpec
from .stepping import Recording


def _label(series, unit: str | None) -> str:
    shown = series.unit or unit
    name = series.label or series.variable
    return f"{name} [{shown}]" if shown else name


def _ylabel(p: PlotSpec, units: list[str | None]) -> str | None:
    if p.ylabel:
        return p.ylabel
    shown = {s.unit or u for s, u in zip(p.series, units, strict=True)}
    return f"[{shown.pop()}]" if len(shown) == 1 and None not in shown else None


def _draw(ax, p: PlotSpec, rec: Recording, index: dict, window=None) -> None:
    t = rec.time
    sel = slice(None)
    if window is not None:
        lo, hi = np.searchsorted(t, [window.start, window.stop], side="left")
        sel = slice(max(lo - 1, 0), min(hi + 1, len(t)))
    units = []
    for s in p.series:
        j = index[s.variable]
        units.append(rec.units[j])
        y = rec.values[sel, j] * (s.scale if s.scale is not None else 1.0)
        ax.plot(t[sel], y, label=_label(s, rec.units[j]),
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


def write_plots(outdir: Path, plots: list[PlotSpec], rec: Recording, complete: bool) -> list[str]:
    """Draw each plot into staged(outdir / its file name, marked when incomplete); returns
    the names (the caller renames the staged files to them)."""
    if not plots:
        return []
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    written = []
    index = {c: j for j, c in enumerate(rec.columns)}
    for p in plots:
        rows = 1 + len(p.zoom)
        fig, axes = plt.subplots(rows, 1, figsize=(8, 3.2 + 2.6 * rows), dpi=100,
                                 squeeze=False)
        axes = axes[:, 0]
        _draw(axes[0], p, rec, index)
        title = p.title or ", ".join(p.variables)
        axes[0].set_title(title if complete else f"{title} (incomplete run)")
        axes[0].legend(loc="best", fontsize="small")
        for ax, w in zip(axes[1:], p.zoom, strict=True):
            _draw(ax, p, rec, index, w)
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
