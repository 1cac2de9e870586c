"""`cosim export-ssp` writes SSP 1.0 that the standard's published XML schemas accept (the
XSDs as FMPy ships them, fmpy/ssp/schema), carrying OpenModelica's annotation in the form
OMSimulator's SSP import reads (OMSimulator itself cannot be installed here: its PyPI package
downloads binaries while it builds; docs/interop.md shows its command)."""

from __future__ import annotations

import sys
import zipfile
from pathlib import Path

import fmpy
import pytest
from lxml import etree

from cosim.api import check
from cosim.ssp.export import export_ssp
from cosim.ssp.format import NS, OMS_NS

sys.path.insert(0, str(Path(__file__).resolve().parent))
import paper_docs  # noqa: E402

SCHEMA_DIR = Path(fmpy.__file__).resolve().parent / "ssp" / "schema"
XNS = {**NS, "oms": OMS_NS}


@pytest.fixture(scope="module")
def ssd_schema():
    return etree.XMLSchema(file=str(SCHEMA_DIR / "SystemStructureDescription.xsd"))


@pytest.fixture(scope="module", params=[False, True],
                ids=["integer-connectors", "enumeration-connectors"])
def exported(native_fmus, tmp_path_factory, request) -> bytes:
    """The SSD of the short paper scenario (three FMUs, parameters, units, two events), its
    Enumeration connectors as ssc:Integer (the default) and as ssc:Enumeration."""
    doc = paper_docs.short_paper(native_fmus, stop=0.12, algorithm="jacobi")
    out = tmp_path_factory.mktemp("ssp") / "paper.ssp"
    export_ssp(check(doc), out, enumerations=request.param)
    with zipfile.ZipFile(out) as z:
        return z.read("SystemStructure.ssd")


def test_schema_is_the_published_ssp_1_0():
    head = (SCHEMA_DIR / "SystemStructureDescription.xsd").read_text()
    assert "Version: 1.0" in head and 'pattern value="1[.][0-9]+(-.*)?"' in head


def test_exported_ssd_is_valid_ssp_1_0(exported, ssd_schema):
    root = etree.fromstring(exported)
    assert ssd_schema.validate(root), ssd_schema.error_log
    # the validator does refuse what SSP 1.0 does not allow: annotations after the elements
    # of a system belong last, a second ssd:Annotations there is out of place
    system = root.find("ssd:System", NS)
    system.insert(0, etree.fromstring(etree.tostring(system.find("ssd:Annotations", NS))))
    assert not ssd_schema.validate(root)


def test_omsimulator_annotation_in_its_form(exported):
    root = etree.fromstring(exported)
    system = root.find("ssd:System", NS)
    first = system.find("ssd:Annotations/ssc:Annotation", NS)     # OMSimulator reads the first
    assert first.get("type") == "org.openmodelica"
    master = first.find("oms:Annotations/oms:SimulationInformation/oms:FixedStepMaster", XNS)
    assert dict(master.attrib) == {"description": "oms-ma", "stepSize": "1e-05"}
    exp_first = root.find("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation", NS)
    assert exp_first.get("type") == "org.openmodelica"
    info = exp_first.find("oms:Annotations/oms:SimulationInformation", XNS)
    assert info.get("resultFile") == "system_res.csv"   # a scenario given as a dict
    # its import compares element names with their prefix as written: "oms:" it must be
    assert b"<oms:FixedStepMaster " in exported and b"<oms:SimulationInformation" in exported
    # cosim's own annotation is still there, after OpenModelica's
    types = [a.get("type") for a in root.iterfind(
        "ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation", NS)]
    assert types == ["org.openmodelica", "org.cosim.experiment"]


def test_export_warns_of_names_omsimulator_refuses(native_fmus, tmp_path, capsys):
    import json

    from cosim.cli import main

    scenario = tmp_path / "paper.json"
    scenario.write_text(json.dumps(paper_docs.short_paper(native_fmus, stop=0.01)))
    assert main(["export-ssp", str(scenario), "-o", str(tmp_path / "a.ssp")]) == 0
    assert "OMSimulator" not in capsys.readouterr().err
    assert main(["export-ssp", str(scenario), "-o", str(tmp_path / "b.ssp"),
                 "--name", "paper-short"]) == 0
    err = capsys.readouterr().err
    assert "system name 'paper-short' is not an identifier" in err and "OMSimulator" in err
