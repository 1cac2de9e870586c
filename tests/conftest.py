"""Shared pytest fixtures. Fixtures of the co-simulation master tests are prefixed `master_`
(others may append their own fixtures below)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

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


# --- master: PythonFMU runtimes run a destructor at process exit that reads freed memory
# (seen with valgrind: finalizePythonInterpreter) and sometimes aborts the test process after
# every test passed. When such an FMU was loaded, leave with pytest's exit status without
# running C-level exit handlers. Set COSIM_TEST_HARD_EXIT=0 to disable.
def pytest_sessionfinish(session, exitstatus):
    session.config._master_exitstatus = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    import os
    import sys

    if os.environ.get("COSIM_TEST_HARD_EXIT", "1") != "1":
        return
    fmu = sys.modules.get("cosim.fmu")
    if fmu is not None and fmu.needs_hard_exit():
        fmu.hard_exit(getattr(config, "_master_exitstatus", 0))
