"""The results file OUTDIR/cases.jsonl: one JSON record per finished case, appended, flushed
and fsynced at once; read back on resume, a torn last line (killed writer) dropped and cut."""

from __future__ import annotations

import json
import os
import threading
from pathlib import Path

CASES_FILE = "cases.jsonl"


def read_records(path: Path) -> dict[str, dict]:
    """Finished cases of cases.jsonl by id; a torn last line (killed writer) is dropped."""
    done: dict[str, dict] = {}
    if not path.is_file():
        return done
    with open(path, encoding="utf-8") as f:
        for line in f:
            line = line.strip()
            if not line:
                continue
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue
            if isinstance(rec, dict) and "id" in rec:
                done[rec["id"]] = rec
    return done


def _repair_tail(path: Path) -> None:
    """Cut a torn last line so that appended records start on a fresh line."""
    if not path.is_file() or path.stat().st_size == 0:
        return
    with open(path, "rb+") as f:
        f.seek(-1, os.SEEK_END)
        if f.read(1) == b"\n":
            return
        data = f.seek(0) or f.read()
        cut = data.rfind(b"\n") + 1
        f.truncate(cut)


class Appender:
    def __init__(self, path: Path):
        path.parent.mkdir(parents=True, exist_ok=True)
        _repair_tail(path)
        self.f = open(path, "a", encoding="utf-8")  # noqa: SIM115
        self.lock = threading.Lock()

    def write(self, rec: dict) -> None:
        line = json.dumps(rec) + "\n"
        with self.lock:
            self.f.write(line)
            self.f.flush()
            os.fsync(self.f.fileno())

    def close(self) -> None:
        self.f.close()
