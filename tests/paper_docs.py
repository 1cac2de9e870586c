"""The shipped paper scenario, shortened for the tests that compare hosts, loops and
flavours: one builder instead of one per test module."""

from __future__ import annotations

import json
from pathlib import Path

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
INSTANCES = (("controller", "FalseGapController"), ("plant", "MaglevPlanarMotor"),
             ("estimator", "PowerEstimator"))


def short_paper(fmus: dict, stop: float = 0.2, land: float = 0.1, algorithm: str = "jacobi",
                errors: bool = True, outputs: dict | None = None, probe=None) -> dict:
    """The paper scenario to `stop` s with the landing command at `land` s, on the FMUs of
    `fmus` (model name -> .fmu path). errors=False turns the random errors off; outputs
    replaces the outputs section (default: the scenario's variables, no plots); probe =
    (Recorder FMU, file) adds a Recorder fed by plant.z, stepped last."""
    doc = json.loads((SCENARIOS / "paper_takeoff_hover_landing.json").read_text())
    doc["experiment"].update(stop=stop, algorithm=algorithm)
    doc["events"][1]["time"] = land
    doc["outputs"] = outputs if outputs is not None else {**doc["outputs"], "plots": []}
    if not errors:
        doc["fmus"]["plant"]["parameters"]["amp_err"] = 0.0
        doc["fmus"]["estimator"]["parameters"]["error_model"] = "none"
    for inst, model in INSTANCES:
        doc["fmus"][inst]["path"] = str(fmus[model])
    if probe is not None:
        recorder_fmu, record_file = probe
        doc["fmus"]["probe"] = {"path": str(recorder_fmu),
                                "parameters": {"file": str(record_file)}}
        doc["connections"].append({"from": "plant.z", "to": "probe.u"})
        doc["experiment"]["order"].append("probe")
    return doc
