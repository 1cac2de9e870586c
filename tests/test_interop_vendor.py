"""Vendor swaps end to end: a controller FMU not built with pythonfmu (C, gcc, against the
FMI 2 headers FMPy ships) swapped in with --fmu; a plant variant through --set; an FMU that
lacks a contract port."""

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from cosim.api import run_scenario
from maglev.controller import Commutation
from maglev.params import PAPER

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
NAIVE = ROOT / "scenarios" / "naive_desired_gap.json"
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE / "vendor_fmus"))

import vendor_build as vendor  # noqa: E402

Z_CE = 1e-3


@pytest.fixture(scope="module")
def fmus(python_fmus):
    dest = next(iter(python_fmus.values())).parent      # built once per session (conftest)
    return {"controller": dest / "DesiredGapController.fmu",
            "plant": dest / "MaglevPlanarMotor.fmu",
            "estimator": dest / "PowerEstimator.fmu"}


@pytest.fixture(scope="module")
def c_controllers(tmp_path_factory):
    """The C naive controller, its currents for z_ce from Eqs (1)-(4) (src/maglev)."""
    dest = tmp_path_factory.mktemp("vendor")
    com = Commutation(PAPER.tau, PAPER.K_f0, PAPER.K2, PAPER.K3, 0.0, 0.0)
    F = PAPER.m * PAPER.g
    cur = com.currents(F, Z_CE)
    return {"full": vendor.naive_controller(dest, Z_CE, cur, F),
            "no_D3": vendor.naive_controller(dest, Z_CE, cur, F, omit=("i_D3",),
                                             fmu_name="NaiveControllerNoD3")}


def naive(fmus, stop):
    doc = json.loads(NAIVE.read_text())
    doc["experiment"]["stop"] = stop
    doc["outputs"]["plots"] = []
    doc["outputs"]["decimation"] = 1
    for k, p in fmus.items():
        doc["fmus"][k]["path"] = str(p)
    return doc


def test_c_controller_swapped_in_gives_the_desired_gap_controllers_trajectory(
        fmus, c_controllers):
    doc = naive(fmus, 0.1)
    ref = run_scenario(doc, plots=False)
    swapped = run_scenario(doc, fmus={"controller": c_controllers["full"]}, plots=False)
    assert swapped.summary["fmus"]["controller"]["generation_tool"].endswith("(gcc)")
    # same currents into the same plant: the same numbers
    assert np.array_equal(swapped["plant.z"], ref["plant.z"])
    assert np.array_equal(swapped["controller.mode"], ref["controller.mode"])
    assert np.array_equal(swapped["estimator.P_z"], ref["estimator.P_z"])
    # and it is the naive controller's trajectory: from rest to ~2 z_ce (Fig 3)
    assert ref["plant.z"].max() == pytest.approx(2.063e-3, rel=1e-3)


def test_c_controller_through_the_cli(fmus, c_controllers, tmp_path):
    doc = naive(fmus, 0.02)
    (tmp_path / "naive.json").write_text(json.dumps(doc))
    r = subprocess.run([sys.executable, "-m", "cosim.cli", "run", str(tmp_path / "naive.json"),
                        "--fmu", f"controller={c_controllers['full']}", "-o",
                        str(tmp_path / "out"), "-q", "--no-plots"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["overrides"]["fmu"] == {"controller": str(c_controllers["full"])}


def test_c_controller_refuses_a_gap_it_was_not_built_for(fmus, c_controllers, tmp_path):
    doc = naive(fmus, 0.01)
    (tmp_path / "naive.json").write_text(json.dumps(doc))
    r = subprocess.run([sys.executable, "-m", "cosim.cli", "run", str(tmp_path / "naive.json"),
                        "--fmu", f"controller={c_controllers['full']}", "--set",
                        "controller.z_ce=0.002", "-o", str(tmp_path / "out"), "-q"],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 1
    assert "controller: fmi2ExitInitializationMode returned Error" in r.stderr
    assert "built for z_ce = 0.001 m, got z_ce = 0.002 m" in r.stderr


def test_fmu_lacking_a_contract_port_gets_the_precise_error(fmus, c_controllers, tmp_path):
    doc = naive(fmus, 0.01)
    (tmp_path / "naive.json").write_text(json.dumps(doc))
    bad = c_controllers["no_D3"]
    for cmd in ("check", "run", "export-ssp"):
        extra = ["-o", str(tmp_path / "x.ssp")] if cmd == "export-ssp" else []
        r = subprocess.run([sys.executable, "-m", "cosim.cli", cmd, str(tmp_path / "naive.json"),
                            "--fmu", f"controller={bad}", *extra],
                           capture_output=True, text=True, cwd=ROOT)
        assert r.returncode == 2, cmd
        assert (f"--fmu controller={bad}: controller: the FMU given by --fmu controller={bad} "
                f"(NaiveControllerNoD3.fmu) lacks 1 port(s) the scenario uses: i_D3"
                in r.stderr), r.stderr
        assert "i_D3 (used at $.connections[0].from); it has instead: i_D2" in r.stderr
        assert "plant.i_D3" not in r.stderr or "inputs neither connected" in r.stderr
    assert not (tmp_path / "x.ssp").exists()


def test_plant_variant_with_a_payload_tops_out_where_the_energy_balance_says(fmus):
    """The same plant FMU with a 10 % payload (--set plant.m): the naive controller's force
    is computed for the nominal mass, so the mover now rises to the height where the work
    of F(z) = m_nom g exp(-(pi/tau)(z - z_ce)) equals the heavier weight's, 0.940 mm,
    instead of 2.063 mm: it never reaches z_ce."""
    m = PAPER.m * 1.1
    res = run_scenario(naive(fmus, 0.12), sets={"plant.m": m}, plots=False)
    assert res.summary["overrides"]["set"] == {"plant.m": m}
    k = math.pi / PAPER.tau

    def work(z):
        return PAPER.m * PAPER.g * math.exp(k * Z_CE) / k * (1 - math.exp(-k * z)) - m * PAPER.g * z

    z_top = brentq(work, 1e-6, 1e-2)
    assert z_top == pytest.approx(0.9403e-3, rel=1e-4)
    assert res["plant.z"].max() == pytest.approx(z_top, rel=2e-3)
    assert res["plant.z"].max() < Z_CE
