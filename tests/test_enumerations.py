"""Choice parameters as FMI Enumerations (issue 24 item 2), and Enumerations of any FMU in
cosim: by item name or by value, the value in the CSV, a bad name refused naming the items,
SSP export and import, names in `cosim info`, the port tables and plot axes."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmpy import read_model_description

from cosim.api import check, run_scenario
from cosim.fmu import read_model_info
from cosim.porttable import render_table
from cosim.ssp.export import export_ssp
from cosim.ssp.format import NS
from maglev.noise import DISTRIBUTIONS
from maglev.params import PAPER
from maglev.power import ERROR_MODELS, PowerMeter
from models.interface import CHOICES, INTERFACES

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "vendor_fmus"))
import paper_docs  # noqa: E402
import vendor_build as vendor  # noqa: E402
from master_fmi3_fmus.build import build as build_flags3  # noqa: E402

FLAVOURS = ("python_fmus", "native_fmus", "native3_fmus")   # pythonfmu, native FMI 2 and 3
COILS = [f"{u}{j}" for u in "ABCD" for j in (1, 2, 3)]
LIFT = [c for c in COILS if c[0] in "AC"]
H = 1e-5
# model, the choice and an item other than its default, parameters it needs, steps
CASES = [
    ("MaglevPlanarMotor", "amplifier", "current_loop", {"L_coil": 1.5e-3}, 300),
    ("MaglevPlanarMotor", "amp_err_dist", "gaussian", {}, 300),
    ("MaglevPlanarMotor", "field_model", "halbach", {"x0": PAPER.tau / 4}, 200),
    ("MaglevPlanarMotor", "coil_model", "turns", {"x0": PAPER.tau / 4}, 200),
    ("PowerEstimator", "error_model", "sensor", {"sigma_u": 0.01, "sigma_i": 0.001}, 300),
    ("PowerEstimator", "error_model", "adc", {}, 300),
    ("PowerEstimator", "error_model", "none", {}, 300),
]


def alone(path, parameters: dict, n: int):
    """One FMU alone through cosim for n steps of H, its inputs held: the plant with lift
    currents that levitate it, the estimator with fixed u and i of the lift coils."""
    if "MaglevPlanarMotor" in str(path):
        inputs = {f"i_{c}": (-6.0 if c[1] == "2" else 0.0) for c in COILS if c in LIFT}
        inputs.update({f"i_{c}": 0.0 for c in COILS if c not in LIFT})
    else:
        inputs = {**{f"u_{c}": 9.0 + 0.1 * k for k, c in enumerate(LIFT)},
                  **{f"i_{c}": 2.0 - 0.3 * k for k, c in enumerate(LIFT)}}
    doc = {"format": "1.0",
           "fmus": {"m": {"path": str(path), "parameters": {**parameters, **inputs}}},
           "connections": [], "experiment": {"start": 0.0, "stop": n * H, "step": H},
           "outputs": {}}
    return run_scenario(doc, plots=False)


def _same(a, b) -> bool:
    return a.columns == b.columns and all(np.array_equal(a[c], b[c]) for c in a.columns)


def test_every_string_option_is_a_choice_of_its_src_maglev_list():
    """No String parameter is left; each choice's items are the list of src/maglev."""
    strings = [(i.name, v.name) for i in INTERFACES.values() for v in i.variables
               if v.type == "String"]
    assert strings == []
    choices = {(i.name, v.name): v.items for i in INTERFACES.values() for v in i.variables
               if v.choice}
    assert choices == {("MaglevPlanarMotor", "amp_err_dist"): DISTRIBUTIONS,
                       ("MaglevPlanarMotor", "amplifier"): ("ideal", "current_loop"),
                       ("MaglevPlanarMotor", "field_model"): ("first_harmonic", "halbach"),
                       ("MaglevPlanarMotor", "coil_model"): ("bars", "turns"),
                       ("PowerEstimator", "error_model"): ERROR_MODELS}
    assert set(CHOICES) == {v.choice for i in INTERFACES.values() for v in i.variables
                            if v.choice}


@pytest.mark.parametrize("flavour", FLAVOURS)
@pytest.mark.parametrize("name", ["MaglevPlanarMotor", "PowerEstimator"])
def test_model_description_declares_the_enumerations(request, flavour, name):
    """FMI 2 SimpleType/Enumeration or FMI 3 EnumerationType, the items 1..n in the list's
    order, each choice an Enumeration of its type with its default's value as start."""
    fmu = request.getfixturevalue(flavour)[name]
    md = read_model_description(str(fmu))
    types = {t.name: [(i.name, int(i.value)) for i in t.items] for t in md.typeDefinitions
             if t.type == "Enumeration"}
    by_name = {v.name: v for v in md.modelVariables}
    for v in INTERFACES[name].variables:
        if not v.choice:
            continue
        assert types[v.choice] == [(item, k) for k, item in enumerate(v.items, 1)]
        mv = by_name[v.name]
        assert (mv.type, mv.declaredType.name) == ("Enumeration", v.choice)
        assert int(mv.start) == v.items.index(v.start) + 1


@pytest.mark.parametrize("flavour", FLAVOURS)
@pytest.mark.parametrize("model, choice, item, extra, n", CASES,
                         ids=[f"{c[1]}={c[2]}" for c in CASES])
def test_a_choice_by_name_and_by_value_give_the_same_run(request, flavour, model, choice,
                                                         item, extra, n):
    """Set by item name and by its value, every output at every step is equal (the same
    integer reaches the same FMU: exact); the choice acts (the default's run differs)."""
    fmu = request.getfixturevalue(flavour)[model]
    value = INTERFACES[model].variables[
        [v.name for v in INTERFACES[model].variables].index(choice)].items.index(item) + 1
    by_name = alone(fmu, {choice: item, **extra}, n)
    by_value = alone(fmu, {choice: value, **extra}, n)
    default = alone(fmu, extra, n)
    assert _same(by_name, by_value)
    assert not _same(by_name, default), f"{choice}={item} does not show in the run"


@pytest.mark.parametrize("model", ERROR_MODELS)
def test_the_estimator_by_name_equals_the_physics_with_the_string(python_fmus, model):
    """The pythonfmu estimator with error_model given by name runs maglev.power.PowerMeter
    with that string: the same numbers to the bit (the same Python code)."""
    extra = {"sigma_u": 0.01, "sigma_i": 0.001} if model == "sensor" else {}
    res = alone(python_fmus["PowerEstimator"], {"error_model": model, **extra}, 50)
    starts = {v.name: v.start for v in INTERFACES["PowerEstimator"].variables
              if v.causality == "parameter"}
    starts.update(extra)
    meter = PowerMeter(starts["R_hat"], model, starts["power_err"], starts["sigma_u"],
                       starts["sigma_i"], starts["lsb_u"], starts["lsb_i"], starts["window"],
                       starts["seed"], L_hat=starts["L_hat"],
                       **{k: starts[k] for k in ("adc_bits_u", "adc_bits_i", "adc_fs_u",
                                                 "adc_fs_i", "adc_noise_u", "adc_noise_i",
                                                 "adc_samples")})
    u = np.array([9.0 + 0.1 * k for k in range(6)])
    i = np.array([2.0 - 0.3 * k for k in range(6)])
    ref = [meter.measure(u, i, H)[0] for _ in range(50)]
    assert np.array_equal(res["m.P_z"][1:], ref)


@pytest.mark.parametrize("flavour", ["native_fmus", "native3_fmus", "python_fmus"])
def test_a_bad_name_or_value_is_refused_naming_the_items(request, flavour, tmp_path):
    folder = next(iter(request.getfixturevalue(flavour).values())).parent
    doc = paper_docs.short_paper(request.getfixturevalue(flavour), stop=0.001, land=0.0005)
    scenario = tmp_path / "s.json"
    scenario.write_text(json.dumps(doc))
    for given, words in (("pwm", "'pwm' is not an item of enumeration Amplifier"),
                         ("current_lop", "(did you mean current_loop?)"),
                         ("3", "3 is not the value of an item of enumeration Amplifier")):
        r = subprocess.run([sys.executable, "-m", "cosim.cli", "run", str(scenario),
                            "--fmu-dir", str(folder), "--set", f"plant.amplifier={given}",
                            "-o", str(tmp_path / "out")], capture_output=True, text=True)
        assert r.returncode == 2, r.stderr
        line = next(ln for ln in r.stderr.splitlines() if ln.startswith("error:"))
        assert f"--set plant.amplifier={given!r}"[:22] in line and "plant.amplifier: " in line
        assert words in line and "of FMU MaglevPlanarMotor.fmu" in line
        assert line.endswith("items: ideal (1), current_loop (2)")


def test_the_fmi3_fmu_refuses_a_value_no_item_has(native3_fmus):
    """A host that sets an Enumeration's value directly (fmi3SetInt64): the FMU refuses a
    value outside its items at initialisation with the items in the message."""
    from fmpy import simulate_fmu

    messages = []
    with pytest.raises(Exception, match="fmi3ExitInitializationMode"):
        simulate_fmu(str(native3_fmus["PowerEstimator"]), stop_time=1e-4, step_size=1e-5,
                     start_values={"error_model": 9},
                     logger=lambda *a: messages.append(a[-1].decode()
                                                       if isinstance(a[-1], bytes) else a[-1]))
    assert any("PowerEstimator: parameter error_model = 9 must be one of 1 (none), 2 (paper), "
               "3 (sensor), 4 (adc)" in m for m in messages), messages


def test_the_paper_scenario_by_name_equals_by_value_and_records_values(native_fmus):
    """The shipped paper scenario gives error_model = "paper" by name; by value (2) it is
    the same run; the CSV column of an Enumeration output would hold the value."""
    doc = paper_docs.short_paper(native_fmus, stop=0.05, land=0.03)
    assert doc["fmus"]["estimator"]["parameters"]["error_model"] == "paper"
    by_name = run_scenario(doc, plots=False)
    by_value = run_scenario(doc, sets={"estimator.error_model": 2}, plots=False)
    assert _same(by_name, by_value)


# --- SSP ---------------------------------------------------------------------------------------
def test_ssp_export_and_import_round_trip(native_fmus, tmp_path):
    """Export (an Enumeration's connector ssc:Integer, the FMUs' enumeration types in
    ssd:Enumerations, values as ssv:Integer), run the package: every output of the JSON run to
    the bit; with --enumeration-connectors (ssc:Enumeration of those types) and an SSP 1.0
    ssv:Enumeration by item name too."""
    doc = paper_docs.short_paper(native_fmus, stop=0.02, land=0.01, outputs={})
    doc["fmus"]["estimator"]["parameters"]["error_model"] = "adc"
    doc["fmus"]["plant"]["parameters"].update(amplifier="current_loop", L_coil=1.5e-3)
    ssp = tmp_path / "p.ssp"
    export_ssp(check(doc), ssp)
    with zipfile.ZipFile(ssp) as z:
        ssd = z.read("SystemStructure.ssd").decode()
    root = ET.fromstring(ssd)
    enums = {e.get("name"): [(i.get("name"), int(i.get("value"))) for i in e]
             for e in root.find(f"{{{NS['ssd']}}}Enumerations")}
    assert enums["Amplifier"] == [("ideal", 1), ("current_loop", 2)]
    assert enums["ErrorModel"][3] == ("adc", 4)
    connector = root.find(f".//{{{NS['ssd']}}}Connector[@name='amplifier']")
    assert connector[0].tag == f"{{{NS['ssc']}}}Integer" and not connector[0].attrib
    assert re.search(r'<ssv:Parameter name="amplifier">\s*<ssv:Integer value="2" />', ssd)
    reference = run_scenario(doc, plots=False)
    assert _same(run_scenario(ssp, plots=False), reference)
    # SSP's own typing of the connector, asked for
    typed = tmp_path / "typed.ssp"
    scenario = tmp_path / "p.json"
    scenario.write_text(json.dumps(doc))
    r = subprocess.run([sys.executable, "-m", "cosim.cli", "export-ssp", str(scenario), "-o",
                        str(typed), "--enumeration-connectors"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with zipfile.ZipFile(typed) as z:
        typed_root = ET.fromstring(z.read("SystemStructure.ssd"))
    connector = typed_root.find(f".//{{{NS['ssd']}}}Connector[@name='amplifier']")
    assert connector[0].tag == f"{{{NS['ssc']}}}Enumeration"
    assert connector[0].get("name") == "Amplifier"
    assert _same(run_scenario(typed, plots=False), reference)
    # SSP 1.0's own form: the value as the item's name
    named = tmp_path / "named.ssp"
    with zipfile.ZipFile(typed) as zin, zipfile.ZipFile(named, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "SystemStructure.ssd":
                text, k = re.subn(r'(<ssv:Parameter name="error_model">\s*)<ssv:Integer '
                                  r'value="4" />', r'\1<ssv:Enumeration value="adc" '
                                  r'name="ErrorModel" />', data.decode())
                assert k == 1
                data = text.encode()
            zout.writestr(item, data)
    assert _same(run_scenario(named, plots=False), reference)


# --- Enumerations of other tools' FMUs ----------------------------------------------------------
@pytest.fixture(scope="module")
def third_party(tmp_path_factory):
    """An FMI 2 FMU with Enumerations (tests/vendor_fmus/Chooser.c) and an FMI 3 one
    (tests/master_fmi3_fmus/Flags3.c: e_in of type Level, passed to e_out)."""
    d = tmp_path_factory.mktemp("enum_fmus")
    return {"chooser": vendor.chooser(d), "flags3": build_flags3(d)}


def _third_party_doc(fmus, shape, level, e_in) -> dict:
    return {"format": "1.0",
            "fmus": {"a": {"path": str(fmus["chooser"]),
                           "parameters": {"shape": shape, "level": level}},
                     "b": {"path": str(fmus["chooser"]), "parameters": {"shape": "constant"}},
                     "f": {"path": str(fmus["flags3"]), "parameters": {"e_in": e_in,
                                                                       "k_in": 0,
                                                                       "b_in": False}}},
            "connections": [{"from": "a.level_out", "to": "b.level"}],
            "experiment": {"start": 0.0, "stop": 0.5, "step": 0.05},
            "events": [{"time": 0.25, "variable": "a.level", "value": "middle"},
                       {"time": 0.25, "variable": "f.e_in", "value": "low"}],
            "outputs": {"variables": ["a.y", "a.level_out", "b.level_out", "f.e_out"],
                        "plots": [{"file": "levels.png",
                                   "variables": ["a.level_out", "b.level_out"]}]}}


def test_third_party_enumerations_by_name_fmi2_and_fmi3(third_party, tmp_path):
    doc = _third_party_doc(third_party, "square", "high", "high")
    res = run_scenario(doc, outdir=tmp_path / "out")
    # the values in the results: high (3) until the event at 0.25 s, then middle (2) / low (1)
    before = res.time < 0.25 + 1e-9         # the event's value acts in the step from 0.25 s
    assert np.array_equal(res["a.level_out"], np.where(before, 3, 2))
    assert np.array_equal(res["f.e_out"][1:], np.where(before, 3, 1)[1:])
    assert set(res["a.y"][1:]) == {1.0, -1.0}                 # square: item value 5
    by_value = run_scenario(_third_party_doc(third_party, 5, 3, 3), plots=False)
    assert _same(res, by_value)
    header = (tmp_path / "out" / "results.csv").read_text().splitlines()[1]
    assert header.split(",")[2] == "3"                    # a.level_out at t = 0: the value
    # the plot of two Enumerations of one type names its axis by the items
    ck = check(doc)
    assert ck.scenario.plots[0].ticks == {1: "low", 2: "middle", 3: "high"}
    assert (tmp_path / "out" / "levels.png").stat().st_size > 1000


def test_third_party_bad_names_are_refused_with_the_items(third_party):
    from cosim.errors import BadInput

    doc = _third_party_doc(third_party, "sine", "high", "top")
    doc["events"][1]["value"] = 7
    with pytest.raises(BadInput) as e:
        check(doc)
    text = e.value.report()
    assert ("a.shape: 'sine' is not an item of enumeration Shape of FMU Chooser.fmu; items: "
            "constant (1), ramp (2), square (5)") in text
    assert ("f.e_in: 'top' is not an item of enumeration Level of FMU Flags3.fmu; items: "
            "low (1), middle (2), high (3)") in text
    assert "$.events[1].value: f.e_in: 7 is not the value of an item" in text


def test_cosim_info_and_the_port_table_show_the_items(third_party, native3_fmus):
    info = read_model_info(third_party["chooser"])
    assert info.variables["shape"].items == (("constant", 1), ("ramp", 2), ("square", 5))
    r = subprocess.run([sys.executable, "-m", "cosim.cli", "info", "--json",
                        str(third_party["flags3"])], capture_output=True, text=True, check=True)
    e_in = next(v for v in json.loads(r.stdout)["inputs"] if v["name"] == "e_in")
    assert e_in["declaredType"] == "Level" and e_in["items"][2] == {"name": "high", "value": 3}
    r = subprocess.run([sys.executable, "-m", "cosim.cli", "info",
                        str(native3_fmus["MaglevPlanarMotor"])], capture_output=True, text=True,
                       check=True)
    line = next(ln for ln in r.stdout.splitlines() if ln.strip().startswith("amplifier "))
    assert "start=1 (ideal) {ideal (1), current_loop (2)}" in line
    table = render_table(native3_fmus["PowerEstimator"])
    assert ("| `error_model` | parameter | Enumeration ErrorModel: none (1), paper (2), "
            "sensor (3), adc (4) |") in table
