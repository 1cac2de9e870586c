"""The results file OUTDIR/cases.jsonl: one JSON record per finished case, appended, flushed
and fsynced at once; read back on resume, a torn last line (killed writer) dropped and cut;
records of an older sweep found by their legacy case ids (match_records)."""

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


def match_records(cases, done: dict[str, dict]) -> tuple[dict[str, dict], list[dict]]:
    """The records of `cases` in `done` (read_records) by case id, and those found only
    under a case's legacy id (an older sweep's, sweep/fingerprint.py), each re-keyed to the
    new id with "legacy_id" beside it: the records to append once (migrate)."""
    records: dict[str, dict] = {}
    migrated: list[dict] = []
    for c in cases:
        rec = done.get(c.id)
        if rec is None and c.legacy_id is not None and c.legacy_id in done:
            rec = {**done[c.legacy_id], "id": c.id, "legacy_id": c.legacy_id}
            migrated.append(rec)
        if rec is not None:
            records[c.id] = rec
    return records, migrated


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
    """cases.jsonl opened for appending whole records: a record that cannot be written (a
    full disk) is cut off again and the error raised, so the file holds whole lines only."""

    def __init__(self, path: Path):
        path.parent.mkdir(parents=True, exist_ok=True)
        _repair_tail(path)
        self.path = path
        self.fd = os.open(path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
        self.lock = threading.Lock()

    def write(self, rec: dict) -> None:
        data = memoryview((json.dumps(rec) + "\n").encode("utf-8"))
        with self.lock:
            size = os.fstat(self.fd).st_size
            try:
                while data:
                    data = data[os.write(self.fd, data):]
                os.fsync(self.fd)
            except OSError as e:
                try:
                    os.ftruncate(self.fd, size)
                except OSError:
                    pass        # then read_records drops the torn line on resume
                raise OSError(e.errno, e.strerror, str(self.path)) from None

    def close(self) -> None:
        if self.fd >= 0:
            os.close(self.fd)
            self.fd = -1
