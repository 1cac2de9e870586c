"""Findings of the paper robustness study, computed from a `cosim sweep` table.

    .venv/bin/python -m validation.sweep_findings sweeps/paper_robustness [--soft 0.01]
        [--columns all|landing|hover]

Reads OUTDIR/results.csv (one row per case) and OUTDIR/sweep.json and prints a Markdown table,
one row per grid point: the varied parameter and its value, cases, failed cases (with the
first message), landed, soft landings (touchdown speed below --soft) with the Wilson 95 %
interval of that rate, and the touchdown speed, height at the hover switch and hover ripple
(median / 95th percentile / worst).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

LABELS = {"controller.P_zmin": ("P_zmin", 1e3, "mW"),
          "controller.dT_frac": ("dT_frac = ΔT/t_run", 1.0, ""),
          "plant.amp_err": ("force (current) error amp_err", 1e2, "%"),
          "estimator.power_err": ("power error power_err", 1e2, "%")}


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    if n == 0:
        return (math.nan, math.nan)
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def _f(x) -> float:
    return float(x) if x not in ("", None) else math.nan


def findings(outdir: Path, soft: float = 0.01, columns: str = "all") -> str:
    desc = json.loads((outdir / "sweep.json").read_text())
    names = list(desc["values"])
    base = desc.get("base", {})
    with open(outdir / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    points: dict[tuple, list[dict]] = {}
    for r in rows:
        points.setdefault(tuple(r[n] for n in names), []).append(r)

    def label(key):
        diff = [(n, v) for n, v in zip(names, key, strict=True) if _f(v) != float(base[n])]
        if not diff:
            return "paper point (all at base)"
        return ", ".join(f"{LABELS.get(n, (n, 1, ''))[0]} = "
                         f"{_f(v) * LABELS.get(n, (n, 1.0, ''))[1]:g} "
                         f"{LABELS.get(n, (n, 1, ''))[2]}".rstrip() for n, v in diff)

    head = ("| point | cases | failed | landed | touchdown < "
            f"{soft * 1e3:g} mm/s (95 % CI) | touchdown speed median / p95 / max [mm/s] | "
            "switch height - z_ce median / worst [µm] | hover ripple p95 / worst [µm] |")
    keep = {"all": range(8), "landing": range(6),
            "hover": (0, 1, 2, 6, 7)}[columns]

    def pick(line: str) -> str:
        cells = line.strip("|").split(" | ")
        return "| " + " | ".join(cells[i].strip() for i in keep) + " |"

    out = [pick(head), "|" + "---|" * len(keep)]
    notes = []
    for key, rs in points.items():
        n = len(rs)
        ok = [r for r in rs if r["status"] == "ok"]
        landed = [r for r in ok if r.get("landed") == "true"]
        v = np.array([_f(r["touchdown_speed"]) for r in landed])
        k_soft = int(np.sum(v < soft))
        lo, hi = wilson(k_soft, n)
        dz = np.array([_f(r["switch_dz"]) for r in ok])
        rip = np.array([_f(r["ripple"]) for r in ok])
        dz, rip = dz[np.isfinite(dz)], rip[np.isfinite(rip)]

        def stat(x, fn, scale):
            return f"{fn(x) * scale:.2f}" if len(x) else "-"

        out.append(pick(
            f"| {label(key)} | {n} | {n - len(ok)} | {len(landed)} | "
            f"{k_soft}/{n} = {k_soft / n * 100:.0f} % ({lo * 100:.0f}-{hi * 100:.0f} %) | "
            f"{stat(v, np.median, 1e3)} / {stat(v, lambda x: np.quantile(x, .95), 1e3)} / "
            f"{stat(v, np.max, 1e3)} | "
            f"{stat(dz, np.median, 1e6)} / {stat(dz, lambda x: x[np.argmax(abs(x))], 1e6)} | "
            f"{stat(rip, lambda x: np.quantile(x, .95), 1e6)} / {stat(rip, np.max, 1e6)} |"))
        errs = sorted({r["error"] for r in rs if r["status"] != "ok"})
        if errs:
            notes.append(f"- {label(key)}: {len(rs) - len(ok)} failed: "
                         f"{errs[0].split('|')[-1].strip()}")
    return "\n".join(out + ([""] + notes if notes else [])) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("outdir", type=Path)
    ap.add_argument("--soft", type=float, default=0.01, help="soft touchdown speed [m/s]")
    ap.add_argument("--columns", choices=["all", "landing", "hover"], default="all",
                    help="the landing columns, the hover columns, or both")
    a = ap.parse_args(argv)
    sys.stdout.write(findings(a.outdir, a.soft, a.columns))
    return 0


if __name__ == "__main__":
    sys.exit(main())
