"""One figure per plot of the scenario (matplotlib's Agg canvas, no pyplot: works headless).

A plot shows its series in their display units, with what cosim/plotspec.py resolved from the
scenario: reference lines and bands, markers at the plot events (value changes of a recorded
variable, moved by recorded values), an offset (value - parameter), named integer levels (y
ticks and shaded spans), a time unit per panel, and a caption naming the scenario, the
parameters it names and the command line's changes. One extra panel per zoom window comes
below the whole run. A panel of more than POINTS rows is drawn from each bucket's extremes,
read from the recording in blocks (a run streamed to its file is read back from it).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .fmu import FLOAT_TYPES
from .plotspec import PlotSpec, View
from .results import marked, staged

MARKER_COLORS = ("C3", "C2", "C4", "C1", "C6", "C8", "C9", "C5", "C7")   # by plot event
LEVEL_COLORS = ("#b3cde3", "#ccebc5", "#fed9a6", "#decbe4", "#fbb4ae", "#e5d8bd", "#fddaec")
REFERENCE_COLOR = "0.35"
WIDTH, AXES_H, GAP_H, TOP_H, BOTTOM_H = 10.0, 2.3, 0.85, 0.8, 0.55   # inches
LEGEND_AT = 0.75          # the axes end here; the legend takes the figure's right part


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


class _Changes:
    """The rows at which a column's value differs from the row before: their times, new
    values and the `extra` columns' values there (fed block by block, like a _Panel)."""

    def __init__(self, columns: list[int]):
        self.columns = columns           # [the watched column, *extra columns]
        self.first = self.prev = None
        self.parts: list[tuple[np.ndarray, np.ndarray]] = []

    def feed(self, a: int, t: np.ndarray, block: np.ndarray) -> None:
        if not len(t):
            return
        v = block[:, 0]
        if self.first is None:
            self.first = self.prev = v[0]
        k = np.nonzero(v != np.concatenate([[self.prev], v[:-1]]))[0]
        self.parts.append((t[k], block[k]))
        self.prev = v[-1]

    def result(self) -> tuple[np.ndarray, np.ndarray]:
        """(times, rows: [new value, *extra values])."""
        if not self.parts:
            return np.zeros(0), np.zeros((0, len(self.columns)))
        return (np.concatenate([t for t, _ in self.parts]),
                np.concatenate([x for _, x in self.parts]))


@dataclass
class _Rows:
    """What a plot reads of the recording: its panels and the value changes it marks."""

    panels: list[_Panel]
    changes: dict[tuple, _Changes]      # (variable, *extra variables) -> its changes


def _watched(p: PlotSpec) -> list[tuple]:
    keys = [(e.variable, *(a for a, _ in e.after)) for e in p.marker_events
            if e.event is None]
    if p.ticks and len(p.series) == 1:        # named levels: shaded stretches of each
        keys.append((p.series[0].variable,))
    return list(dict.fromkeys(keys))


def _read(plots: list[PlotSpec], rec, index: dict) -> list[_Rows]:
    """Per plot, its panels (the whole run, then each zoom window) and value changes, filled
    in one pass over the recording's rows."""
    n = rec.n_rows
    out, needed = [], []
    for p in plots:
        cols = [index[s.variable] for s in p.series]
        panels = [_Panel(0, n, cols)]
        for w in p.zoom:           # the rows inside the window and one beyond each end
            lo, hi = rec.rows_before(w.start), rec.rows_before(w.stop)
            panels.append(_Panel(max(lo - 1, 0), min(hi + 1, n), cols))
        changes = {key: _Changes([index[v] for v in key]) for key in _watched(p)}
        for reader in (*panels, *changes.values()):
            needed.extend(c for c in reader.columns if c not in needed)
        out.append(_Rows(panels, changes))
    where = {c: i for i, c in enumerate(needed)}
    for a, t, block in rec.chunks(needed):
        for rows in out:
            for reader in (*rows.panels, *rows.changes.values()):
                reader.feed(a, t, block[:, [where[c] for c in reader.columns]])
    return out


def event_times(p: PlotSpec, rows: _Rows) -> dict[str, np.ndarray]:
    """Each marker event's times [s]."""
    out = {}
    for e in p.marker_events:
        if e.event is not None:               # the scenario's timed events
            out[e.name] = np.asarray(e.times, dtype=np.float64)
            continue
        t, x = rows.changes[(e.variable, *(a for a, _ in e.after))].result()
        if e.becomes is not None:
            keep = np.isin(x[:, 0], np.asarray(e.becomes, dtype=np.float64))
            t, x = t[keep], x[keep]
        shift = sum((scale * x[:, j + 1] for j, (_, scale) in enumerate(e.after)),
                    np.zeros(len(t)))
        out[e.name] = t + shift
    return out


def _spans(p: PlotSpec, rows: _Rows, rec) -> list[tuple[float, float, int]]:
    """(start, end, level) of each stretch of the one series of a plot with named levels."""
    key = (p.series[0].variable,)
    if key not in rows.changes or rows.changes[key].first is None:
        return []
    t, x = rows.changes[key].result()
    starts = np.concatenate([[rec.time[0]], t])
    ends = np.concatenate([t, [rec.time[-1]]])
    values = np.concatenate([[rows.changes[key].first], x[:, 0]])
    return [(a, b, int(v)) for a, b, v in zip(starts, ends, values, strict=True)]


def _unit(p: PlotSpec, view: View, i: int, rec, index: dict) -> str | None:
    s = p.series[i]
    return view.unit or s.unit or rec.units[index[s.variable]]


def _label(p: PlotSpec, i: int, unit: str | None) -> str:
    s = p.series[i]
    name = s.label or s.variable
    return f"{name} [{unit}]" if unit else name


def _ylabel(p: PlotSpec, view: View, units: list[str | None]) -> str | None:
    if view.ylabel:
        return view.ylabel
    shown = set(units)
    unit = f" [{shown.pop()}]" if len(shown) == 1 and None not in shown else ""
    if view.offset is not None:
        return f"value - {view.offset}{unit}"
    return unit.strip() or None


def _ylim(seen: list[float], refs: list[float]) -> tuple[float, float]:
    """The shown values' range, widened by the references near it (within twice its span;
    a far one, z_ce over a touchdown, would flatten the data), plus a margin."""
    lo, hi = min(seen), max(seen)
    span = hi - lo
    near = [y for y in refs if lo - 2 * span <= y <= hi + 2 * span]
    lo, hi = min([lo, *near]), max([hi, *near])
    pad = 0.05 * (hi - lo) if hi > lo else max(0.05 * abs(hi), 0.5)
    return lo - pad, hi + pad


def _draw(ax, p: PlotSpec, view: View, panel: _Panel, rec, index: dict, xlim, times,
          spans, first: bool) -> None:
    ts = view.time_scale
    lo, hi = xlim
    units, seen = [], []          # the display units; the shown values' range in the panel
    for i, s in enumerate(p.series):
        j = index[s.variable]
        unit = _unit(p, view, i, rec, index)
        units.append(unit)
        t, y = panel.series(i)
        y = view.scales[i] * (y - view.offset_value)
        inside = y[(t >= lo) & (t <= hi)]
        if len(inside):
            seen += [float(inside.min()), float(inside.max())]
        ax.plot(t * ts, y, label=_label(p, i, unit) if first else "_series",
                drawstyle="steps-post" if rec.types[j] not in FLOAT_TYPES else "default")
    for a, b, level in spans:
        if b >= lo and a <= hi:
            k = sorted(p.ticks).index(level) if level in p.ticks else -1
            ax.axvspan(a * ts, b * ts, color=LEVEL_COLORS[k % len(LEVEL_COLORS)]
                       if k >= 0 else "0.85", alpha=0.6, lw=0,
                       label=p.ticks.get(level, str(level)))
    refs: list[float] = []
    for r in p.references:
        if r.resolved is None or (r.half_width is not None and r.resolved_half is None):
            continue
        if r.half_width is None:
            y = view.shown(r.resolved)
            refs.append(y)
            ax.axhline(y, color=REFERENCE_COLOR, ls=":", lw=1.2, label=r.label or f"{r.value}")
        else:
            a, b = sorted((view.shown(r.resolved - r.resolved_half),
                           view.shown(r.resolved + r.resolved_half)))
            refs += [a, b]
            ax.axhspan(a, b, color=REFERENCE_COLOR, alpha=0.12, lw=0,
                       label=r.label or f"{r.value} +- {r.half_width}")
    for e in p.marker_events:
        k = p.events.index(e)          # one colour per event in every plot
        for tm in times[e.name]:
            if lo <= tm <= hi:
                ax.axvline(tm * ts, color=MARKER_COLORS[k % len(MARKER_COLORS)], ls="--",
                           lw=1.0, alpha=0.85, label=e.name)
    ax.set_xlim(lo * ts, hi * ts)
    if view.ylim is not None:
        ax.set_ylim(*sorted((view.shown(view.ylim[0]), view.shown(view.ylim[1]))))
    elif seen:
        ax.set_ylim(*_ylim(seen, refs))
    if p.ticks:
        ax.set_yticks(sorted(p.ticks))
        ax.set_yticklabels([p.ticks[k] for k in sorted(p.ticks)])
    ylabel = _ylabel(p, view, units)
    if ylabel:
        ax.set_ylabel(ylabel)
    unit = view.time_unit or "s"
    ax.set_xlabel(f"time [{unit}]")
    ax.grid(True, alpha=0.3)


def _legend(fig, axes) -> None:
    """One legend for the figure, each label once (series, levels, references, markers)."""
    seen: dict[str, object] = {}
    for ax in axes:
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            seen.setdefault(label, h)
    if seen:
        axes[0].legend(list(seen.values()), list(seen), loc="upper left", fontsize="small",
                       bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)


def figure(p: PlotSpec, rec, complete: bool = True, rows: _Rows | None = None,
           index: dict | None = None):
    """The plot's matplotlib Figure (Agg canvas): the whole run, then each zoom window."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    index = index if index is not None else {c: j for j, c in enumerate(rec.columns)}
    rows = rows if rows is not None else _read([p], rec, index)[0]
    panels = rows.panels
    n = 1 + len(p.zoom)
    height = TOP_H + n * AXES_H + (n - 1) * GAP_H + BOTTOM_H
    fig = Figure(figsize=(WIDTH, height), dpi=100)
    FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.1, right=LEGEND_AT, top=1 - TOP_H / height,
                        bottom=BOTTOM_H / height, hspace=GAP_H / AXES_H)
    axes = fig.subplots(n, 1, squeeze=False)[:, 0]
    times = event_times(p, rows)
    spans = _spans(p, rows, rec)
    run = (float(rec.time[0]), float(rec.time[-1])) if rec.n_rows else (0.0, 1.0)
    _draw(axes[0], p, p.view, panels[0], rec, index, run, times, spans, True)
    title = p.title or ", ".join(p.variables)
    axes[0].set_title(title if complete else f"{title} (incomplete run)")
    for ax, w, panel in zip(axes[1:], p.zoom, panels[1:], strict=True):
        _draw(ax, p, w.view, panel, rec, index, (w.start, w.stop), times, spans, False)
        ts, unit = w.view.time_scale, w.view.time_unit or "s"
        ax.set_title(w.title or f"{w.start * ts:g} .. {w.stop * ts:g} {unit}",
                     fontsize="medium")
    if p.caption:
        fig.suptitle(p.caption, x=0.1, ha="left", fontsize="small", color="0.3")
    _legend(fig, axes)
    return fig


class _Quiet:
    def set_postfix_str(self, s): pass

    def update(self, n=1): pass

    def close(self): pass


def plot_progress(total: int, enabled: bool):
    """'plots: 2/6 speed.png' on stderr while the plots are drawn (a terminal's progress)."""
    if not enabled or not total:
        return _Quiet()
    from tqdm import tqdm

    return tqdm(total=total, desc="plots", unit="plot", file=sys.stderr, leave=False,
                dynamic_ncols=True, bar_format="{desc}: {n_fmt}/{total_fmt} {postfix}")


def write_plots(outdir: Path, plots: list[PlotSpec], rec, complete: bool,
                progress=None) -> list[str]:
    """Draw and save each plot (under its staged name: the caller renames it; never a torn
    PNG). rec: a Recording or a StreamedRecording (read back in blocks: bounded memory).
    progress: a plot_progress bar, advanced once per plot."""
    if not plots:
        return []
    bar = progress if progress is not None else _Quiet()
    written = []
    index = {c: j for j, c in enumerate(rec.columns)}
    for p, rows in zip(plots, _read(plots, rec, index), strict=True):
        bar.set_postfix_str(p.file)
        fig = figure(p, rec, complete, rows, index)
        name = marked(p.file, complete)             # never over a complete run's plot
        path = outdir / name
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(staged(path), format=path.suffix[1:] or "png")
        written.append(name)
        bar.update(1)
    return written
