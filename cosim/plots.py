"""One PNG per plot of the scenario (matplotlib, Agg backend: works headless)."""

from __future__ import annotations

from pathlib import Path

from .results import marked
from .scenario import PlotSpec
from .stepping import Recording


def write_plots(outdir: Path, plots: list[PlotSpec], rec: Recording, complete: bool) -> list[str]:
    if not plots:
        return []
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    written = []
    index = {c: j for j, c in enumerate(rec.columns)}
    for p in plots:
        fig, ax = plt.subplots(figsize=(8, 4.5), dpi=100)
        for name in p.variables:
            j = index[name]
            unit = rec.units[j]
            ax.plot(rec.time, rec.values[:, j], label=f"{name} [{unit}]" if unit else name,
                    drawstyle="steps-post" if rec.types[j] != "Real" else "default")
        title = p.title or ", ".join(p.variables)
        ax.set_title(title if complete else f"{title} (incomplete run)")
        ax.set_xlabel("time [s]")
        if p.ylabel:
            ax.set_ylabel(p.ylabel)
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
        fig.tight_layout()
        name = marked(p.file, complete)             # never over a complete run's plot
        path = outdir / name
        path.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(path)
        plt.close(fig)
        written.append(name)
    return written
