"""The figures of a sweep: a histogram of each metric (one curve per grid point) and each
metric against each varied parameter. matplotlib is imported when drawing, not before."""

from __future__ import annotations

import os
import re
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .tables import numeric_metrics, point_key

if TYPE_CHECKING:
    from .spec import SweepSpec


def write_plots(spec: SweepSpec, rows: list[dict], outdir: Path) -> list[str]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    ok = [r for r in rows if r["status"] == "ok"]
    numeric = numeric_metrics(spec, rows)
    points = sorted({point_key(r, spec) for r in ok}, key=lambda k: tuple(map(str, k)))
    for m in numeric:
        fig, ax = plt.subplots(figsize=(6.4, 4.0))
        allv = np.array([r[m] for r in ok if r.get(m) is not None], float)
        allv = allv[np.isfinite(allv)]
        bins = np.histogram_bin_edges(allv, bins=40) if len(allv) else 10
        for key in points[:12]:
            vals = np.array([r[m] for r in ok if point_key(r, spec) == key
                             and r.get(m) is not None], float)
            vals = vals[np.isfinite(vals)]
            if len(vals):
                shown = [(v, k) for v, k in zip(spec.varies, key, strict=True)
                         if not spec.one_at_a_time or k != spec.base.get(v.name)]
                label = ", ".join(f"{v.name}={k:g}" if isinstance(k, (int, float)) else
                                  f"{v.name}={k}" for v, k in shown) or (
                                      "base" if spec.one_at_a_time else "all")
                ax.hist(vals, bins=bins, histtype="step", label=label)
        ax.set_xlabel(m)
        ax.set_ylabel("cases")
        ax.set_title(f"{m}: {len(allv)} values from {len(ok)} completed runs")
        if len(points) > 1:
            ax.legend(fontsize=6)
        name = f"hist_{_safe(m)}.png"
        fig.tight_layout()
        _save(fig, outdir / name)
        plt.close(fig)
        written.append(name)
    for v in spec.varies:
        others = [w for w in spec.varies if w is not v]
        sel = [r for r in rows if not spec.one_at_a_time
               or all(r.get(w.name) == spec.base.get(w.name) for w in others)]
        xs = sorted({r[v.name] for r in sel}, key=str)
        if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in xs):
            continue
        xs = sorted(xs)
        panels = numeric + (["success_rate"] if spec.success else [])
        fig, axes = plt.subplots(len(panels), 1, figsize=(6.4, 2.2 * len(panels) + 0.6),
                                 sharex=True, squeeze=False)
        for ax, m in zip(axes[:, 0], panels, strict=True):
            if m == "success_rate":
                rate = [np.mean([bool(r.get("success")) for r in sel if r[v.name] == x])
                        for x in xs]
                ax.plot(xs, rate, "o-")
                ax.set_ylim(-0.05, 1.05)
            else:
                for x in xs:
                    ys = np.array([r[m] for r in sel if r[v.name] == x and r["status"] == "ok"
                                   and r.get(m) is not None], float)
                    ys = ys[np.isfinite(ys)]
                    if len(ys):
                        ax.plot(np.full(len(ys), x), ys, ".", color="C0", alpha=0.3, ms=3)
                        ax.plot([x], [np.median(ys)], "s", color="C1")
            nfail = [sum(1 for r in sel if r[v.name] == x and r["status"] != "ok") for x in xs]
            if m == panels[0] and any(nfail):
                ax.set_title("failed cases: " + ", ".join(
                    f"{x:g}: {n}" for x, n in zip(xs, nfail, strict=True) if n), fontsize=8)
            ax.set_ylabel(m, fontsize=8)
            ax.grid(True, alpha=0.3)
        axes[-1, 0].set_xlabel(v.name)
        if min(xs) > 0 and max(xs) / min(xs) > 20:
            axes[-1, 0].set_xscale("log")
        fig.tight_layout()
        name = f"vs_{_safe(v.name)}.png"
        _save(fig, outdir / name)
        plt.close(fig)
        written.append(name)
    return written


def _save(fig, path: Path) -> None:
    """Under a temporary name first: a killed sweep leaves no torn PNG under the name."""
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")
    try:
        fig.savefig(tmp, dpi=100, format="png")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def _safe(name: str) -> str:
    return re.sub(r"[^\w.-]", "_", name)
