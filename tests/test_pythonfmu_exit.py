"""The pythonfmu flavour in a plain C host exits cleanly (issue: every FMU passed a C
checker, then the PowerEstimator's process aborted at exit, glibc "free(): corrupted unsorted
chunks", after pythonfmu's finalizePythonInterpreter wrote into a block an earlier exit
handler had freed). The native front now resets that state first (cosim/pyhost/loader.c)."""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest
from helpers import build_exit_check


@pytest.fixture(scope="module")
def host(tmp_path_factory) -> Path:
    return build_exit_check(tmp_path_factory.mktemp("exit_host") / "exit_check")


def unpack(fmu: Path, dest: Path) -> tuple[Path, str, str]:
    with zipfile.ZipFile(fmu) as z:
        z.extractall(dest)
    root = ET.parse(dest / "modelDescription.xml").getroot()
    return dest, root.find("CoSimulation").get("modelIdentifier"), root.get("guid")


@pytest.mark.parametrize("name", ["PowerEstimator", "MaglevPlanarMotor", "FalseGapController",
                                  "DesiredGapController"])
def test_a_c_host_exits_0_after_a_pythonfmu_fmu(host, python_fmus, tmp_path, name):
    d, ident, guid = unpack(python_fmus[name], tmp_path / name)
    for _ in range(3):              # the crash came every time; a clean exit every time too
        r = subprocess.run([str(host), str(d), ident, guid], capture_output=True, text=True,
                           timeout=120)
        assert r.returncode == 0, r.stderr[-2000:]


@pytest.mark.slow
def test_no_use_after_free_at_exit_under_valgrind(host, python_fmus, tmp_path):
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.fail("valgrind is not installed (apt-get install valgrind)")
    d, ident, guid = unpack(python_fmus["PowerEstimator"], tmp_path / "pe")
    r = subprocess.run([valgrind, str(host), str(d), ident, guid], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0
    assert "finalizePythonInterpreter" not in r.stderr
    assert "Invalid write" not in r.stderr and "Invalid free" not in r.stderr
