"""Two or more of the native source FMUs linked into one binary, each compiled from its
sources/ with its own prefix (-DFMI2_FUNCTION_PREFIX=<Model>_: models/native/src/names.h and
the FMI headers put it before every external name): the link finds no duplicate symbol, every
external symbol carries its FMU's prefix, and each FMU run through its prefixed functions
gives its shipped binary's outputs bit for bit (the same sources and flags: equal by design).
"""

from __future__ import annotations

import ctypes
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import calloc, free, read_model_description
from fmpy.fmi2 import (
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)

from models.build_native import OPTIMISE, WARNINGS, fmi_headers

MODELS = ("MaglevPlanarMotor", "PowerEstimator", "DesiredGapController")
# inputs that keep the plant inside its model's domain (as test_native_fmus's fmpy run)
START = {"i_A2": -5.0, "i_C2": -5.0, "amp_err": 0.0}
STEPS, H = 300, 1e-5


def _objects(fmu: Path, work: Path, prefix: str | None, version: int) -> list[Path]:
    src = work / (prefix or fmu.stem) / "sources"
    with zipfile.ZipFile(fmu) as z:
        for n in z.namelist():
            if n.startswith("sources/") and n.endswith((".c", ".h")):
                (src / Path(n).name).parent.mkdir(parents=True, exist_ok=True)
                (src / Path(n).name).write_bytes(z.read(n))
    flags = [f"-DFMI{version}_FUNCTION_PREFIX={prefix}"] if prefix else []
    objs = []
    for c in sorted(src.glob("*.c")):
        o = c.with_suffix(".o")
        res = subprocess.run(["gcc", *WARNINGS, *OPTIMISE, "-fPIC", *flags, f"-I{src}",
                              f"-I{fmi_headers()}", "-c", str(c), "-o", str(o)],
                             capture_output=True, text=True)
        assert res.returncode == 0, res.stderr
        objs.append(o)
    return objs


def _link(objs: list[Path], out: Path) -> Path:
    res = subprocess.run(["gcc", "-shared", *map(str, objs), "-o", str(out), "-lm"],
                         capture_output=True, text=True)
    assert res.returncode == 0, f"link failed:\n{res.stderr[-3000:]}"
    return out


def _globals(objs: list[Path]) -> set[str]:
    out = subprocess.run(["nm", "-g", "--defined-only", *map(str, objs)], capture_output=True,
                         text=True, check=True).stdout
    return {line.split()[-1] for line in out.splitlines() if line and not line.endswith(":")}


@pytest.fixture(scope="module")
def combined(native_fmus, tmp_path_factory):
    """(one library of MODELS, each with prefix <Model>_; objects per model)"""
    work = tmp_path_factory.mktemp("prefixed")
    objs = {m: _objects(native_fmus[m], work, f"{m}_", 2) for m in MODELS}
    lib = _link([o for os_ in objs.values() for o in os_], work / "combined.so")
    return ctypes.CDLL(str(lib)), objs


def test_every_external_symbol_carries_its_fmus_prefix(combined):
    _, objs = combined
    for m, os_ in objs.items():
        bad = sorted(s for s in _globals(os_) if not s.startswith(f"{m}_"))
        assert not bad, f"{m}: external symbols without the prefix {m}_ : {bad}"


def test_unprefixed_physics_names_start_with_mgl(native_fmus, tmp_path):
    """Without a prefix (the shipped build) our own names are mgl_<name>: nothing of ours is
    called lcp or plan in a tool's link."""
    objs = _objects(native_fmus["MaglevPlanarMotor"], tmp_path, None, 2)
    bad = sorted(s for s in _globals(objs) if not s.startswith(("mgl_", "fmi2")))
    assert not bad, bad


def _run(lib, prefix: str, fmu: Path) -> np.ndarray:
    """STEPS steps of H from the start values (START where the FMU has them as inputs or
    parameters): every Real after each step."""
    md = read_model_description(str(fmu))
    reals = [v for v in md.modelVariables if v.type == "Real"]
    vr = (ctypes.c_uint * len(reals))(*(v.valueReference for v in reals))
    sets = [(v.valueReference, START[v.name]) for v in reals
            if v.name in START and v.causality != "output"]

    def fn(name, restype, *argtypes):
        f = getattr(lib, prefix + name)
        f.restype, f.argtypes = restype, list(argtypes)
        return f

    P, D, I = ctypes.c_void_p, ctypes.c_double, ctypes.c_int
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda *a: None)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    inst = fn("fmi2Instantiate", P, ctypes.c_char_p, I, ctypes.c_char_p, ctypes.c_char_p, P,
              I, I)(b"x", 1, md.guid.encode(), b"", ctypes.addressof(cb), 0, 0)
    assert inst
    set_real = fn("fmi2SetReal", I, P, P, ctypes.c_size_t, P)
    get_real = fn("fmi2GetReal", I, P, P, ctypes.c_size_t, P)
    do_step = fn("fmi2DoStep", I, P, D, D, I)
    assert fn("fmi2SetupExperiment", I, P, I, D, D, I, D)(inst, 0, 0.0, 0.0, 0, 0.0) == 0
    assert fn("fmi2EnterInitializationMode", I, P)(inst) == 0
    for r, x in sets:
        assert set_real(inst, ctypes.byref(ctypes.c_uint(r)), 1, ctypes.byref(D(x))) == 0
    assert fn("fmi2ExitInitializationMode", I, P)(inst) == 0
    rows = np.empty((STEPS, len(reals)))
    for k in range(STEPS):
        assert do_step(inst, k * H, H, 1) == 0
        assert get_real(inst, vr, len(reals), rows[k].ctypes.data) == 0
    fn("fmi2FreeInstance", None, P)(inst)
    return rows


@pytest.mark.parametrize("model", MODELS)
def test_prefixed_fmu_in_one_binary_gives_the_shipped_numbers(combined, native_fmus, model,
                                                              tmp_path):
    lib, _ = combined
    fmu = native_fmus[model]
    with zipfile.ZipFile(fmu) as z:
        (tmp_path / "shipped.so").write_bytes(z.read(f"binaries/linux64/{model}.so"))
    shipped = ctypes.CDLL(str(tmp_path / "shipped.so"))
    got, want = _run(lib, f"{model}_", fmu), _run(shipped, "", fmu)
    assert got.tobytes() == want.tobytes()


def test_fmi3_sources_link_into_one_binary_with_prefixes(native3_fmus, tmp_path):
    """The FMI 3 glue takes FMI3_FUNCTION_PREFIX the same way (its fmi3 functions too)."""
    pair = ("MaglevPlanarMotor", "PowerEstimator")
    objs = {m: _objects(native3_fmus[m], tmp_path, f"{m}_", 3) for m in pair}
    lib = ctypes.CDLL(str(_link([o for os_ in objs.values() for o in os_],
                                tmp_path / "combined3.so")))
    for m, os_ in objs.items():
        assert all(s.startswith(f"{m}_") for s in _globals(os_)), m
        get_version = getattr(lib, f"{m}_fmi3GetVersion")
        get_version.restype = ctypes.c_char_p
        assert get_version() == b"3.0"
