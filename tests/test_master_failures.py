"""FMU failures during the run: message, time, step, partial results marked incomplete, exit 1."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy.util import read_csv

from cosim import RunFailure, native_loop, run_scenario
from cosim.api import check
from cosim.cli import main

sys.path.insert(0, str(Path(__file__).resolve().parent / "vendor_fmus"))
import vendor_build as vendor  # noqa: E402


def faulty(**params):
    return {
        "format": "1.0",
        "fmus": {"f": {"path": "Faulty", "parameters": params}, "src": {"path": "Ramp"}},
        "experiment": {"stop": 1.0, "step": 0.1},
        "outputs": {"variables": ["f.y", "src.y"]},
    }


@pytest.fixture(scope="module")
def stoppers(tmp_path_factory):
    """C FMUs (tests/vendor_fmus/Stopper.c) that from t = 0.3 terminate, discard, warn, pend."""
    dest = tmp_path_factory.mktemp("stoppers")
    return {b: vendor.stopper(dest, b, 0.3, fmu_name=f"Stopper{b}") for b in range(4)}


def stopper_doc(stoppers, behaviour, warn_at=-1):
    return {"format": "1.0",
            "fmus": {"f": {"path": str(stoppers[behaviour])},
                     "w": {"path": "Faulty", "parameters": {"warn_at": warn_at}},
                     "src": {"path": "Ramp"}},
            "experiment": {"stop": 1.0, "step": 0.1},
            "outputs": {"variables": ["f.y", "w.y", "src.y"]}}


def test_discard_stops_the_run_with_the_fmu_message(capsys, master_scenario, stoppers,
                                                    tmp_path):
    """fmi2Discard from fmi2DoStep without fmi2Terminated: a failure (no retry)."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.csv").write_text("earlier complete results\n")
    rc = main(["run", str(master_scenario(stopper_doc(stoppers, 1, warn_at=2))), "-o",
               str(out)])
    err = capsys.readouterr().err
    assert rc == 1
    assert ("run failed: f: fmi2DoStep returned Discard at t=0.30000000000000004 (step 3)\n"
            "  [f] Stopper: cannot take the step from t = 0.3") in err
    assert "without fmi2Terminated" in err
    assert "cosim: WARNING: [w] careful at t=0.1" in err  # FMU warning logged, run went on
    assert "partial results (4 rows, 3 of 10 steps) in " in err
    # earlier results untouched, partial ones beside them
    assert (out / "results.csv").read_text() == "earlier complete results\n"
    traj = read_csv(str(out / "results.incomplete.csv"))
    assert traj["time"].tolist() == [0.0, 0.1, 0.2, 0.30000000000000004]
    assert traj["f.y"].tolist() == [0.0, 0.1, 0.2, 0.30000000000000004]
    assert traj["src.y"].tolist() == [0.0, 1.0, 2.0, 3.0]
    # a failed run marks what it writes and leaves a complete run's files alone
    assert not (out / "summary.json").exists()
    s = json.loads((out / "summary.incomplete.json").read_text())
    assert s["complete"] is False and s["status"] == "failed" and s["ended_by"] is None
    assert s["steps_done"] == 3 and s["steps_total"] == 10 and s["rows"] == 4
    assert s["files"]["results"] == "results.incomplete.csv"
    assert s["files"]["summary"] == "summary.incomplete.json"
    assert s["failure"]["instance"] == "f" and s["failure"]["status"] == 2
    assert s["failure"]["step"] == 3 and s["failure"]["function"] == "fmi2DoStep"


@pytest.mark.parametrize("loop", ["c", "python"])
def test_an_fmu_that_asks_to_terminate_ends_the_run_cleanly(capsys, master_scenario,
                                                           stoppers, tmp_path, monkeypatch,
                                                           loop):
    """fmi2Discard with fmi2Terminated = true: exit 0, results complete up to t_k."""
    monkeypatch.setenv("COSIM_LOOP", loop)
    monkeypatch.setattr(native_loop, "_cached", {})
    out = tmp_path / "out"
    rc = main(["run", str(master_scenario(stopper_doc(stoppers, 0))), "-o", str(out)])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert ("f ended the simulation at t=0.30000000000000004 (step 3 of 10): fmi2DoStep "
            "returned Discard with fmi2Terminated = true") in cap.err
    assert "3 steps in " in cap.out and f"({loop} loop)" in cap.out
    traj = read_csv(str(out / "results.csv"))
    assert traj["src.y"].tolist() == [0.0, 1.0, 2.0, 3.0]
    s = json.loads((out / "summary.json").read_text())
    assert s["complete"] is True and s["failure"] is None and s["master"]["loop"] == loop
    assert s["ended_by"] == {"instance": "f", "time": 0.30000000000000004, "step": 3,
                             "last_successful_time": 0.30000000000000004,
                             "reason": "fmi2DoStep returned Discard with fmi2Terminated = true"}


def test_pythonfmu_do_step_false_asks_to_terminate(master_scenario):
    """pythonfmu answers fmi2Terminated = true after do_step returned False: by FMI 2.0 that
    is a request to end the simulation, not a failure (a pythonfmu model that fails raises)."""
    res = run_scenario(master_scenario(faulty(fail_at=4)), plots=False)
    assert res.complete and res.summary["ended_by"]["instance"] == "f"
    assert res["f.y"].tolist() == [0.0, 1.0, 2.0, 3.0]


@pytest.mark.parametrize("loop", ["c", "python"])
def test_warnings_are_logged_and_the_run_goes_on(caplog, master_scenario, stoppers, loop):
    res = run_scenario(master_scenario(stopper_doc(stoppers, 2)), plots=False)
    import cosim.stepping as stepping

    ck = check(master_scenario(stopper_doc(stoppers, 2)))
    out = stepping.run_checked(ck, loop=loop)
    assert out.complete and out.loop == loop and out.steps_done == 10
    assert res.complete and res["f.y"][-1] == pytest.approx(1.0)
    assert sum("f: fmi2DoStep returned Warning" in w for w in out.warnings) == 7
    assert "f: fmi2DoStep returned Warning at t=0.30000000000000004 (step 3)" in out.warnings


def test_pending_is_refused_with_a_message(master_scenario, stoppers):
    with pytest.raises(RunFailure) as ei:
        run_scenario(master_scenario(stopper_doc(stoppers, 3)), plots=False)
    assert ei.value.status == 5 and "asynchronous steps are not supported" in str(ei.value)


def test_fatal_exception_inside_the_fmu(capsys, master_scenario, tmp_path):
    rc = main(["run", str(master_scenario(faulty(raise_at=7))), "-o", str(tmp_path / "o"), "-q"])
    err = capsys.readouterr().err
    assert rc == 1
    assert "run failed: f: fmi2DoStep returned Fatal at t=0.6000000000000001 (step 6)" in err
    assert "RuntimeError('exploded inside do_step')" in err
    traj = read_csv(str(tmp_path / "o" / "results.incomplete.csv"))
    assert len(traj) == 7


def test_api_raises_run_failure_with_partial_result(master_scenario, stoppers):
    doc = stopper_doc(stoppers, 1)
    doc["fmus"]["f"]["parameters"] = {"t_event": 0.1}
    path = master_scenario(doc)
    with pytest.raises(RunFailure) as ei:
        run_scenario(path)
    f = ei.value
    assert (f.instance, f.function, f.status, f.step, f.time) == ("f", "fmi2DoStep", 2, 1, 0.1)
    assert f.result.complete is False
    assert f.result["f.y"].tolist() == [0.0, 0.1]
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
