"""The native flavour: the same interface and the same numbers as the pythonfmu flavour,
Python-free, rebuildable from the sources it ships, and running in hosts without Python.

Tolerances (tests/tolerances.py): over the shortened paper scenario (takeoff, hover,
landing), with the random errors off and on (one portable generator in both flavours: the
same draws), every output of every FMU agrees within STATE_ULPS (the state) or STEP_ULPS
(the rest) of its block's magnitude (assert_results_close): the C mirror of src/maglev
differs by a few ulps per step (tests/test_native_physics.py). Hosts that run the same
native FMUs with the same Jacobi steps (ecos) give the same bits.
"""

from __future__ import annotations

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu

from cosim.api import check, run_scenario
from cosim.ssp.export import export_ssp
from models.build_native import fmi_headers
from models.interface import INTERFACES

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SCENARIOS = ROOT / "scenarios"
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE / "vendor_fmus"))

import paper_docs  # noqa: E402
import vendor_build as vendor  # noqa: E402
from helpers import Host  # noqa: E402
from interop_ecos import (  # noqa: E402
    ecos_lib_env,
    read_recorder,
    run_ecos_cli,
    run_ecos_python,
)
from tolerances import assert_results_close  # noqa: E402

MODELS = list(INTERFACES)
FMI2_CS_FUNCTIONS = [
    "fmi2GetTypesPlatform", "fmi2GetVersion", "fmi2SetDebugLogging", "fmi2Instantiate",
    "fmi2FreeInstance", "fmi2SetupExperiment", "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset", "fmi2GetReal",
    "fmi2GetInteger", "fmi2GetBoolean", "fmi2GetString", "fmi2SetReal", "fmi2SetInteger",
    "fmi2SetBoolean", "fmi2SetString", "fmi2GetFMUstate", "fmi2SetFMUstate",
    "fmi2FreeFMUstate", "fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate", "fmi2GetDirectionalDerivative", "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives", "fmi2DoStep", "fmi2CancelStep", "fmi2GetStatus",
    "fmi2GetRealStatus", "fmi2GetIntegerStatus", "fmi2GetBooleanStatus",
    "fmi2GetStringStatus"]


# --- one interface ---------------------------------------------------------------------------
VARIABLE_FIELDS = ("name", "valueReference", "type", "causality", "variability", "initial",
                   "start", "unit", "description")


@pytest.mark.parametrize("name", MODELS)
def test_interface_equals_the_pythonfmu_flavour(python_fmus, native_fmus, name):
    """A scenario or a Simulink model switches flavour by path alone: variable by variable
    the same; only the GUID, the generation tool and the capability flags differ."""
    py, nat = (read_model_description(str(f[name])) for f in (python_fmus, native_fmus))
    assert len(py.modelVariables) == len(nat.modelVariables)
    for a, b in zip(py.modelVariables, nat.modelVariables, strict=True):
        for f in VARIABLE_FIELDS:
            assert getattr(a, f) == getattr(b, f), f"{name}.{a.name}: {f}"
    for f in ("modelName", "description", "author", "variableNamingConvention"):
        assert getattr(py, f) == getattr(nat, f), f
    for f in ("startTime", "stopTime", "stepSize"):
        assert getattr(py.defaultExperiment, f) == getattr(nat.defaultExperiment, f)
    assert [(u.name, str(u.baseUnit)) for u in py.unitDefinitions] == \
        [(u.name, str(u.baseUnit)) for u in nat.unitDefinitions]
    assert [o.variable.name for o in py.outputs] == [o.variable.name for o in nat.outputs]
    assert [u.variable.name for u in py.initialUnknowns] == \
        [u.variable.name for u in nat.initialUnknowns]
    assert py.guid != nat.guid and py.generationTool != nat.generationTool
    assert nat.coSimulation.canGetAndSetFMUstate and nat.coSimulation.canSerializeFMUstate
    assert not nat.coSimulation.needsExecutionTool and py.coSimulation.needsExecutionTool


# --- what is inside --------------------------------------------------------------------------
@pytest.mark.parametrize("name", MODELS)
def test_native_fmu_ships_sources_and_both_binaries_without_python(native_fmus, name,
                                                                   tmp_path):
    with zipfile.ZipFile(native_fmus[name]) as z:
        names = set(z.namelist())
        z.extractall(tmp_path)
    root = ET.fromstring((tmp_path / "modelDescription.xml").read_bytes())
    listed = [f.get("name") for f in root.find("CoSimulation/SourceFiles")]
    shipped = sorted(n.split("/", 1)[1] for n in names if n.startswith("sources/"))
    assert sorted(listed) == sorted(n for n in shipped if n.endswith(".c"))
    assert f"{name}.c" in listed and "fmi2_glue.c" in listed and "variables.h" in shipped
    assert not [n for n in shipped if n.startswith("fmi2") and n.endswith(".h")]  # the tool's
    so = tmp_path / "binaries" / "linux64" / f"{name}.so"
    dll = tmp_path / "binaries" / "win64" / f"{name}.dll"
    assert so.is_file() and dll.is_file()
    needed = subprocess.run(["readelf", "-d", str(so)], capture_output=True, text=True,
                            check=True).stdout
    libs = {line.split("[")[1].rstrip("]") for line in needed.splitlines() if "NEEDED" in line}
    assert libs <= {"libm.so.6", "libc.so.6"}, libs            # no libpython, nothing else
    dyn = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True,
                         text=True, check=True).stdout.split()
    assert set(FMI2_CS_FUNCTIONS) <= set(dyn)
    assert not [s for s in dyn if s.startswith(("rk4", "wrench", "plant_", "mover_"))]


@pytest.mark.parametrize("name", ["MaglevPlanarMotor", "PowerEstimator", "FalseGapController"])
def test_sources_compile_alone_into_a_working_fmu(native_fmus, name, tmp_path):
    """What OpenModelica or a user without our build does: unpack, compile sources/ with the
    command the FMU documents, run the result; it equals the shipped binary bit for bit."""
    d = Path(extract(str(native_fmus[name]), unzipdir=str(tmp_path / "fmu")))
    text = (d / "documentation" / "build.txt").read_text()
    cmd = next(line.strip() for line in text.splitlines() if line.strip().startswith("cc "))
    cmd = cmd.replace("<FMI 2 headers>", str(fmi_headers()))
    res = subprocess.run(cmd, shell=True, cwd=d, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    built = d / f"{name}.so"
    shipped = d / "binaries" / "linux64" / f"{name}.so"
    sv = {"MaglevPlanarMotor": {"i_A2": -5.0, "i_C2": -5.0, "seed": 3},
          "PowerEstimator": {"u_A1": 10.0, "i_A1": 1.0, "seed": 3},
          "FalseGapController": {"levitate": True}}[name]
    out = [v.name for v in read_model_description(str(d)).modelVariables
           if v.causality == "output" and v.type == "Real"]

    def run():
        return simulate_fmu(str(d), stop_time=2e-3, step_size=1e-5, output=out,
                            start_values=sv)

    ref = run()
    shutil.copyfile(built, shipped)
    again = run()
    for v in out:
        assert np.array_equal(ref[v], again[v]), v


# --- the same numbers ------------------------------------------------------------------------
def scenario(file: str, errors: bool = True) -> dict:
    """A shipped scenario shortened to 0.2 s (a landing command moved to 0.1 s), recording
    every output of every FMU; errors off on request. The paper scenario: takeoff, hover,
    landing and landed, every mode and both switch rules' paths; the naive one: its first
    rise to 2 z_ce and fall back onto the stator (a full period)."""
    doc = json.loads((SCENARIOS / file).read_text())
    doc["experiment"]["stop"] = 0.2
    for e in doc["events"]:
        if e["value"] is False:
            e["time"] = 0.1
    doc["outputs"].pop("variables", None)
    doc["outputs"]["plots"] = []
    if not errors:
        doc["fmus"]["plant"].setdefault("parameters", {})["amp_err"] = 0.0
        doc["fmus"]["estimator"].setdefault("parameters", {})["error_model"] = "none"
    return doc


def both(doc, python_fmus, native_fmus):
    py = run_scenario(doc, base_dir=SCENARIOS, fmu_dir=next(iter(python_fmus.values())).parent,
                      plots=False)
    nat = run_scenario(doc, base_dir=SCENARIOS,
                       fmu_dir=next(iter(native_fmus.values())).parent, plots=False)
    assert py.columns == nat.columns and len(py.time) == len(nat.time)
    return py, nat


@pytest.mark.parametrize("file", ["paper_takeoff_hover_landing.json", "naive_desired_gap.json"])
def test_every_output_equal_with_errors_off(python_fmus, native_fmus, file):
    py, nat = both(scenario(file, errors=False), python_fmus, native_fmus)
    assert_results_close(nat, py, f"{file}: native vs pythonfmu")
    assert len(py.columns) >= 60                        # every output of every FMU
    assert np.max(py["plant.z"]) > 0.9e-3               # a real takeoff


def test_same_seed_same_errors_in_both_flavours(python_fmus, native_fmus):
    py, nat = both(scenario("paper_takeoff_hover_landing.json"), python_fmus, native_fmus)
    assert_results_close(nat, py, "errors on: native vs pythonfmu")   # the same draws
    assert np.array_equal(py["controller.mode"], nat["controller.mode"])
    assert set(np.unique(nat["controller.mode"])) == {0, 1, 2, 3}     # up, hover, down, landed
    # the amplifier error is really on: delivered currents differ from commanded ones
    # (Gauss-Seidel: row k holds the command the plant used in the step that ended there)
    on = nat["controller.i_A2"] != 0
    rel = nat["plant.i_meas_A2"][on] / nat["controller.i_A2"][on] - 1
    assert 0.004 < np.max(np.abs(rel)) <= 0.005


# --- robustness beyond the shared tests of test_fmus.py ------------------------------------------
def test_fmu_state_restores_and_serializes_a_run(native_fmus):
    a = Host(native_fmus["MaglevPlanarMotor"], "a")
    a.init(seed=4, i_A2=-5.0, i_C2=-5.0)
    a.run(300)
    state = a.fmu.getFMUstate()
    blob = a.fmu.serializeFMUstate(state)
    t_saved = a.t
    a.run(300)
    first = (a.get("z"), a.get("vz"), a.get("u_A2"))
    a.fmu.setFMUstate(state)
    a.t = t_saved
    a.run(300)
    assert (a.get("z"), a.get("vz"), a.get("u_A2")) == first
    b = Host(native_fmus["MaglevPlanarMotor"], "b")
    b.init(seed=4, i_A2=-5.0, i_C2=-5.0)
    b.fmu.setFMUstate(b.fmu.deSerializeFMUstate(blob))
    b.t = t_saved
    b.run(300)
    assert (b.get("z"), b.get("vz"), b.get("u_A2")) == first and first[0] > 0
    a.fmu.freeFMUstate(state)
    for h in (a, b):
        h.fmu.terminate()
        h.fmu.freeInstance()


# --- hosts without Python ----------------------------------------------------------------------
@pytest.mark.slow
def test_fmpy_alone_runs_the_native_fmus(native_fmus, tmp_path):
    """A venv with fmpy and nothing of this project (no numpy-based physics, no pythonfmu)."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    pip = subprocess.run([str(venv / "bin" / "pip"), "install", "-q", "fmpy"],
                         capture_output=True, text=True)
    assert pip.returncode == 0, pip.stderr[-2000:]
    code = ("import importlib.util, sys\n"
            "assert all(importlib.util.find_spec(m) is None for m in "
            "('maglev', 'pythonfmu', 'scipy', 'cosim'))\n"
            "from fmpy import simulate_fmu\n"
            f"r = simulate_fmu({str(native_fmus['MaglevPlanarMotor'])!r}, stop_time=5e-3, "
            "step_size=1e-5, output=['z'], start_values={'i_A2': -5.0, 'i_C2': -5.0, "
            "'amp_err': 0.0})\n"
            "print(repr(float(r['z'][-1])))\n")
    out = subprocess.run([str(venv / "bin" / "python"), "-c", code], cwd=tmp_path,
                         capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    ref = simulate_fmu(str(native_fmus["MaglevPlanarMotor"]), stop_time=5e-3, step_size=1e-5,
                       output=["z"], start_values={"i_A2": -5.0, "i_C2": -5.0, "amp_err": 0.0})
    assert float(out.stdout.strip()) == float(ref["z"][-1]) > 0


def short_native_paper(native_fmus, recorder_fmu=None, record_file=None) -> dict:
    """The paper scenario to 0.2 s (landing at 0.1 s), Jacobi (what ecos computes), errors on."""
    return paper_docs.short_paper(native_fmus,
                                  probe=(recorder_fmu, record_file) if recorder_fmu else None)


def test_ecos_cli_runs_the_native_ssp_in_an_empty_environment(native_fmus, tmp_path):
    recorder = vendor.recorder(tmp_path / "vendor", unit="m")
    z = run_scenario(short_native_paper(native_fmus), plots=False)["plant.z"]
    rec = tmp_path / "ecos_probe.txt"
    files = export_ssp(check(short_native_paper(native_fmus, recorder, rec)),
                       tmp_path / "system.ssp")
    # env -i, but for ecos's own libtbb when it comes from PyPI's wheel: nothing of Python
    p = run_ecos_cli(files["ssp"], 1e-5, 0.2, tmp_path, files["events"], env=ecos_lib_env())
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    values, _ = read_recorder(rec)
    done = len(values)
    assert done >= 19999
    got = np.array([values[k] for k in range(done)])
    # exact: the same native FMUs fed the same values by the same Jacobi steps
    assert np.array_equal(got, z[:done])
    assert z.max() == pytest.approx(1e-3, rel=1e-2)


def test_ecos_python_api_runs_the_native_ssp(native_fmus, tmp_path):
    z = run_scenario(short_native_paper(native_fmus), plots=False)["plant.z"]
    files = export_ssp(check(short_native_paper(native_fmus)), tmp_path / "system.ssp")
    r = run_ecos_python(files["ssp"], 1e-5, 20000, files["events"], record=["plant::z"],
                        tmp=tmp_path)
    assert np.array_equal(np.array(r["values"]["plant::z"]), z)    # exact, as above
