"""FMU failures during the run: message, time, step, partial results marked incomplete, exit 1."""

from __future__ import annotations

import json

import numpy as np
import pytest
from fmpy.util import read_csv

from cosim import RunFailure, run_scenario
from cosim.cli import main


def faulty(**params):
    return {
        "format": "1.0",
        "fmus": {"f": {"path": "Faulty", "parameters": params}, "src": {"path": "Ramp"}},
        "experiment": {"stop": 1.0, "step": 0.1},
        "outputs": {"variables": ["f.y", "src.y"]},
    }


def test_discard_stops_the_run_with_the_fmu_message(capsys, master_scenario, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.csv").write_text("earlier complete results\n")
    rc = main(["run", str(master_scenario(faulty(fail_at=4, warn_at=2))), "-o", str(out)])
    err = capsys.readouterr().err
    assert rc == 1
    assert ("run failed: f: fmi2DoStep returned Discard at t=0.30000000000000004 (step 3)\n"
            "  [f] boom: cannot step from t=0.30000000000000004") in err
    assert "cosim: WARNING: [f] careful at t=0.1" in err  # FMU warning logged, run went on
    assert "partial results (4 rows, 3 of 10 steps) in " in err
    # earlier results untouched, partial ones beside them
    assert (out / "results.csv").read_text() == "earlier complete results\n"
    traj = read_csv(str(out / "results.incomplete.csv"))
    assert traj["time"].tolist() == [0.0, 0.1, 0.2, 0.30000000000000004]
    assert traj["f.y"].tolist() == [0.0, 1.0, 2.0, 3.0]
    assert traj["src.y"].tolist() == [0.0, 1.0, 2.0, 3.0]
    s = json.loads((out / "summary.json").read_text())
    assert s["complete"] is False and s["status"] == "failed"
    assert s["steps_done"] == 3 and s["steps_total"] == 10 and s["rows"] == 4
    assert s["files"]["results"] == "results.incomplete.csv"
    assert s["failure"] == {"instance": "f", "function": "fmi2DoStep", "status": 2,
                            "time": 0.30000000000000004, "step": 3,
                            "fmu_log": ["boom: cannot step from t=0.30000000000000004"]}


def test_fatal_exception_inside_the_fmu(capsys, master_scenario, tmp_path):
    rc = main(["run", str(master_scenario(faulty(raise_at=7))), "-o", str(tmp_path / "o"), "-q"])
    err = capsys.readouterr().err
    assert rc == 1
    assert "run failed: f: fmi2DoStep returned Fatal at t=0.6000000000000001 (step 6)" in err
    assert "RuntimeError('exploded inside do_step')" in err
    traj = read_csv(str(tmp_path / "o" / "results.incomplete.csv"))
    assert len(traj) == 7


def test_api_raises_run_failure_with_partial_result(master_scenario):
    path = master_scenario(faulty(fail_at=2))
    with pytest.raises(RunFailure) as ei:
        run_scenario(path)
    f = ei.value
    assert (f.instance, f.function, f.status, f.step, f.time) == ("f", "fmi2DoStep", 2, 1, 0.1)
    assert f.result.complete is False
    assert f.result["f.y"].tolist() == [0.0, 1.0]
    res = run_scenario(path, raise_on_failure=False)
    assert not res.complete and res.failure is not None
    assert np.array_equal(res.time, [0.0, 0.1])


def test_no_progress_bar_when_stderr_is_not_a_terminal(capsys, master_scenario, tmp_path):
    doc = faulty()
    doc["experiment"].update(stop=20.0, step=0.001)
    rc = main(["run", str(master_scenario(doc)), "-o", str(tmp_path / "o")])
    cap = capsys.readouterr()
    assert rc == 0
    assert cap.err == ""
    assert cap.out.startswith("20000 steps in ")
