"""OUTDIR/inputs.json: what a sweep folder's cases ran with, the SHA-256 of each FMU file and
the --metrics function; recorded when the folder gets its first cases, checked on every resume.

A case id leaves the FMU files and --metrics out on purpose (FMU bytes differ between machines
and compilers, and a committed study must resume anywhere, sweep/fingerprint.py); without this
record a resume after an FMU rebuild would put new results beside the old ones unnoticed.
- a fresh folder (no finished case): the inputs are (re)written;
- a resume with other FMU bytes or another --metrics: refused (BadInput, exit 2), unless
  accept=True (--accept-changed): then the new inputs are recorded, the old ones kept under
  "earlier" with the number of cases finished until then;
- a folder written before this record existed (cases, no inputs.json): resumes as it did,
  nothing written (accept=True starts the record)."""

from __future__ import annotations

import hashlib
import json
import os
from pathlib import Path

from ..errors import BadInput, Issue
from ..scenario import Overrides, load_scenario

INPUTS_FILE = "inputs.json"


def sha256_of(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def current_inputs(spec) -> dict:
    """The FMU files of the spec's scenario (after --fmu) with their digests, and --metrics."""
    sc = load_scenario(spec.scenario, Overrides(fmu=dict(spec.fmus)), base_dir=spec.base_dir)
    return {"fmus": {name: {"path": str(i.path), "sha256": sha256_of(i.path)}
                     for name, i in sc.instances.items()},
            "metrics": spec.metrics}


def _read(file: Path) -> dict:
    try:
        doc = json.loads(file.read_text(encoding="utf-8"))
    except (OSError, ValueError) as e:
        raise BadInput(Issue(f"unreadable record of the sweep's inputs: {e}; move it away "
                             "to resume without the check", file=str(file))) from None
    if not (isinstance(doc, dict) and isinstance(doc.get("fmus"), dict)):
        raise BadInput(Issue("expected an object with \"fmus\"", file=str(file)))
    return doc


def _write(file: Path, doc: dict) -> None:
    tmp = file.with_name(f"{file.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(doc, indent=2) + "\n", encoding="utf-8")
    os.replace(tmp, file)


def changes(recorded: dict, now: dict, file: Path, n_records: int) -> list[Issue]:
    """One issue per instance whose FMU bytes differ, one for another --metrics."""
    issues = []
    for name, new in now["fmus"].items():
        old = recorded["fmus"].get(name)
        if isinstance(old, dict) and old.get("sha256") != new["sha256"]:
            issues.append(Issue(
                f"FMU {new['path']} is not the one this folder's {n_records} finished "
                f"case(s) ran with: SHA-256 {old.get('sha256')} recorded (from "
                f"{old.get('path')}), {new['sha256']} now", file=str(file), fmu=name))
    if "metrics" in recorded and recorded["metrics"] != now["metrics"]:
        issues.append(Issue(f"--metrics {now['metrics']} but the finished cases were measured "
                            f"with {recorded['metrics']}", file=str(file),
                            json_path="--metrics"))
    return issues


def check_inputs(outdir: Path, now: dict, n_records: int, accept: bool = False) -> None:
    """Record `now` (current_inputs) in OUTDIR/inputs.json or check it against the record;
    n_records: the records cases.jsonl holds. BadInput when a resume would mix inputs."""
    file = outdir / INPUTS_FILE
    if not file.is_file():
        if n_records == 0 or accept:
            _write(file, {**now, "earlier": []})
        return                  # a folder of before the record: resumes as it did
    recorded = _read(file)
    issues = changes(recorded, now, file, n_records)
    if issues and n_records and not accept:
        raise BadInput([*issues, Issue(
            "resuming would put results of other inputs beside the finished ones: give a "
            "new -o OUTDIR, or add --accept-changed to go on in this one (the finished cases "
            f"are kept, the new inputs recorded in {INPUTS_FILE})", file=str(file))])
    fmus = {**recorded["fmus"], **now["fmus"]}  # an instance added by an edit joins the record
    if issues and n_records:
        earlier = [*recorded.get("earlier", []),
                   {"fmus": recorded["fmus"], "metrics": recorded.get("metrics"),
                    "finished_cases": n_records}]
        _write(file, {**now, "earlier": earlier})
    elif issues or fmus != recorded["fmus"]:
        _write(file, {**recorded, **now, "fmus": fmus})
