"""`cosim validate --case observer`: ObserverController against the issue 14 targets beside
the paper strategy, on the native FMUs (the pythonfmu ObserverController steps ~40x slower)."""

import json
import subprocess
import sys

import pytest

from validation import observer_cases

COSIM = [sys.executable, "-m", "cosim.cli"]
SEEDS = 2          # 8 native runs (2 conditions x 2 controllers x 2 seeds), 2 corners


def _validate(*args, timeout=600):
    return subprocess.run([*COSIM, "validate", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def fmu_dir(native_fmus):
    return next(iter(native_fmus.values())).parent


@pytest.fixture(scope="module")
def observer_set(fmu_dir, tmp_path_factory):
    report = tmp_path_factory.mktemp("report")
    out = _validate("--case", "observer", "--fmus", str(fmu_dir), "--seeds", str(SEEDS),
                    "--report", str(report))
    return out, report


def test_observer_case_set_passes_the_targets_beside_the_paper_strategy(observer_set):
    out, report = observer_set
    assert out.returncode == 0, out.stdout + out.stderr
    rows = [ln for ln in out.stdout.splitlines() if ln.rstrip().endswith(("PASS", "FAIL"))]
    assert len(rows) == 6 and all(r.rstrip().endswith("PASS") for r in rows), out.stdout
    assert sum("paper errors" in r for r in rows) == 3
    assert sum("realistic" in r for r in rows) == 3
    assert "6/6 pass" in out.stdout
    # the page, its figure and every run's metrics; the paper cases' page is not written
    page = (report / observer_cases.PAGE).read_text()
    assert "| PASS |" in page and "FAIL" not in page
    assert "![observer_compare.png](observer_compare.png)" in page
    assert (report / "observer_compare.png").stat().st_size > 10_000
    assert not (report / "README.md").exists()
    runs = json.loads((report / observer_cases.RUNS).read_text())
    assert len(runs) == 4 * SEEDS
    # the seeds are the validation's pairs and the realistic runs visit one corner per seed
    assert sorted({tuple(r["seed"]) for r in runs}) == [(1, 2), (1001, 2001)]
    obs = [r["metrics"] for r in runs if r["controller"] == "observer"]
    fg = [r["metrics"] for r in runs if r["controller"] == "false_gap"]
    # the observer, every run: the paper-error targets of touchdown and takeoff, and the
    # realistic hover bound (the rows check the p95s; these are the worst runs)
    assert all(m["landed"] == 1.0 for m in obs)
    assert max(m["touchdown_speed"] for m in obs) <= 0.5e-3
    assert max(m["takeoff_ratio"] for m in obs) <= 1.5
    assert max(m["hover_dev"] for m in obs) <= 1e-6
    # the paper strategy ran on the same seeds and misses them: its hover oscillation is
    # undamped (2.1 to 116 um on these seeds) and its landing ends in a free fall (4.5 to
    # 40 mm/s); the bounds leave a factor 2 or more
    assert all(m["touchdown_speed"] > 1e-3 for m in fg)
    assert all(m["hover_dev"] > 1e-6 for m in fg)


@pytest.mark.parametrize("args, text", [
    (["--case", "observers"], "unknown case(s) observers; the cases are table, fig3, fig4, "
                              "error-free, noisy, observer"),
    (["--case", "observer", "--report", "{tmp}", "--update-readme", "{readme}"],
     "the observer case set has its own page"),
])
def test_bad_case_set_input_exits_2(args, text, fmu_dir, tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("<!-- validation:begin -->\n<!-- validation:end -->\n")
    args = [a.format(tmp=tmp_path / "r", readme=readme) for a in args]
    out = _validate(*args, "--fmus", str(fmu_dir), timeout=120)
    assert out.returncode == 2, out.stdout + out.stderr
    assert text in out.stderr
    assert readme.read_text() == "<!-- validation:begin -->\n<!-- validation:end -->\n"


def test_observer_case_set_names_its_missing_fmu(native_fmus, tmp_path):
    """The paper's cases do not need ObserverController.fmu; the observer case set does."""
    for name, path in native_fmus.items():
        if name != "ObserverController":
            (tmp_path / path.name).symlink_to(path)
    out = _validate("--case", "observer", "--fmus", str(tmp_path), timeout=120)
    assert out.returncode == 2
    assert f"missing FMU(s): {tmp_path / 'ObserverController.fmu'}" in out.stderr
