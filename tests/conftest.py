"""Shared pytest fixtures. Fixtures of the co-simulation master tests are prefixed `master_`
(others may append their own fixtures below)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

# The installed pythonfmu, imported before any pythonfmu FMU runs in this process: such an
# FMU puts its own bundled copy of pythonfmu (without the builder's binaries) on sys.path,
# and a later first import of pythonfmu.builder would take that copy and build FMUs with no
# binaries/ folder.
import pythonfmu.builder  # noqa: F401

MASTER_FMU_SOURCES = Path(__file__).parent / "master_fmus"


@pytest.fixture(scope="session")
def master_fmus(tmp_path_factory) -> dict[str, Path]:
    """The tiny test FMUs of tests/master_fmus/, built once per session: name -> .fmu path."""
    from pythonfmu.builder import FmuBuilder

    dest = tmp_path_factory.mktemp("master_fmus")
    out = {}
    for src in sorted(MASTER_FMU_SOURCES.glob("*.py")):
        if src.name.startswith("_"):
            continue
        out[src.stem] = Path(FmuBuilder.build_FMU(src, dest=dest))
    return out


@pytest.fixture
def master_scenario(tmp_path, master_fmus):
    """write(doc) -> path of a scenario JSON file in tmp_path; an FMU "path" that is a test
    FMU name (e.g. "Gain") is replaced by that FMU's absolute path."""

    def write(doc: dict, name: str = "scenario.json") -> Path:
        doc = json.loads(json.dumps(doc))
        for spec in doc.get("fmus", {}).values():
            p = spec.get("path", "")
            if p in master_fmus:
                spec["path"] = str(master_fmus[p])
        path = tmp_path / name
        path.write_text(json.dumps(doc, indent=2))
        return path

    return write


# --- master (applies to the whole session): PythonFMU runtimes run a destructor at process
# exit that reads freed memory (seen with valgrind: finalizePythonInterpreter), and FMUs freed
# and unloaded by fmpy.simulate_fmu leave dangling objects; either can abort the test process
# after every test passed (pytest's unconfigure runs gc.collect()). When fmpy was used in the
# session, leave with pytest's own exit status once the session finished and its summary was
# printed, without running exit handlers. Set COSIM_TEST_HARD_EXIT=0 to disable.
def pytest_sessionfinish(session, exitstatus):
    session.config._master_exitstatus = int(exitstatus)


@pytest.hookimpl(tryfirst=True)  # before pytest's own gc.collect() in its unconfigure hooks
def pytest_unconfigure(config):
    import os
    import sys

    if os.environ.get("COSIM_TEST_HARD_EXIT", "1") != "1" or "fmpy" not in sys.modules:
        return
    from cosim.fmu import hard_exit

    hard_exit(getattr(config, "_master_exitstatus", 0))


# --- master (whole session): fmpy's FMU2Slave.freeInstance (used by fmpy.simulate_fmu) calls
# fmi2FreeInstance and then dlclose()s the library. For PythonFMU FMUs hosted by this Python
# process both corrupt the interpreter (crashes in the garbage collector much later, in an
# unrelated test). During the test session, fmpy skips both for PythonFMU FMUs (recognised by
# resources/slavemodule.txt); other FMUs are freed as usual. cosim's master does the same by
# itself (cosim.fmu.Instance.safe_to_free). Set COSIM_TEST_FMPY_FREE=1 to keep fmpy's behaviour.
def _master_is_pythonfmu(slave) -> bool:
    import os

    d = getattr(slave, "unzipDirectory", None)
    return bool(d) and os.path.isfile(os.path.join(d, "resources", "slavemodule.txt"))


def pytest_configure(config):
    import os

    if os.environ.get("COSIM_TEST_FMPY_FREE", "0") == "1":
        return
    from fmpy.fmi1 import _FMU
    from fmpy.fmi2 import FMU2Slave

    if getattr(FMU2Slave, "_master_patched", False):
        return
    orig_free_instance, orig_free_library = FMU2Slave.freeInstance, _FMU.freeLibrary

    def freeInstance(self):
        if _master_is_pythonfmu(self):
            return
        orig_free_instance(self)

    def freeLibrary(self):
        if _master_is_pythonfmu(self):
            return
        orig_free_library(self)

    FMU2Slave.freeInstance = freeInstance
    _FMU.freeLibrary = freeLibrary
    FMU2Slave._master_patched = True


# --- the modules with the most long end-to-end runs (marked slow) first: pytest-xdist's
# --dist loadfile hands the modules to its workers in this order, so that a long one does not
# end the run alone
def pytest_collection_modifyitems(session, config, items):
    from collections import Counter

    slow = Counter(item.path for item in items if item.get_closest_marker("slow"))
    items.sort(key=lambda item: -slow[item.path])     # stable: module order otherwise


# --- the project's FMUs, built once per test run ---------------------------------------------
def built_once(tmp_path_factory, name: str, build) -> Path:
    """The folder `name` where build(folder) ran once in this test run. Under pytest-xdist the
    workers share it (in the run's base temp folder): the first builds it under a lock, the
    others wait and reuse it; nothing is written into the repository."""
    import fcntl
    import os
    import shutil

    if "PYTEST_XDIST_WORKER" not in os.environ:
        dest = tmp_path_factory.mktemp(name)
        build(dest)
        return dest
    root = tmp_path_factory.getbasetemp().parent         # one per run, shared by its workers
    dest, done = root / name, root / f"{name}.done"
    with open(root / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)                   # released when the file closes
        if not done.exists():
            shutil.rmtree(dest, ignore_errors=True)        # a worker that died building
            dest.mkdir()
            build(dest)
            done.touch()
    return dest


@pytest.fixture(scope="session")
def python_fmus(tmp_path_factory) -> dict[str, Path]:
    """The pythonfmu flavour (models/build.py): model name -> .fmu path. Built in a fresh
    interpreter (see interop_ecos.build_fmus)."""
    from interop_ecos import build_fmus

    from models.build import MODELS

    dest = built_once(tmp_path_factory, "fmus_python", build_fmus)
    return {name: dest / f"{name}.fmu" for name in MODELS}


@pytest.fixture(scope="session")
def native_fmus(tmp_path_factory) -> dict[str, Path]:
    """The native C flavour (models/build_native.py): model name -> .fmu path."""
    from models.build_native import build_all
    from models.interface import INTERFACES

    dest = built_once(tmp_path_factory, "fmus_native",
                      lambda d: build_all(d, log=lambda *a: None))
    return {name: dest / f"{name}.fmu" for name in INTERFACES}


@pytest.fixture(scope="session")
def native3_fmus(tmp_path_factory) -> dict[str, Path]:
    """The native C flavour as FMI 3.0 FMUs (cosim build --native --fmi3): model name ->
    .fmu path."""
    from models.build_native import build_all
    from models.interface import INTERFACES

    dest = built_once(tmp_path_factory, "fmus_native3",
                      lambda d: build_all(d, log=lambda *a: None, fmi_version=3))
    return {name: dest / f"{name}.fmu" for name in INTERFACES}


@pytest.fixture(scope="session")
def physics_lib(tmp_path_factory):
    """models/native/src and every tests/native_physics/*.c in one shared library (ctypes):
    the flat entry points the C-vs-Python equality tests call."""
    import ctypes
    import subprocess

    root = Path(__file__).resolve().parent.parent
    src = root / "models" / "native" / "src"
    here = root / "tests" / "native_physics"

    def build(dest):
        cmd = ["gcc", "-std=c99", "-Wall", "-Wextra", "-pedantic", "-Werror", "-O2",
               "-ffp-contract=off", "-shared", "-fPIC", "-fvisibility=hidden", f"-I{src}",
               f"-I{here}", *map(str, sorted(here.glob("*.c"))),
               *map(str, sorted(src.glob("*.c"))), "-o", str(dest / "testapi.so"), "-lm"]
        res = subprocess.run(cmd, capture_output=True, text=True)
        assert res.returncode == 0, \
            f"the native physics test library does not build:\n{res.stderr}"

    return ctypes.CDLL(str(built_once(tmp_path_factory, "native_physics", build) / "testapi.so"))


@pytest.fixture(scope="session")
def fmi3_test_fmus(tmp_path_factory) -> dict[str, Path]:
    """The FMI 3.0 test FMUs of tests/fmi3_fmus/ (C), built once per session: name -> .fmu."""
    from fmi3_fmus.fmi3_build import MODELS, build_all

    dest = built_once(tmp_path_factory, "fmi3_test_fmus", build_all)
    return {name: dest / f"{name}.fmu" for name in MODELS}
