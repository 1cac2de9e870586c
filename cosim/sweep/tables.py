"""The tables of a sweep: one row per case (results.csv) and the aggregates per grid point
(points.csv). Both derive from cases.jsonl (the records a resume reads): one table format,
written again at the end of every run."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .spec import success_of

if TYPE_CHECKING:
    from .cases import Case
    from .spec import SweepSpec

TABLE_FILE = "results.csv"
POINTS_FILE = "points.csv"


def metric_names(records) -> list[str]:
    names: list[str] = []
    for r in records:
        for k in r.get("metrics", {}):
            if k not in names:
                names.append(k)
    return names


def table_rows(spec: SweepSpec, cases: list[Case], records: dict[str, dict]) -> list[dict]:
    recs = [records[c.id] for c in cases if c.id in records]
    mnames = metric_names(recs)
    rows = []
    for c in cases:
        r = records.get(c.id)
        if r is None:
            continue
        row: dict[str, Any] = {"case_id": c.id, "index": c.index, "group": c.group,
                               "seed_index": c.seed_index}
        for v in spec.varies:
            row[v.name] = c.params.get(v.name)
        row.update(c.seeds)
        row["status"] = r.get("status")
        s = success_of(r, spec.success)
        if s is not None:
            row["success"] = s
        m = r.get("metrics", {})
        for k in mnames:
            row[k] = m.get(k)
        row["wall_time_s"] = r.get("wall_time_s")
        row["error"] = (r.get("error") or "").replace("\n", " | ")
        rows.append(row)
    return rows


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


def write_csv_rows(path: Path, rows: list[dict]) -> None:
    import csv

    cols: list[str] = []
    for r in rows:
        for k in r:
            if k not in cols:
                cols.append(k)
    tmp = path.with_name(f"{path.name}.{os.getpid()}.tmp")   # a --report-only may run beside
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(cols)
        for r in rows:
            w.writerow([_fmt(r.get(k)) for k in cols])
    os.replace(tmp, path)


def point_key(row: dict, spec: SweepSpec) -> tuple:
    return tuple(row.get(v.name) for v in spec.varies)


def point_rows(spec: SweepSpec, rows: list[dict]) -> list[dict]:
    """Per grid point: counts, success rate, median / 5 % / 95 % / max of each metric."""
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        groups.setdefault(point_key(r, spec), []).append(r)
    numeric = numeric_metrics(spec, rows)
    out = []
    for key, rs in groups.items():
        row: dict[str, Any] = {"group": rs[0]["group"]}
        row.update({v.name: k for v, k in zip(spec.varies, key, strict=True)})
        ok = [r for r in rs if r["status"] == "ok"]
        row.update(cases=len(rs), ok=len(ok), failed=len(rs) - len(ok))
        if spec.success:
            n_s = sum(1 for r in rs if r.get("success"))
            row["successes"] = n_s
            row["success_rate"] = n_s / len(rs)
        for m in numeric:
            vals = np.array([r[m] for r in ok if r.get(m) is not None], float)
            vals = vals[np.isfinite(vals)]
            for stat, fn in (("median", np.median), ("p05", lambda x: np.quantile(x, 0.05)),
                             ("p95", lambda x: np.quantile(x, 0.95)), ("max", np.max)):
                row[f"{m}_{stat}"] = float(fn(vals)) if len(vals) else None
        fails = sorted({r["error"] for r in rs if r["status"] != "ok" and r["error"]})
        row["first_error"] = fails[0][:300] if fails else ""
        out.append(row)
    return out


def numeric_metrics(spec: SweepSpec, rows: list[dict]) -> list[str]:
    fixed = {"case_id", "index", "group", "seed_index", "status", "success", "wall_time_s",
             "error", *(v.name for v in spec.varies), *spec.seed_params}
    names = []
    for r in rows:
        for k, v in r.items():
            if k in fixed or k in names:
                continue
            if isinstance(v, (int, float)) and not isinstance(v, bool):
                names.append(k)
    return names
