"""Scenario variants of the shipped scenarios, run through the master."""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from maglev.params import PAPER_SCENARIO

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"
PAPER_SCENARIO_FILE = SCENARIOS / "paper_takeoff_hover_landing.json"
NAIVE_SCENARIO_FILE = SCENARIOS / "naive_desired_gap.json"
FMU_FILES = {"controller": "FalseGapController.fmu", "naive": "DesiredGapController.fmu",
             "plant": "MaglevPlanarMotor.fmu", "estimator": "PowerEstimator.fmu"}
RECORD = ["plant.z", "plant.vz", "plant.v_impact", "estimator.P_z", "controller.mode"]


class MissingFMU(FileNotFoundError):
    pass


def fmu_paths(fmu_dir: Path) -> dict[str, Path]:
    paths = {k: Path(fmu_dir) / v for k, v in FMU_FILES.items()}
    missing = [str(p) for p in paths.values() if not p.is_file()]
    if missing:
        raise MissingFMU(f"missing FMU(s): {', '.join(missing)} (build them with `cosim build`)")
    return paths


def load(path: Path) -> dict:
    return json.loads(Path(path).read_text())


def paper_doc(*, z_ce=PAPER_SCENARIO.z_ce, P_zmin=PAPER_SCENARIO.P_zmin, errors=True,
              plant_seed=1, estimator_seed=2, stop=None, land=None, record=RECORD) -> dict:
    """The shipped paper scenario with the case's settings; land=None: no landing."""
    doc = copy.deepcopy(load(PAPER_SCENARIO_FILE))
    f = doc["fmus"]
    f["controller"]["parameters"].update(z_ce=z_ce, P_zmin=P_zmin)
    f["plant"]["parameters"].update(seed=plant_seed,
                                    amp_err=PAPER_SCENARIO.amp_err if errors else 0.0)
    f["estimator"]["parameters"].update(seed=estimator_seed,
                                        error_model="paper" if errors else "none",
                                        power_err=PAPER_SCENARIO.power_err)
    if stop is not None:
        doc["experiment"]["stop"] = stop
    doc["events"] = [e for e in doc["events"] if e["value"] is True]
    if land is not None:
        doc["events"].append({"time": land, "variable": "controller.levitate",
                              "value": False})
    doc["outputs"] = {"variables": list(record), "decimation": 1, "plots": []}
    return doc


def naive_doc(*, z_ce=PAPER_SCENARIO.z_ce, stop=None, z0=0.0, levitate=True) -> dict:
    """The shipped naive scenario with the case's settings (the current for z_ce)."""
    doc = copy.deepcopy(load(NAIVE_SCENARIO_FILE))
    doc["fmus"]["controller"].setdefault("parameters", {})["z_ce"] = z_ce
    doc["fmus"]["plant"].setdefault("parameters", {})["z0"] = z0
    if stop is not None:
        doc["experiment"]["stop"] = stop
    if not levitate:
        doc["events"] = []
    doc["outputs"] = {"variables": ["plant.z", "plant.vz", "plant.v_impact",
                                    "plant.contact"], "decimation": 1, "plots": []}
    return doc


def landing_time(path: Path = PAPER_SCENARIO_FILE) -> float:
    """The time of the scenario's landing command (controller.levitate set false)."""
    times = [e["time"] for e in load(path)["events"]
             if e["variable"] == "controller.levitate" and e["value"] is False]
    if len(times) != 1:
        raise ValueError(f"{path}: expected one landing command, found {len(times)}")
    return float(times[0])


def controller_doc(z_ce: float, P_zmin: float) -> dict:
    """The controller alone: its z_cf, t_run and P_zmax outputs after initialisation."""
    return {"format": "1.0",
            "fmus": {"controller": {"path": "../fmus/FalseGapController.fmu",
                                    "parameters": {"z_ce": z_ce, "P_zmin": P_zmin,
                                                   "levitate": False, "P_z": 0.0}}},
            "experiment": {"stop": 1e-5, "step": 1e-5},
            "outputs": {"variables": ["controller.z_cf", "controller.t_run",
                                      "controller.P_zmax"]}}


@dataclass
class Trace:
    """The recorded columns of one run, by variable name, and time."""

    t: np.ndarray
    columns: dict

    def __getitem__(self, name):
        return self.columns[name]


def run(doc: dict, fmus: dict[str, Path], controller: str = "controller") -> Trace:
    from cosim.api import run_scenario

    key = {"plant": "plant", "estimator": "estimator", "controller": controller}
    swap = {name: fmus[key[name]] for name in doc["fmus"]}
    res = run_scenario(doc, base_dir=SCENARIOS, fmus=swap)
    return Trace(res.time.copy(), {c: res[c].copy() for c in res.columns})
