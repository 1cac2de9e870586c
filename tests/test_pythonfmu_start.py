"""The pythonfmu flavour's native front never ends its host: when Python could not start
(the PYTHONHOME the build recorded is gone, and the host sets only MAGLEV_LIBPYTHON, or it and
PYTHONPATH), fmi2Instantiate returns NULL with the reason logged, as it does for a missing
libpython, instead of Python's "Fatal Python error: init_fs_encoding ... No module named
'encodings'" ending the process (cosim/pyhost/loader.c, check_stdlib). A plain C host
(tests/native_host/exit_check.c) exits 4 when fmi2Instantiate returns NULL."""

from __future__ import annotations

import os
import subprocess
import sys
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import pytest
from helpers import build_exit_check

from models.build import OVERRIDE_ENV

INSTANTIATE_NULL = 4        # exit_check's exit status when fmi2Instantiate returns NULL


@pytest.fixture(scope="module")
def host(tmp_path_factory) -> Path:
    return build_exit_check(tmp_path_factory.mktemp("start_host") / "exit_check")


@pytest.fixture
def moved(python_fmus, tmp_path):
    """FalseGapController unpacked, its host file's pythonhome pointing where nothing is:
    (folder, model identifier, guid, the host file as built)."""
    d = tmp_path / "fgc"
    with zipfile.ZipFile(python_fmus["FalseGapController"]) as z:
        z.extractall(d)
    root = ET.parse(d / "modelDescription.xml").getroot()
    host_file = d / "resources" / "python_host.txt"
    built = dict(line.split("=", 1) for line in host_file.read_text().splitlines() if "=" in line)
    host_file.write_text("".join(f"{k}={tmp_path / 'gone' if k == 'pythonhome' else v}\n"
                                 for k, v in built.items()))
    return d, root.find("CoSimulation").get("modelIdentifier"), root.get("guid"), built


def run_host(host, moved, **env_set):
    d, ident, guid, _ = moved
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONHOME", "PYTHONPATH",
                                                            OVERRIDE_ENV)}
    env.update(env_set)
    return subprocess.run([str(host), str(d), ident, guid], capture_output=True, text=True,
                          env=env, timeout=120)


@pytest.mark.parametrize("with_path", [False, True])
def test_a_gone_python_home_is_a_null_instance_with_the_reason(host, moved, with_path):
    built = moved[3]
    env = {OVERRIDE_ENV: built["libpython"]}
    if with_path:
        env["PYTHONPATH"] = built["pythonpath"]
    r = run_host(host, moved, **env)
    assert r.returncode == INSTANTIATE_NULL, r.stderr[-2000:]
    assert "Fatal Python error" not in r.stderr
    gone = moved[0].parent / "gone"
    assert (f"cannot start: no lib/python3.{sys.version_info.minor}/encodings "
            f"(its standard library) under PYTHONHOME {gone}, nor in PYTHONPATH: set "
            "PYTHONHOME to that Python's installation prefix") in r.stderr
    assert "Python 3." in r.stderr and built["libpython"] in r.stderr


def test_the_host_s_own_python_home_still_runs_it(host, moved):
    """The same FMU with PYTHONHOME from the environment (it wins over the host file):
    Python starts, the host steps and exits 0."""
    built = moved[3]
    r = run_host(host, moved, **{OVERRIDE_ENV: built["libpython"],
                                 "PYTHONHOME": built["pythonhome"]})
    assert r.returncode == 0, r.stderr[-2000:]
