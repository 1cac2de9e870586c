"""The FMUs in an independent FMI importer, ecos (PyPI ecospy): `cosim export-ssp` packages,
run unchanged through ecos's Python API and its standalone CLI binary.

ecos steps every FMU at once (Jacobi: each sees the others' outputs of the previous step),
so its z(t) is compared with `cosim run --algorithm jacobi` on the same scenario, with the
random errors off (plant.amp_err = 0, estimator.error_model = "none"): equal within 1e-12 m
at every recorded time. The ecos CLI writes its CSV with 6 decimals ("%f"), so for the
1e-12 comparison the scenario carries a Recorder (a small C FMU, tests/vendor_fmus) fed by
plant.z, which writes every value it receives at full precision.
"""

import functools
import json
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest

from cosim.api import check, run_scenario
from cosim.ssp.export import NS, PARAMETER_SET, export_ssp

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
SCENARIOS = ROOT / "scenarios"
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE / "vendor_fmus"))

import paper_docs  # noqa: E402
import vendor_build as vendor  # noqa: E402
from interop_ecos import (  # noqa: E402
    ecos_binary,
    ecos_env,
    plain_pythonfmu_copy,
    preload_tbb,
    read_ecos_csv,
    read_recorder,
    run_ecos_cli,
    run_ecos_python,
)
from paper_docs import INSTANCES  # noqa: E402

try:
    preload_tbb()                       # PyPI's libtbb.so.12 (the test extra's tbb wheel)
    import ecospy  # noqa: F401
    HAVE_ECOS = True
    ECOS_WHY = ""
except (ImportError, OSError) as e:  # OSError: libecosc.so without libtbb12
    HAVE_ECOS = False
    ECOS_WHY = f"ecospy not usable ({e}); pip install ecospy tbb (the test extra)"


def needs_ecos(test):
    """ecos is a test requirement (the `test` extra and .ci/run install it): without it the
    test fails and says what to install, rather than skipping and hiding the gap."""
    if HAVE_ECOS:
        return test

    @functools.wraps(test)
    def missing(*args, **kwargs):
        pytest.fail(ECOS_WHY)
    return missing


H = 1e-5
STOP = 0.2
N = round(STOP / H)


@pytest.fixture(scope="module")
def fmus(python_fmus):
    dest = next(iter(python_fmus.values())).parent      # built once per session (conftest)
    return {"controller": dest / "FalseGapController.fmu",
            "plant": dest / "MaglevPlanarMotor.fmu",
            "estimator": dest / "PowerEstimator.fmu"}


@pytest.fixture(scope="module")
def recorder(tmp_path_factory):
    return vendor.recorder(tmp_path_factory.mktemp("vendor"), unit="m")


def short_paper(fmus, recorder_fmu=None, record_file=None):
    """The paper scenario shortened to 0.2 s (landing at 0.1 s), errors off."""
    models = {model: fmus[inst] for inst, model in INSTANCES}
    return paper_docs.short_paper(models, stop=STOP, errors=False,
                                  probe=(recorder_fmu, record_file) if recorder_fmu else None)


@pytest.fixture(scope="module")
def cosim_jacobi(fmus):
    return run_scenario(short_paper(fmus), plots=False)


# --- the package -------------------------------------------------------------------------

def test_export_ssp_writes_a_complete_system_structure(fmus, tmp_path):
    doc = short_paper(fmus)
    ck = check(doc)
    out = tmp_path / "system.ssp"
    r = subprocess.run([sys.executable, "-m", "cosim.cli", "export-ssp",
                        str(_write(tmp_path, doc)), "-o", str(out)],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "system.events.xml").is_file()
    with zipfile.ZipFile(out) as z:
        names = set(z.namelist())
        root = ET.fromstring(z.read("SystemStructure.ssd"))
        assert z.read("resources/events.xml") == (tmp_path / "system.events.xml").read_bytes()
    assert root.tag == f"{{{NS['ssd']}}}SystemStructureDescription"
    assert root.get("version") == "1.0"
    comps = {c.get("name"): c for c in root.iter(f"{{{NS['ssd']}}}Component")}
    assert set(comps) == {"controller", "plant", "estimator"}
    for name, c in comps.items():
        assert c.get("source") in names and c.get("source").endswith(".fmu")
        assert c.get("type") == "application/x-fmu-sharedlibrary"
        info = ck.infos[name]
        conns = {k.get("name"): k for k in c.iter(f"{{{NS['ssd']}}}Connector")}
        for v in info.variables.values():
            if v.causality in ("input", "output", "parameter"):
                assert conns[v.name].get("kind") == v.causality
                t = conns[v.name][0]     # an Enumeration's: ssc:Integer (FMI sets it so)
                assert t.tag == f"{{{NS['ssc']}}}{'Integer' if v.items else v.type}"
                assert t.get("unit") == v.unit
    # every connection, patterns expanded
    got = {(c.get("startElement"), c.get("startConnector"), c.get("endElement"),
            c.get("endConnector")) for c in root.iter(f"{{{NS['ssd']}}}Connection")}
    assert got == {(c.src, c.src_var.name, c.dst, c.dst_var.name) for c in ck.connections}
    assert len(got) == 25
    # the scenario's parameter values, as one parameter set, with units
    ps = {}
    for comp in comps.values():
        for s in comp.iter(f"{{{NS['ssv']}}}ParameterSet"):
            assert s.get("name") == PARAMETER_SET
            for p in s.iter(f"{{{NS['ssv']}}}Parameter"):
                ps[(comp.get("name"), p.get("name"))] = (p[0].tag.split("}")[1], p[0].attrib)
    assert ps[("plant", "amp_err")] == ("Real", {"value": "0.0", "unit": "1"})
    assert ps[("plant", "seed")] == ("Integer", {"value": "1"})
    # an Enumeration's value as an ssv:Integer (ecos knows no ssv:Enumeration); its
    # type, with the items, in ssd:Enumerations
    assert ps[("estimator", "error_model")] == ("Integer", {"value": "1"})
    enum = {e.get("name"): [(i.get("name"), i.get("value")) for i in e]
            for e in root.find(f"{{{NS['ssd']}}}Enumerations")}
    assert enum["ErrorModel"] == [("none", "1"), ("paper", "2"), ("sensor", "3"), ("adc", "4")]
    assert ps[("controller", "levitate")] == ("Boolean", {"value": "false"})
    assert ps[("controller", "z_ce")] == ("Real", {"value": "0.001", "unit": "m"})
    # every unit used is defined, with its SI base units
    units = {u.get("name"): u[0].attrib for u in root.iter(f"{{{NS['ssc']}}}Unit")}
    assert units["V"] == {"kg": "1", "m": "2", "s": "-3", "A": "-1"}
    used = {e.get("unit") for e in root.iter() if e.get("unit")}
    assert used <= set(units)
    exp = root.find(f"{{{NS['ssd']}}}DefaultExperiment")
    assert (float(exp.get("startTime")), float(exp.get("stopTime"))) == (0.0, STOP)
    # OpenModelica's annotation first (OMSimulator reads the first), then cosim's
    anns = exp.findall(f".//{{{NS['ssc']}}}Annotation")
    assert [a.get("type") for a in anns] == ["org.openmodelica", "org.cosim.experiment"]
    ann = anns[1]
    ex = ann[0]
    assert float(ex.get("stepSize")) == H and ex.get("algorithm") == "jacobi"
    assert [(e.get("time"), e.get("value")) for e in ex] == [("0.0", "true"), ("0.1", "false")]


def _write(tmp_path, doc, name="system.json"):
    p = tmp_path / name
    p.write_text(json.dumps(doc))
    return p


def test_export_ssp_refuses_bad_input(fmus, tmp_path):
    def cli(*args):
        return subprocess.run([sys.executable, "-m", "cosim.cli", "export-ssp", *args],
                              capture_output=True, text=True, cwd=ROOT)

    doc = short_paper(fmus)
    doc["connections"].append({"from": "plant.zz", "to": "controller.P_z"})
    r = cli(str(_write(tmp_path, doc)), "-o", str(tmp_path / "x.ssp"))
    assert r.returncode == 2
    assert "$.connections[6].from: plant.zz: unknown output 'zz'" in r.stderr
    assert not (tmp_path / "x.ssp").exists()
    r = cli(str(_write(tmp_path, short_paper(fmus))), "-o", str(tmp_path / "x.zip"))
    assert r.returncode == 2 and "output file must end in .ssp" in r.stderr
    r = cli(str(tmp_path / "missing.json"), "-o", str(tmp_path / "x.ssp"))
    assert r.returncode == 2 and "missing.json: scenario file not found" in r.stderr


# --- ecos ----------------------------------------------------------------------------------

@needs_ecos
def test_ecos_python_api_equals_cosim_jacobi(fmus, cosim_jacobi, tmp_path):
    files = export_ssp(check(short_paper(fmus)), tmp_path / "system.ssp")
    r = run_ecos_python(files["ssp"], H, N, files["events"], record=["plant::z"], tmp=tmp_path)
    z_ecos = np.array(r["values"]["plant::z"])
    z = cosim_jacobi["plant.z"]
    assert len(z_ecos) == len(z) == N + 1
    # exact: the same FMUs fed the same values by the same Jacobi steps on this machine
    assert np.array_equal(z_ecos, z)
    # a real trajectory: takeoff to z_ce = 1 mm, landing after the event at 0.1 s
    assert z.max() == pytest.approx(1e-3, rel=1e-3) and z[-1] == 0.0


@needs_ecos
def test_gauss_seidel_is_not_what_ecos_computes(fmus, cosim_jacobi):
    gs = run_scenario(short_paper(fmus), algorithm="gauss-seidel", plots=False)
    assert np.max(np.abs(gs["plant.z"] - cosim_jacobi["plant.z"])) > 1e-7


@needs_ecos
def test_ecos_cli_equals_cosim_jacobi(fmus, recorder, tmp_path):
    """The standalone ecos binary, no Python in its environment: our FMUs load Python by
    themselves. z from the recorder (full precision) and from ecos's CSV (6 decimals)."""
    rec_cosim = tmp_path / "cosim_probe.txt"
    res = run_scenario(short_paper(fmus, recorder, rec_cosim), plots=False)
    z = res["plant.z"]
    rec_ecos = tmp_path / "ecos_probe.txt"
    files = export_ssp(check(short_paper(fmus, recorder, rec_ecos)), tmp_path / "system.ssp")
    p = run_ecos_cli(files["ssp"], H, STOP, tmp_path, files["events"])
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    values, last = read_recorder(rec_ecos)
    # ecos steps while t + h <= stop with its time summed up step by step, so it may stop
    # one step short; every step it did is compared
    done = len(values)
    assert done in (N - 1, N) and sorted(values) == list(range(done))
    got = np.array([values[k] for k in range(done)])
    # exact: the same FMUs, the same Jacobi steps; the recorder keeps full precision
    assert np.array_equal(got, z[:done])
    assert last == z[done]
    # the recorder saw the same values in cosim: it does not disturb the loop
    cv, _ = read_recorder(rec_cosim)
    assert np.array_equal(np.array([cv[k] for k in range(N)]), z[:N])
    head, rows = read_ecos_csv(tmp_path / "system.csv")
    j = head.index("plant::z[REAL]")
    zc = np.array([r[j] for r in rows])
    assert len(zc) == done + 1
    assert np.max(np.abs(zc - z[: done + 1])) <= 5e-7     # its "%f" rounding
    assert z.max() == pytest.approx(1e-3, rel=1e-3)


@needs_ecos
def test_ecos_cli_needs_python_for_plain_pythonfmu_fmus_and_doctor_exec_gives_it(
        fmus, tmp_path):
    """What pythonfmu alone builds does not run in a non-Python host; `cosim doctor --exec`
    launches the host with what it needs (pystart preload, PYTHONHOME, PYTHONPATH)."""
    plain = {k: plain_pythonfmu_copy(f, tmp_path / "plain") for k, f in fmus.items()}
    doc = short_paper(plain)
    doc["experiment"]["stop"] = 0.01
    doc["events"] = doc["events"][:1]
    files = export_ssp(check(doc), tmp_path / "plain.ssp")
    bare = run_ecos_cli(files["ssp"], H, 0.01, tmp_path, files["events"],
                        extra=["--noCsv"])
    assert bare.returncode != 0          # segfault: the Python C API is not in the process
    cmd = [sys.executable, "-m", "cosim.cli", "doctor", files["ssp"], "--exec",
           str(ecos_binary()), "simulate", "--path", files["ssp"], "--stepSize", repr(H),
           "--stopTime", "0.01", "--parameterSet", PARAMETER_SET, "--scenarioConfig",
           files["events"], "-l", "warn"]
    for _ in range(3):      # pythonfmu alone would crash on exit now and then: not here
        p = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, env=ecos_env())
        assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    head, rows = read_ecos_csv(tmp_path / "plain.csv")
    z = np.array([r[head.index("plant::z[REAL]")] for r in rows])
    ref = run_scenario(doc, plots=False)["plant.z"]
    assert np.max(np.abs(z - ref[: len(z)])) <= 5e-7 and ref.max() > 1e-6
