"""The native flavour as FMI 3.0 co-simulation FMUs (models/native/fmi3/fmi3_glue.c with the
unchanged model files): standard-clean, the FMI 2 native interface variable for variable,
the same numbers bit for bit, the model's errors, FMU states, the win64 exports."""

import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from models.build_native import build_all
from models.interface import INTERFACES

MODELS = list(INTERFACES)
PLANT_START = {"i_A2": -5.0, "i_C2": -5.0, "amp_err": 0.005, "seed": 3}
CS_FUNCTIONS = [
    "fmi3GetVersion", "fmi3SetDebugLogging", "fmi3InstantiateCoSimulation",
    "fmi3FreeInstance", "fmi3EnterInitializationMode", "fmi3ExitInitializationMode",
    "fmi3Terminate", "fmi3Reset", "fmi3GetFloat64", "fmi3SetFloat64", "fmi3GetInt32",
    "fmi3SetInt32", "fmi3GetBoolean", "fmi3SetBoolean", "fmi3GetString", "fmi3SetString",
    "fmi3GetFMUState", "fmi3SetFMUState", "fmi3FreeFMUState", "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState", "fmi3DeserializeFMUState", "fmi3DoStep", "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives", "fmi3EnterEventMode", "fmi3InstantiateModelExchange",
    "fmi3InstantiateScheduledExecution",
]


def test_build_layout_and_idempotent(native3_fmus, tmp_path):
    lines = []
    before = {n: p.read_bytes() for n, p in native3_fmus.items()}
    for p in native3_fmus.values():       # copies: the session's folder is shared, read only
        shutil.copy2(p, tmp_path)
    build_all(tmp_path, log=lines.append, fmi_version=3)
    assert len(lines) == len(INTERFACES) and all(line.endswith("up to date") for line in lines)
    assert {n: (tmp_path / p.name).read_bytes() for n, p in native3_fmus.items()} == before
    for name, path in native3_fmus.items():
        names = set(zipfile.ZipFile(path).namelist())
        assert {"modelDescription.xml", f"binaries/x86_64-linux/{name}.so",
                "sources/buildDescription.xml", "sources/fmi3_glue.c",
                f"sources/{name}.c"} <= names
        if shutil.which("x86_64-w64-mingw32-gcc"):
            assert f"binaries/x86_64-windows/{name}.dll" in names
        assert not any("fmi2" in n for n in names)


@pytest.mark.parametrize("name", MODELS)
def test_fmpy_validate_finds_no_problem(native3_fmus, name):
    assert validate_fmu(str(native3_fmus[name])) == []


@pytest.mark.parametrize("name", MODELS)
def test_interface_equals_fmi2_native(native3_fmus, native_fmus, name):
    md3 = read_model_description(str(native3_fmus[name]))
    md2 = read_model_description(str(native_fmus[name]))
    assert md3.fmiVersion == "3.0" and md2.fmiVersion == "2.0"
    assert md3.coSimulation.modelIdentifier == name
    assert md3.modelExchange is None and md3.scheduledExecution is None
    types = {"Float64": "Real", "Int32": "Integer", "Boolean": "Boolean", "String": "String",
             "Enumeration": "Enumeration"}
    independent = [v for v in md3.modelVariables if v.causality == "independent"]
    assert [(v.name, v.type) for v in independent] == [("time", "Float64")]
    vs3 = [v for v in md3.modelVariables if v.causality != "independent"]
    assert len(vs3) == len(md2.modelVariables)
    for v3, v2 in zip(vs3, md2.modelVariables, strict=True):
        for attr in ("name", "valueReference", "causality", "variability", "start",
                     "description"):
            assert getattr(v3, attr) == getattr(v2, attr), (v2.name, attr)
        assert types[v3.type] == v2.type, v2.name
        u3 = v3.declaredType.unit if v3.declaredType else v3.unit
        assert u3 == v2.unit, v2.name
        if v2.type == "Enumeration":        # the same type of the same items and values
            assert v3.declaredType.name == v2.declaredType.name, v2.name
            assert [(i.name, i.value) for i in v3.declaredType.items] == \
                [(i.name, i.value) for i in v2.declaredType.items], v2.name
    assert [u.name for u in md3.unitDefinitions] == sorted(
        {u.name for u in md2.unitDefinitions} | {"s"})
    assert [o.variable.name for o in md3.outputs] == [o.variable.name for o in md2.outputs]
    assert (md3.defaultExperiment.stopTime, md3.defaultExperiment.stepSize) == (
        md2.defaultExperiment.stopTime, md2.defaultExperiment.stepSize)


def test_plant_bit_identical_to_fmi2(native3_fmus, native_fmus):
    kw = dict(stop_time=2000 * 1e-5, step_size=1e-5, output_interval=1e-5,
              start_values=PLANT_START)
    r3 = simulate_fmu(str(native3_fmus["MaglevPlanarMotor"]), **kw)
    r2 = simulate_fmu(str(native_fmus["MaglevPlanarMotor"]), **kw)
    assert len(r3) == len(r2) == 2001
    outputs = [v.name for v in INTERFACES["MaglevPlanarMotor"].variables
               if v.causality == "output"]
    assert set(outputs) <= set(r3.dtype.names)
    for name in ["time", *outputs]:
        assert np.array_equal(r3[name], r2[name]), name
    assert np.ptp(r3["z"]) > 0      # it moved: the comparison is not of constants


def test_controllers_and_meter_equal_fmi2(native3_fmus, native_fmus):
    for name in ("PowerEstimator", "FalseGapController", "DesiredGapController"):
        kw = dict(stop_time=2e-3, step_size=1e-5, output_interval=1e-5)
        r3 = simulate_fmu(str(native3_fmus[name]), **kw)
        r2 = simulate_fmu(str(native_fmus[name]), **kw)
        for out in r2.dtype.names:
            assert np.array_equal(r3[out], r2[out]), (name, out)


def _slave(path: Path, tmp_path: Path, messages: list):
    md = read_model_description(str(path))
    unzipped = extract(str(path), unzipdir=str(tmp_path / path.stem))
    fmu = FMU3Slave(guid=md.guid, unzipDirectory=unzipped,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="t")
    fmu.instantiate(logMessage=lambda env, status, cat, msg: messages.append(
        (status, cat.decode(), msg.decode())))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return fmu, vr


def test_bad_parameter_reports_the_model_message(native3_fmus, tmp_path):
    messages = []
    with pytest.raises(FMICallException):
        simulate_fmu(str(native3_fmus["MaglevPlanarMotor"]), stop_time=1e-4, step_size=1e-5,
                     start_values={"m": -1.0},
                     logger=lambda env, status, cat, msg: messages.append(msg.decode()))
    assert any("parameter m = -1.0 must be > 0" in m for m in messages), messages
    # and directly: fmi3Error, the message, then only getters and reset
    messages = []
    fmu, vr = _slave(native3_fmus["MaglevPlanarMotor"], tmp_path, messages)
    fmu.setFloat64([vr["m"]], [-1.0])
    fmu.enterInitializationMode()
    with pytest.raises(FMICallException, match="status 3"):       # fmi3Error
        fmu.exitInitializationMode()
    assert (3, "logStatusError") == messages[-1][:2]
    assert "parameter m = -1.0 must be > 0" in messages[-1][2]
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, 1e-5)
    assert "not allowed in phase 'error'" in messages[-1][2]
    assert fmu.getFloat64([vr["m"]]) == [-1.0]
    fmu.reset()
    fmu.freeInstance()


def test_unsupported_entry_points_are_logged_errors(native3_fmus, tmp_path):
    messages = []
    fmu, vr = _slave(native3_fmus["PowerEstimator"], tmp_path, messages)
    with pytest.raises(FMICallException):
        fmu.enterEventMode()
    assert "not supported" in messages[-1][2]
    with pytest.raises(FMICallException):
        fmu.fmi3EnterContinuousTimeMode(fmu.component)
    assert "co-simulation only" in messages[-1][2]
    int_vr = next(v.valueReference for v in read_model_description(
        str(native3_fmus["PowerEstimator"])).modelVariables if v.type == "Int32")
    with pytest.raises(FMICallException):       # a variable of another type is refused
        fmu.setFloat64([int_vr], [1.0])
    assert "is of type Int32, not Float64" in messages[-1][2]
    with pytest.raises(FMICallException):
        fmu.setFloat64([len(vr) + 5], [1.0])
    assert "does not exist" in messages[-1][2]
    fmu.freeInstance()


def test_fmu_state_restores_a_run(native3_fmus, tmp_path):
    messages = []
    fmu, vr = _slave(native3_fmus["MaglevPlanarMotor"], tmp_path, messages)
    for k, v in PLANT_START.items():
        (fmu.setInt32 if k == "seed" else fmu.setFloat64)([vr[k]], [v])
    fmu.enterInitializationMode(startTime=0.0)
    fmu.exitInitializationMode()
    outs = [vr[v.name] for v in INTERFACES["MaglevPlanarMotor"].variables
            if v.causality == "output" and v.type == "Real"]
    h, t = 1e-5, 0.0

    def run(n):
        nonlocal t
        rows = []
        for _ in range(n):
            *_, last = fmu.doStep(t, h)
            assert last == t + h
            t = last
            rows.append(fmu.getFloat64(outs))
        return rows

    run(300)
    state = fmu.getFMUState()
    t0 = t
    first = run(300)
    fmu.setFMUState(state)
    t = t0
    assert fmu.getFloat64([vr["time"]]) == [t0]
    assert run(300) == first
    blob = fmu.serializeFMUState(state)
    restored = fmu.deserializeFMUState(blob)
    fmu.setFMUState(restored)
    t = t0
    assert run(300) == first
    fmu.freeFMUState(restored)
    fmu.freeFMUState(state)
    fmu.terminate()
    fmu.freeInstance()
    assert not any(m[0] >= 3 for m in messages), messages


@pytest.mark.skipif(not shutil.which("x86_64-w64-mingw32-objdump"), reason="no mingw objdump")
def test_win64_dll_exports_fmi3_functions(native3_fmus, tmp_path):
    name = "MaglevPlanarMotor"
    with zipfile.ZipFile(native3_fmus[name]) as z:
        dll = tmp_path / f"{name}.dll"
        dll.write_bytes(z.read(f"binaries/x86_64-windows/{name}.dll"))
    out = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(dll)], capture_output=True,
                         text=True, check=True).stdout
    exported = set(out.split("[Ordinal/Name Pointer] Table", 1)[1].split()) if \
        "[Ordinal/Name Pointer] Table" in out else set(out.split())
    missing = [f for f in CS_FUNCTIONS if f not in exported]
    assert not missing, missing
    assert not any(w.startswith("fmi2") for w in exported)
