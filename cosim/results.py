"""Result files: the CSV of recorded values and the run summary (JSON).

CSV form (read back by fmpy.util.read_csv with the exact column names):
    time,plant.x,plant.v,controller.mode
    0.0,0.0,1.5,1
    ...
The first line holds only the names: fmpy's read_csv takes every character of a header
field (after stripping double quotes) as the column name and parses every later line as
numbers, so units cannot go into the CSV without breaking the names. The units are written
in the summary ("columns": name, unit, type) and, for humans, in '<results>.units.csv', a
two-line CSV (names, then units; 's' for time). Reals are written with repr() (shortest
round-trip form, so identical runs give byte-identical files), Integer and Boolean values as
integers.

A run that failed writes '<stem>.incomplete.csv' instead of '<stem>.csv' (earlier complete
results of the same name stay untouched) and "complete": false in the summary.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from .stepping import Recording

SUMMARY_FILE = "summary.json"
INCOMPLETE_SUFFIX = ".incomplete"


def csv_name(results_file: str, complete: bool) -> str:
    if complete:
        return results_file
    stem, ext = os.path.splitext(results_file)
    return stem + INCOMPLETE_SUFFIX + ext


def _write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", encoding="utf-8", newline="\n") as f:
        f.write(text)
    os.replace(tmp, path)


def format_csv(rec: Recording) -> str:
    cols = [list(map(repr, rec.time.tolist()))]
    for j, typ in enumerate(rec.types):
        col = rec.values[:, j]
        if typ == "Real":
            cols.append(list(map(repr, col.tolist())))
        else:
            cols.append(list(map(str, col.astype(np.int64).tolist())))
    lines = [",".join(["time", *rec.columns])]
    lines += [",".join(row) for row in zip(*cols, strict=True)]
    return "\n".join(lines) + "\n"


def write_csv(path: Path, rec: Recording) -> None:
    _write_atomic(path, format_csv(rec))
    units = ["s"] + [u or "" for u in rec.units]
    _write_atomic(path.with_suffix(".units.csv"),
                  ",".join(["time", *rec.columns]) + "\n" + ",".join(units) + "\n")


def write_summary(path: Path, summary: dict) -> None:
    _write_atomic(path, json.dumps(summary, indent=2, sort_keys=False) + "\n")
