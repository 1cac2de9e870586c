"""FMI 3.0 FMUs in the independent masters: ecos (PyPI ecospy 0.7.2, its Python API and its
CLI) runs them, libcosim (PyPI libcosimpy 0.0.6, the newest there is) does not.

* ecos: the project's FMI 3 native set (cosim build --native --fmi3) on the shortened paper
  scenario, exported as SSP, gives z(t) equal bit for bit to cosim's Jacobi run of the FMI 2
  native set (the FMI 3 plant equals the FMI 2 plant bit for bit, tests/test_native_fmi3.py,
  and ecos steps Jacobi); the CLI the same with an FMI 2 Recorder in the FMI 3 system. The
  FMI 3 test FMUs of tests/fmi3_fmus: BouncingBall and VanDerPol equal fmpy making the same
  calls bit for bit; what ecos gets wrong is pinned (see docs/interop.md, "FMI 3"):
  it ignores terminateSimulation and fmi3Error from fmi3DoStep.
* libcosim: its importer knows FMI 1.0 and 2.0 only ("Unsupported FMI version").

Every ecos and libcosim run is a process of its own (as in tests/interop_ecos.py).
"""

from __future__ import annotations

import json
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi3 import FMU3Slave

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE / "vendor_fmus"))

import paper_docs  # noqa: E402
import vendor_build as vendor  # noqa: E402
from interop_ecos import (  # noqa: E402
    ecos_env,
    preload_tbb,
    read_ecos_csv,
    read_recorder,
    run_ecos_cli,
    run_ecos_python,
)
from test_fmi3_fmus import ball_impacts  # noqa: E402

preload_tbb()  # PyPI's libtbb.so.12 (the test extra's tbb wheel), before ecospy loads

from cosim.api import check, run_scenario  # noqa: E402
from cosim.ssp.export import export_ssp  # noqa: E402

H = 1e-5
STOP = 0.2
N = round(STOP / H)
PAPER_MODELS = ("FalseGapController", "MaglevPlanarMotor", "PowerEstimator")


@pytest.fixture(scope="module")
def fmi2_jacobi_z(native_fmus):
    """z(t) of cosim's Jacobi run of the FMI 2 native set: the reference."""
    res = run_scenario(paper_docs.short_paper(native_fmus, stop=STOP, errors=False),
                       plots=False)
    z = np.asarray(res["plant.z"])
    assert len(z) == N + 1 and z.max() == pytest.approx(1e-3, rel=1e-3) and z[-1] == 0.0
    return z


def _fmi3_ssp(native3_fmus, tmp_path, probe=None):
    doc = paper_docs.short_paper(native3_fmus, stop=STOP, errors=False, probe=probe)
    files = export_ssp(check(doc), tmp_path / "system.ssp")
    with zipfile.ZipFile(files["ssp"]) as z:
        fmus = [n for n in z.namelist() if n.endswith(".fmu")]
        for n in fmus:
            if "Recorder" not in n:
                md = z.read(n)
                (tmp_path / "md.fmu").write_bytes(md)
                assert read_model_description(str(tmp_path / "md.fmu")).fmiVersion == "3.0"
    return files


# --- ecos, the project's FMI 3 FMUs -------------------------------------------------------

def test_ecos_python_api_runs_the_fmi3_paper_scenario(native3_fmus, fmi2_jacobi_z, tmp_path):
    files = _fmi3_ssp(native3_fmus, tmp_path)
    r = run_ecos_python(files["ssp"], H, N, files["events"], record=["plant::z"], tmp=tmp_path)
    z = np.array(r["values"]["plant::z"])
    assert len(z) == N + 1
    # bit for bit: the same model code and the same Jacobi order of calls, against cosim on
    # the FMI 2 set and cosim on the same FMI 3 set
    assert np.array_equal(z, fmi2_jacobi_z), np.max(np.abs(z - fmi2_jacobi_z))
    res = run_scenario(paper_docs.short_paper(native3_fmus, stop=STOP, errors=False), plots=False)
    assert np.array_equal(z, np.asarray(res["plant.z"]))


def test_ecos_cli_runs_the_fmi3_paper_scenario_with_an_fmi2_recorder(native3_fmus, fmi2_jacobi_z,
                                                                      tmp_path):
    """The standalone ecos binary on FMI 3 FMUs plus one FMI 2 FMU (the Recorder, fed by
    plant.z, writing every value at full precision)."""
    rec = vendor.recorder(tmp_path / "vendor", unit="m")
    out = tmp_path / "ecos_probe.txt"
    files = _fmi3_ssp(native3_fmus, tmp_path, probe=(rec, out))
    p = run_ecos_cli(files["ssp"], H, STOP, tmp_path, files["events"])
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    values, last = read_recorder(out)
    done = len(values)  # ecos steps while t + h <= stop with t summed: maybe one step short
    assert done in (N - 1, N) and sorted(values) == list(range(done))
    got = np.array([values[k] for k in range(done)])
    assert np.array_equal(got, fmi2_jacobi_z[:done])
    assert last == fmi2_jacobi_z[done]
    head, rows = read_ecos_csv(tmp_path / "system.csv")
    zc = np.array([r[head.index("plant::z[REAL]")] for r in rows])
    assert len(zc) == done + 1
    assert np.max(np.abs(zc - fmi2_jacobi_z[: done + 1])) <= 5e-7  # its "%f" rounding


# --- ecos, the FMI 3 test FMUs ------------------------------------------------------------

ECOS_RUNNER = r'''
import json, sys
from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure
cfg = json.load(open(sys.argv[1]))
EcosLib.set_log_level("debug")
ss = EcosSimulationStructure()
for name, path in cfg["models"].items():
    ss.add_model(name, path)
for kind, src, dst in cfg["connections"]:
    getattr(ss, "make_" + kind + "_connection")(src, dst)
if cfg["parameters"]:
    ss.add_parameter_set("p", cfg["parameters"])
sim = EcosSimulation(structure=ss, step_size=cfg["h"])
if not sim.init(0.0, "p" if cfg["parameters"] else None):
    raise SystemExit("ecos init failed: " + EcosLib.get_last_error())
get = {"real": sim.get_real, "int": sim.get_integer, "bool": sim.get_bool,
       "string": sim.get_string}
def row():
    return [get[kind](ident) for ident, kind in cfg["record"]]
times, rows = [sim.get_time()], [row()]
for _ in range(cfg["n"]):
    times.append(sim.step(1))
    rows.append(row())
sim.terminate()
sim.free()
json.dump({"t": times, "rows": rows}, open(sys.argv[2], "w"))
'''


def run_ecos(tmp_path, models, record, h, n, parameters=None, connections=(), raw=False):
    """ecos's Python API in a process of its own: its times and the recorded values (a
    float array; raw=True: lists as ecos gave them) after each of n steps, and its log."""
    cfg = tmp_path / "ecos.json"
    out = tmp_path / "ecos_out.json"
    cfg.write_text(json.dumps({"models": {k: str(v) for k, v in models.items()},
                               "record": record, "h": h, "n": n,
                               "parameters": parameters or {},
                               "connections": list(connections)}))
    p = subprocess.run([sys.executable, "-c", ECOS_RUNNER, str(cfg), str(out)],
                       capture_output=True, text=True, env=ecos_env(), timeout=600)
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    r = json.loads(out.read_text())
    rows = r["rows"] if raw else np.array(r["rows"], dtype=float)
    return np.array(r["t"]), rows, p.stdout + p.stderr


def fmpy_same_calls(fmu, tmp_path, names, h, n, start=None):
    """The calls ecos makes (fixed h, the time summed step by step), with fmpy's FMU3Slave."""
    md = read_model_description(str(fmu))
    unzip = tmp_path / ("unzip_" + md.coSimulation.modelIdentifier)
    zipfile.ZipFile(fmu).extractall(unzip)
    vr = {v.name: v for v in md.modelVariables}
    s = FMU3Slave(guid=md.guid, unzipDirectory=str(unzip),
                  modelIdentifier=md.coSimulation.modelIdentifier, instanceName="ref")
    s.instantiate()
    for name, value in (start or {}).items():
        s.setFloat64([vr[name].valueReference], [value])
    s.enterInitializationMode(startTime=0.0)
    s.exitInitializationMode()

    def row():
        return [float((s.getFloat64 if vr[x].type == "Float64" else s.getInt32)(
            [vr[x].valueReference])[0]) for x in names]

    t, rows = 0.0, [row()]
    for _ in range(n):
        s.doStep(t, h)
        t += h
        rows.append(row())
    s.terminate()
    s.freeInstance()
    return np.array(rows)


@pytest.mark.parametrize("name, names, h, n, start", [
    ("BouncingBall", ["h", "v", "bounces"], 0.01, 300, {"e": 0.8}),
    ("VanDerPol", ["x0", "x1"], 0.01, 2000, {"mu": 2.0}),
])
def test_ecos_runs_the_fmi3_test_fmus_as_fmpy_does(fmi3_test_fmus, tmp_path, name, names, h,
                                                   n, start):
    fmu = fmi3_test_fmus[name]
    kinds = {"bounces": "int"}
    t, rows, _ = run_ecos(tmp_path, {"m": fmu}, [[f"m::{x}", kinds.get(x, "real")]
                                                 for x in names], h, n,
                          parameters={f"m::{k}": v for k, v in start.items()})
    ref = fmpy_same_calls(fmu, tmp_path, names, h, n, start)
    assert len(rows) == n + 1
    assert np.array_equal(rows, ref), np.max(np.abs(rows - ref))  # bit for bit
    if name == "BouncingBall":  # it bounced, inside the steps, when the closed form does
        times, _ = ball_impacts(e=start["e"])
        assert rows[-1, 2] == np.sum(times <= h * n) == 6 and rows[:, 0].min() >= 0


FEED = [("Float64", "real", -1.7976931348623157e308), ("Int32", "int", -(2**31)),
        ("Boolean", "bool", True), ("String", "string", "ünï ✓ text")]


def test_ecos_feeds_float64_int32_boolean_string_through(fmi3_test_fmus, tmp_path):
    """Two Feedthrough FMUs a -> b connected through ecos's four kinds, a's inputs from
    ecos's parameter set at extremes: b's Float64, Int32 and Boolean outputs equal them
    exactly. Strings do not come back: ecos calls fmi3SetString with the parameter's value,
    but its get_string reads every FMI 3 String as "" (an FMI 2 String parameter, the
    Recorder's file, reads back right in the same ecos). Connecting a Float32 as well breaks
    the reals: ecos reads every real of a with fmi3GetFloat64, which the FMU refuses for
    Float32_output; ecos goes on and b's Float64 input stays 0."""
    fmu = fmi3_test_fmus["Feedthrough"]
    conns = [[kind, f"a::{t}_output", f"b::{t}_input"] for t, kind, _ in FEED]
    params = {f"a::{t}_input": v for t, _, v in FEED}
    record = [[f"b::{t}_output", kind] for t, kind, _ in FEED]
    _, rows, log = run_ecos(tmp_path, {"a": fmu, "b": fmu}, record, 0.1, 3, params, conns,
                            raw=True)
    assert rows[1:] == [[v for _, _, v in FEED[:3]] + [""]] * 3
    assert "Error" not in log
    conns.append(["real", "a::Float32_output", "b::Float32_input"])
    _, rows, log = run_ecos(tmp_path, {"a": fmu, "b": fmu}, record, 0.1, 3, params, conns,
                            raw=True)
    assert "fmi3GetFloat64: Float32_output (value reference 2) is a Float32" in log
    assert [r[0] for r in rows] == [0.0] * 4


def test_ecos_ignores_terminate_simulation_and_step_errors(fmi3_test_fmus, tmp_path):
    """Terminator asks to stop at t_stop = 0.3 s (terminateSimulation out of fmi3DoStep). ecos
    0.7.2 does not look at the flag (its fmi3_slave::step returns status == fmi3OK only) and
    steps again; our FMU refuses that step with fmi3Error, which ecos does not act on either:
    its time runs on to 0.6 s while the FMU stays at 0.3 s."""
    t, rows, log = run_ecos(tmp_path, {"t": fmi3_test_fmus["Terminator"]},
                            [["t::time_reached", "real"], ["t::steps", "int"]], 0.1, 6,
                            parameters={"t::t_stop": 0.3})
    assert t[-1] == pytest.approx(0.6)
    assert rows[-1].tolist() == [pytest.approx(0.3), 3]
    assert log.count("the FMU asked to terminate the simulation") == 3


# --- libcosim -----------------------------------------------------------------------------

LIBCOSIM_PROBE = r'''
import json, sys
from libcosimpy.CosimExecution import CosimExecution
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
from libcosimpy.CosimSlave import CosimLocalSlave
from libcosimpy._internal import get_last_error_message
log_output_level(CosimLogLevel.ERROR)
ssp, fmus = sys.argv[1], sys.argv[2:]
out = {"slaves": []}
for f in fmus:
    s = CosimLocalSlave(fmu_path=f, instance_name="x")
    # a NULL slave: libcosimpy does not check, and add_local_slave would segfault
    out["slaves"].append([bool(s.ptr()), get_last_error_message()])
try:
    CosimExecution.from_ssp_file(ssp, step_size=10000)
    out["ssp"] = "loaded"
except AssertionError as e:
    out["ssp"] = str(e) + " | " + get_last_error_message()
print(json.dumps(out))
'''


def test_libcosim_cannot_load_fmi3_fmus(native3_fmus, fmi3_test_fmus, tmp_path):
    """libcosimpy 0.0.6 (the newest on PyPI) bundles a libcosim whose importer recognises
    fmiVersion 1.0 and 2.0 only: every FMI 3 FMU, ours and the test ones, is refused with
    errc::unsupported_feature "Unsupported FMI version for FMU '...'", as a local slave and
    inside an SSP. When a libcosim with FMI 3 reaches PyPI this test fails: then compare it
    numerically instead."""
    files = _fmi3_ssp(native3_fmus, tmp_path)
    fmus = [*(native3_fmus[m] for m in PAPER_MODELS), *fmi3_test_fmus.values()]
    p = subprocess.run([sys.executable, "-c", LIBCOSIM_PROBE, files["ssp"], *map(str, fmus)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    out = json.loads(p.stdout.strip().splitlines()[-1])
    for f, (created, err) in zip(fmus, out["slaves"], strict=True):
        assert not created and err == f"Unsupported feature: Unsupported FMI version for FMU '{f}'"
    assert out["ssp"].startswith("Unable to create execution from path")
    assert "Unsupported FMI version for FMU" in out["ssp"]
