"""`cosim doctor`: what a host needs to run an FMU, and launching one with it."""

import json
import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

from cosim.doctor import KIND_NATIVE, KIND_PYTHONFMU, KIND_SELF_LOADING, diagnose, read_elf

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE / "vendor_fmus"))

import vendor_build as vendor  # noqa: E402
from interop_ecos import plain_pythonfmu_copy  # noqa: E402


@pytest.fixture(scope="module")
def fmus(python_fmus):
    dest = next(iter(python_fmus.values())).parent      # built once per session (conftest)
    return {"plant": dest / "MaglevPlanarMotor.fmu", "estimator": dest / "PowerEstimator.fmu"}


@pytest.fixture(scope="module")
def plain(fmus, tmp_path_factory):
    return plain_pythonfmu_copy(fmus["estimator"], tmp_path_factory.mktemp("plain"))


def doctor(*args, env=None):
    return subprocess.run([sys.executable, "-m", "cosim.cli", "doctor", *map(str, args)],
                          capture_output=True, text=True, cwd=ROOT, env=env)


def host_file(fmu):
    with zipfile.ZipFile(fmu) as z:
        return dict(line.split("=", 1) for line in
                    z.read("resources/python_host.txt").decode().splitlines())


def test_project_fmu_loads_python_by_itself(fmus):
    r = doctor(fmus["plant"])
    assert r.returncode == 0, r.stdout + r.stderr
    host = host_file(fmus["plant"])
    out = r.stdout
    assert "native front in front of pythonfmu: it loads Python by itself" in out
    assert f"[ok] libpython {host['libpython']}" in out
    assert f"[ok] PYTHONHOME {host['pythonhome']}" in out
    assert "[ok] package numpy: imports (numpy " in out
    assert "[ok] package scipy: imports (scipy " in out
    assert "a non-Python host (ecos, Simulink, OpenModelica): nothing needed" in out
    assert out.rstrip().endswith("verdict: ready")
    d = json.loads(doctor(fmus["plant"], "--json").stdout)[0]
    assert d["kind"] == KIND_SELF_LOADING and d["host_env"] == {} and d["ready"]
    assert d["packages"] == ["numpy", "scipy"]      # maglev, pythonfmu ship in resources/
    assert d["python_api_symbols"] == 0              # the front resolves Python by dlsym


def test_plain_pythonfmu_fmu_needs_libpython_and_doctor_says_how(plain):
    d = diagnose(plain)
    assert d.kind == KIND_PYTHONFMU
    assert not any(n.startswith("libpython") for n in d.elf.needed)
    assert len(d.elf.python_api) > 10               # Py_* symbols left to the host
    r = doctor(plain)
    assert r.returncode == 0
    assert "pythonfmu binary: uses the Python C API but does not link libpython" in r.stdout
    assert "libpython loaded with global symbol scope before the FMU" in r.stdout
    env = doctor(plain, "--env").stdout.splitlines()
    keys = [ln.split("=", 1)[0] for ln in env]
    assert keys == ["export LD_PRELOAD", "export PYTHONHOME", "export PYTHONPATH"]
    shim = Path(env[0].split("=", 1)[1].strip("'"))
    assert shim.is_file()
    needed = read_elf(shim.read_bytes()).needed
    assert any(n.startswith("libpython3") for n in needed)   # it brings libpython along


def test_doctor_exec_launches_a_host_with_that_environment(plain):
    code = ("import os; print(os.environ['LD_PRELOAD']); print(os.environ['PYTHONHOME']); "
            "print(os.environ['PYTHONPATH'])")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONHOME", "PYTHONPATH")}
    r = doctor(plain, "--exec", sys.executable, "-c", code, env=env)
    assert r.returncode == 0, r.stderr
    exports = dict(ln[len("export "):].split("=", 1) for ln in doctor(plain, "--env")
                   .stdout.splitlines())
    assert r.stdout.splitlines() == [exports["LD_PRELOAD"].strip("'"),
                                     exports["PYTHONHOME"].strip("'"),
                                     exports["PYTHONPATH"].strip("'")]


def test_c_fmu_needs_nothing(tmp_path):
    fmu = vendor.recorder(tmp_path)
    d = diagnose(fmu)
    assert d.kind == KIND_NATIVE and d.ok and d.host_env() == {}
    r = doctor(fmu, "--env")
    assert r.returncode == 0 and r.stdout.startswith("# these FMUs need no environment")


def test_doctor_reports_a_missing_libpython(fmus, tmp_path):
    bad = tmp_path / fmus["plant"].name
    with zipfile.ZipFile(fmus["plant"]) as zin, zipfile.ZipFile(bad, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "resources/python_host.txt":
                data = b"libpython=/nonexistent/libpython3.11.so.1.0\npythonhome=/nonexistent\n"
            zout.writestr(item, data)
    r = doctor(bad)
    assert r.returncode == 1
    assert "[MISSING] libpython /nonexistent/libpython3.11.so.1.0: no such file" in r.stdout
    assert "[MISSING] PYTHONHOME /nonexistent" in r.stdout
    assert "verdict: NOT READY" in r.stdout


def test_doctor_bad_input(tmp_path):
    r = doctor(tmp_path / "missing.fmu")
    assert r.returncode == 2
    assert f"error: {tmp_path / 'missing.fmu'}: FMU file not found" in r.stderr
    (tmp_path / "junk.fmu").write_text("not a zip")
    r = doctor(tmp_path / "junk.fmu")
    assert r.returncode == 2 and "not an FMU (not a zip archive)" in r.stderr
    r = doctor(tmp_path / "missing.ssp")
    assert r.returncode == 2 and "SSP file not found" in r.stderr


def test_override_variable_comes_from_the_fmu(fmus):
    """The native front's contract is read from the FMU: the host file names the variable
    that overrides libpython (cosim knows no project's name for it)."""
    var = host_file(fmus["plant"])["override_env"]
    assert var and var.isupper()
    out = doctor(fmus["plant"]).stdout
    assert f"override the library with ${var}" in out
    env = {**os.environ, var: "/nonexistent/libpython3.99.so"}
    r = doctor(fmus["plant"], env=env)
    assert f"(libpython overridden by ${var})" in r.stdout
    assert "/nonexistent/libpython3.99.so" in r.stdout and r.returncode == 1
