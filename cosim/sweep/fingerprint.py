"""What a case id hashes of the scenario: its results form, not its bytes.

A case id (cases.case_id) hashes the sweep's fingerprint: the scenario, the fixed overrides,
the case's parameters and seeds. The scenario enters as the SHA-256 of its *results form*:
the document parsed (so that spacing, key order and number spelling do not count) with
what cannot change a recorded value or a metric left out:

- the top-level `description`;
- the plot section (`outputs.plots`, `outputs.plot_events`, `outputs.plot_parameters`),
  except the variables it makes the run record (a plotted or marked variable joins the
  recording, so a metric may read it): those stay, in the order the recording takes them.

Everything else stays (a parameter, an event, the recorded variables, the decimation, the
results file's name, the scenario's own metrics function): an edit there reruns the cases.
An SSP package enters by its bytes.

Sweeps of cosim before this rule (2026-12-18) hashed the scenario file's bytes
(`legacy_fingerprint`); a resume still finds their records by that id (run.py migrates
them: it appends each under its new id once).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

PLOT_KEYS = ("plots", "plot_events", "plot_parameters")
LEFT_OUT = ("description",)


def _canon(obj) -> str:
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False)


def plot_records(outputs: dict) -> list[str]:
    """The variables the plot section makes a run record, first mention first (the order
    cosim.checks adds them in: plotted series, then the markers' variables)."""
    names: list[str] = []

    def add(name) -> None:
        if isinstance(name, str) and name not in names:
            names.append(name)

    for p in outputs.get("plots") or ():
        for s in (p.get("variables") or ()) if isinstance(p, dict) else ():
            add(s.get("variable") if isinstance(s, dict) else s)
    for e in outputs.get("plot_events") or ():
        if isinstance(e, dict):
            add(e.get("variable"))
            for a in e.get("after") or ():
                add(a.get("variable") if isinstance(a, dict) else None)
    return names


def results_form(doc: dict) -> dict:
    """The scenario document with what cannot change results left out (module doc)."""
    form = {k: v for k, v in doc.items() if k not in LEFT_OUT}
    outputs = form.get("outputs")
    if isinstance(outputs, dict) and any(k in outputs for k in PLOT_KEYS):
        kept = {k: v for k, v in outputs.items() if k not in PLOT_KEYS}
        kept["plot_records"] = plot_records(outputs)
        form["outputs"] = kept
    return form


def scenario_digest(path: Path) -> str:
    """SHA-256 of the scenario's results form (of its bytes for an SSP package)."""
    from ..scenario import parse_json

    raw = Path(path).read_bytes()
    if Path(path).suffix.lower() == ".ssp":
        return hashlib.sha256(raw).hexdigest()
    doc = parse_json(raw, str(path))
    if not isinstance(doc, dict):          # not a scenario: the checks say why
        return hashlib.sha256(raw).hexdigest()
    return hashlib.sha256(_canon(results_form(doc)).encode()).hexdigest()


def fingerprint(scenario: Path, overrides: dict) -> dict:
    """What every case id of a sweep hashes besides the case's own values."""
    return {"scenario_results_sha256": scenario_digest(scenario), **overrides}


def legacy_fingerprint(scenario: Path, overrides: dict) -> dict:
    """The fingerprint of sweeps before the results form: the scenario file's bytes."""
    return {"scenario_sha256": hashlib.sha256(Path(scenario).read_bytes()).hexdigest(),
            **overrides}


__all__ = ["PLOT_KEYS", "LEFT_OUT", "plot_records", "results_form", "scenario_digest",
           "fingerprint", "legacy_fingerprint"]
