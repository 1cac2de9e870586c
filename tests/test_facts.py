"""One source for each fact: the shipped scenarios and sweeps keep their values explicit (users
read them), and this checks them against the sources (the FMUs' start values in
models.interface, built from maglev.params), so that neither can drift from the other
silently; and the sources against the paper's printed numbers, copied here."""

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

# The paper's printed numbers (Lu & Ruan 2017: the parameter list after Eq 6 and section 4,
# as listed in docs/paper.md, "Parameters" and "Reference values"), by the
# FMU variable that carries each one in any of the FMUs.
PAPER_PRINTED = {
    "tau": 17.68e-3,       # pole pitch tau_n 17.68 mm
    "h_coil": 7.4e-3,      # coil thickness h 7.4 mm
    "n_turns": 175,        # turns n 175
    "R": 2.65,             # coil resistance R 2.65 ohm (the plant's) ...
    "R_hat": 2.65,         # ... the estimator's value of it ...
    "R_nom": 2.65,         # ... and the observer controller's
    "K_f0": -4.69,         # force coefficient K_f -4.69 N/A (read as K_f at z = 0)
    "m": 4.31,             # mover mass m 4.31 kg
    "g": 9.8,              # g 9.8 m/s^2
    "z_ce": 1e-3,          # desired gap (section 4) 1 mm
    "dT_frac": 0.005,      # window Delta T = 0.005 t_run
    "P_zmin": 0.001,       # zero-power threshold P_zmin 0.001 W
    "amp_err": 0.005,      # levitation force output error 0.5 %
    "power_err": 0.001,    # power measurement error 0.1 %
}
PAPER_STEP = 1e-5          # sampling period 10 us
PAPER_HOVER = 0.8          # hover time (section 4) 0.8 s
PAPER_T_RUN = "0.0753"     # t_run for z_ce = 1 mm [s], as printed (4 digits)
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


@pytest.mark.parametrize("fmu", sorted(INTERFACES))
def test_fmu_start_values_and_step_are_the_papers_printed_numbers(fmu):
    starts = {v.name: v.start for v in INTERFACES[fmu].variables if v.causality == "parameter"}
    carried = sorted(set(starts) & set(PAPER_PRINTED))
    assert carried, f"{fmu} carries none of the paper's parameters"
    for name in carried:
        want = PAPER_PRINTED[name]
        assert starts[name] == want and type(starts[name]) is type(want), (fmu, name)
    assert INTERFACES[fmu].step_size == PAPER_STEP


def test_every_printed_number_is_a_parameter_of_the_model():
    """maglev.params holds each of them (the FMUs' start values come from there) and some
    FMU carries each, under the name used above."""
    names = {v.name for i in INTERFACES.values() for v in i.variables
             if v.causality == "parameter"}
    assert set(PAPER_PRINTED) <= names
    for name, want in PAPER_PRINTED.items():
        for source in (PAPER, PAPER_SCENARIO):
            if hasattr(source, name):
                assert getattr(source, name) == want, name
    assert PAPER_SCENARIO.dt == PAPER_STEP and PAPER_SCENARIO.hover_time == PAPER_HOVER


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
    """The scenario file's landing command: the rise (t_run, the paper's 0.0753 s) and then
    the paper's 0.8 s of hover."""
    from validation import runs

    t_land = runs.landing_time(ROOT / "scenarios" / "paper_takeoff_hover_landing.json")
    t_run = run_time(PAPER_PRINTED["z_ce"], PAPER_PRINTED["tau"], PAPER_PRINTED["g"])
    assert f"{t_run:.4f}" == PAPER_T_RUN
    assert t_land == round(t_run + PAPER_HOVER, 4) == 0.8753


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
