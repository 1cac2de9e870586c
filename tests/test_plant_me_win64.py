"""The plant's Model Exchange FMU outside Python, and in the normal build (issue 24 item 4).

A small C ME host of our own (tests/native_host/me_host.c: fixed-step RK4 over
GetDerivatives / SetContinuousStates, time, state and input events; one source, built for
FMI 2 and, with -DME_HOST_FMI=3, for FMI 3: tests/native_host/me_host_fmi.h) runs the ME
FMU's linux64 .so and, under wine, its win64 .dll, both FMI versions, on two cases:
- loop: the paper's takeoff currents as the current loop's commands (L_coil 1.5 mH, sensing
  gain, offset and noise on), 0.1 s;
- drop: from 1 mm onto the stator, restitution 0.5, the ideal amplifier's error drawn every
  10 us (time events), the bounces (state events).
The FMI 2 linux trace equals maglev.plant_me under the same algorithm (tests/test_plant_me.py's
fixed-step driver) bit for bit: the FMU's ME interface adds no arithmetic; the FMI 3 one
equals the FMI 2 one bit for bit. Each version's win64 trace is compared with its linux one
(the same C; the libm differs, see test_win64_equals_linux64).
If wine is missing the wine test fails (install wine64); it is not skipped.

Also: `cosim build --native` and build_native.build_all build the ME FMU into its own folder
beside the co-simulation FMUs (fmus/native_me, fmus/native3_me), so that a folder holds one
FMU per interface.
"""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
import sys
import urllib.parse
import zipfile
from pathlib import Path

import numpy as np
import pytest
from test_plant_me import (
    N_STATES,
    T_SWITCH,
    Z_CE,
    Z_CF,
    built_me,
    fixed_options,
    lift_currents,
    run_fixed_python,
)

from maglev.electrics import AMPLIFIERS
from models.interface import COILS, INTERFACES

HERE = Path(__file__).resolve().parent
ME_HOST_C = HERE / "native_host" / "me_host.c"
VERSIONS = (2, 3)   # FMI
H = 1e-5            # the host's step = the loop period and the amplifier error's sample
RECORD_EVERY = 10


def _load_run_host():
    spec = importlib.util.spec_from_file_location("native_host_run_host",
                                                  HERE / "native_host" / "run_host.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


run_host = _load_run_host()

# the recorded Reals and their columns in the fixed-step driver's rows (test_plant_me.ROW)
RECORD = {"z": 2, "vz": 8, "i_coil_A2": 25, "T_A2": 13, "v_impact": N_STATES + 1,
          "touchdown_indicator": N_STATES + 2, "liftoff_indicator": N_STATES + 3,
          "u_A2": N_STATES + 5, "i_meas_A2": N_STATES + 17, "Fz": N_STATES + 30}
STEPS_SWITCH = round(T_SWITCH / H)
CASES = {   # FMU parameters, the driver's (free, restitution, q0, opt), currents (steps, 12)
    "loop": ({"amplifier": AMPLIFIERS.index("current_loop") + 1, "L_coil": 1.5e-3,
              "gain_err": 0.01, "offset_err": 0.01, "noise_rms": 0.005, "seed": 4,
              "amp_err": 0.0},
             ((False, False, True, False, False, False), 0.0, [0] * 6,
              fixed_options(seed=4, loop=1, L=1.5e-3, gain_err=0.01, offset_err=0.01,
                            noise_rms=0.005)),
             np.vstack([np.tile(lift_currents(Z_CF), (STEPS_SWITCH, 1)),
                        np.tile(lift_currents(Z_CE), (10_000 - STEPS_SWITCH, 1))])),
    "drop": ({"z0": 1e-3, "restitution": 0.5, "amp_err": 0.005, "seed": 5},
             ((False, False, True, False, False, False), 0.5, [0, 0, 1e-3, 0, 0, 0],
              fixed_options(amp_err=0.005, seed=5)),
             np.zeros((6000, 12))),
}


@pytest.fixture(scope="module")
def me_fmus(tmp_path_factory) -> dict[int, str]:
    """MaglevPlanarMotorME.fmu by FMI version (models.build_native_me's build)"""
    return {v: built_me(tmp_path_factory, v) for v in VERSIONS}


@pytest.fixture(scope="module")
def hosts(tmp_path_factory) -> dict[tuple[int, str], Path]:
    """me_host compiled for each FMI version, linux64 and win64 (strict: no compiler output
    at all)."""
    out = tmp_path_factory.mktemp("me_host")
    exes = {}
    for version in VERSIONS:
        for platform, (cc, _, exe, libs) in run_host.PLATFORMS.items():
            if shutil.which(cc) is None:
                pytest.fail(f"{cc} not found: install it to build the {platform} ME host")
            target = out / exe.replace("host", f"me{version}_host")
            cmd = [cc, *run_host.STRICT, *run_host.OPTIMISE, f"-DME_HOST_FMI={version}",
                   f"-I{run_host.fmi_headers()}", str(ME_HOST_C), "-o", str(target), *libs]
            res = subprocess.run(cmd, capture_output=True, text=True)
            assert res.returncode == 0 and not res.stderr.strip(), res.stderr
            exes[version, platform] = target
    return exes


# the FMU's binaries folder by FMI version and platform (FMI 3 names platforms arch-os)
BINARIES = {2: {"linux64": "linux64", "win64": "win64"},
            3: {"linux64": "x86_64-linux", "win64": "x86_64-windows"}}
# the plan's parameter kinds by model variable type (FMI 2 and FMI 3 names)
PARAM_KIND = {"Real": "R", "Float64": "R", "Integer": "I", "Int32": "I", "Enumeration": "E"}


def resource_text(res: Path, platform: str, version: int) -> str:
    """FMI 2: the resources folder's URI; FMI 3: its path with a trailing separator."""
    if platform == "win64":
        if version == 3:
            return run_host.windows_path(res) + "\\"
        return "file:///Z:" + urllib.parse.quote(res.resolve().as_posix())
    return str(res.resolve()) + "/" if version == 3 else res.resolve().as_uri()


def plan(me_fmu: str, work: Path, platform: str, case: str) -> Path:
    from fmpy import read_model_description
    md = read_model_description(me_fmu)
    version = int(md.fmiVersion[0])
    var = {v.name: v for v in md.modelVariables}
    unzip = work / f"fmu{version}"
    if not unzip.exists():
        with zipfile.ZipFile(me_fmu) as z:
            z.extractall(unzip)
    name, res = md.modelExchange.modelIdentifier, unzip / "resources"
    binaries = unzip / "binaries" / BINARIES[version][platform]
    if platform == "win64":
        lib = run_host.windows_path(binaries / f"{name}.dll")
    else:
        lib = str((binaries / f"{name}.so").resolve())
    params, _, currents = CASES[case]
    lines = [f"fmu {md.guid} {resource_text(res, platform, version)} {lib}",
             f"sizes {md.numberOfContinuousStates} {md.numberOfEventIndicators}",
             f"experiment {run_host.real_text(H)} {len(currents)} {RECORD_EVERY}"]
    for n, v in params.items():
        kind = PARAM_KIND[var[n].type]
        lines.append(f"param {kind} {var[n].valueReference} "
                     f"{run_host.real_text(v) if kind == 'R' else int(v)}")
    for k, row in enumerate(currents):
        if k == 0 or not np.array_equal(row, currents[k - 1]):
            lines += [f"input {k} {var[f'i_{c}'].valueReference} {run_host.real_text(i)}"
                      for c, i in zip(COILS, row, strict=True)]
    lines += [f"record {var[n].valueReference} {n}" for n in RECORD]
    stem = f"{case}_{platform}_fmi{version}"
    return run_host.write_plan(work / f"plan_{stem}.txt", "\n".join(lines) + "\n")


def run(hosts, me_fmus, work: Path, version: int, platform: str, case: str) -> dict:
    p = plan(me_fmus[version], work, platform, case)
    trace = work / f"trace_{case}_{platform}_fmi{version}.txt"
    if platform == "win64":
        run_host.run_wine(hosts[version, "win64"], p, trace)
    else:
        run_host.run_linux(hosts[version, "linux64"], p, trace)
    return run_host.read_trace(trace)


def traces(hosts, me_fmus, work: Path, platform: str) -> dict:
    """(FMI version, case) -> the platform's host trace"""
    return {(v, case): run(hosts, me_fmus, work, v, platform, case)
            for v in VERSIONS for case in CASES}


@pytest.fixture(scope="module")
def linux_traces(hosts, me_fmus, tmp_path_factory) -> dict:
    return traces(hosts, me_fmus, tmp_path_factory.mktemp("me_runs"), "linux64")


@pytest.fixture(scope="module")
def win_traces(hosts, me_fmus, tmp_path_factory) -> dict:
    return traces(hosts, me_fmus, tmp_path_factory.mktemp("me_runs_wine"), "win64")


def test_me_host_compiles_for_both_platforms_and_versions(hosts):
    for v in VERSIONS:
        assert hosts[v, "win64"].read_bytes()[:2] == b"MZ"
        assert hosts[v, "linux64"].read_bytes()[:4] == b"\x7fELF"


@pytest.mark.parametrize("case", CASES)
def test_linux64_host_equals_python(linux_traces, case):
    """The C host over the .so against tests/test_plant_me.py's fixed-step driver over
    maglev.plant_me (the same RK4, stage times and events at the step ends, the inputs of a
    step set at the event that starts it): every recorded value bit for bit."""
    _, (free, e, q0, opt), currents = CASES[case]
    py = run_fixed_python(free, e, q0, opt, currents, H)[RECORD_EVERY - 1::RECORD_EVERY]
    tr = linux_traces[2, case]
    assert np.array_equal(tr["step"], np.arange(1, len(py) + 1) * RECORD_EVERY)
    for name, col in RECORD.items():
        assert np.array_equal(tr[name], py[:, col]), name
    if case == "loop":
        assert tr["z"][-1] == pytest.approx(Z_CE, rel=1e-2)
        assert np.abs(tr["i_coil_A2"]).min() > 1.0
    else:
        assert np.count_nonzero(np.diff(tr["v_impact"])) >= 5      # it bounced


@pytest.mark.parametrize("platform", ["linux64", "win64"])
def test_fmi3_host_equals_fmi2_host(linux_traces, win_traces, platform):
    """The FMI 3 host over the FMI 3 binary against the FMI 2 host over the FMI 2 one, on
    each platform: every recorded value bit for bit (exact by design: both are me_host.c
    with the same algorithm, both FMUs me_core.c's ME functions over the same plant, one
    platform's libm; only the calls' names and signatures differ). On linux64 the FMI 3
    trace is so maglev.plant_me's too (test_linux64_host_equals_python)."""
    tr = linux_traces if platform == "linux64" else win_traces
    for case in CASES:
        fmi2, fmi3 = tr[2, case], tr[3, case]
        assert np.array_equal(fmi3["step"], fmi2["step"])
        for name in RECORD:
            assert np.array_equal(fmi3[name], fmi2[name]), f"{case} {name}"


@pytest.mark.parametrize("version", VERSIONS)
def test_win64_equals_linux64(linux_traces, win_traces, version):
    """The same C under wine. Not bit for bit by construction: the win64 .dll takes sin,
    cos, exp and sinh from mingw-w64's libm (linked in statically), which rounds differently
    from glibc's in a fraction of cases (tests/test_native_win64.py: the CS plant, the same
    finding). Measured, FMI 2 and FMI 3 alike (test_fmi3_host_equals_fmi2_host): every
    column bit-identical except the loop case's v_z from the row of step 8910 on (after the
    switch to z_ce), 5.4e-20 m/s = 0.012 eps of its magnitude. Bound: 64 eps of each
    column's magnitude (a last-bit difference of a libm call, grown by the stable, damped
    dynamics over the rest of the run)."""
    for case in CASES:
        win, lin = win_traces[version, case], linux_traces[version, case]
        assert np.array_equal(win["step"], lin["step"])
        for name in RECORD:
            scale = np.abs(lin[name]).max()
            d = np.abs(win[name] - lin[name]).max()
            assert d <= 64 * np.finfo(float).eps * scale, f"{case} {name}: {d!r} of {scale!r}"
        assert np.array_equal(win["z"], lin["z"]) and np.array_equal(win["Fz"], lin["Fz"])


# --- the build ----------------------------------------------------------------------------
@pytest.mark.parametrize("version", [2, 3])
def test_build_all_puts_the_me_plant_in_its_own_folder(native_fmus, native3_fmus,
                                                       tmp_path_factory, tmp_path, version,
                                                       capsys):
    """`cosim build --native [--fmi3] --dest DIR` builds the co-simulation FMUs into DIR and
    the ME plant into DIR_me (build_all's me_dest; with build_all's default dest,
    fmus/native_me and fmus/native3_me). Copies of built FMUs: every one is up to date."""
    from cosim.cli import main
    from models.build_native_me import NAME
    fmus = native_fmus if version == 2 else native3_fmus
    dest, me_dest = tmp_path / "native", tmp_path / "native_me"
    dest.mkdir()
    me_dest.mkdir()
    for p in fmus.values():
        shutil.copy2(p, dest)
    shutil.copy2(built_me(tmp_path_factory, version), me_dest)
    args = ["build", "--native", "--dest", str(dest)] + (["--fmi3"] if version == 3 else [])
    assert main(args) == 0
    out = capsys.readouterr().out.splitlines()
    assert len(out) == len(INTERFACES) + 1 and all(s.endswith("up to date") for s in out)
    assert out[-1] == f"{me_dest / NAME}.fmu: up to date"
    assert sorted(p.stem for p in dest.glob("*.fmu")) == sorted(INTERFACES)
    assert [p.name for p in me_dest.iterdir()] == [f"{NAME}.fmu"]
