"""Helpers of the ecos interoperability tests (and benchmarks/bench_ecos.py).

ecos (PyPI ecospy) is an independent FMI/SSP importer: a C++ engine with a Python API and a
standalone `ecos` binary. These helpers use it the way docs/interop.md tells users to:

* the CLI binary is ecospy/binaries/ecos inside the installed package (the wheel installs
  it without the execute bit: chmod +x it once);
* the Python API runs in a process of its own (run_ecos_python starts one), loads the
  events file with ecos's own scenario loader and applies the parameter set "scenario".
"""

from __future__ import annotations

import ctypes
import json
import os
import stat
import subprocess
import sys
from pathlib import Path

from models.build import OVERRIDE_ENV

RUNNER = r'''
import ctypes, json, sys, time
from ecospy import EcosLib, EcosSimulation
from ecospy.lib import dll

ssp, h, n, events, parameter_set, out = sys.argv[1:7]
record = sys.argv[7:]
h, n = float(h), int(n)
EcosLib.set_log_level("warn")
sim = EcosSimulation(h, ssp_path=ssp)
if events:
    # ecospy 0.7's add_scenario(scenario_config=...) is broken; ecos's C API loads the file
    load = dll.ecos_scenario_load
    load.argtypes, load.restype = [ctypes.c_char_p], ctypes.c_void_p
    scenario = load(events.encode())
    if not scenario:
        raise SystemExit("ecos could not load " + events + ": " + EcosLib.get_last_error())
    sim._add_listener(sim.sim, b"scenario", scenario)
if not sim.init(0.0, parameter_set):
    raise SystemExit("ecos init failed: " + EcosLib.get_last_error())
values = {v: [sim.get_real(v)] for v in record}
t0 = time.perf_counter()
if record:
    for _ in range(n):
        sim.step(1)
        for v in record:
            values[v].append(sim.get_real(v))
else:
    sim.step(n)
wall = time.perf_counter() - t0
t_end = sim.get_time()
sim.terminate()
sim.free()   # free before interpreter shutdown (ecos unloads the FMUs)
json.dump({"values": values, "wall_step_s": wall, "t_end": t_end}, open(out, "w"))
'''


def ecos_binary() -> Path:
    """The standalone ecos CLI shipped in the ecospy wheel, made executable."""
    preload_tbb()        # importing ecospy loads its library, which needs libtbb
    import ecospy

    exe = Path(ecospy.__file__).parent / "binaries" / "ecos"
    if not exe.is_file():
        raise FileNotFoundError(f"no ecos binary at {exe}")
    mode = exe.stat().st_mode
    if not mode & stat.S_IXUSR:
        exe.chmod(mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return exe


def tbb_dir() -> str | None:
    """The folder of libtbb.so.12 from PyPI's `tbb` wheel (<prefix>/lib), which ecos's
    binaries need; None when only the system's (Debian libtbb12) can give it."""
    for d in (Path(sys.prefix) / "lib", Path(sys.base_prefix) / "lib"):
        if (d / "libtbb.so.12").is_file():
            return str(d)
    return None


def preload_tbb() -> None:
    """Load PyPI's libtbb.so.12 into this process (global scope), so that importing ecospy
    finds it without the system's; a no-op without the wheel."""
    d = tbb_dir()
    if d:
        ctypes.CDLL(os.path.join(d, "libtbb.so.12"), mode=ctypes.RTLD_GLOBAL)


def ecos_lib_env() -> dict[str, str]:
    """What an ecos process needs in its environment for its own libraries: the wheel's
    libtbb folder on LD_LIBRARY_PATH (nothing when the system has libtbb12)."""
    d = tbb_dir()
    if not d:
        return {}
    old = os.environ.get("LD_LIBRARY_PATH")
    return {"LD_LIBRARY_PATH": d + (os.pathsep + old if old else "")}


def ecos_env(**extra) -> dict[str, str]:
    """This environment without anything that would hand Python to the host."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONHOME", "PYTHONPATH", "LD_PRELOAD", OVERRIDE_ENV)}
    env.update(ecos_lib_env())
    env.update(extra)
    return env


def run_ecos_python(ssp, h: float, n: int, events=None, record=(), tmp=None,
                    parameter_set: str = "scenario") -> dict:
    """Run an SSP with ecos's Python API in a fresh process: n steps of h; the values of
    `record` (ecos identifiers "instance::variable") at t_0..t_n; wall time of the loop."""
    out = Path(tmp) / "ecos_python.json"
    cmd = [sys.executable, "-c", RUNNER, str(ssp), repr(h), str(n), str(events or ""),
           parameter_set, str(out), *record]
    p = subprocess.run(cmd, capture_output=True, text=True, env=ecos_env())
    if p.returncode != 0:
        raise RuntimeError(f"ecos Python API run failed ({p.returncode}):\n{p.stderr[-3000:]}")
    return json.loads(out.read_text())


def run_ecos_cli(ssp, h: float, stop: float, cwd, events=None, env=None,
                 parameter_set: str = "scenario", extra=()) -> subprocess.CompletedProcess:
    """`ecos simulate` on an SSP, as docs/interop.md shows; CSV goes to cwd/<stem>.csv."""
    cmd = [str(ecos_binary()), "simulate", "--path", str(ssp), "--stepSize", repr(h),
           "--stopTime", repr(stop), "--parameterSet", parameter_set, "-l", "warn", *extra]
    if events:
        cmd += ["--scenarioConfig", str(events)]
    return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True,
                          env=env if env is not None else ecos_env(), timeout=1800)


def read_recorder(path) -> tuple[dict[int, float], float | None]:
    """A Recorder FMU's file: {k: u(t_k)} and the value at fmi2Terminate."""
    values, last = {}, None
    for line in Path(path).read_text().splitlines():
        k, t, u = line.split()
        if t == "end":
            last = float(u)
        else:
            values[int(k)] = float(u)
    return values, last


def read_ecos_csv(path) -> tuple[list[str], list[list[float]]]:
    lines = Path(path).read_text().splitlines()
    head = [c.strip() for c in lines[0].split(",")]
    def num(x):
        try:
            return float(x)
        except ValueError:   # String variables
            return float("nan")

    rows = [[num(x) for x in ln.split(",")] for ln in lines[1:] if ln.strip()]
    return head, rows


def plain_pythonfmu_copy(fmu, dest) -> Path:
    """A copy of a project FMU without its native front: pythonfmu's own binary as the
    FMU's binary, no resources/python_host.txt (what pythonfmu alone builds)."""
    import zipfile

    fmu, dest = Path(fmu), Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    out = dest / fmu.name
    with zipfile.ZipFile(fmu) as zin, zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as zout:
        names = zin.namelist()
        inner = [n for n in names if n.endswith(".pythonfmu.so")]
        for item in zin.infolist():
            if item.filename in inner or item.filename == "resources/python_host.txt":
                continue
            data = zin.read(item.filename)
            if item.filename + "" in {n.replace(".pythonfmu.so", ".so") for n in inner}:
                data = zin.read(item.filename.replace(".so", ".pythonfmu.so"))
            zout.writestr(item, data)
    return out


def build_fmus(dest) -> Path:
    """models.build.build_all(dest) in a fresh interpreter. In this one, the build would
    import the model scripts by module name, and after other tests ran FMUs in process
    those names are the FMUs' own copies (pythonfmu puts them in sys.modules); the garbage
    collector then crashed the test process."""
    code = ("import sys; from pathlib import Path; from models.build import build_all; "
            "build_all(Path(sys.argv[1]), log=lambda *a: None)")
    root = Path(__file__).resolve().parent.parent
    p = subprocess.run([sys.executable, "-c", code, str(dest)], capture_output=True,
                       text=True, cwd=root)
    if p.returncode != 0:
        raise RuntimeError(f"building the FMUs failed:\n{p.stderr[-3000:]}")
    return Path(dest)
