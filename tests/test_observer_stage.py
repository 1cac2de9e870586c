"""validation/observer_stage.py (`cosim validate --case observer_stage`, issue 25): each
condition becomes the intended parameters of the comparison scenarios, for both controllers
(the runs themselves are the case set's, not the suite's: 22 conditions x 2 controllers per
seed)."""

from __future__ import annotations

import json

import pytest

from maglev.params import PAPER
from validation import observer_stage as st


def params(doc, inst):
    return doc["fmus"][inst].get("parameters", {})


def test_the_observer_runs_the_stage_configuration_and_the_paper_strategy_its_own():
    obs = st.scenario_doc("z_ce 2 mm", "observer", 0, (1, 2))
    fg = st.scenario_doc("z_ce 2 mm", "false_gap", 0, (1, 2))
    assert {k: params(obs, "controller")[k] for k in st.STAGE} == st.STAGE
    assert params(obs, "controller")["z_ce"] == params(fg, "controller")["z_ce"] == 2e-3
    assert not set(st.STAGE) & set(params(fg, "controller"))
    assert params(obs, "controller")["seed"] == 2 and params(fg, "estimator")["seed"] == 2
    assert params(obs, "plant")["seed"] == params(fg, "plant")["seed"] == 1


@pytest.mark.parametrize("k, sign", [(0, 1.0), (1, -1.0), (2, 1.0)])
def test_x_hat_errors_and_mass_changes_alternate_their_sign_with_the_seed(k, sign):
    name = list(st.CONDITIONS)[-1]          # all at once
    doc = st.scenario_doc(name, "observer", k, (1000 + k, 2000 + k))
    x0 = 0.25 * PAPER.tau
    assert params(doc, "plant")["x0"] == x0
    assert params(doc, "controller")["x_hat"] == x0 + sign * 0.5e-3
    assert params(doc, "plant")["m"] == PAPER.m * (1.0 + sign * 0.10)
    assert params(doc, "plant")["free_roll"] and params(doc, "plant")["free_yaw"]
    # the realistic plant's corner k mod 4 of K_f0 and coil temperature
    K_f0, T_coil0 = st.observer_cases.CORNERS[k % 4]
    assert (params(doc, "plant")["K_f0"], params(doc, "plant")["T_coil0"]) == (K_f0, T_coil0)


def test_the_common_offset_is_on_the_plants_readings_for_both_controllers():
    name = "a common voltage offset on all channels (2 mV)"
    for ctl in ("observer", "false_gap"):
        doc = st.scenario_doc(name, ctl, 0, (1, 2))
        assert params(doc, "plant")["offset_u_common"] == 2e-3
        assert "offset_u" not in params(doc, "plant")
        assert not {"offset_u", "offset_i"} & set(params(doc, "controller")) - set(st.STAGE)


def stored(condition, controller, k, pair, hover):
    return {"condition": condition, "controller": controller, "seed": list(pair), "k": k,
            "metrics": {"landed": 1.0, "touchdown_speed": 0.2e-3, "hover_dev": hover}}


def test_a_full_store_is_reused_without_a_run(tmp_path):
    """Every run of two seeds already in the store (and a line cut short by an interruption
    after them): case_stage runs nothing, appends nothing, and its rows come from the store."""
    from validation.cases import seeds

    conditions = ["z_ce 2 mm", "y0 2 mm"]
    lines = [stored(c, ctl, k, pair, 0.3e-6 * (k + 1))
             for k, pair in enumerate(seeds(2)) for c in conditions
             for ctl in st.observer_cases.CONTROLLERS]
    store = tmp_path / st.STORE
    text = "".join(json.dumps(r) + "\n" for r in lines) + '{"condition": "z_ce'
    store.write_text(text)
    rows, traces = st.case_stage(None, 2, conditions=conditions, store=store)
    assert store.read_text() == text
    assert [r["metrics"]["hover_dev"] for r in traces[st.TRACES]] == \
        [r["metrics"]["hover_dev"] for r in lines]
    assert "k" not in traces[st.TRACES][0]
    assert [r.passed for r in rows] == [True, True]
    assert "hover median 0.45 / p95 0.585 um" in rows[0].simulated, rows[0].simulated


def test_both_case_sets_write_their_own_runs_file(tmp_path):
    """--case observer and --case observer_stage in one report: observer_runs.json and
    observer_stage_runs.json, neither overwriting the other."""
    from validation import observer_cases, report
    from validation.cases import Row

    row = Row("observer: stage, 1 seed, z_ce 2 mm", "q", "-", "d", "v", "t", True)
    traces = {"observer_runs": [stored("c1", "observer", 0, (1, 2), 1e-7)],
              st.TRACES: [stored("c2", "observer", 0, (1, 2), 2e-7)]}
    files = report.write([row], traces, tmp_path, 1)
    for key, name in observer_cases.RUN_FILES.items():
        assert name in files
        assert json.loads((tmp_path / name).read_text())[0]["condition"] == \
            traces[key][0]["condition"]
