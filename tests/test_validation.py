"""`cosim validate` end to end: the paper's cases through the FMUs and the master. The
20-seed run (and its report) uses the native FMUs; the pythonfmu flavour is held to the same
table row by row on 2 seeds (a paper run through pythonfmu costs ~100x the native one)."""

import subprocess
import sys
from pathlib import Path

import pytest

COSIM = [sys.executable, "-m", "cosim.cli"]


@pytest.fixture(scope="module")
def native_dir(native_fmus):
    return next(iter(native_fmus.values())).parent


@pytest.fixture(scope="module")
def python_dir(python_fmus):
    return next(iter(python_fmus.values())).parent


def _validate(*args, timeout=1800):
    return subprocess.run([*COSIM, "validate", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def validation(native_dir, tmp_path_factory):
    report = tmp_path_factory.mktemp("report")
    out = _validate("--fmus", str(native_dir), "--seeds", "20", "--report", str(report))
    return out, report


def table_rows(stdout: str) -> list[str]:
    return [ln for ln in stdout.splitlines() if ln.rstrip().endswith(("PASS", "FAIL"))]


@pytest.mark.slow
def test_paper_is_reproduced_over_20_seeds(validation):
    out, report = validation
    assert out.returncode == 0, out.stdout + out.stderr
    table = out.stdout
    for quantity in ("z_cf for z_ce = 0.5 mm", "z_cf for z_ce = 3 mm", "t_run for z_ce = 1 mm",
                     "naive: peak height", "naive: oscillations", "naive: period",
                     "P_z vs Eq 26, z_ce = 2 mm", "P_zmax, z_ce = 3 mm",
                     "height at the hover switch", "hover ripple",
                     "hover oscillation frequency", "last free fall", "touchdown speed",
                     "naive cut-off landing", "rise: largest abs(z_sim - z_Eq9)"):
        line = next((ln for ln in table.splitlines() if quantity in ln), None)
        assert line is not None, quantity
        assert line.rstrip().endswith("PASS"), line
    assert "FAIL" not in table and len(table_rows(table)) == 24
    md = (report / "README.md").read_text()
    for png in ("fig3_naive.png", "fig4_power.png", "fig6_height.png", "fig7_hover.png",
                "fig8_speed.png", "rise_error.png", "seeds.png"):
        assert (report / png).stat().st_size > 10_000
        assert f"]({png})" in md
    assert "min/median/max" in md


@pytest.mark.slow
def test_pythonfmu_flavour_gives_the_native_table_on_2_seeds(python_dir, native_dir):
    """Same seeds, one portable generator: the pythonfmu FMUs give the native table, row by
    row (every simulated figure printed to its shown precision), with the seed-spread rows
    over the first 2 seeds of the 20."""
    py = _validate("--fmus", str(python_dir), "--seeds", "2")
    nat = _validate("--fmus", str(native_dir), "--seeds", "2")
    for out in (py, nat):
        assert out.returncode == 0, out.stdout + out.stderr
    rows = table_rows(py.stdout)
    assert len(rows) == 24 and "FAIL" not in py.stdout
    assert rows == table_rows(nat.stdout)


@pytest.mark.parametrize("args, text", [
    (["--case", "nope"], "unknown case(s) nope"),
    (["--fmus", "/nonexistent"], "missing FMU(s): /nonexistent/FalseGapController.fmu"),
    (["--seeds", "0"], "at least 1 seed"),
])
def test_bad_input_exits_2(args, text):
    out = _validate(*args, timeout=120)
    assert out.returncode == 2
    assert text in out.stderr


def test_unwritable_report_directory_exits_2(native_dir, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    out = _validate("--fmus", str(native_dir), "--case", "table", "--report",
                    str(blocker / "report"), timeout=120)
    assert out.returncode == 2
    assert f"--report {blocker / 'report'}: cannot write there" in out.stderr
    assert blocker.read_text() == "not a directory"


def test_single_case_runs_and_passes(python_dir):
    out = _validate("--fmus", str(python_dir), "--case", "table", timeout=300)
    assert out.returncode == 0, out.stderr
    assert "5/5 pass" in out.stdout
    assert Path(python_dir).is_dir()
