"""The shipped scenarios through the master and the built FMUs, against the one-process
reference loop of src/maglev (same objects, same order: the numbers must be identical)."""

import json
from pathlib import Path

import numpy as np
import pytest

from cosim.api import run_scenario
from maglev.closed_loop import paper_setup, simulate
from maglev.params import PAPER, PAPER_SCENARIO

ROOT = Path(__file__).resolve().parent.parent
SCENARIOS = ROOT / "scenarios"


@pytest.fixture(scope="module")
def fmus(python_fmus):
    dest = next(iter(python_fmus.values())).parent      # built once per session (conftest)
    return {"controller": dest / "FalseGapController.fmu",
            "plant": dest / "MaglevPlanarMotor.fmu",
            "estimator": dest / "PowerEstimator.fmu",
            "naive": dest / "DesiredGapController.fmu"}


def _short_paper(stop=0.3, land=0.15):
    doc = json.loads((SCENARIOS / "paper_takeoff_hover_landing.json").read_text())
    doc["experiment"]["stop"] = stop
    doc["events"][1]["time"] = land
    doc["outputs"]["plots"] = []
    return doc


def test_cosimulation_equals_reference_loop_bit_for_bit(fmus):
    res = run_scenario(_short_paper(), base_dir=SCENARIOS,
                       fmus={k: fmus[k] for k in ("controller", "plant", "estimator")})
    ctl, plant, meter = paper_setup(PAPER, PAPER_SCENARIO, plant_seed=1, meter_seed=2)
    ref = simulate(ctl, plant, meter, 0.3, 1e-5, 0.15)
    assert np.array_equal(res["plant.z"], ref["z"])
    assert np.array_equal(res["estimator.P_z"], ref["P_z"])
    assert np.array_equal(res["controller.mode"], ref["mode"])
    modes = ref["mode"]
    assert [int(m) for k, m in enumerate(modes) if k == 0 or m != modes[k - 1]] == \
        [0, 1, 2, 3, 0]


def test_jacobi_delays_the_loop_by_one_step(fmus):
    # Jacobi: each FMU sees the others' outputs of the previous step, so the plant gets the
    # controller's first current one step later than with Gauss-Seidel
    kw = dict(base_dir=SCENARIOS, sets={"plant.amp_err": 0.0, "estimator.error_model": "none"},
              fmus={k: fmus[k] for k in ("controller", "plant", "estimator")})
    doc = _short_paper(stop=0.01, land=0.005)
    gs = run_scenario(doc, **kw)
    ja = run_scenario(doc, algorithm="jacobi", **kw)
    z_gs, z_ja = gs["plant.z"], ja["plant.z"]
    assert z_gs[1] > 0 and z_ja[1] == 0 and z_ja[2] > 0
    # (errors off: the plant then does exactly the same steps, one step later)
    assert np.array_equal(z_ja[2:], z_gs[1:-1])


def test_swapping_in_the_naive_controller_reproduces_fig3(fmus):
    doc = _short_paper(stop=0.2, land=0.19)
    # the naive controller has no window-rule parameters (the master would name them)
    doc["fmus"]["controller"]["parameters"] = {"z_ce": 0.001, "levitate": False}
    res = run_scenario(doc, base_dir=SCENARIOS,
                       fmus={"controller": fmus["naive"], "plant": fmus["plant"],
                             "estimator": fmus["estimator"]},
                       sets={"plant.amp_err": 0.0, "estimator.error_model": "none"})
    z = res["plant.z"]
    # Eq (9) with z_hat = z_ce from rest at 0: the top is where the energy integral
    # vanishes, 2.063 mm (docs/paper.md); first top after half a period, 0.0754 s
    assert z.max() == pytest.approx(2.063e-3, rel=1e-3)
    t_top = res.time[np.argmax(z[: int(0.1 / 1e-5)])]
    assert t_top == pytest.approx(0.1508 / 2, rel=5e-3)
