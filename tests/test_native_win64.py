"""The native FMUs' binaries outside Python: a small C host of our own (tests/native_host/host.c,
driven by tests/native_host/run_host.py) runs the paper scenario on the linux64 .so files and,
under wine, on the win64 .dll files.

* the DLLs export the whole FMI 2 co-simulation API and import system DLLs only (fast);
* the host compiles warning-free for both platforms and stops, with the FMU's message on
  stderr and a non-zero exit, when a call fails;
* the linux host's trace equals cosim's CSV bit for bit over the whole run (same binaries,
  same algorithm: the host makes cosim's calls in cosim's order);
* (slow) the win64 host under wine agrees with the linux one within STATE_ULPS ulp of the
  1 mm hover on z (tests/tolerances.py) over 20000 steps. Not bit for bit: the .dll files
  get sin, cos, exp, expm1, log and sinh from mingw-w64's own libm (linked in statically)
  and hypot from msvcrt.dll (wine's one), which round differently from glibc's libm in a
  fraction of cases (last-bit differences); they show first in plant.vz after a few
  thousand steps and stay ~1e-19 m on z.
If wine is missing the wine test fails (install wine64); it is not skipped.
"""

from __future__ import annotations

import importlib.util
import json
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from tolerances import EPS, STATE_ULPS

from models.interface import INTERFACES

HERE = Path(__file__).resolve().parent


def _load_run_host():
    spec = importlib.util.spec_from_file_location("native_host_run_host",
                                                  HERE / "native_host" / "run_host.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up
    spec.loader.exec_module(mod)
    return mod


run_host = _load_run_host()

# every function of the FMI 2.0 co-simulation API (common functions + co-simulation ones)
CS_API = ["fmi2" + f for f in """GetTypesPlatform GetVersion SetDebugLogging Instantiate
FreeInstance SetupExperiment EnterInitializationMode ExitInitializationMode Terminate Reset
GetReal GetInteger GetBoolean GetString SetReal SetInteger SetBoolean SetString GetFMUstate
SetFMUstate FreeFMUstate SerializedFMUstateSize SerializeFMUstate DeSerializeFMUstate
GetDirectionalDerivative SetRealInputDerivatives GetRealOutputDerivatives DoStep CancelStep
GetStatus GetRealStatus GetIntegerStatus GetBooleanStatus GetStringStatus""".split()]
SYSTEM_DLL = re.compile(r"(kernel32|msvcrt|api-ms-win-crt-[a-z0-9-]+)\.dll", re.IGNORECASE)
OBJDUMP = "x86_64-w64-mingw32-objdump"
WINE_STEPS = 20000
# m, on z: a state comparison (last-bit differences of libm integrated over the run) of the
# 1 mm hover; ~1e-19 m (half an ulp of 1 mm) seen
WINE_TOL = STATE_ULPS * EPS * 1e-3


@pytest.fixture(scope="module")
def fmu_dir(native_fmus) -> Path:
    """The folder of the native FMUs (conftest: built once per test run; read only here)."""
    return next(iter(native_fmus.values())).parent


@pytest.fixture(scope="module")
def host(fmu_dir, tmp_path_factory):
    """The scenario's FMUs unzipped and the linux64 host compiled."""
    work = tmp_path_factory.mktemp("native_host")
    infos = run_host.unzip_fmus(fmu_dir, work)
    return SimpleNamespace(work=work, infos=infos,
                           linux=run_host.compile_host("linux64", work))


@pytest.fixture(scope="module")
def linux_full(host):
    """The linux host's trace of the whole scenario (100000 steps)."""
    plan = run_host.write_plan(host.work / "plan_linux64.txt",
                               run_host.make_plan(host.infos, "linux64"))
    return run_host.run_linux(host.linux, plan, host.work / "trace_linux64.txt")


# --- the DLLs --------------------------------------------------------------------------------
def _objdump(dll: Path) -> str:
    if shutil.which(OBJDUMP) is None:
        pytest.fail(f"{OBJDUMP} not found: install mingw-w64 (binutils-mingw-w64-x86-64)")
    res = subprocess.run([OBJDUMP, "-p", str(dll)], capture_output=True, text=True, check=True)
    return res.stdout


def exports_and_imports(text: str) -> tuple[set[str], list[str]]:
    """Exported names (the [Ordinal/Name Pointer] Table) and imported DLLs of objdump -p."""
    imports = re.findall(r"^\s*DLL Name:\s*(\S+)\s*$", text, re.MULTILINE)
    m = re.search(r"\[Ordinal/Name Pointer\] Table\n(.*?)(?:\n\s*\n|\Z)", text, re.DOTALL)
    exports = set(re.findall(r"^\s*\[\s*\d+\]\s+(\S+)\s*$", m[1], re.MULTILINE)) if m else set()
    return exports, imports


def test_dlls_export_the_cs_api_and_import_only_system_dlls(fmu_dir, tmp_path):
    fmus = sorted(fmu_dir.glob("*.fmu"))
    assert [f.stem for f in fmus] == sorted(INTERFACES)
    for fmu in fmus:
        name = fmu.stem
        dll = tmp_path / f"{name}.dll"
        with zipfile.ZipFile(fmu) as z:
            dll.write_bytes(z.read(f"binaries/win64/{name}.dll"))
        exports, imports = exports_and_imports(_objdump(dll))
        missing = [f for f in CS_API if f not in exports]
        assert not missing, f"{name}.dll does not export {missing}"
        assert imports, f"{name}.dll: no import table found in objdump -p"
        foreign = [d for d in imports if not SYSTEM_DLL.fullmatch(d)]
        assert not foreign, f"{name}.dll imports non-system DLLs: {foreign} (all: {imports})"


# --- the host --------------------------------------------------------------------------------
def test_host_compiles_warning_free_for_linux64_and_win64(host):
    # compile_host uses -std=c99 -Wall -Wextra -pedantic -Werror and refuses any compiler output
    exe = run_host.compile_host("win64", host.work)
    assert exe.read_bytes()[:2] == b"MZ"
    assert host.linux.read_bytes()[:4] == b"\x7fELF"


def test_host_stops_with_the_fmus_message_on_a_failed_call(host):
    text = run_host.make_plan(host.infos, "linux64", steps=10)
    guid = host.infos["plant"].guid
    bad_guid = run_host.write_plan(host.work / "plan_bad_guid.txt",
                                   text.replace(guid, "{00000000-0000-0000-0000-000000000000}"))
    with pytest.raises(run_host.HostError) as e:
        run_host.run_linux(host.linux, bad_guid, host.work / "trace_bad_guid.txt")
    assert "exit 1" in str(e.value)
    assert "[plant] Error" in str(e.value) and "wrong GUID" in str(e.value)
    assert "fmi2Instantiate failed" in str(e.value)
    # a value reference the FMU does not have: fmi2SetReal returns Error during the params
    lines = text.splitlines()
    i = next(j for j, ln in enumerate(lines) if ln.startswith("param plant R "))
    lines[i] = "param plant R 99999 b:0000000000000000"
    bad_vr = run_host.write_plan(host.work / "plan_bad_vr.txt", "\n".join(lines) + "\n")
    with pytest.raises(run_host.HostError) as e:
        run_host.run_linux(host.linux, bad_vr, host.work / "trace_bad_vr.txt")
    assert "value reference 99999 does not exist" in str(e.value)
    assert "fmi2SetReal returned Error" in str(e.value)


def test_linux_host_equals_cosim_bit_for_bit(fmu_dir, host, linux_full):
    csv, _ = run_host.run_cosim(fmu_dir, host.work / "cosim")
    cmp = run_host.compare_with_cosim(linux_full.trace, csv)
    assert cmp["rows"] == [100001, 100001]
    assert cmp["bit_identical"], cmp
    assert cmp["max_abs_dz"] == 0.0
    trace = run_host.read_trace(linux_full.trace)
    assert np.array_equal(trace["step"], np.arange(100001))
    # the scenario did what the paper describes: takeoff, hover near 1 mm, landing
    z, mode = trace["plant.z"], trace["controller.mode"]
    assert 0.9e-3 < z[80000] < 1.1e-3 and mode[80000] == 2
    assert z[-1] < 1e-4 and set(np.unique(mode)) == {0, 1, 2, 3}


@pytest.mark.slow
def test_win64_host_under_wine_equals_linux(fmu_dir, host, tmp_path):
    if run_host.find_wine() is None:
        pytest.fail(run_host.WINE_MISSING)
    out = tmp_path / "figures.json"
    rc = run_host.main([str(fmu_dir), "--steps", str(WINE_STEPS), "--no-cosim",
                        "--work", str(tmp_path / "work"), "--json", str(out),
                        "--tol", repr(WINE_TOL)])
    figures = json.loads(out.read_text()) if out.exists() else None
    assert figures is not None, f"run_host.py failed (exit {rc}) before writing its figures"
    cmp = figures["linux64_vs_win64"]
    assert cmp["rows"] == [WINE_STEPS + 1, WINE_STEPS + 1] and cmp["steps_equal"]
    assert cmp["max_abs_dz"] <= WINE_TOL, cmp
    assert cmp["columns"]["controller.mode"]["bit_identical"], cmp
    assert rc == 0 and figures["ok"]
