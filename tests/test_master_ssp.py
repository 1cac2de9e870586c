"""`cosim run system.ssp` / `cosim check system.ssp`: SSP 1.0 packages as scenarios, ours
from `cosim export-ssp` (round trip bit for bit) and one written by hand the way other tools
write them (external .ssv parameter file, no cosim annotation, connector units)."""

from __future__ import annotations

import json
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from cosim.api import check, run_scenario
from cosim.cli import main
from cosim.ssp.export import export_ssp

sys.path.insert(0, str(Path(__file__).resolve().parent))
import paper_docs  # noqa: E402


def short_paper(native_fmus, algorithm):
    return paper_docs.short_paper(native_fmus, stop=0.12, algorithm=algorithm,
                                  outputs={})     # every output of every FMU


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_round_trip_scenario_ssp_run_is_bit_for_bit(native_fmus, tmp_path, algorithm):
    doc = short_paper(native_fmus, algorithm)
    ref = run_scenario(doc, plots=False)
    ssp = export_ssp(check(doc), tmp_path / "system.ssp")["ssp"]
    got = run_scenario(ssp, plots=False)
    assert got.columns == ref.columns and len(ref.columns) > 60
    assert np.array_equal(got.time, ref.time)
    for c in ref.columns:
        assert np.array_equal(got[c], ref[c]), c
    assert ref["plant.z"].max() > 0.9e-3


def test_cli_runs_and_checks_an_ssp(native_fmus, tmp_path, capsys):
    ssp = export_ssp(check(short_paper(native_fmus, "gauss-seidel")), tmp_path / "paper.ssp")
    assert main(["check", ssp["ssp"]]) == 0
    assert "step 10000 (t=0.1): controller.levitate = False" in capsys.readouterr().out
    out = tmp_path / "out"
    assert main(["run", ssp["ssp"], "-o", str(out), "-q", "--no-plots",
                 "--stop-time", "0.01"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["steps_total"] == 1000 and summary["scenario"] == ssp["ssp"]
    assert (out / "paper.csv").is_file()


# --- an SSP as other tools write it ------------------------------------------------------------
SSD = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    name="chain" version="1.0" generationTool="handwritten">
  <ssd:System name="root">
    <ssd:Elements>
      <ssd:Component name="src" type="application/x-fmu-sharedlibrary"
                     source="resources/0001_src.fmu">
        <ssd:Connectors>
          <ssd:Connector name="y" kind="output"><ssc:Real unit="{y_unit}"/></ssd:Connector>
          <ssd:Connector name="count" kind="output"><ssc:Integer/></ssd:Connector>
          <ssd:Connector name="high" kind="output"><ssc:Boolean/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding>
            <ssd:ParameterValues>
              <ssv:ParameterSet version="1.0" name="Default">
                <ssv:Parameters>
                  <ssv:Parameter name="gain"><ssv:Real value="2"/></ssv:Parameter>
                  <ssv:Parameter name="offset"><ssv:Real value="1.0"/></ssv:Parameter>
                  <ssv:Parameter name="label"><ssv:String value="from an ssd"/></ssv:Parameter>
                </ssv:Parameters>
              </ssv:ParameterSet>
            </ssd:ParameterValues>
          </ssd:ParameterBinding>
        </ssd:ParameterBindings>
      </ssd:Component>
      <ssd:Component name="g" type="application/x-fmu-sharedlibrary"
                     source="resources/0002_g.fmu">
        <ssd:Connectors>
          <ssd:Connector name="u" kind="input"><ssc:Real unit="m"/></ssd:Connector>
          <ssd:Connector name="y" kind="output"><ssc:Real unit="m"/></ssd:Connector>
        </ssd:Connectors>
        <ssd:ParameterBindings>
          <ssd:ParameterBinding source="resources/g.ssv" prefix="g."/>
        </ssd:ParameterBindings>
      </ssd:Component>
      {extra}
    </ssd:Elements>
    <ssd:Connections>
      <ssd:Connection startElement="src" startConnector="y" endElement="g" endConnector="u"/>
      <ssd:Connection startElement="src" startConnector="count" endElement="g" endConnector="n"/>
      <ssd:Connection startElement="src" startConnector="high" endElement="g" endConnector="b"/>
    </ssd:Connections>
  </ssd:System>
  <ssd:Units>
    <ssc:Unit name="m"><ssc:BaseUnit m="1"/></ssc:Unit>
  </ssd:Units>
  <ssd:DefaultExperiment startTime="0.0" stopTime="0.01"/>
</ssd:SystemStructureDescription>
"""
SSV = """<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues"
    version="1.0" name="gain-settings">
  <ssv:Parameters>
    <ssv:Parameter name="g.k"><ssv:Real value="3"/></ssv:Parameter>
    <ssv:Parameter name="g.v"><ssv:Real value="0" unit="V"/></ssv:Parameter>
    <ssv:Parameter name="g.w"><ssv:Real value="0"/></ssv:Parameter>
    <ssv:Parameter name="g.enable"><ssv:Boolean value="true"/></ssv:Parameter>
  </ssv:Parameters>
</ssv:ParameterSet>
"""


def handwritten(master_fmus, path, y_unit="m", extra="", with_fmus=True):
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("SystemStructure.ssd", SSD.format(y_unit=y_unit, extra=extra))
        z.writestr("resources/g.ssv", SSV)
        if with_fmus:
            z.write(master_fmus["Ramp"], "resources/0001_src.fmu")
            z.write(master_fmus["Gain"], "resources/0002_g.fmu")
    return path


def test_handwritten_ssp_equals_the_same_json_scenario(master_fmus, tmp_path):
    ssp = handwritten(master_fmus, tmp_path / "chain.ssp")
    got = run_scenario(ssp, step=0.001, plots=False)
    doc = {"format": "1.0",
           "fmus": {"src": {"path": str(master_fmus["Ramp"]),
                            "parameters": {"gain": 2.0, "offset": 1.0, "label": "from an ssd"}},
                    "g": {"path": str(master_fmus["Gain"]),
                          "parameters": {"k": 3.0, "v": 0.0, "w": 0.0, "enable": True}}},
           "connections": [{"from": "src.y", "to": "g.u"}, {"from": "src.count", "to": "g.n"},
                           {"from": "src.high", "to": "g.b"}],
           "experiment": {"start": 0.0, "stop": 0.01, "step": 0.001, "algorithm": "jacobi"}}
    ref = run_scenario(doc, plots=False)
    assert got.columns == ref.columns
    for c in ref.columns:
        assert np.array_equal(got[c], ref[c]), c
    assert got["g.y"][-1] != 0.0                # parameters from the .ssv arrived (k = 3)


@pytest.mark.parametrize("kind, args, texts", [
    ("no step", [], ["gives no step size", "--step H"]),
    ("unit", ["--step", "0.001"], ["src.y: unit 'mm' differs from the FMU's unit 'm'",
                                   "ssd:Connector[@name='y']"]),
    ("nested", ["--step", "0.001"], ["nested systems are not supported"]),
    ("no fmus", ["--step", "0.001"], ["FMU resources/0001_src.fmu is neither in the package"]),
    ("not a zip", [], ["not an SSP package"]),
])
def test_bad_ssp_is_refused_with_where(master_fmus, tmp_path, capsys, kind, args, texts):
    p = tmp_path / "bad.ssp"
    if kind == "not a zip":
        p.write_text("hello")
    else:
        handwritten(master_fmus, p, y_unit="mm" if kind == "unit" else "m",
                    extra='<ssd:System name="inner"/>' if kind == "nested" else "",
                    with_fmus=kind != "no fmus")
    assert main(["check", str(p), *args]) == 2
    err = capsys.readouterr().err
    for t in texts:
        assert t in err, err
