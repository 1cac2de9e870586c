"""The ModelStructure of every FMU we build (issue 24): each output listed with the
dependencies its declaration in models/interface.py gives, fmpy's validation clean, and the
dependencies true: an input changed after initialisation changes no output before the next
doStep, and inputs set during initialisation leave the initial outputs alone."""

from __future__ import annotations

import zipfile
from xml.etree import ElementTree as ET

import pytest
from fmpy.validation import validate_fmu
from fmu_slave import Slave

from cosim.cli import main
from cosim.fmu import read_model_info
from models.interface import INTERFACES

FLAVOURS = ("python_fmus", "native_fmus", "native3_fmus")


@pytest.fixture(params=FLAVOURS)
def fmus(request) -> dict:
    return request.getfixturevalue(request.param)


def model_structure(path) -> tuple[dict, dict, dict]:
    """(outputs, initial unknowns, names): each unknown's name -> the names in its
    dependencies attribute (None when absent); names: FMI 2 index / FMI 3 value reference ->
    variable name."""
    root = ET.fromstring(zipfile.ZipFile(path).read("modelDescription.xml"))
    if root.get("fmiVersion") == "2.0":
        names = {str(i + 1): sv.get("name") for i, sv in enumerate(root.iter("ScalarVariable"))}
        ms = root.find("ModelStructure")
        groups = [ms.findall("Outputs/Unknown"), ms.findall("InitialUnknowns/Unknown")]
        key = "index"
    else:
        names = {el.get("valueReference"): el.get("name")
                 for el in root.find("ModelVariables")}
        ms = root.find("ModelStructure")
        groups = [ms.findall("Output"), ms.findall("InitialUnknown")]
        key = "valueReference"

    def deps(el):
        text = el.get("dependencies")
        return None if text is None else [names[k] for k in text.split()]

    outputs, initial = ({names[el.get(key)]: deps(el) for el in g} for g in groups)
    return outputs, initial, names


def test_every_output_declares_its_dependencies(fmus, capsys):
    """Outputs: none (they change only in doStep); InitialUnknowns: the parameters (the
    initialisation computes the outputs from them, never from the inputs). cosim reads the
    Outputs' lists and `cosim info` shows them."""
    for name, path in fmus.items():
        iface = INTERFACES[name]
        out_names = [v.name for v in iface.variables if v.causality == "output"]
        params = [v.name for v in iface.variables if v.causality == "parameter"]
        assert all(not v.depends_on for v in iface.variables), name
        outputs, initial, _ = model_structure(path)
        assert list(outputs) == out_names and list(initial) == out_names, name
        assert all(d == [] for d in outputs.values()), (name, outputs)
        assert all(d == params for d in initial.values()), (name, initial)
        assert validate_fmu(str(path)) == [], (name, path)
        assert read_model_info(path).dependencies == dict.fromkeys(out_names, ()), name
    assert main(["info", str(path)]) == 0
    rows = [ln for ln in capsys.readouterr().out.splitlines() if "feedthrough:" in ln]
    assert len(rows) == len(out_names) and all("feedthrough: none" in r for r in rows)


def perturbed(slave: Slave) -> dict:
    """Every input at a value other than its present one."""
    out = {}
    for name in slave.names("input"):
        x = slave.get(name)
        out[name] = (not x) if isinstance(x, bool) else x + 1
    return out


def test_no_output_changes_before_the_next_step(fmus):
    """Twin instances three steps into a run; one gets every input changed. Before the next
    doStep its outputs equal its own earlier ones and its twin's (exactly: an output is a
    stored value, nothing is computed on get); after it, the inputs show in some output.
    A third instance gets the changed inputs during initialisation: its initial outputs are
    the default instance's."""
    h = 1e-5
    for name, path in fmus.items():
        a, b, c = Slave(path), Slave(path), Slave(path)
        a.init()
        new_inputs = perturbed(a)
        c.init(**new_inputs)
        assert c.outputs() == a.outputs(), name
        b.init()
        a.step(h, 3)
        b.step(h, 3)
        before = b.outputs()
        for k, x in new_inputs.items():
            b.set(k, x)
        assert b.outputs() == before == a.outputs(), name
        a.step(h)
        b.step(h)
        assert b.outputs() != a.outputs(), f"{name}: no output sees the inputs"
        for s in (a, b, c):
            s.free()
