"""One source for each fact: the shipped scenarios and sweeps keep their values explicit (users
read them), and this checks them against the sources (maglev.params through the FMUs' start
values in models.interface), so that neither can drift from the other silently."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from maglev.params import PAPER, PAPER_SCENARIO
from maglev.strategy import run_time
from models.interface import INTERFACES

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = sorted(p for p in (ROOT / "scenarios").glob("*.json")
                   if not p.name.endswith(".sweep.json"))
SIDECARS = sorted((ROOT / "scenarios").glob("*.sweep.json"))
SWEEPS = sorted((ROOT / "sweeps").glob("*/sweep.json"))

# FMU variable -> the PaperScenario field its start value is
PAPER_FACTS = {
    ("FalseGapController", "z_ce"): "z_ce",
    ("FalseGapController", "P_zmin"): "P_zmin",
    ("FalseGapController", "dT_frac"): "dT_frac",
    ("FalseGapController", "t_c"): "t_c",
    ("FalseGapController", "power_err"): "power_err",
    ("DesiredGapController", "z_ce"): "z_ce",
    ("PowerEstimator", "power_err"): "power_err",
    ("MaglevPlanarMotor", "amp_err"): "amp_err",
}
REALISTIC = "issue 14's realistic uncertainty, all at once (docs/observer.md)"
# values a shipped scenario sets on purpose away from the start value, and why
DELIBERATE = {
    ("naive_desired_gap.json", "plant", "amp_err"): (0.0, "Fig 3 is error-free"),
    ("naive_desired_gap.json", "estimator", "error_model"): ("none", "Fig 3 is error-free"),
    **{("observer_realistic_uncertainty.json", inst, name): (value, REALISTIC) for inst, name, value
       in (("plant", "amplifier", "current_loop"), ("plant", "L_coil", 1.5e-3),
           ("plant", "M_adjacent", -0.281e-3), ("plant", "M_outer", -0.0379e-3),
           ("plant", "noise_rms", 1.5e-4), ("plant", "thermal", True),
           ("controller", "adc_bits", 16), ("controller", "adc_noise", 1.0))},
    # the comparison set (docs/observer.md): the realistic set at one corner, for both
    **{(f"compare_realistic_{ctl}.json", inst, name): (value, f"{REALISTIC}, at one corner")
       for ctl, extra in (("observer", (("controller", "adc_bits", 16),
                                        ("controller", "adc_noise", 1.0))),
                          ("false_gap", (("estimator", "error_model", "adc"),
                                         ("estimator", "adc_noise_u", 1.0),
                                         ("estimator", "adc_noise_i", 1.0))))
       for inst, name, value in (
           ("plant", "amplifier", "current_loop"), ("plant", "L_coil", 1.5e-3),
           ("plant", "M_adjacent", -0.281e-3), ("plant", "M_outer", -0.0379e-3),
           ("plant", "noise_rms", 1.5e-4), ("plant", "thermal", True),
           ("plant", "K_f0", -4.7369), ("plant", "T_coil0", 298.15), *extra)},
}
FREE = {"seed"}       # free choices: any value


def _start(fmu: str, name: str):
    var = {v.name: v for v in INTERFACES[fmu].variables}.get(name)
    assert var is not None, f"{fmu} has no variable {name!r}"
    return var.start


def _instances(doc: dict) -> dict[str, tuple[str, dict]]:
    """instance -> (interface name, parameters) for the project's own FMUs."""
    out = {}
    for inst, spec in doc["fmus"].items():
        fmu = Path(spec["path"]).stem
        assert fmu in INTERFACES, f"instance {inst}: {spec['path']} is not a project FMU"
        out[inst] = (fmu, spec.get("parameters", {}))
    return out


def _load(path: Path) -> dict:
    return json.loads(path.read_text())


@pytest.mark.parametrize(("fmu", "name"), sorted(PAPER_FACTS))
def test_fmu_start_values_are_the_paper_scenario(fmu, name):
    assert _start(fmu, name) == getattr(PAPER_SCENARIO, PAPER_FACTS[(fmu, name)])


def test_fmu_step_and_plant_parameters_are_the_paper_values():
    assert all(i.step_size == PAPER_SCENARIO.dt for i in INTERFACES.values())
    for name in ("tau", "K_f0", "m", "g", "R", "n_turns"):
        assert _start("MaglevPlanarMotor", name) == getattr(PAPER, name)


@pytest.mark.parametrize("path", SCENARIOS, ids=lambda p: p.name)
def test_scenario_values_are_the_fmus_start_values(path):
    doc = _load(path)
    for inst, (fmu, params) in _instances(doc).items():
        for name, value in params.items():
            start = _start(fmu, name)     # also: the name is one the FMU has
            if name in FREE:
                continue
            want, why = DELIBERATE.get((path.name, inst, name), (start, "the start value"))
            assert value == want and type(value) is type(want), (
                f"{path.name}: {inst}.{name} = {value!r}, expected {want!r} ({why})")
    assert doc["experiment"]["step"] == PAPER_SCENARIO.dt


def test_paper_scenario_lands_after_the_paper_hover():
    from validation import cases, runs

    t_land = runs.landing_time(ROOT / "scenarios" / "paper_takeoff_hover_landing.json")
    t_run = run_time(PAPER_SCENARIO.z_ce, PAPER.tau, PAPER.g)
    assert t_land == round(t_run + PAPER_SCENARIO.hover_time, 4)
    assert cases.LAND == t_land


@pytest.mark.parametrize("path", SIDECARS, ids=lambda p: p.name)
def test_sidecar_names_are_fmu_variables(path):
    scenario = path.with_name(path.name.replace(".sweep.json", ".json"))
    inst = _instances(_load(scenario))
    for qname in _load(path).get("seed_params", []):
        i, name = qname.split(".", 1)
        _start(inst[i][0], name)


@pytest.mark.parametrize("path", SWEEPS, ids=lambda p: p.parent.name)
def test_sweep_base_values_are_the_scenarios_and_the_fmus(path):
    spec = _load(path)
    scenario = ROOT / "scenarios" / Path(spec["scenario"]).name
    inst = _instances(_load(scenario))
    if not spec["one_at_a_time"]:       # a grid has no base point: its names must exist
        assert spec["base"] == {}
        for qname in spec["values"]:
            i, name = qname.split(".", 1)
            _start(inst[i][0], name)
    assert set(spec["base"]) == set(spec["values"]) or not spec["one_at_a_time"]
    for qname, value in spec["base"].items():
        i, name = qname.split(".", 1)
        fmu, params = inst[i]
        start = _start(fmu, name)
        assert value == params.get(name, start) == start, (
            f"{path.parent.name}: base {qname} = {value!r}, scenario "
            f"{params.get(name)!r}, FMU start value {start!r}")
        assert value in spec["values"][qname]
    for qname in spec["seed_params"]:
        i, name = qname.split(".", 1)
        _start(inst[i][0], name)
    assert all(v.split("=", 1)[0] in spec["values"] for v in spec["varies"])
