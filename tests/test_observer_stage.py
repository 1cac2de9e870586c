"""validation/observer_stage.py (`cosim validate --case observer_stage`, issue 25): each
condition becomes the intended parameters of the comparison scenarios, for both controllers
(the runs themselves are the case set's, not the suite's: 22 conditions x 2 controllers per
seed)."""

from __future__ import annotations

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
    assert params(doc, "plant")["free_roll"] and not params(doc, "plant")["free_yaw"]
    # the realistic plant's corner k mod 4 of K_f0 and coil temperature
    K_f0, T_coil0 = st.observer_cases.CORNERS[k % 4]
    assert (params(doc, "plant")["K_f0"], params(doc, "plant")["T_coil0"]) == (K_f0, T_coil0)
