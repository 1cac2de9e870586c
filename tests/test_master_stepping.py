"""Stepping semantics of the master, checked against closed-form answers of the test FMUs.

Ramp: y(t_k) = offset + gain * k, count = k, high = (k >= threshold) (outputs after k steps).
Gain: after a step, y = k * u (0 when enable is false), ny = 2 n, flag = not b, where u, n, b
are the inputs seen during that step; y, ny, flag start at 0 / False.
"""

from __future__ import annotations

import json
import random

import numpy as np
import pytest
from fmpy.util import read_csv
from helpers import H, N, chain

from cosim import run_scenario
from cosim.cli import main

GAIN_INPUTS = {"v": 0.0, "w": 0.0, "n": 0, "b": False, "enable": True}


def ks(n=N):
    return np.arange(n + 1)


def test_gauss_seidel_uses_the_new_outputs_of_earlier_fmus(master_scenario):
    res = run_scenario(master_scenario(chain()))
    k = ks()
    assert res.complete
    assert res.checked.order == ["src", "g"]
    assert np.array_equal(res["src.y"], 1.0 + 2.0 * k)
    assert np.array_equal(res["g.u"], 1.0 + 2.0 * k)
    # g steps after src: during step k it sees src.y(t_{k+1}) -> no delay
    assert np.array_equal(res["g.y"], np.where(k == 0, 0.0, 3.0 * (1.0 + 2.0 * k)))
    assert np.array_equal(res["g.ny"], 2.0 * k)  # Integer through a connection
    assert np.array_equal(res["g.flag"], np.where(k == 0, 0.0, (k < 3).astype(float)))
    assert np.array_equal(res["src.count"], k.astype(float))
    assert np.array_equal(res["src.high"], (k >= 3).astype(float))


def test_jacobi_delays_every_connection_by_one_step(master_scenario):
    res = run_scenario(master_scenario(chain("jacobi")))
    k = ks()
    assert np.array_equal(res["g.y"], np.where(k == 0, 0.0, 3.0 * (2.0 * k - 1.0)))
    assert np.array_equal(res["g.ny"], np.where(k == 0, 0.0, 2.0 * (k - 1)))
    assert np.array_equal(res["g.flag"], np.where(k == 0, 0.0, (k - 1 < 3).astype(float)))


def test_gauss_seidel_declared_order_against_the_flow_acts_like_a_delay(master_scenario):
    res = run_scenario(master_scenario(chain(order=["g", "src"])))
    k = ks()
    assert res.checked.order == ["g", "src"]
    assert not res.checked.order_derived
    assert np.array_equal(res["g.y"], np.where(k == 0, 0.0, 3.0 * (2.0 * k - 1.0)))


def _chain3(algorithm):
    return {
        "format": "1.0",
        "fmus": {  # declared against the flow: the derived order must fix it
            "g2": {"path": "Gain", "parameters": {"k": 5.0, **GAIN_INPUTS}},
            "g1": {"path": "Gain", "parameters": {"k": 3.0, **GAIN_INPUTS}},
            "src": {"path": "Ramp", "parameters": {"gain": 2.0, "offset": 1.0}},
        },
        "connections": [{"from": "src.y", "to": "g1.u"}, {"from": "g1.y", "to": "g2.u"}],
        "experiment": {"stop": N * H, "step": H, "algorithm": algorithm},
        "outputs": {"variables": ["g1.y", "g2.y"]},
    }


def test_derived_order_and_two_stage_delays(master_scenario):
    k = ks()
    gs = run_scenario(master_scenario(_chain3("gauss-seidel"), "gs.json"))
    assert gs.checked.order == ["src", "g1", "g2"]
    assert np.array_equal(gs["g2.y"], np.where(k == 0, 0.0, 15.0 * (1.0 + 2.0 * k)))
    ja = run_scenario(master_scenario(_chain3("jacobi"), "ja.json"))
    assert np.array_equal(ja["g1.y"], np.where(k == 0, 0.0, 3.0 * (2.0 * k - 1.0)))
    assert np.array_equal(ja["g2.y"], np.where(k <= 1, 0.0, 15.0 * (2.0 * k - 3.0)))


def test_events_land_on_grid_points(master_scenario):
    events = [
        {"time": 0.5, "variable": "g.enable", "value": False},  # Boolean input
        {"time": 0.7, "variable": "src.threshold", "value": 100},  # Integer tunable parameter
        {"time": 0.30000000000000004, "variable": "src.gain", "value": 0.0},  # Real, k = 3
    ]
    res = run_scenario(master_scenario(chain(events=events)))
    k = ks()
    assert [(e.step, e.var.name) for e in res.checked.events] == [
        (3, "gain"), (5, "enable"), (7, "threshold")]
    y = np.where(k <= 3, 1.0 + 2.0 * k, 1.0)  # gain 0 from step 3 on: y = offset
    assert np.array_equal(res["src.y"], y)
    assert np.array_equal(res["g.enable"], (k < 5).astype(float))  # new value shown at t_5
    gy = np.where(k == 0, 0.0, 3.0 * y)
    assert np.array_equal(res["g.y"], np.where(k >= 6, 0.0, gy))
    assert np.array_equal(res["src.high"], ((k >= 3) & (k <= 7)).astype(float))


def test_time_grid_is_start_plus_k_times_h(master_scenario):
    doc = chain()
    doc["experiment"].update(start=0.1, stop=0.1 + 1000 * 0.001, step=0.001)
    res = run_scenario(master_scenario(doc))
    expected = [0.1 + k * 0.001 for k in range(1001)]
    assert res.time.tolist() == expected  # exact, no accumulated error
    acc, t = [], 0.1
    for _ in range(1001):
        acc.append(t)
        t += 0.001
    assert acc != expected  # accumulation would have drifted
    assert res.summary["steps_done"] == 1000


def test_decimation_records_every_nth_grid_point(master_scenario, tmp_path):
    res = run_scenario(master_scenario(chain(decimation=3)), outdir=tmp_path / "out")
    assert res.time.tolist() == [0.0, 3 * H, 6 * H, 9 * H]
    assert res["src.y"].tolist() == [1.0, 7.0, 13.0, 19.0]
    assert res["g.y"].tolist() == [0.0, 21.0, 39.0, 57.0]
    lines = (tmp_path / "out" / "results.csv").read_text().splitlines()
    assert len(lines) == 5
    assert lines[2].startswith("0.30000000000000004,7.0,3,1,7.0,21.0,6,0,1")


def test_csv_reads_back_with_fmpy_read_csv(master_scenario, tmp_path):
    res = run_scenario(master_scenario(chain()), outdir=tmp_path / "out")
    path = tmp_path / "out" / "results.csv"
    traj = read_csv(str(path))
    assert traj.dtype.names == ("time", "src.y", "src.count", "src.high", "g.u", "g.y", "g.ny",
                                "g.flag", "g.enable")
    assert np.array_equal(traj["time"], res.time)
    for name in traj.dtype.names[1:]:
        assert np.array_equal(traj[name], res[name]), name
    sub = read_csv(str(path), variable_names=["g.y"])
    assert sub.dtype.names == ("time", "g.y")
    units = (tmp_path / "out" / "results.units.csv").read_text().splitlines()
    assert units == ["time,src.y,src.count,src.high,g.u,g.y,g.ny,g.flag,g.enable",
                     "s,m,,,m,m,,,"]
    cols = res.summary["columns"]
    assert cols[0] == {"name": "time", "unit": "s", "type": "Real"}
    assert cols[1] == {"name": "src.y", "unit": "m", "type": "Real"}
    assert cols[3] == {"name": "src.high", "unit": None, "type": "Boolean"}


def test_set_overrides_parameters(master_scenario):
    res = run_scenario(master_scenario(chain()), sets={"src.gain": 5, "g.k": 0.5})
    k = ks()
    assert np.array_equal(res["src.y"], 1.0 + 5.0 * k)
    assert np.array_equal(res["g.y"], np.where(k == 0, 0.0, 0.5 * (1.0 + 5.0 * k)))


def test_cli_set_and_fmu_swap(capsys, master_scenario, master_fmus, tmp_path):
    path = master_scenario(chain())
    out = tmp_path / "o"
    rc = main(["run", str(path), "-o", str(out), "-q", "--set", "src.gain=5",
               "--fmu", f"g={master_fmus['Doubler']}", "--set", "src.label=swapped"])
    assert rc == 0
    cap = capsys.readouterr()
    assert cap.out == "" and cap.err == ""  # --quiet
    traj = read_csv(str(out / "results.csv"))
    k = ks()
    assert np.array_equal(traj["src.y"], 1.0 + 5.0 * k)
    assert np.array_equal(traj["g.y"], np.where(k == 0, 0.0, 6.0 * (1.0 + 5.0 * k)))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["fmus"]["g"]["model_name"] == "Doubler"
    assert summary["overrides"]["set"] == {"src.gain": 5, "src.label": "swapped"}
    assert summary["complete"] is True


def test_cli_stop_time_step_and_algorithm_overrides(master_scenario, tmp_path):
    path = master_scenario(chain())
    out = tmp_path / "o"
    rc = main(["run", str(path), "-o", str(out), "-q", "--stop-time", "0.5", "--step", "0.05",
               "--algorithm", "jacobi"])
    assert rc == 0
    traj = read_csv(str(out / "results.csv"))
    k = np.arange(11)
    assert np.array_equal(traj["time"], k * 0.05)
    assert np.array_equal(traj["g.y"], np.where(k == 0, 0.0, 3.0 * (2.0 * k - 1.0)))


def _noise_doc(seed):
    return {
        "format": "1.0",
        "fmus": {"noise": {"path": "Noise", "parameters": {"seed": seed}},
                 "g": {"path": "Gain", "parameters": {"k": 1.0, "u": 0.0, **GAIN_INPUTS}}},
        "connections": [{"from": "noise.r", "to": "g.w"}],
        "experiment": {"stop": 1.0, "step": 0.01},
        "outputs": {"variables": ["noise.r", "g.internal"]},
    }


def test_same_seed_gives_byte_identical_csv(master_scenario, tmp_path):
    doc = _noise_doc(1234)
    doc["fmus"]["g"]["parameters"].pop("w")
    path = master_scenario(doc)
    a, b, c = tmp_path / "a", tmp_path / "b", tmp_path / "c"
    run_scenario(path, outdir=a)
    run_scenario(path, outdir=b)
    run_scenario(path, outdir=c, sets={"noise.seed": 99})
    data_a = (a / "results.csv").read_bytes()
    assert data_a == (b / "results.csv").read_bytes()
    assert data_a != (c / "results.csv").read_bytes()
    rng = random.Random(1234)
    draws = [rng.random() for _ in range(101)]
    traj = read_csv(str(a / "results.csv"))
    assert traj["noise.r"].tolist() == draws  # exact: repr round-trips
    assert traj["g.internal"].tolist() == [0.0] + draws[1:]  # local recorded, GS, no delay


def test_programmatic_dict_and_result_api(master_fmus, tmp_path):
    doc = chain()
    for spec in doc["fmus"].values():
        spec["path"] = master_fmus[spec["path"]].name
    res = run_scenario(doc, base_dir=master_fmus["Gain"].parent)
    assert res.complete and res.outdir is None and res.files == {}
    assert res.units["g.y"] == "m"
    st = res.to_structured()
    assert st.dtype.names[0] == "time" and np.array_equal(st["g.y"], res["g.y"])
    assert "g.y" in res and "nope" not in res
    with pytest.raises(KeyError, match="not recorded"):
        res["g.nope"]
    assert res.summary["fmus"]["g"]["guid"]
    assert res.summary["scenario"] == "<dict>"


def test_default_records_all_outputs_and_writes_summary(master_scenario, tmp_path):
    doc = chain()
    del doc["outputs"]
    doc["outputs"] = {"plots": [{"file": "y.png", "variables": ["g.y", "src.y"],
                                 "title": "ys"}]}
    res = run_scenario(master_scenario(doc), outdir=tmp_path / "o")
    assert res.columns == ["src.y", "src.count", "src.high", "g.y", "g.ny", "g.flag"]
    png = (tmp_path / "o" / "y.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    s = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert s["complete"] is True and s["steps_total"] == N and s["rows"] == N + 1
    assert set(s["fmus"]) == {"src", "g"}
    assert len(s["scenario_sha256"]) == 64
    assert s["files"] == {"results": "results.csv", "plots": ["y.png"], "summary": "summary.json"}
    assert isinstance(s["wall_time_s"], float)


def test_derived_order_breaks_cycles_by_declaration_order():
    from cosim.connections import derive_order

    assert derive_order(["b", "a", "c"], [("a", "b"), ("b", "c"), ("c", "a")]) == ["b", "c", "a"]
    assert derive_order(["a", "b", "x"], [("a", "b"), ("b", "a"), ("x", "a")]) == ["x", "a", "b"]
    assert derive_order(["p", "q"], [("q", "p"), ("p", "p")]) == ["q", "p"]
