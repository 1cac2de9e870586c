"""A non-finite output stops the run (issue 23, item 7, the master's side): exit 1 naming the
FMU, the variable and the time, the rows up to that one kept; on 2db306e such runs ended with
exit 0 and NaN in the results (only `cosim sweep`'s case runner flagged them, by code of its
own, now the same code: cosim.finite)."""

from __future__ import annotations

import json

import numpy as np

from cosim.cli import main
from cosim.finite import first_non_finite


def ramp_doc(record, **fmus):
    """r.y = offset + gain * count: 0 at the start, 1e308 after one step, inf after two."""
    return {"format": "1.0",
            "fmus": {"r": {"path": "Ramp", "parameters": {"gain": 1e308}}, **fmus},
            "experiment": {"stop": 1.0, "step": 0.1, "unconnected_inputs": "use-start"},
            "outputs": {"variables": record}}


def test_a_recorded_inf_stops_the_run_keeping_the_rows_up_to_it(master_scenario, tmp_path,
                                                                capsys):
    out = tmp_path / "out"
    rc = main(["run", str(master_scenario(ramp_doc(["r.y", "r.count"]))), "-o", str(out),
               "-q"])
    err = capsys.readouterr().err
    assert rc == 1, err
    assert "run stopped: non-finite value inf in r.y at t=0.2 (step 2)" in err
    rows = (out / "results.incomplete.csv").read_text().splitlines()
    assert rows == ["time,r.y,r.count", "0.0,0.0,0", "0.1,1e+308,1", "0.2,inf,2"]
    s = json.loads((out / "summary.incomplete.json").read_text())
    assert s["complete"] is False and s["rows"] == 3
    assert s["failure"]["instance"] == "r" and s["failure"]["function"] == "y"
    assert not (out / "results.csv").exists()


def test_a_connected_output_that_is_not_recorded_is_checked_too(master_scenario, tmp_path,
                                                                capsys):
    doc = ramp_doc(["g.ny"], g={"path": "Gain", "parameters": {"k": 0.0}})
    doc["connections"] = [{"from": "r.y", "to": "g.u"}]
    rc = main(["run", str(master_scenario(doc)), "-o", str(tmp_path / "out"), "-q"])
    err = capsys.readouterr().err
    assert rc == 1 and "run stopped: non-finite value inf in r.y at t=" in err, err


def test_first_non_finite_is_the_earliest_row_then_the_leftmost_column():
    v = np.zeros((4, 3))
    v[2, 2] = np.inf
    v[3, 0] = np.nan
    v[2, 0] = np.nan          # not a checked column
    assert first_non_finite(v, [1, 2]) == (2, 2)
    assert first_non_finite(v, [0, 1]) == (2, 0)
    assert first_non_finite(v, [1]) is None
    assert first_non_finite(v[:0], [0]) is None


def test_a_non_finite_row_is_found_exactly_in_a_ring_that_wrapped(master_scenario, tmp_path,
                                                                  capsys, monkeypatch):
    """The rows stream through a ring of 64 rows (the smallest) that wraps four times before
    r.y overflows at step 180 (1e306 * 180 > the largest double): the guard, reading the new
    rows in place at each tick, still stops at that row."""
    import cosim.stepping

    monkeypatch.setattr(cosim.stepping, "RING_BYTES", 1)
    doc = ramp_doc(["r.count", "r.y"])
    doc["fmus"]["r"]["parameters"]["gain"] = 1e306
    doc["experiment"]["stop"] = 30.0
    out = tmp_path / "out"
    rc = main(["run", str(master_scenario(doc)), "-o", str(out), "-q"])
    err = capsys.readouterr().err
    assert rc == 1, err
    assert f"run stopped: non-finite value inf in r.y at t={180 * 0.1!r} (step 180)" in err
    rows = (out / "results.incomplete.csv").read_text().splitlines()
    assert len(rows) == 1 + 181 and rows[-1].endswith(",180,inf")
